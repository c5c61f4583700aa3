#!/usr/bin/env python3
"""SciPy reference for the forward-prediction benchmark (bench/pbm/pbm_bench.cpp, same case).

solve_ivp(method="BDF") with the dense analytic Jacobian A = (B - I) diag(k): what a MATLAB or
Python user would write. Prints: scipy-bdf,n,best_solve_s,median_solve_s,steps,peak_rss_MiB,-1
Run with /usr/bin/python3 (Debian's numpy/scipy)."""
import resource
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp


def austin_case(n):
    q = n / 12.0
    upper = 4e-3 * 2.0 ** (-np.arange(n) / q)
    lower = np.append(upper[1:], 0.0)
    rep = np.sqrt(upper * np.where(lower > 0, lower, upper[-1] / 2 ** (1 / q)))
    rep[-1] = upper[-1] / np.sqrt(2 ** (1 / q))
    k = 0.8 / 60 * (rep / 1e-3) ** 1.2 / (1 + (rep / 2.5e-3) ** 3.0)
    k[-1] = 0.0
    phi, gamma, beta = 0.55, 0.85, 4.5
    # B[i, j] = Φ (x_i/x_{j+1})^γ + (1-Φ)(x_i/x_{j+1})^β for i > j; b = B_i - B_{i+1}, pan b = B_n
    B = np.zeros((n, n))
    for j in range(n - 1):
        z = upper[j + 1:] / lower[j]
        B[j + 1:, j] = phi * z ** gamma + (1 - phi) * z ** beta
    b = B.copy()
    b[:-1, :] -= B[1:, :]
    b = np.tril(b, -1)
    A = (b - np.eye(n)) * k[None, :]
    return A


def main():
    n = int(sys.argv[1])
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    A = austin_case(n)
    m0 = np.zeros(n)
    m0[0], m0[1] = 0.7, 0.3
    times = 90.0 * np.arange(21)
    seconds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = solve_ivp(lambda t, m: A @ m, (0.0, times[-1]), m0, method="BDF", t_eval=times,
                        jac=lambda t, m: A, rtol=1e-8, atol=1e-12)
        seconds.append(time.perf_counter() - t0)
    seconds.sort()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"scipy-bdf,{n},{seconds[0]:.6g},{seconds[len(seconds)//2]:.6g},-1,{rss:.1f},-1")


if __name__ == "__main__":
    main()
