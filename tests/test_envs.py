"""The Gymnasium environments (issue 28): the API (Gymnasium's own env checker), seeding,
rendering, the vector environment, and the FCS baseline against a random policy."""
import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import hla_mj.envs  # noqa: E402  (registers the ids)
from hla_mj.envs.policies import FCSPolicy, RandomPolicy, evaluate  # noqa: E402

IDS = sorted(hla_mj.envs.ENV_IDS)


@pytest.fixture(scope="module")
def envs():
    out = {i: gym.make(i) for i in IDS}
    yield out
    for e in out.values():
        e.close()


@pytest.mark.parametrize("env_id", IDS)
def test_check_env(envs, env_id):
    """Gymnasium's env checker passes (spaces, reset/step signatures, seeding determinism)."""
    from gymnasium.utils.env_checker import check_env
    check_env(envs[env_id].unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_seeding_reproduces_an_episode(envs, env_id):
    """Regression of the seeding: the same seed and actions give the same observations and
    rewards bit for bit (turbulence field included); another seed another start."""
    env = envs[env_id]
    rng = np.random.default_rng(3)
    acts = rng.uniform(-0.3, 0.3, (15,) + env.action_space.shape).astype(np.float32)

    def run(seed):
        o, _ = env.reset(seed=seed)
        obs, rew = [o], []
        for a in acts:
            o, r, *_ = env.step(a)
            obs.append(o)
            rew.append(r)
        return np.array(obs), np.array(rew)
    a1, r1 = run(7)
    a2, r2 = run(7)
    b, _ = run(8)
    assert np.array_equal(a1, a2) and np.array_equal(r1, r2)
    assert not np.array_equal(a1[0], b[0])
    assert env.observation_space.contains(a1[-1])


def test_controls_action_type_and_bad_action():
    """The 16-control action interface; a wrong-shaped action is refused with the shape."""
    env = gym.make("hla_mj/StationKeeping-v0", action_type="controls")
    assert env.action_space.shape == (16,)
    env.reset(seed=0)
    o, r, term, trunc, _ = env.step(np.zeros(16, dtype=np.float32))
    assert np.all(np.isfinite(o)) and not term
    with pytest.raises(ValueError, match="expected shape"):
        env.step(np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="action_type"):
        gym.make("hla_mj/StationKeeping-v0", action_type="pedals")
    env.close()


def test_render_rgb_array():
    """render() draws the scene with the offscreen renderer: an RGB image with the airship
    in it (not one flat colour)."""
    env = gym.make("hla_mj/StationKeeping-v0", render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    env.close()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    assert img.std() > 5.0


def test_vector_env_matches_single(envs):
    """Independent solution: each vehicle of the vector env follows the single env with the
    same seed and actions exactly; an ended episode resets at the next step (reward 0)."""
    venv = hla_mj.envs.make_vector_env("hla_mj/StationKeeping-v0", 2)
    obs, _ = venv.reset(seed=11)
    single = envs["hla_mj/StationKeeping-v0"]
    o1, _ = single.reset(seed=12)
    assert np.array_equal(obs[1], o1)
    a = np.full((2, 6), 0.1, dtype=np.float32)
    for _ in range(5):
        obs, rew, term, trunc, _ = venv.step(a)
        o1, r1, *_ = single.step(a[1])
    assert np.array_equal(obs[1], o1) and rew[1] == r1
    assert obs.shape == (2, 24) and rew.shape == (2,)
    venv.envs[0].t = venv.envs[0].episode_s          # end vehicle 0's episode
    _, _, _, trunc, _ = venv.step(a)
    assert trunc[0] and not trunc[1]
    obs, rew, _, _, _ = venv.step(a)
    assert rew[0] == 0.0 and venv.envs[0].t == 0.0
    venv.close()


@pytest.mark.parametrize("env_id", IDS)
def test_fcs_baseline_beats_random(env_id):
    """The FCS baseline scores above a random policy on a shortened (25 s) episode, and holds
    station within 30 ft (station keeping) / stays up (placement)."""
    env = gym.make(env_id)
    env.unwrapped.episode_s = 25.0
    fcs = evaluate(env, FCSPolicy(env), episodes=1, seed=0)
    rnd = evaluate(env, RandomPolicy(env, seed=0), episodes=1, seed=0)
    env.close()
    assert fcs["score"] > rnd["score"]
    assert not fcs["terminated"][0]


def test_observation_states_are_the_linearization_states(envs):
    """Independent solution: the observation's paper states equal
    hla_mj.analysis.linearize.state_map of the same MuJoCo state (after random steps)."""
    from hla_mj.analysis.linearize import state_map
    env = envs["hla_mj/StationKeeping-v0"].unwrapped
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(20):
        env.step(rng.uniform(-1, 1, 6).astype(np.float32))
    y = env._paper_states().copy()
    assert np.allclose(y, state_map(env.ship, env.ship.data.qpos, env.ship.data.qvel), rtol=0, atol=1e-12)


def test_batched_physics_equals_airship_step():
    """Independent solution: the vector env's one compiled call for all vehicles
    (hla_mj.simulation.batch.step_ships, here on two threads) leaves each ship in the state
    Airship.step leaves it in, bit for bit (placement: ground contact; station keeping:
    turbulence grown ahead), and
    the batched vector env's observations equal the Python loop's (batched=False)."""
    from hla_mj.simulation.batch import step_ships
    for env_id in IDS:
        a = [gym.make(env_id).unwrapped for _ in range(2)]
        b = [gym.make(env_id).unwrapped for _ in range(2)]
        for i, (ea, eb) in enumerate(zip(a, b)):
            ea.reset(seed=i)
            eb.reset(seed=i)
        for _ in range(3):
            for ea in a:
                ea.ship.step(ea.n_sub)
            assert step_ships([eb.ship for eb in b], b[0].n_sub, threads=2) == [None, None]
        for ea, eb in zip(a, b):
            assert np.array_equal(ea.ship.data.qpos, eb.ship.data.qpos)
            assert np.array_equal(ea.ship.data.qvel, eb.ship.data.qvel)
            assert ea.ship.data.time == eb.ship.data.time
            ea.close()
            eb.close()
    v1 = hla_mj.envs.make_vector_env("hla_mj/PayloadPlacement-v0", 2)
    v0 = hla_mj.envs.make_vector_env("hla_mj/PayloadPlacement-v0", 2, batched=False)
    assert v1.batched and not v0.batched
    o1, _ = v1.reset(seed=3)
    o0, _ = v0.reset(seed=3)
    act = np.full((2, 6), -0.2, dtype=np.float32)
    for _ in range(3):
        o1, r1, *_ = v1.step(act)
        o0, r0, *_ = v0.step(act)
    assert np.array_equal(o1, o0) and np.array_equal(r1, r0)
    v1.close()
    v0.close()
