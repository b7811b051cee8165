#!/usr/bin/env python3
"""Learn a buck converter's duty law with numpy alone, then score it against pi-tuned.

    ./buckrl.sh python examples/random_search_duty.py [--quick]

The policy is linear in four features of what the ADC reads each period (the PI's own plus a
feed-forward): duty = clip(theta . [Vref/Vin, e/Vref, integral of e, iL/Imax], 0, 1). The
cross-entropy method searches theta on buckrl.VectorEnv with the continuous duty action: every
lane of the vector environment runs one candidate on its own randomized plant (L, C, Vin, CPL
and its steps drawn per episode), so one vectorized rollout scores the whole population. The
learned law is then run on the paper's 300 -> 900 -> 300 W scenario by buckrl's scorer, beside
pi-tuned and the untrained start (theta = 0: duty 0), with the CLI's metrics and bounds.
Exits 1 if the trained law does not beat its untrained start.
"""

import argparse
import sys

import numpy as np

import buckrl

VREF_V = 100.0
IMAX_A = 20.0


def features(vo, il, vin, integral):
    e = (VREF_V - vo) / VREF_V
    return np.stack([VREF_V / np.maximum(vin, 1.0), e, integral, il / IMAX_A], axis=-1)


def rollout(env, thetas, seed, steps):
    """Mean reward per step of each lane's theta (one row per lane) on a fresh reset."""
    _, info = env.reset(seed=seed)
    integral = np.zeros(env.num_envs)
    total = np.zeros(env.num_envs)
    dt = env.agent_dt_s
    for _ in range(steps):
        f = features(info["vo_v"], info["il_a"], info["vin_v"], integral)
        duty = np.clip(np.sum(f * thetas, axis=1), 0.0, 1.0)
        _, reward, terminated, truncated, info = env.step(duty)
        total += reward
        integral += (VREF_V - info["vo_v"]) / VREF_V * dt * 1000.0  # per ms
        integral[terminated | truncated] = 0.0  # the lane auto-reset
    return total / steps


def cross_entropy(env, iterations, steps, rng):
    mean, std = np.zeros(4), np.array([0.5, 2.0, 2.0, 0.5])
    elite = max(2, env.num_envs // 5)
    for it in range(iterations):
        thetas = mean + std * rng.standard_normal((env.num_envs, 4))
        thetas[0] = mean  # keep the current mean in the population
        score = rollout(env, thetas, seed=1000 + it, steps=steps)
        best = thetas[np.argsort(score)[-elite:]]
        mean, std = best.mean(axis=0), best.std(axis=0) + 0.02
        print(f"iteration {it + 1}: best {score.max():.4f}, mean {score.mean():.4f} reward/step")
    return mean


def law(theta):
    """The learned law as a buckrl controller: f(t, vo, il, vin) -> duty, with its integral."""
    state = {"integral": 0.0, "t": 0.0}

    def learned(t, vo, il, vin):
        if t == 0.0:
            state["integral"] = 0.0
        f = features(np.array(vo), np.array(il), np.array(vin), np.array(state["integral"]))
        state["integral"] += (VREF_V - vo) / VREF_V * (t - state["t"]) * 1000.0
        state["t"] = t
        return float(np.clip(f @ theta, 0.0, 1.0))

    return learned


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a small budget (the test suite's)")
    args = ap.parse_args()
    iterations, lanes, steps = (6, 32, 400) if args.quick else (20, 64, 2000)
    env = buckrl.VectorEnv(num_envs=lanes, seed=0, action="duty",
                           sets=[f"env.episode_s={steps * 5e-5:.4f}"])
    theta = cross_entropy(env, iterations, steps, np.random.default_rng(0))
    print("theta:", np.array2string(theta, precision=4))

    held_out = buckrl.VectorEnv(num_envs=16, seed=99, action="duty",
                                sets=[f"env.episode_s={steps * 5e-5:.4f}"])
    trained = rollout(held_out, np.tile(theta, (16, 1)), seed=99, steps=steps).mean()
    untrained = rollout(held_out, np.zeros((16, 4)), seed=99, steps=steps).mean()
    print(f"held-out plants: trained {trained:.4f}, untrained {untrained:.4f} reward/step")

    start = law(np.zeros(4))
    start.__name__ = "untrained"
    learned = law(theta)
    report = buckrl.evaluate("paper-900w", [learned, start, "pi-tuned"], traces=False)
    for r in report["results"]:
        events = ", ".join(f"{e['kind']} at {e['t_s']:.2f} s: peak {e['peak_deviation_v']:.2f} V, "
                           f"IAE {1e3 * e['iae_v_s']:.1f} mV s" for e in r["events"])
        print(f"{r['controller']:10s} {r['status']:9s} {events}")
    iae = [sum(e["iae_v_s"] for e in r["events"]) for r in report["results"]]
    if not (trained > untrained and iae[0] < iae[1]):
        print("the trained law does not beat its untrained start", file=sys.stderr)
        return 1
    print(f"the trained law beats its untrained start (IAE {iae[0]:.3f} vs {iae[1]:.3f} V s); "
          f"pi-tuned: {iae[2]:.3f} V s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
