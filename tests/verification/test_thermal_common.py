#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_thermal_common.py: helpers of the conduction tests (tests/verification/test_thermal_*.py)
and, run as a test, a self-check of their independent 1-D reference.

`fin_reference()` solves the radiating-fin equation written in the test, independently of the
solver: kappa T'' = sigma eps (T^4 - Ta^4) - q on [0, L], T(0) = T0, T'(L) = 0, by second-order
central differences on a uniform grid (the insulated end by a ghost node), Newton with a
tridiagonal (Thomas) solve until the update is below 1e-12 K. Run as a program it checks that
reference: (1) with sigma eps = 0 it must equal the exact parabola T0 + q/kappa (L x - x^2/2) to
1e-9 K; (2) at N = 4000 it must agree with N = 8000 to 5e-6 K (second order: the difference is
3/4 of the N = 4000 error, so N = 8000, the one the tests use, is good to about a third of it,
~4e-7 K, far below the solver errors measured against it, ~1e-2 K); (3) the energy balance
q L - kappa T'(0) = int sigma eps (T^4 - Ta^4) dx (heat in at x = 0 is -kappa T'(0)) to 1e-6.

`peri_solve()` runs a peridynamic spec and returns the lattice, the temperature and the report.
Run with /usr/bin/python3 (Debian's, with h5py and numpy). Exit 0 pass, 77 skip, 1 fail.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, h5py, np, solver_path  # noqa: E402

SIGMA = 5.670374419e-8  # Stefan-Boltzmann, W m^-2 K^-4 (CODATA 2018)


def fin_reference(L, kappa, es, q, T0, Ta, N=8000):
    """x (N+1) and T (N+1) of kappa T'' = es (T^4 - Ta^4) - q, T(0) = T0, T'(L) = 0."""
    x = np.linspace(0.0, L, N + 1)
    h = L / N
    T = np.full(N + 1, T0)
    for _ in range(100):
        # residual at nodes 1..N (node N: ghost T_{N+1} = T_{N-1})
        Tm = T[:-1]
        Tp = np.append(T[2:], T[N - 1])
        Ti = T[1:]
        F = kappa * (Tm - 2 * Ti + Tp) / h**2 - es * (Ti**4 - Ta**4) + q
        diag = -2 * kappa / h**2 - 4 * es * Ti**3
        lower = np.full(N, kappa / h**2)  # coefficient of T_{i-1}
        upper = np.full(N, kappa / h**2)  # coefficient of T_{i+1}
        lower[-1] = 2 * kappa / h**2      # ghost: T_{N+1} = T_{N-1}
        upper[-1] = 0.0
        # solve J d = -F (tridiagonal, Thomas); unknowns T_1..T_N, T_0 fixed
        n = N
        cp = np.zeros(n)
        dp = np.zeros(n)
        rhs = -F
        cp[0] = upper[0] / diag[0]
        dp[0] = rhs[0] / diag[0]
        for i in range(1, n):
            m = diag[i] - lower[i] * cp[i - 1]
            cp[i] = upper[i] / m
            dp[i] = (rhs[i] - lower[i] * dp[i - 1]) / m
        d = np.zeros(n)
        d[-1] = dp[-1]
        for i in range(n - 2, -1, -1):
            d[i] = dp[i] - cp[i] * d[i + 1]
        T[1:] += d
        if np.abs(d).max() < 1e-12:
            break
    return x, T


def peri_solve(spec, label="run"):
    """Runs a peridynamic spec; returns {"X", "T", "report"}. Raises RuntimeError on failure."""
    exe = solver_path()
    tmp = tempfile.mkdtemp(prefix="velum-thermal-")
    try:
        path = os.path.join(tmp, "spec.json")
        with open(path, "w") as f:
            json.dump(spec, f)
        out = os.path.join(tmp, "out")
        p = subprocess.run([exe, path, "--out", out, "--quiet"], capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError("%s: velum-solve exited %d: %s" % (label, p.returncode, p.stderr[-2000:]))
        with open(os.path.join(out, "report.json")) as f:
            rep = json.load(f)
        with h5py.File(os.path.join(out, "result.h5"), "r") as f:
            X = f["/mesh/reference"][...]
            T = f["/fields/temperature"][...]
        return {"X": X, "T": T, "report": rep}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    c = Checks("test_thermal_common")
    L, kappa, q, T0 = 0.5, 0.2, 400.0, 400.0
    x, T = fin_reference(L, kappa, 0.0, q, T0, 3.0, N=400)
    exact = T0 + q / kappa * (L * x - x**2 / 2)
    err = np.abs(T - exact).max()
    print("no radiation: max |T - parabola| = %.3e K" % err)
    c.check(err < 1e-9, "fin reference without radiation misses the parabola by %.3e K" % err)
    es = SIGMA * 1.0
    x1, T1 = fin_reference(L, kappa, es, q, T0, 3.0, N=4000)
    x2, T2 = fin_reference(L, kappa, es, q, T0, 3.0, N=8000)
    d = np.abs(T1 - T2[::2]).max()
    print("radiating fin: N 4000 vs 8000 differ by %.3e K (T from %.2f to %.2f K)" % (d, T1[0], T1[-1]))
    c.check(d < 5e-6, "fin reference not converged: %.3e K between N = 4000 and 8000" % d)
    h = L / 8000
    flux0 = kappa * (-3 * T2[0] + 4 * T2[1] - T2[2]) / (2 * h)  # T'(0), second order
    emitted = np.trapz(es * (T2**4 - 3.0**4), x2)
    bal = abs(q * L - flux0 - emitted) / emitted
    print("energy balance: q L = %.6f W, -kappa T'(0) = %.6f W, emitted %.6f W, relative %.2e"
          % (q * L, -flux0, emitted, bal))
    c.check(bal < 1e-6, "fin reference energy balance off by %.2e" % bal)
    c.done()


if __name__ == "__main__":
    main()
