"""Tests of `import buckrl` against the C++ core and the CLI (ctest label python).

Run by ctest with PYTHONPATH=build/python, BUCKRL_BIN (the CLI) and BUCKRL_ENV_REFERENCE (the C++
environment driven with the same actions) set; or ./buckrl.sh python -m unittest on this file.
"""

import json
import math
import os
import subprocess
import unittest

import numpy as np

import buckrl

BIN = os.environ.get("BUCKRL_BIN", "build/bin/buckrl")
REFERENCE = os.environ.get("BUCKRL_ENV_REFERENCE", "build/bin/buckrl-env-reference")


def action_of(i, k, num_actions):  # as env_reference.cpp
    return (i + 2 * k) % num_actions


def duty_of(i, k):
    return 0.3 + 0.05 * ((i + k) % 9)


def run_python(seed, n, steps, action):
    env = buckrl.VectorEnv(num_envs=n, seed=seed, action=action)
    obs, _ = env.reset()
    out = [obs.ravel()]
    lanes = np.arange(n)
    for k in range(steps):
        if action == "duty":
            a = 0.3 + 0.05 * ((lanes + k) % 9)
        else:
            a = (lanes + 2 * k) % env.num_actions
        obs, reward, _, _, _ = env.step(a)
        out += [obs.ravel(), reward]
    return np.concatenate(out).astype(np.float32)


class Trajectories(unittest.TestCase):
    def test_equal_the_cpp_environment_for_the_same_seed_and_actions(self):
        for action in ("discrete", "duty"):
            with self.subTest(action=action):
                ref = subprocess.run([REFERENCE, "7", "5", "300", action], check=True,
                                     capture_output=True).stdout
                cpp = np.frombuffer(ref, dtype=np.float32)
                py = run_python(7, 5, 300, action)
                self.assertEqual(cpp.shape, py.shape)
                self.assertTrue(np.array_equal(cpp, py))  # bit for bit

    def test_lane_i_of_seed_s_is_lane_0_of_seed_s_plus_i(self):
        a = buckrl.VectorEnv(num_envs=3, seed=10, action="duty")
        b = buckrl.VectorEnv(num_envs=1, seed=12, action="duty")
        oa, ia = a.reset()
        ob, ib = b.reset()
        np.testing.assert_array_equal(oa[2], ob[0])
        self.assertEqual(ia["plant"]["inductance_h"][2], ib["plant"]["inductance_h"][0])
        for k in range(50):
            oa = a.step(np.full(3, 0.5))[0]
            ob = b.step(np.full(1, 0.5))[0]
        np.testing.assert_array_equal(oa[2], ob[0])

    def test_reset_with_a_seed_replays_and_another_seed_differs(self):
        env = buckrl.VectorEnv(num_envs=4, seed=0)
        first = env.reset(seed=3)[1]["plant"]["capacitance_f"]
        again = env.reset(seed=3)[1]["plant"]["capacitance_f"]
        other = env.reset(seed=4)[1]["plant"]["capacitance_f"]
        np.testing.assert_array_equal(first, again)
        self.assertFalse(np.array_equal(first, other))


class Shapes(unittest.TestCase):
    def test_outputs_follow_the_vector_env_conventions(self):
        env = buckrl.VectorEnv(num_envs=8, seed=1)
        obs, info = env.reset()
        self.assertEqual(obs.shape, (8, env.obs_dim))
        self.assertEqual(obs.dtype, np.float32)
        obs, reward, terminated, truncated, info = env.step(np.zeros(8, dtype=np.int32))
        self.assertEqual(reward.shape, (8,))
        self.assertEqual(terminated.dtype, np.bool_)
        self.assertEqual(truncated.shape, (8,))
        self.assertEqual(info["final_obs"].shape, (8, env.obs_dim))
        for key in ("vo_v", "il_a", "vin_v", "d1_a_per_s", "d2_v_per_s"):
            self.assertEqual(info[key].shape, (8,), key)
            self.assertTrue(np.all(np.isfinite(info[key])), key)
        plant = info["plant"]
        self.assertTrue(np.all(plant["inductance_h"] > 0))
        self.assertTrue(np.all(plant["p_cpl_w"] >= 0))
        self.assertGreater(np.ptp(plant["inductance_h"]), 0)  # randomized per lane
        self.assertEqual(env.num_actions, 3)

    def test_an_ended_episode_auto_resets_and_keeps_its_final_observation(self):
        env = buckrl.VectorEnv(num_envs=4, seed=2, action="duty",
                               sets=["env.episode_s=0.001", "env.start_rest_prob=0"])
        env.reset()
        steps = round(0.001 / env.agent_dt_s)
        for k in range(steps):
            obs, _, terminated, truncated, info = env.step(np.full(4, 0.5))
            if k < steps - 1:
                self.assertFalse(np.any(truncated))
        self.assertTrue(np.all(truncated | terminated))
        self.assertFalse(np.array_equal(obs, info["final_obs"]))

    def test_d1_and_d2_vanish_on_the_nominal_plant(self):
        fixed = ["randomize.inductance_h=[0.002, 0.002]", "randomize.capacitance_f=[0.00015, 0.00015]",
                 "randomize.vin_v=[200, 200]", "randomize.p_cpl_w=[300, 300]",
                 "env.load_steps_per_episode=0"]
        env = buckrl.VectorEnv(num_envs=2, seed=0, sets=fixed)
        info = env.reset()[1]
        np.testing.assert_allclose(info["d1_a_per_s"], 0.0, atol=1e-6)
        np.testing.assert_allclose(info["d2_v_per_s"], 0.0, atol=1e-6)


class BadInput(unittest.TestCase):
    def assertRaisesNaming(self, exc, text, fn, *args, **kwargs):
        with self.assertRaises(exc) as cm:
            fn(*args, **kwargs)
        self.assertIn(text, str(cm.exception))

    def test_bad_config_and_arguments_raise_value_error_naming_them(self):
        self.assertRaisesNaming(ValueError, "env.nonsense", buckrl.VectorEnv,
                                sets=["env.nonsense=3"])
        self.assertRaisesNaming(ValueError, "dqn.gamma", buckrl.VectorEnv, sets=["dqn.gamma=7"])
        self.assertRaisesNaming(ValueError, "num_envs", buckrl.VectorEnv, num_envs=0)
        self.assertRaisesNaming(ValueError, "action", buckrl.VectorEnv, action="torque")
        self.assertRaisesNaming(ValueError, "nope.toml", buckrl.VectorEnv, config="nope.toml")

    def test_bad_actions_raise_value_error_naming_the_lane(self):
        env = buckrl.VectorEnv(num_envs=3)
        env.reset()
        self.assertRaisesNaming(ValueError, "actions[1] = 5", env.step, np.array([0, 5, 1]))
        self.assertRaisesNaming(ValueError, "shape (3,)", env.step, np.zeros(4, dtype=int))
        self.assertRaisesNaming(ValueError, "integer", env.step, np.zeros(3))
        duty = buckrl.VectorEnv(num_envs=2, action="duty")
        duty.reset()
        self.assertRaisesNaming(ValueError, "duty[0] = nan", duty.step, np.array([np.nan, 0.5]))
        self.assertRaisesNaming(ValueError, "duty[1] = 1.5", duty.step, np.array([0.5, 1.5]))

    def test_bad_scenarios_and_controllers_raise_naming_them(self):
        self.assertRaisesNaming(ValueError, "no-such-scenario", buckrl.evaluate,
                                "no-such-scenario", ["pi"])
        self.assertRaisesNaming(ValueError, "wat", buckrl.evaluate, "paper-startup", ["wat"])
        self.assertRaisesNaming(ValueError, "controllers[0]", buckrl.evaluate, "paper-startup",
                                [42])


class Scoring(unittest.TestCase):
    def test_the_scorer_equals_the_cli_json(self):
        cli = subprocess.run([BIN, "eval", "-c", "pi", "-c", "pi-tuned", "-s", "paper-500w",
                              "--json"], check=True, capture_output=True, text=True).stdout
        want = json.loads(cli)
        got = buckrl.evaluate("paper-500w", ["pi", "pi-tuned"])
        self.assertEqual(got["scenario"], want["scenario"])
        for g, w in zip(got["results"], want["results"]):
            g.pop("wall_s")
            w.pop("wall_s")
            self.assertEqual(g, w)
        trace = got["traces"][1]
        self.assertEqual(trace["vo_v"].shape, trace["t_s"].shape)
        self.assertAlmostEqual(trace["t_s"][-1], 0.2, places=3)

    def test_a_callable_controller_is_scored_like_any_other(self):
        def half(t, vo, il, vin):
            return 0.5

        # The same open loop as the CLI's duty:0.5: the same run, metric for metric.
        got = buckrl.evaluate("paper-startup", [half, "duty:0.5", "pi"])
        self.assertEqual(got["results"][0]["controller"], "half")
        self.assertIn("pi", got["results"][0]["versus"])
        self.assertEqual(got["results"][0]["events"], got["results"][1]["events"])
        self.assertEqual(got["results"][0]["status"], got["results"][1]["status"])
        np.testing.assert_array_equal(got["traces"][0]["vo_v"], got["traces"][1]["vo_v"])

    def test_a_callable_that_raises_or_returns_nan_is_reported(self):
        def boom(t, vo, il, vin):
            if t > 0.001:
                raise ZeroDivisionError("on purpose")
            return 0.5

        with self.assertRaises(RuntimeError) as cm:
            buckrl.evaluate("paper-startup", [boom])
        self.assertIn("boom raised at t = 0.00105", str(cm.exception))
        self.assertIn("on purpose", str(cm.exception))
        got = buckrl.evaluate("paper-startup", [lambda t, vo, il, vin: math.nan])
        self.assertEqual(got["results"][0]["status"], "diverged")
        self.assertIn("non-finite duty", got["results"][0]["message"])
        with self.assertRaises(RuntimeError) as cm:
            buckrl.evaluate("paper-startup", [lambda t, vo, il, vin: "half"])
        self.assertIn("returned no number", str(cm.exception))


if __name__ == "__main__":
    unittest.main()
