#!/usr/bin/python3
"""datasets/experiments/exposure.py on constructed impact streams whose survival is known
analytically: a homogeneous Poisson stream gives form B (not form A), a mixture of two rates gives
the mixture of two exponentials, identical deterministic streams give exp(−A(t)) exactly, the
controls leave a homogeneous stream at form B and find a count spread, and the burst statistic sees
pairs and no excess in a Poisson stream. Exit 77 (skipped) without numpy and scipy."""
import math
import os
import sys
import tempfile
import unittest

try:
    import numpy as np
    import scipy  # noqa: F401
except ImportError:
    print("numpy or scipy missing: skipped")
    sys.exit(77)

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "datasets", "experiments"))
import exposure  # noqa: E402

TIMES = np.round(np.arange(0, 11) * 0.1, 10)


def poisson_stream(rng, n, rate_per_s, window_s, a_values, a_probs):
    counts = rng.poisson(rate_per_s * window_s, n)
    p = np.repeat(np.arange(n), counts)
    t = rng.uniform(0, window_s, len(p))
    a = rng.choice(a_values, len(p), p=a_probs)
    return t, p, a


class Survival(unittest.TestCase):
    def test_identical_deterministic_streams_survive_exp_minus_a(self):
        n = 7
        t = np.tile(np.arange(0.05, 1.0, 0.1), n)
        p = np.repeat(np.arange(n), 10)
        a = np.full(len(t), 0.1)
        s = exposure.survival_matrix(t, p, a, n, TIMES).mean(axis=0)
        expected = np.exp(-0.1 * np.floor(TIMES / 0.1 + 0.5))
        np.testing.assert_allclose(s, expected, rtol=1e-12)

    def test_homogeneous_poisson_gives_form_b_not_form_a(self):
        rng = np.random.default_rng(1)
        n, nu, av = 20000, 5.0, 0.7
        t, p, a = poisson_stream(rng, n, nu, 1.0, [0.0, av], [0.5, 0.5])
        k_b, k_a = nu * 0.5 * (1 - math.exp(-av)), nu * 0.5 * av
        k = exposure.fit_first_order(TIMES, exposure.survival_matrix(t, p, a, n, TIMES).mean(axis=0))
        # Sampling: sd of exp(−A) over particles ≈ 0.3, /√n ≈ 0.002 in S, ≈ 1 % in k; 4 % is 4σ.
        self.assertAlmostEqual(k / k_b, 1.0, delta=0.04)
        self.assertLess(k / k_a, 0.8)  # form A is 39 % above: the test tells the two apart

    def test_two_rates_give_the_mixture_and_a_lower_first_order_k(self):
        rng = np.random.default_rng(2)
        n, av = 20000, 0.2
        t, p, a = poisson_stream(rng, n // 2, 10.0, 1.0, [av], [1.0])  # particles n/2..n-1 are never hit
        s = exposure.survival_matrix(t, p, a, n, TIMES).mean(axis=0)
        hazard = 10.0 * (1 - math.exp(-av))
        np.testing.assert_allclose(s, 0.5 + 0.5 * np.exp(-hazard * TIMES), atol=0.01)
        self.assertLess(exposure.fit_first_order(TIMES, s), 0.5 * hazard)  # the mean hazard is hazard/2

    def test_fit_recovers_an_exponential(self):
        self.assertAlmostEqual(exposure.fit_first_order(TIMES, np.exp(-1.7 * TIMES)), 1.7, places=6)


class Controls(unittest.TestCase):
    def ks(self, t, p, a, n, seed):
        rng = np.random.default_rng(seed)
        ctl = exposure.controls(t, p, a, n, 1.0, TIMES, rng)
        return {name: exposure.fit_first_order(TIMES, exposure.survival_matrix(*ctl[name], n, TIMES).mean(axis=0))
                for name in ctl}

    def test_every_control_of_a_homogeneous_poisson_stream_is_form_b(self):
        rng = np.random.default_rng(3)
        n, nu = 20000, 5.0
        t, p, a = poisson_stream(rng, n, nu, 1.0, [0.0, 0.7], [0.5, 0.5])
        k_b = float((-np.expm1(-a)).sum() / n)
        for name, k in self.ks(t, p, a, n, 4).items():
            self.assertAlmostEqual(k / k_b, 1.0, delta=0.04, msg=name)

    def test_a_count_spread_shows_in_the_count_step_not_in_the_poisson_control(self):
        rng = np.random.default_rng(5)
        n = 20000
        t, p, a = poisson_stream(rng, n // 2, 10.0, 1.0, [0.0, 0.4], [0.5, 0.5])
        k = self.ks(t, p, a, n, 6)
        k_b = float((-np.expm1(-a)).sum() / n)
        self.assertAlmostEqual(k["P"] / k_b, 1.0, delta=0.04)
        self.assertLess(k["n"], 0.8 * k["P"])
        for name in ("e", "o", "seq", "a"):
            self.assertAlmostEqual(k[name] / k["n"], 1.0, delta=0.04, msg=name)


class Bursts(unittest.TestCase):
    def test_pairs_follow_within_delta_and_poisson_impacts_do_not_exceed_chance(self):
        rng = np.random.default_rng(7)
        n = 2000
        u = rng.uniform(0.01, 0.99, n)
        t = np.concatenate([u, u + 0.3e-3])
        p = np.concatenate([np.arange(n), np.arange(n)])
        a = np.full(2 * n, 1.0)  # S = 0.63 > 0.1
        count, measured, expected = exposure.burst_statistic(t, p, a, 1.0, 0.1, 1e-3)
        self.assertEqual(count, 2 * n)
        self.assertAlmostEqual(measured, 0.5, places=12)
        self.assertAlmostEqual(expected, 1e-3, delta=1e-9)  # the other one, uniform over 1 s, in the Δ before
        t, p, a = poisson_stream(rng, n, 20.0, 1.0, [1.0], [1.0])
        count, measured, expected = exposure.burst_statistic(t, p, a, 1.0, 0.1, 5e-3)
        sd = math.sqrt(expected * (1 - expected) / count)
        self.assertLess(abs(measured - expected), 4 * sd)


class Reader(unittest.TestCase):
    def test_an_impact_table_becomes_times_from_the_window_start_feed_indices_and_a(self):
        with tempfile.TemporaryDirectory() as d:
            table, mill = os.path.join(d, "impacts.csv"), os.path.join(d, "mill.toml")
            with open(table, "w") as f:
                f.write("# window_s: 1\n# particles: 5\n# balls: 3\n# class_particles: 2\n")
                f.write("time_s,particle,diameter_m,partner_type,normal_speed_m_per_s,reduced_mass_kg,contact_work_J_per_kg\n")
                f.write("0.35,3,0.002,ball,1.5,1e-5,0.02\n0.5,4,0.002,feed,0.5,2e-6,0.004\n")
            with open(mill, "w") as f:
                f.write('[materials.glass]\ndensity_kg_m3 = 2500\n[feed]\nmaterial = "glass"\n[run]\nsettle_s = 0.3\n')
            ex = exposure.Exposure(table, mill, 500.0, 1e-5)
        self.assertEqual(ex.n, 2)
        np.testing.assert_allclose(ex.t, [0.05, 0.2], atol=1e-15)
        np.testing.assert_array_equal(ex.p, [0, 1])
        m_p = 2500 * math.pi * 0.002**3 / 6
        onset = [0.5 * 1e-5 * 1.5**2 / m_p, 0.5 * 2e-6 * 0.25 / m_p]
        np.testing.assert_allclose(ex.a["onset"], [500 * max(0.002 * e - 1e-5, 0) for e in onset], rtol=1e-14)
        np.testing.assert_allclose(ex.a["work"], [500 * (0.002 * 0.02 - 1e-5), 0.0], rtol=1e-14, atol=0)


if __name__ == "__main__":
    unittest.main()
