"""Train a policy for hla_mj's station keeping with PPO (Stable-Baselines3), if installed.

    pip install stable-baselines3
    python examples/rl/train_ppo.py --steps 200000 --out ppo_station_keeping

Not run in CI (minutes to hours). Trains on the vector environment
(hla_mj.envs.make_vector_env, one vehicle a worker), then scores the policy as
examples/rl/baselines.py scores the FCS and a random policy.
"""
import argparse
import sys

import gymnasium as gym
import numpy as np

import hla_mj.envs  # noqa: F401  (registers the ids)
from hla_mj.envs.policies import evaluate


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000, help="training agent steps")
    ap.add_argument("--envs", type=int, default=4, help="vehicles stepped together")
    ap.add_argument("--out", default="ppo_station_keeping")
    args = ap.parse_args()
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
    except ImportError:
        print("stable-baselines3 is not installed: pip install stable-baselines3", file=sys.stderr)
        return 1
    venv = make_vec_env(lambda: gym.make("hla_mj/StationKeeping-v0"), n_envs=args.envs)
    model = PPO("MlpPolicy", venv, n_steps=1024, batch_size=256, gamma=0.995, verbose=1)
    model.learn(total_timesteps=args.steps)
    model.save(args.out)
    env = gym.make("hla_mj/StationKeeping-v0")

    class Learned:
        def reset(self):
            pass

        def __call__(self, obs):
            return np.asarray(model.predict(obs, deterministic=True)[0], dtype=np.float32)
    print("learned policy:", evaluate(env, Learned(), episodes=3, seed=0))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
