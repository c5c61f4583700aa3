#!/usr/bin/env python3
"""The table of the virtual experiment (issue 9): fitted k_i (free-k, 95 % intervals) against the
DEM-predicted k_i, form A and B, per sieve class, for contact work and onset energy, at both
fillings. Reads the CSVs that datasets/experiments/run.sh wrote into OUT. All rates in 1/s.

The top sieve class holds the monosized 2.2 mm feed, whose spectrum `millpbm rates` turns into
k_A and k_B. The finer classes have no spectrum of their own (the run without breakage has only
2.2 mm particles): for them the fit's DEM column is form A of the 2.2 mm spectrum at the class's own
size (--spectra-outside nearest), an extrapolation, and form B is not given.

A PBM counts as broken only the mass that leaves a class (b_ii = 0), while the DEM breaks every
particle that an impact breaks, including chips whose largest fragment stays in the class. The
share r_1 of the broken mass that stayed in the top class is measured by the DEM run itself
(the '# share of the broken mass' comment of psd_dem.csv); k (1 − r_1) is the DEM prediction of
the rate at which mass leaves the top class."""
import csv
import math
import sys


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def stay_share(path):
    """r per class from the comment line of psd_dem.csv."""
    with open(path) as f:
        for line in f:
            if line.startswith("# share of the broken mass"):
                return [float(v) for v in line.split(":")[1].split()]
    return []


def fmt(v):
    return "—" if v is None or not math.isfinite(v) else f"{v:.3g}"


def main(out):
    print("| filling | energy | class (µm) | k fit (1/s) | 95 % interval | k DEM form A | k DEM form B | r (stays in class) | "
          "A (1 − r) | B (1 − r) | fit / A(1 − r) | fit / B(1 − r) | top class at end |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for filling in ("low", "packed"):
        for energy in ("work", "onset"):
            fit = rows(f"{out}/fit_{filling}_{energy}/k_fit.csv")
            rate = {form: float(rows(f"{out}/rates_{filling}_{energy}_{form}/dem_rates.csv")[0]["rate_per_s"]) for form in "AB"}
            psd = rows(f"{out}/psd_{filling}_{energy}/psd_dem.csv")
            r_stay = stay_share(f"{out}/psd_{filling}_{energy}/psd_dem.csv")
            last = [k for k in psd[0] if k.startswith("t_")][-1]
            top_end = float(psd[0][last])
            for i, r in enumerate(fit):
                k = float(r["k_fit_per_min"]) / 60
                lo, hi = float(r["k_fit_ci95_low_per_min"]) / 60, float(r["k_fit_ci95_high_per_min"]) / 60
                if i == 0:
                    ka, kb = rate["A"], rate["B"]
                else:
                    ka, kb = float(r["k_dem_per_min"]) / 60, None
                note = f"{100 * top_end:.1f} % at {last[2:-2]} s" if i == 0 else ""
                rs = r_stay[i] if i < len(r_stay) else float("nan")
                ka_c = ka * (1 - rs)
                kb_c = kb * (1 - rs) if kb else None
                print(f"| {filling} | {energy} | {r['upper_um']}–{r['lower_um']} | {fmt(k)} | {fmt(lo)}–{fmt(hi)} | "
                      f"{fmt(ka)}{'' if i == 0 else ' (extrapolated)'} | {fmt(kb)} | {fmt(rs)} | {fmt(ka_c)} | "
                      f"{fmt(kb_c)} | {fmt(k / ka_c)} | {fmt(k / kb_c) if kb_c else '—'} | {note} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "experiments_out")
