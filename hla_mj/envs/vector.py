"""Many vehicles stepped at once: a Gymnasium vector environment over the airship envs.

Each sub-environment owns its ship (its own MuJoCo model and data, its own compiled
force kernel call); one :meth:`AirshipVectorEnv.step` applies every action, advances
every ship by the agent step in ONE compiled call (:func:`hla_mj.simulation.batch.step_ships`:
all the vehicles' physics steps without Python between them, not a Python loop over
single environments' ``step``), then computes observations, rewards and flags per
vehicle. The states are bit for bit those of the single environments (tested);
``batched=False`` steps each sub-environment by its own ``step`` instead (the reference).
``benchmarks/envs_vs_step.py`` measures both against ``Airship.step``. An episode that
ends is reset at the next call (Gymnasium's ``next_step`` autoreset): that call returns
the reset observation, reward 0.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

__all__ = ["AirshipVectorEnv"]


class AirshipVectorEnv(VectorEnv):
    """``num_envs`` copies of a registered hla_mj environment (keywords to each; ``batched``:
    the physics of all of them in one compiled call, default True; ``threads``: shared
    among that many threads, default 1)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}

    def __init__(self, env_id: str, num_envs: int = 4, batched: bool = True, threads: int = 1, **kwargs):
        if num_envs < 1:
            raise ValueError(f"num_envs: expected >= 1, got {num_envs}")
        spec = gym.spec(env_id)
        from gymnasium.envs.registration import load_env_creator
        creator = load_env_creator(spec.entry_point)
        self.envs = [creator(**kwargs) for _ in range(num_envs)]
        self.num_envs = num_envs
        e0 = self.envs[0]
        self.single_observation_space = e0.observation_space
        self.single_action_space = e0.action_space
        self.observation_space = gym.vector.utils.batch_space(e0.observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(e0.action_space, num_envs)
        self.render_mode = e0.render_mode
        self.spec = spec
        self._done = np.zeros(num_envs, dtype=bool)
        self._obs = np.zeros((num_envs,) + e0.observation_space.shape, dtype=np.float32)
        from hla_mj.simulation.batch import compiled_batch_ready
        self.batched = bool(batched) and all(compiled_batch_ready(e.ship) for e in self.envs)
        if threads < 1:
            raise ValueError(f"threads: expected >= 1, got {threads}")
        self.threads = int(threads)

    def reset(self, *, seed=None, options=None):
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
        infos = {}
        for i, (e, s) in enumerate(zip(self.envs, seeds)):
            self._obs[i], info = e.reset(seed=s, options=options)
            infos = self._add_info(infos, info, i)
        self._done[:] = False
        return self._obs.copy(), infos

    def step(self, actions):
        actions = np.asarray(actions)
        rew = np.zeros(self.num_envs)
        term = np.zeros(self.num_envs, dtype=bool)
        trunc = np.zeros(self.num_envs, dtype=bool)
        infos = {}
        if not self.batched:
            for i, e in enumerate(self.envs):
                if self._done[i]:
                    self._obs[i], info = e.reset()
                else:
                    self._obs[i], rew[i], term[i], trunc[i], info = e.step(actions[i])
                infos = self._add_info(infos, info, i)
            self._done = term | trunc
            return self._obs.copy(), rew, term, trunc, infos
        from hla_mj.simulation.batch import step_ships
        live = [i for i in range(self.num_envs) if not self._done[i]]
        acts = {i: self.envs[i]._apply_action(actions[i]) for i in live}
        fails = dict(zip(live, step_ships([self.envs[i].ship for i in live], self.envs[0].n_sub, self.threads)))
        for i, e in enumerate(self.envs):
            if self._done[i]:
                self._obs[i], info = e.reset()
            else:
                self._obs[i], rew[i], term[i], trunc[i], info = e._finish_step(acts[i], fails[i] is not None)
            infos = self._add_info(infos, info, i)
        self._done = term | trunc
        return self._obs.copy(), rew, term, trunc, infos

    def render(self):
        return tuple(e.render() for e in self.envs)

    def close_extras(self, **kwargs):
        for e in self.envs:
            e.close()
