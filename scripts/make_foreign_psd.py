#!/usr/bin/env python3
"""Writes the "foreign" sieve tables of tests/estimation/data: batch-grinding size distributions
that millpbm did not make, for testing the fit on data outside its own model family.

They are SYNTHETIC (not measured): two empirical descriptions of batch grinding, neither of them a
population balance, written the way a lab writes a sieve table (grams retained of a 500 g charge
on the √2 series 1700 ... 38 µm and the pan, the feed -2360+1700 µm, rounded to 0.01 g, a sieving
loss of 0.5-1.5 % of the charge, 2 % relative and 0.05 g absolute scatter):

  cumulative_kinetic  the cumulative kinetic model of Menéndez-Aguado and co-workers (Metals 2020,
                      10, 925): the oversize at a sieve x falls as R(x,t) = exp(-K (x/x_f)^n t),
                      K = 0.35 /min, n = 0.9, x_f = 1700 µm (the top class is exactly first order);
  rosin_rammler       a Rosin-Rammler distribution whose x63 falls as x63_0/(1 + t/tau)^p and whose
                      spread widens with time: no population balance of this form exists.

Usage (from the repository root):  /usr/bin/python3 scripts/make_foreign_psd.py
(numpy.random.default_rng(seed), seeds 20261221 and 20261222; the files are committed, so the tests
do not need numpy).
  --replicate-seed S [S ...]  also writes foreign_cumulative_kinetic_seed<S>.csv, the same table with
                      the noise of seed S (the replicates of bench/estimation/foreign_coverage.py,
                      which uses seeds 1000 ...; 1010 and 1043 are shipped: their k_1 profiles
                      exposed two faults of the profile walk, tests/estimation/trustworthy_fit_test.cpp).
"""
import argparse
import pathlib

import numpy as np

SIEVES_UM = [1700, 1180, 850, 600, 425, 300, 212, 150, 106, 75, 53, 38]  # then the pan
TOP_UM = 2360
TIMES_MIN = [0, 0.5, 1, 2, 4, 8, 15]


def oversize_cumulative_kinetic(x_um, t_min, k_per_min=0.35, n=0.9, feed_um=1700.0):
    return float(np.exp(-k_per_min * (x_um / feed_um) ** n * t_min))


def oversize_rosin_rammler(x_um, t_min, x63_0_um=2000.0, tau_min=1.5, p=0.9, m0=6.0, m1=1.1):
    x63 = x63_0_um / (1.0 + t_min / tau_min) ** p
    m = m1 + (m0 - m1) * np.exp(-t_min / 2.0)
    return float(np.exp(-((x_um / x63) ** m)))


def grams_retained(oversize, rng, charge_g=500.0, loss=(0.005, 0.015), relative=0.02, absolute_g=0.05):
    """Per time, grams on each sieve and in the pan; the feed (t = 0) is written without scatter."""
    table = []
    for t in TIMES_MIN:
        cumulative = [oversize(x, t) if t > 0 else 1.0 for x in SIEVES_UM]
        fractions = np.diff([0.0] + cumulative + [1.0])
        grams = fractions * charge_g
        if t > 0:
            grams = grams * (1.0 + relative * rng.standard_normal(grams.size)) + absolute_g * rng.standard_normal(grams.size)
            grams = np.clip(grams, 0.0, None) * (1.0 - rng.uniform(*loss))
        table.append(np.round(grams, 2))
    return np.array(table).T  # rows: sieves then the pan; columns: times


def write(path, name, description, table):
    lines = [
        f"# SYNTHETIC sieve table, not measured and not made by millpbm: {description}",
        "# written by scripts/make_foreign_psd.py (grams retained of a 500 g charge, 0.5-1.5 % sieving loss)",
        "# quantity: retained_g",
        f"# top_size_um: {TOP_UM}",
        "aperture_um," + ",".join(f"t_{t:g}_min" for t in TIMES_MIN),
    ]
    for sieve, row in zip(SIEVES_UM + [0], table):
        lines.append(f"{sieve}," + ",".join(f"{v:.2f}" for v in row))
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path} ({name})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="tests/estimation/data", help="folder (default tests/estimation/data)")
    parser.add_argument("--replicate-seed", type=int, nargs="*", default=[],
                        help="also write the cumulative kinetic table with the noise of these seeds")
    a = parser.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    for seed in a.replicate_seed:
        write(out / f"foreign_cumulative_kinetic_seed{seed}.csv", f"cumulative_kinetic, seed {seed}",
              f"cumulative kinetic model R(x,t) = exp(-0.35 (x/1700 um)^0.9 t/min), noise of seed {seed}",
              grams_retained(oversize_cumulative_kinetic, np.random.default_rng(seed)))
    write(out / "foreign_cumulative_kinetic.csv", "cumulative_kinetic",
          "cumulative kinetic model R(x,t) = exp(-0.35 (x/1700 um)^0.9 t/min)",
          grams_retained(oversize_cumulative_kinetic, np.random.default_rng(20261221)))
    write(out / "foreign_rosin_rammler.csv", "rosin_rammler",
          "Rosin-Rammler, x63 = 2000 um/(1 + t/1.5 min)^0.9, spread 6 -> 1.1",
          grams_retained(oversize_rosin_rammler, np.random.default_rng(20261222)))


if __name__ == "__main__":
    main()
