#!/usr/bin/python3
"""Why the fitted top-class k of the virtual experiment (issue 9) lies below form B: per-impact
sampling on the measured impact sequences of the unbroken feed, without a Poisson assumption.

Reads what datasets/experiments/run.sh and exposure.sh wrote into OUT and prints the tables of
docs/virtual_experiment.md ("Why the fitted k is below form B"). All data are DEM-made and synthetic.

Per-impact sampling breaks a particle at impact i with S_i = 1 − exp(−a_i),
a_i = f_Mat (x_i E_i − x·W_min)⁺ (docs/science.md §6), so a particle survives its impacts up to t
with probability Π (1 − S_i) = exp(−A_p(t)), A_p(t) = Σ_{t_i ≤ t} a_i, and the unbroken share of
the feed is

    S_seq(t) = (1/N) Σ_p exp(−A_p(t))        (every feed particle, those never hit too).

If every particle's impacts were a Poisson stream of one rate ν with independent energies,
S_seq(t) = exp(−ν⟨S⟩ t): form B. Anything that spreads A_p(t) more than that (particles that
get more or stronger impacts than others, strong impacts that come in bursts) raises
E[exp(−A)] above it (Jensen) and so lowers the apparent first-order rate.

k of a survival curve is fitted as the fit sees the top class: least squares of exp(−k t) on the
values at the PSD times t > 0 of the breakage run (unweighted, as `millpbm fit` weights the
retained fractions when no sd is given).

The chain of controls (each adds one structure to the one before, so the steps add up to the gap
k_B − k_seq):
  B     form B: ν⟨S⟩ over the same impacts (as `millpbm rates --form B`),
  P     a homogeneous Poisson stream per particle (rate ν, energies drawn from the pool): checks
        that the machinery gives form B,
  n     each particle keeps its impact count, energies drawn from the pool, times uniform,
  e     each particle keeps its own energies, times uniform in the window,
  o     each particle keeps its own impact times, its energies shuffled among them,
  seq   the impacts as they happened.
P → n: between-particle spread of the impact count; n → e: of the energies; e → o: the time
structure of a particle's impact arrivals; o → seq: the order of its strong and weak impacts
(bursts of strong impacts). The control the issue asked for, "pooled energies, own times", is "a".
"""
import csv
import math
import os
import sys
import tomllib

import numpy as np
from scipy.optimize import minimize_scalar

KINDS = ("P", "n", "e", "o", "seq")


def read_impact_table(path):
    """An impact table (dem/README.md, "Impact tables"): header dict and columns as arrays."""
    header = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                key, value = line[1:].split(":", 1)
                header[key.strip()] = value.strip()
                continue
            columns = line.strip().split(",")
            break
        want = ["time_s", "particle", "diameter_m", "normal_speed_m_per_s", "reduced_mass_kg", "contact_work_J_per_kg"]
        data = np.loadtxt(f, delimiter=",", usecols=[columns.index(c) for c in want], ndmin=2)
    return header, {c: data[:, k] for k, c in enumerate(want)}


class Exposure:
    """The impacts on the feed particles of one breakage-free run: times from the window start,
    particle index 0..N-1, and per energy measure the a_i of the material."""

    def __init__(self, table_path, mill_path, f_mat, xw_min):
        header, col = read_impact_table(table_path)
        with open(mill_path, "rb") as f:
            mill = tomllib.load(f)
        density = mill["materials"][mill["feed"]["material"]]["density_kg_m3"]
        self.window_s = float(header["window_s"])
        balls = int(header["balls"])
        self.n = int(header["particles"]) - balls
        self.t = col["time_s"] - mill["run"]["settle_s"]
        self.p = col["particle"].astype(np.int64) - balls
        if len(self.p) and (self.p.min() < 0 or self.p.max() >= self.n):
            # The built-in engine numbers the balls first, then the feed (dem/README.md, "Impact tables").
            raise SystemExit(f"exposure.py: {table_path}: particle ids outside the feed's {balls}..{balls + self.n - 1}")
        x = col["diameter_m"]
        m_p = density * math.pi * x**3 / 6
        energy = {"work": col["contact_work_J_per_kg"],
                  "onset": 0.5 * col["reduced_mass_kg"] * col["normal_speed_m_per_s"] ** 2 / m_p}
        self.a = {e: f_mat * np.maximum(x * v - xw_min, 0.0) for e, v in energy.items()}


def survival_matrix(t, p, a, n, times):
    """exp(−A_p(t_j)) for every particle p (rows) and time t_j (columns)."""
    order = np.argsort(t, kind="stable")
    t, p, a = t[order], p[order], a[order]
    out = np.empty((n, len(times)))
    for j, tj in enumerate(times):
        k = np.searchsorted(t, tj, side="right")
        out[:, j] = np.exp(-np.bincount(p[:k], weights=a[:k], minlength=n))
    return out


def ufrj_strength_at(material, x, u):
    """UFRJ (docs/science.md §6b, src/particle/ufrj_strength.h): the initial strength E [J/kg] at cumulative
    probability u of the upper-truncated log-normal F for particles of diameter x [m]."""
    from scipy.special import ndtri
    e50 = material["e_inf_J_per_kg"] * (1.0 + (material["d0_m"] / x) ** material["phi_size"])
    e_max = material["e_max_ratio"] * e50
    e_star = e50 * np.exp(material["sigma_ln"] * ndtri(u)) if material["sigma_ln"] > 0 else e50 * np.ones_like(u)
    return e_star * e_max / (e_max + e_star)


def ufrj_damage(ratio, gamma):
    """The root D in [0, 1) of D = [2γ/(2γ − 5D + 5) · ratio]^(2γ/5) for each ratio = e/E in (0, 1):
    Newton from D = 0 inside the bracket [lo, hi], bisection where a step would leave it (the
    solver of docs/science.md §6b)."""
    ratio = np.asarray(ratio, float)
    n = 2.0 * gamma / 5.0
    d, lo, hi = np.zeros_like(ratio), np.zeros_like(ratio), np.ones_like(ratio)
    for _ in range(200):
        g = (2.0 * gamma * ratio / (2.0 * gamma + 5.0 - 5.0 * d)) ** n
        f = d - g
        lo = np.where(f < 0, d, lo)
        hi = np.where(f > 0, d, hi)
        fp = 1.0 - 2.0 * gamma * g / (2.0 * gamma + 5.0 - 5.0 * d)
        nxt = np.where(fp > 0, d - f / np.where(fp > 0, fp, 1.0), 0.5 * (lo + hi))
        nxt = np.where((nxt > lo) & (nxt < hi), nxt, 0.5 * (lo + hi))
        nxt = np.where(f == 0, d, nxt)
        if np.all(np.abs(nxt - d) <= 1e-16):
            return nxt
        d = nxt
    return d


def ufrj_survival_matrix(t, p, e, x, n, times, material, nodes=64):
    """UFRJ: for every particle p (rows) and time t_j (columns) the probability that it survives
    its impacts (times t, energies e, diameters x) up to t_j, over its initial strength E0 ~ F:
    quadrature on `nodes` equal-probability nodes u_k = (k + ½)/K of F (one node when σ = 0). A node
    breaks at the first impact with e ≥ its current strength; a weaker impact weakens it,
    E ← E (1 − D(e/E)). The reference of `millpbm rates --form sequence` for a UFRJ material."""
    nodes = nodes if material["sigma_ln"] > 0 else 1
    u = (np.arange(nodes) + 0.5) / nodes
    order = np.argsort(t, kind="stable")
    t, p, e, x = t[order], p[order], e[order], x[order]
    strength = {}
    alive = np.ones((n, len(times)))
    j = 0
    current = np.ones(n)
    for ti, pi, ei, xi in zip(t, p, e, x):
        while j < len(times) and ti > times[j]:
            alive[:, j] = current
            j += 1
        if j == len(times):
            break
        s = strength.get(pi)
        if s is None:
            s = strength[pi] = ufrj_strength_at(material, xi, u)
        broken = (ei >= s) | np.isnan(s)
        s[broken] = np.nan
        ok = ~broken
        if ei > 0 and ok.any():
            s[ok] = s[ok] * (1.0 - ufrj_damage(ei / s[ok], material["gamma_damage"]))
        current[pi] = ok.sum() / nodes
    while j < len(times):
        alive[:, j] = current
        j += 1
    return alive


def fit_first_order(times, s):
    """k [1/s] of exp(−k t) fitted to s(t) at the times t > 0 by least squares."""
    times, s = np.asarray(times, float), np.asarray(s, float)
    keep = times > 0
    cost = lambda k: float(np.sum((s[keep] - np.exp(-k * times[keep])) ** 2))
    top = 50.0 / times[keep].max()
    return minimize_scalar(cost, bounds=(0.0, top), method="bounded", options={"xatol": 1e-10}).x


def controls(t, p, a, n, window_s, times, rng):
    """(t, p, a) of each control of the chain (module doc), over the impacts with t <= window_s."""
    keep = t <= window_s
    t, p, a = t[keep], p[keep], a[keep]
    m = len(a)
    out = {"seq": (t, p, a)}
    # P: Poisson counts of the mean rate, uniform times, energies from the pool.
    counts = rng.poisson(m / n, n)
    pp = np.repeat(np.arange(n), counts)
    out["P"] = (rng.uniform(0, window_s, len(pp)), pp, a[rng.integers(0, m, len(pp))])
    # n: own counts, pooled energies (a permutation of the pool), uniform times.
    out["n"] = (rng.uniform(0, window_s, m), p, rng.permutation(a))
    # e: own energies, uniform times.
    out["e"] = (rng.uniform(0, window_s, m), p, a)
    # o: own times, own energies shuffled among them.
    by_p = np.argsort(p, kind="stable")
    shuffled = np.lexsort((rng.random(m), p))
    a_o = np.empty_like(a)
    a_o[by_p] = a[shuffled]
    out["o"] = (t, p, a_o)
    # a (the control): own times, energies from the pool.
    out["a"] = (t, p, rng.permutation(a))
    return out


def first_order_ks(mats, times, boot_rows=None):
    """Fitted k of the mean survival of each matrix; with boot_rows (resampled particle indices,
    one row per bootstrap draw) also the bootstrap k for each draw (paired across the matrices)."""
    k = {name: fit_first_order(times, m.mean(axis=0)) for name, m in mats.items()}
    if boot_rows is None:
        return k, None
    boot = {name: np.array([fit_first_order(times, m[rows].mean(axis=0)) for rows in boot_rows])
            for name, m in mats.items()}
    return k, boot


def burst_statistic(t, p, a, window_s, level, delta_s):
    """Of the impacts with S > level: the share that follow another such impact on the same particle
    within delta_s, measured, and expected if each particle's strong impacts were independent
    (its n_p strong impacts uniform over the window: P = 1 − (1 − min(Δ, t)/T)^(n_p − 1))."""
    strong = (-np.expm1(-a) > level) & (t <= window_s)
    t, p = t[strong], p[strong]
    if len(t) == 0:
        return 0, float("nan"), float("nan")
    order = np.lexsort((t, p))
    t, p = t[order], p[order]
    follows = np.zeros(len(t), bool)
    same = p[1:] == p[:-1]
    follows[1:] = same & (t[1:] - t[:-1] <= delta_s)
    n_p = np.bincount(p)[p]
    expected = 1.0 - (1.0 - np.minimum(delta_s, t) / window_s) ** (n_p - 1)
    return len(t), float(follows.mean()), float(expected.mean())


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def psd_top(path):
    """Times [s], top-class retained fraction and r (broken mass that stayed in the class)."""
    table = rows(path)
    times = [float(k[2:-2]) for k in table[0] if k.startswith("t_")]
    m1 = [float(v) for k, v in table[0].items() if k.startswith("t_")]
    r = 0.0
    with open(path) as f:
        for line in f:
            if line.startswith("# share of the broken mass"):
                r = float(line.split(":")[1].split()[0])
    return np.array(times), np.array(m1), r


def fmt(v, d=3):
    return "—" if v is None or not math.isfinite(v) else f"{v:.{d}g}"


def analyse(out, tag, energy, psd_tag, fit_tag, rates_tag, f_mat, xw_min, rng, exposure_cache, n_boot=200):
    if tag not in exposure_cache:
        exposure_cache[tag] = Exposure(f"{out}/impacts_{tag}/impacts.csv", f"{out}/mill_{tag}_impacts.toml", f_mat, xw_min)
    ex = exposure_cache[tag]
    times, m1, r = psd_top(f"{out}/psd_{psd_tag}/psd_dem.csv")
    window = times.max()
    if window > ex.window_s + 1e-9:
        raise SystemExit(f"exposure.py: {psd_tag} runs to {window} s, the impacts of {tag} only {ex.window_s} s")
    a = ex.a[energy]
    inside = ex.t <= window
    k_a_py = float(a[inside].sum() / (ex.n * window))
    k_b_py = float((-np.expm1(-a[inside])).sum() / (ex.n * window))
    ctl = controls(ex.t, ex.p, a, ex.n, window, times, rng)
    mats = {name: survival_matrix(*ctl[name], ex.n, times) for name in (*KINDS, "a")}
    boot_rows = [rng.integers(0, ex.n, ex.n) for _ in range(n_boot)]
    k, boot = first_order_ks(mats, times, boot_rows)
    s_p = np.bincount(ex.p[inside], weights=-np.expm1(-a[inside]), minlength=ex.n) / window
    boot["B"] = np.array([s_p[rows].mean() for rows in boot_rows])
    fit = rows(f"{out}/fit_{fit_tag}/k_fit.csv")[0]
    rates = {form: float(rows(f"{out}/rates_{rates_tag}_{form}/dem_rates.csv")[0]["rate_per_s"]) for form in "AB"}
    s_seq = mats["seq"].mean(axis=0)
    return {
        "tag": tag, "energy": energy, "psd": psd_tag, "window": window, "n": ex.n, "impacts": int(inside.sum()),
        "k_fit": float(fit["k_fit_per_min"]) / 60, "k_fit_lo": float(fit["k_fit_ci95_low_per_min"]) / 60,
        "k_fit_hi": float(fit["k_fit_ci95_high_per_min"]) / 60, "r": r,
        "k_direct": fit_first_order(times, m1), "k_A": rates["A"], "k_B": rates["B"],
        "k_A_py": k_a_py, "k_B_py": k_b_py, "k": k, "boot": boot, "times": times, "m1": m1, "s_seq": s_seq,
        "ex": ex,
    }


def share_table(results):
    print("| filling | energy | k_B | P (Poisson) | n (own counts) | e (+ own energies) | o (+ own times) | "
          "seq (as recorded) | k_seq (1 − r) | k fit | top class alone | fit / k_seq(1 − r) | fit / k_B(1 − r) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for res in results:
        k, b = res["k"], res["boot"]
        cell = lambda name: f"{k[name]:.3f} ± {b[name].std(ddof=1):.3f}"
        kc = k["seq"] * (1 - res["r"])
        print(f"| {res['tag']} | {res['energy']} | {res['k_B_py']:.3f} | {cell('P')} | {cell('n')} | {cell('e')} | "
              f"{cell('o')} | {cell('seq')} | {kc:.3f} | {res['k_fit']:.3f} | {res['k_direct']:.3f} | {res['k_fit'] / kc:.3f} | "
              f"{res['k_fit'] / (res['k_B_py'] * (1 - res['r'])):.3f} |")


def gap_table(results):
    print("| filling | energy | gap k_B − k_seq (1/s) | count spread (B→n) | energy spread (n→e) | arrival times (e→o) | "
          "order of strong impacts (o→seq) | machinery check (B − P) | control a (pooled energies, own times) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for res in results:
        k, b = res["k"], res["boot"]
        kk = dict(k, B=res["k_B_py"])
        gap = kk["B"] - k["seq"]
        steps = [("B", "n"), ("n", "e"), ("e", "o"), ("o", "seq")]
        cells = []
        for x, y in steps:
            d, sd = kk[x] - kk[y], (b[x] - b[y]).std(ddof=1)
            cells.append(f"{d:+.3f} ± {sd:.3f} ({100 * d / gap:.0f} %)")
        print(f"| {res['tag']} | {res['energy']} | {gap:.3f} ± {(b['B'] - b['seq']).std(ddof=1):.3f} | {' | '.join(cells)} | "
              f"{res['k_B_py'] - k['P']:+.3f} ± {b['P'].std(ddof=1):.3f} | {k['a']:.3f} ± {b['a'].std(ddof=1):.3f} |")


def main(out):
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "material.toml"), "rb") as f:
        mat = tomllib.load(f)
    f_mat, xw_min = mat["f_mat_kg_per_J_m"], mat["x_w_min_J_m_per_kg"]
    rng = np.random.default_rng(20261215)
    cache = {}
    runs = [("low", e, f"low_{e}", f"low_{e}", f"low_{e}") for e in ("work", "onset")]
    runs += [("packed", e, f"packed_{e}", f"packed_{e}", f"packed_{e}") for e in ("work", "onset")]
    results = [analyse(out, *run, f_mat, xw_min, rng, cache) for run in runs]
    seeds = [analyse(out, f"packed_seed{s}", e, f"packed_{e}_seed{s}", f"packed_{e}_seed{s}", f"packed_seed{s}_{e}",
                     f_mat, xw_min, rng, cache) for e in ("work", "onset") for s in (2, 3)]

    print("### Form B from the impact tables, against `millpbm rates`\n")
    print("| filling | energy | window (s) | feed particles | impacts | k_A python | k_A rates | k_B python | k_B rates |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for res in results + seeds:
        print(f"| {res['tag']} | {res['energy']} | {res['window']:g} | {res['n']} | {res['impacts']} | {res['k_A_py']:.4f} | "
              f"{res['k_A']:.4f} | {res['k_B_py']:.4f} | {res['k_B']:.4f} |")

    print("\n### First-order k of the survival under per-impact sampling (1/s; ± bootstrap sd over particles)\n")
    share_table(results + seeds)
    worst = max(abs(r["k_direct"] / r["k_fit"] - 1) for r in results + seeds)
    print(f"\n(top class alone: exp(−k t) fitted to the breakage run's top class by itself, as k_seq is fitted to"
          f" S_seq; it differs from the free-k fit's k_1 by at most {worst:.1e} relative)")
    print("\n### The gap k_B − k_seq, step by step (1/s; share of the gap)\n")
    gap_table(results + seeds)

    print("\n### Survival curves: recorded sequences against form B and the breakage run\n")
    for res in results:
        hdr = " | ".join(f"{t:g}" for t in res["times"][1:])
        print(f"{res['tag']} {res['energy']}, t (s): {hdr}")
        print("  S_seq:            " + " ".join(f"{v:.3f}" for v in res["s_seq"][1:]))
        print("  exp(-k_B t):      " + " ".join(f"{math.exp(-res['k_B_py'] * t):.3f}" for t in res["times"][1:]))
        h = np.diff(-np.log(res["s_seq"])) / np.diff(res["times"])
        print("  hazard of S_seq per interval (1/s): " + " ".join(f"{v:.2f}" for v in h))
        h1 = np.diff(-np.log(res["m1"])) / np.diff(res["times"])
        print("  top class of the breakage run, per interval (1/s): " + " ".join(f"{v:.2f}" for v in h1))

    print("\n### Bursts: strong impacts that follow another on the same particle within Δ\n")
    print("| filling | energy | level S > | strong impacts | Δ (ms) | measured | expected (independent) | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for res in results:
        ex = res["ex"]
        for level in (0.1, 0.01):
            for delta in (0.2e-3, 1e-3, 5e-3):
                n, meas, exp_ = burst_statistic(ex.t, ex.p, ex.a[res["energy"]], res["window"], level, delta)
                print(f"| {res['tag']} | {res['energy']} | {level:g} | {n} | {1e3 * delta:g} | {fmt(meas)} | {fmt(exp_)} | "
                      f"{fmt(meas / exp_ if exp_ > 0 else float('nan'))} |")

    print("\n### Spread of A_p(T) over particles against a compound Poisson stream\n")
    print("| filling | energy | Var n_p / mean n_p | Var A_p / (ν T ⟨a²⟩) | particles never above threshold |")
    print("| --- | --- | --- | --- | --- |")
    for res in results:
        ex, T = res["ex"], res["window"]
        inside = ex.t <= T
        a = ex.a[res["energy"]][inside]
        counts = np.bincount(ex.p[inside], minlength=ex.n)
        big_a = np.bincount(ex.p[inside], weights=a, minlength=ex.n)
        compound = (a**2).sum() / ex.n
        print(f"| {res['tag']} | {res['energy']} | {counts.var() / counts.mean():.2f} | {big_a.var() / compound:.2f} | "
              f"{100 * np.mean(big_a == 0):.1f} % |")

    for energy in ("work", "onset"):
        trio = [r for r in results + seeds if r["energy"] == energy and r["tag"].startswith("packed")]
        print(f"\n### Packed bed, {energy}: three seeds\n")
        print("| seed | k fit (1/s) | fit's 95 % interval | r | k_B (1/s) | k_B (1 − r) | k_seq (1 − r) | fit / k_B(1 − r) | "
              "fit / k_seq(1 − r) |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for s, res in zip((1, 2, 3), trio):
            kb, ks = res["k_B_py"] * (1 - res["r"]), res["k"]["seq"] * (1 - res["r"])
            print(f"| {s} | {res['k_fit']:.3f} | {res['k_fit_lo']:.3f}–{res['k_fit_hi']:.3f} | {res['r']:.3f} | "
                  f"{res['k_B_py']:.3f} | {kb:.3f} | {ks:.3f} | {res['k_fit'] / kb:.3f} | {res['k_fit'] / ks:.3f} |")
        print()
        for name, key in (("k fit (1/s)", lambda r: r["k_fit"]),
                          ("half width of the fit's 95 % interval (1/s)", lambda r: (r["k_fit_hi"] - r["k_fit_lo"]) / 2),
                          ("k_B (1/s)", lambda r: r["k_B_py"]), ("k_seq (1/s)", lambda r: r["k"]["seq"]),
                          ("fit / k_B(1 − r)", lambda r: r["k_fit"] / (r["k_B_py"] * (1 - r["r"]))),
                          ("fit / k_seq(1 − r)", lambda r: r["k_fit"] / (r["k"]["seq"] * (1 - r["r"])))):
            v = np.array([key(r) for r in trio])
            print(f"- {name}: mean {v.mean():.3f}, sd {v.std(ddof=1):.3f} over the three seeds")

if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "experiments_out")
