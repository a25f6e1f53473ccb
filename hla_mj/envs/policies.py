"""Baseline policies for the airship environments, and a policy's score.

:class:`FCSPolicy` flies hla_mj's scheduled flight control system
(:mod:`hla_mj.control.fcs`, ``controller.toml``, position hold on) through the
environment's action interface (the six mixer commands): what a learned policy
should beat. :class:`RandomPolicy` samples the action space. :func:`evaluate` runs
episodes from fixed seeds and returns the mean return (the score).
"""
from __future__ import annotations

import numpy as np

from hla_mj.core import units

__all__ = ["FCSPolicy", "RandomPolicy", "evaluate"]


class FCSPolicy:
    """The flight control system as a policy: position hold over the target point.

    For payload placement it first moves over the pad (``hover_s``), then lowers the
    altitude reference at ``descent_ft_s`` until the container is down.

    Parameters
    ----------
    env : gymnasium.Env
        An hla_mj environment with ``action_type="commands"`` (wrappers allowed).
    """

    def __init__(self, env, descent_ft_s: float = 1.5, hover_s: float = 30.0):
        from hla_mj.control.fcs import FlightControlSystem
        base = env.unwrapped
        if base.action_type != "commands":
            raise ValueError("FCSPolicy: needs action_type='commands' (the FCS drives the mixer commands)")
        self.env = base
        self.fcs = FlightControlSystem(ship=base.ship, position_hold=True)
        self.descent = descent_ft_s * units.FT
        self.hover_s = hover_s
        self._h0 = 0.0

    def reset(self) -> None:
        """Call after ``env.reset()``: references at the target from the trim's sensor readings."""
        import mujoco
        e = self.env
        ship, d = e.ship, e.ship.data
        q, v = d.qpos.copy(), d.qvel.copy()
        d.qpos[:], d.qvel[:] = e.op.qpos, e.op.qvel
        mujoco.mj_forward(ship.model, d)
        self.fcs.reset(ship, e.op)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(ship.model, d)
        shift = e.target - e._y_trim[9:12]            # target minus the trim place (north, east, up), m
        r = self.fcs.reference
        from hla_mj.control.controller_file import REFERENCES
        i_n, i_e, i_h = (REFERENCES.index(k) for k in ("north", "east", "h"))
        r[i_n] += shift[0]
        r[i_e] += shift[1]
        r[i_h] += shift[2]
        self._h0 = float(r[i_h])

    def __call__(self, obs) -> np.ndarray:
        e = self.env
        if hasattr(e, "pad") and e.t >= self.hover_s:
            from hla_mj.control.controller_file import REFERENCES
            self.fcs.reference[REFERENCES.index("h")] = self._h0 - self.descent * (e.t - self.hover_s)
        self.fcs.step(e.ship, t=e.t)
        cmd = np.asarray(e.ship.data.ctrl[0:6], dtype=float)
        return np.clip((cmd - e._ctrl0[0:6]) / e._scale, -1.0, 1.0).astype(np.float32)


class RandomPolicy:
    """Uniform samples of the action space (seeded)."""

    def __init__(self, env, seed: int = 0):
        self.space = env.action_space
        self.space.seed(seed)

    def reset(self) -> None:
        pass

    def __call__(self, obs) -> np.ndarray:
        return self.space.sample()


def evaluate(env, policy, episodes: int = 3, seed: int = 0) -> dict:
    """Run ``episodes`` from seeds ``seed, seed + 1, ...``; the mean return is the score.

    Returns
    -------
    dict
        ``score`` (mean return), ``returns``, ``lengths_s``, ``successes`` (placement),
        ``terminated`` (failures or touchdowns) per episode.
    """
    rets, lens, succ, terms = [], [], [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        policy.reset()
        total, done, info, term = 0.0, False, {}, False
        while not done:
            obs, r, term, trunc, info = env.step(policy(obs))
            total += r
            done = term or trunc
        rets.append(total)
        lens.append(float(info.get("t_s", env.unwrapped.t)))
        succ.append(bool(info.get("success", False)))
        terms.append(bool(term))
    return {"score": float(np.mean(rets)), "returns": rets, "lengths_s": lens, "successes": succ,
            "terminated": terms}
