#!/usr/bin/env python3
"""env-steps/s of buckrl.VectorEnv through Python against the same C++ loop in the same run.

    ./buckrl.sh python tests/bench/python_env.py [--repetitions 3]

For 16, 256 and 4096 environments: the C++ rate (buckrl._cpp_steps_per_s: VectorEnv stepped
from C++ with no Python in the loop) and the Python rate (env.step from a Python loop, numpy
actions in, numpy observations, rewards, flags and info out), each the best of the
repetitions, and their ratio. Discrete actions (the DQN's) and the continuous duty.
"""

import argparse
import time

import numpy as np

import buckrl


def python_rate(n, steps, action):
    env = buckrl.VectorEnv(num_envs=n, seed=0, action=action)
    env.reset()
    if action == "duty":
        acts = [np.full(n, 0.5)] * steps
    else:
        acts = [(np.arange(n) + k) % env.num_actions for k in range(steps)]
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    return steps * n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repetitions", type=int, default=3)
    args = ap.parse_args()
    print(f"{'action':8s} {'envs':>5s} {'C++ steps/s':>12s} {'Python steps/s':>15s} {'ratio':>6s}")
    for action in ("discrete", "duty"):
        for n in (16, 256, 4096):
            steps = max(20, 400_000 // n)
            cpp = max(buckrl._cpp_steps_per_s(n, steps, action) for _ in range(args.repetitions))
            py = max(python_rate(n, steps, action) for _ in range(args.repetitions))
            print(f"{action:8s} {n:5d} {cpp:12.4g} {py:15.4g} {py / cpp:6.1%}")


if __name__ == "__main__":
    main()
