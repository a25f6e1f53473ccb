"""Train a policy for hla_mj's station keeping with PPO (Stable-Baselines3), if installed.

    pip install stable-baselines3          # with PyTorch; CPU is enough
    python examples/rl/train_ppo.py --steps 60000 --out ppo_station_keeping

Not run in CI (minutes to hours). Trains on hla_mj's vector environment (the vehicles'
physics in one compiled call, hla_mj.envs.make_vector_env) through a small adapter to
Stable-Baselines3's VecEnv API, with a stated budget of agent steps (``--steps``; each 0.1 s
of flight). Writes to ``--out``: the model (``model.zip``, with the observation normalisation
``vec_normalize.pkl``), the learning curve (every
finished training episode's return and length against the agent steps so far,
``learning_curve.csv`` and ``learning_curve.png``) and ``scores.json``: the learned policy
scored as examples/rl/baselines.py scores the FCS baseline and a random policy (mean
return over seeds 0, 1, 2, ..., ``--episodes``), beside them.

Station keeping's episode is 120 s (1,200 agent steps, at most 1 a step): a policy that
only survives scores near 0 or below, the FCS about 1,100, a random policy about -12,000.
"""
import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import hla_mj.envs
from hla_mj.envs.policies import FCSPolicy, RandomPolicy, evaluate


def sb3_vec_env(venv):
    """Stable-Baselines3's VecEnv over an :class:`hla_mj.envs.vector.AirshipVectorEnv`
    (SB3 resets a finished episode at once and hands its last observation in
    ``infos[i]["terminal_observation"]``; the Gymnasium vector env resets at the next call)."""
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class HLAVecEnv(VecEnv):
        def __init__(self):
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
            self._actions = None
            self._seed = 0

        def reset(self):
            obs, _ = venv.reset(seed=self._seed)
            self._seed += venv.num_envs
            return obs

        def step_async(self, actions):
            self._actions = np.asarray(actions, dtype=np.float32)

        def step_wait(self):
            obs, rew, term, trunc, info = venv.step(self._actions)
            infos = [{} for _ in range(self.num_envs)]
            done = term | trunc
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                obs[i], _ = venv.envs[i].reset(seed=self._seed)
                self._seed += 1
            venv._done[:] = False                  # reset here, not at the next call
            return obs, rew.astype(np.float32), done, infos

        def close(self):
            venv.close()

        def get_attr(self, name, indices=None):
            return [getattr(venv.envs[i], name) for i in self._get_indices(indices)]

        def set_attr(self, name, value, indices=None):
            for i in self._get_indices(indices):
                setattr(venv.envs[i], name, value)

        def env_method(self, name, *args, indices=None, **kw):
            return [getattr(venv.envs[i], name)(*args, **kw) for i in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False for _ in self._get_indices(indices)]

    return HLAVecEnv()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=60_000, help="training budget, agent steps (0.1 s each)")
    ap.add_argument("--envs", type=int, default=4, help="vehicles stepped together")
    ap.add_argument("--episodes", type=int, default=3, help="evaluation episodes per policy")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="ppo_station_keeping", help="output folder")
    args = ap.parse_args()
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    except ImportError:
        print("stable-baselines3 is not installed: pip install stable-baselines3", file=sys.stderr)
        return 1
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # returns recorded before normalisation (VecMonitor inside); observations and rewards
    # normalised by running statistics (the station-keeping reward falls quadratically with the
    # drift: a random start costs hundreds a step, which PPO's value function cannot follow raw)
    venv = VecNormalize(VecMonitor(sb3_vec_env(hla_mj.envs.make_vector_env("hla_mj/StationKeeping-v0", args.envs))),
                        gamma=0.995)
    curve = []

    class Curve(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                ep = info.get("episode")
                if ep:
                    curve.append((self.num_timesteps, float(ep["r"]), float(ep["l"]), time.perf_counter() - t0))
            return True

    # a gentle initial policy (action std e^-1.5 = 0.22 of the range about the trim commands)
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=256, gamma=0.995, learning_rate=3e-4,
                policy_kwargs={"log_std_init": -1.5}, seed=args.seed, device="cpu", verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps, callback=Curve())
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    venv.save(str(out / "vec_normalize.pkl"))
    venv.training = False
    with open(out / "learning_curve.csv", "w") as fh:
        fh.write("agent_steps,episode_return,episode_length_steps,wall_s\n")
        for row in curve:
            fh.write(",".join(f"{x:g}" for x in row) + "\n")
    env = gym.make("hla_mj/StationKeeping-v0")

    class Learned:
        def reset(self):
            pass

        def __call__(self, obs):
            return np.asarray(model.predict(venv.normalize_obs(obs), deterministic=True)[0], dtype=np.float32)
    scores = {"budget_agent_steps": args.steps, "vehicles": args.envs, "train_wall_s": wall,
              "training_episodes": len(curve)}
    for name, pol in (("learned", Learned()), ("FCS", FCSPolicy(env)), ("random", RandomPolicy(env, seed=0))):
        r = evaluate(env, pol, episodes=args.episodes, seed=0)
        scores[name] = {k: r[k] for k in ("score", "returns", "lengths_s")}
        print(f"{name:8s} score {r['score']:10.1f}  returns {[round(x, 1) for x in r['returns']]}  "
              f"episode s {[round(x) for x in r['lengths_s']]}", flush=True)
    (out / "scores.json").write_text(json.dumps(scores, indent=2))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4))
        if curve:
            c = np.array(curve)
            ax.plot(c[:, 0], c[:, 1], ".", alpha=0.5, label="training episode return")
            k = max(1, len(c) // 10)
            if len(c) >= k:
                ax.plot(c[k - 1:, 0], np.convolve(c[:, 1], np.ones(k) / k, mode="valid"), "-",
                        label=f"mean of {k}")
        for name, style in (("FCS", "g--"), ("random", "r:"), ("learned", "k-.")):
            ax.axhline(scores[name]["score"], color=style[0], ls=style[1:], label=f"{name} (evaluation)")
        ax.set_xlabel("agent steps (0.1 s each)")
        ax.set_ylabel("episode return")
        ax.set_yscale("symlog", linthresh=100.0)
        ax.set_title(f"PPO on hla_mj/StationKeeping-v0, {args.steps} steps, {args.envs} vehicles, CPU")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "learning_curve.png", dpi=120)
    except ImportError:
        pass
    print(f"trained {args.steps} agent steps in {wall:.0f} s; {len(curve)} training episodes; wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
