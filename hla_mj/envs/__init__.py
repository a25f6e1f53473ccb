"""Gymnasium environments of hla_mj (the optional extra ``pip install ".[rl]"``).

Registered under the ``hla_mj/`` namespace when this package is imported (and by
Gymnasium itself through the ``gymnasium.envs`` entry point)::

    import gymnasium as gym
    import hla_mj.envs                                  # registers the ids
    env = gym.make("hla_mj/StationKeeping-v0")          # or PayloadPlacement-v0
    envs = hla_mj.envs.make_vector_env("hla_mj/StationKeeping-v0", 8)

:mod:`hla_mj.envs.airship_env` documents observations, actions, rewards and
termination; :mod:`hla_mj.envs.policies` has the flight control system as a baseline
policy and the evaluation of a policy's score.
"""
from __future__ import annotations

__all__ = ["ENV_IDS", "register_envs", "make_vector_env"]

#: id -> entry point.
ENV_IDS = {"hla_mj/StationKeeping-v0": "hla_mj.envs.airship_env:StationKeepingEnv",
           "hla_mj/PayloadPlacement-v0": "hla_mj.envs.airship_env:PayloadPlacementEnv"}


def register_envs() -> None:
    """Register the environments with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry
    for env_id, entry in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry, vector_entry_point="hla_mj.envs.vector:AirshipVectorEnv")


def make_vector_env(env_id: str, num_envs: int, **kwargs):
    """``num_envs`` vehicles stepped together (:class:`hla_mj.envs.vector.AirshipVectorEnv`)."""
    from hla_mj.envs.vector import AirshipVectorEnv
    register_envs()
    return AirshipVectorEnv(env_id, num_envs, **kwargs)


register_envs()
