"""Scores of the FCS baseline and of a random policy on hla_mj's Gymnasium environments.

    python examples/rl/baselines.py [--episodes 3]

The score is the mean return over episodes from seeds 0, 1, 2, ... (hla_mj.envs.policies.evaluate);
the FCS is hla_mj's scheduled flight control system with position hold
(hla_mj.envs.policies.FCSPolicy), what a learned policy should beat.
"""
import argparse
import time

import gymnasium as gym

import hla_mj.envs
from hla_mj.envs.policies import FCSPolicy, RandomPolicy, evaluate


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=3)
    args = ap.parse_args()
    print(f"{'environment':28s} {'policy':7s} {'score':>9s}  returns; episode length s; success")
    for env_id in sorted(hla_mj.envs.ENV_IDS):
        env = gym.make(env_id)
        for name, pol in (("FCS", FCSPolicy(env)), ("random", RandomPolicy(env, seed=0))):
            t0 = time.perf_counter()
            r = evaluate(env, pol, episodes=args.episodes, seed=0)
            print(f"{env_id:28s} {name:7s} {r['score']:9.1f}  {[round(x, 1) for x in r['returns']]}; "
                  f"{[round(x) for x in r['lengths_s']]}; {r['successes']}  ({time.perf_counter() - t0:.0f} s)")
        env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
