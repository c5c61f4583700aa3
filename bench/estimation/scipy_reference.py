#!/usr/bin/python3
"""SciPy reference for the 7-parameter Austin fit of bench/RESULTS.md (## Estimation).

The same problem as `millpbm fit datasets/psd/austin_30_synthetic.csv --relative-error 0.01`:
30 sieve classes x 7 measured times (synthetic), parameters a, alpha, mu, Lambda, Phi, gamma, beta
(delta = 0), a and mu fitted as logarithms, the same bounds and the same data-informed start, residuals
(measured - model) / (0.01 max(y, 1e-4)). scipy.optimize.least_squares (trf, 2-point numeric Jacobian)
over scipy.integrate.solve_ivp(BDF) with the exact ODE Jacobian A supplied.

    /usr/bin/python3 bench/estimation/scipy_reference.py [--rtol 1e-8] [--atol 1e-12] [--repeats 3]
"""
import argparse
import os
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def read(path):
    lines = [l for l in open(path) if not l.startswith("#")]
    header = lines[0].strip().split(",")
    data = np.array([[float(v) for v in l.strip().split(",")] for l in lines[1:]])
    times_min = np.array([float(h[2:-4]) for h in header[2:]])
    return data[:, 0] * 1e-6, times_min * 60.0, data[:, 2:].T  # upper edges m, times s, [t][i]


def model_matrix(p, upper):
    a_per_min, alpha, mu_um, lam, phi, gamma, beta = p
    n = len(upper)
    lower = np.append(upper[1:], 0.0)
    rep = np.sqrt(upper * np.where(lower > 0, lower, upper / 2.0))
    rep[-1] = upper[-1] / np.sqrt(upper[-2] / upper[-1])
    k = a_per_min / 60.0 * (rep / 1e-3) ** alpha / (1.0 + (rep / (mu_um * 1e-6)) ** lam)
    k[-1] = 0.0
    b = np.zeros((n, n))
    for j in range(n - 1):
        rho = upper[j + 1:] / upper[j + 1]
        B = phi * rho ** gamma + (1 - phi) * rho ** beta
        b[j + 1:, j] = B - np.append(B[1:], 0.0)
    return (b - np.eye(n)) * k[None, :]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=os.path.join(ROOT, "datasets", "psd", "austin_30_synthetic.csv"))
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-12)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    upper, times_s, y = read(args.data)
    sd = 0.01 * np.maximum(y[1:], 1e-4)
    feed = y[0]

    def unpack(x):
        return [np.exp(x[0]), x[1], np.exp(x[2]), x[3], x[4], x[5], x[6]]

    def residuals(x):
        A = model_matrix(unpack(x), upper)
        sol = solve_ivp(lambda t, m: A @ m, (0.0, times_s[-1]), feed, method="BDF", t_eval=times_s[1:], jac=A,
                        rtol=args.rtol, atol=args.atol)
        return ((y[1:] - sol.y.T) / sd).ravel()

    # The start millpbm uses: alpha 1, mu half the top size, Lambda 2, Phi 0.5, gamma 1, beta 4, and a
    # from the first class's decay, k_1 = ln(m_1(0)/m_1(t_1))/t_1.
    rep0 = np.sqrt(upper[0] * upper[1])
    mu0 = 0.5 * upper[0] * 1e6
    k1 = np.log(y[0, 0] / y[1, 0]) / (times_s[1] / 60.0)
    a0 = k1 / ((rep0 / 1e-3) ** 1.0 / (1.0 + (rep0 / (mu0 * 1e-6)) ** 2.0))
    x0 = np.array([np.log(a0), 1.0, np.log(mu0), 2.0, 0.5, 1.0, 4.0])
    top = upper[0] * 1e6
    # millpbm's default bounds (estimation/parametrised_model.cpp): gamma and beta kept apart at 2.5.
    lo = [np.log(1e-4), 0.0, np.log(1e-3 * top), 0.0, 0.0, 0.05, 2.5]
    hi = [np.log(1e3), 3.0, np.log(1e3 * top), 10.0, 1.0, 2.5, 12.0]
    best = None
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        res = least_squares(residuals, x0, jac="2-point", bounds=(lo, hi), method="trf", x_scale="jac")
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    p = unpack(res.x)
    print(f"scipy: {len(upper)} classes x {len(times_s) - 1} times, 7 free parameters, nfev {res.nfev}, "
          f"cost {res.cost:.6g}, {best:.3f} s per fit (best of {args.repeats}), rtol {args.rtol:g}")
    print("  a_per_min %.6g alpha %.6g mu_um %.6g lambda %.6g phi %.6g gamma %.6g beta %.6g" % tuple(p))


if __name__ == "__main__":
    main()
