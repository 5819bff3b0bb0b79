# SPDX-License-Identifier: MIT
"""test_mem_common.py: shared helpers of the membrane verification suite (tests/verification/
test_mem_*.py), and, run as a test, a self-check of the suite's own independent references.

The references used by the membrane tests are computed here, in Python, from closed forms and from
our own shooting of the Foeppl-Hencky ODE; none of them comes from the solver or from an earlier
run of it. Run as a program, this file checks those references against the numbers that
notes/membrane-anchors.md (section 2) and physics.md (section 1.3, B7, B9) list, so that a broken
reference cannot make a solver test pass or fail:

  - Foeppl-Hencky C_w(nu) by RK4 shooting vs the anchors' table (2.2): 0.653443 at nu 0.3, and the
    other tabulated nu; agreement 2e-6 (the table gives 6 digits; RK4 with 500 steps is good to
    ~1e-9, so the limit is the table's rounding).
  - The wrinkled radius L of the Lame tension field, from the quadratic that matching the taut Lame
    zone gives, vs the anchors' limits (2.4): L/R_in = 2.0871 at R_out/R_in = 10 and 2.5000 at 5
    for T_in/T_out = 4 (4 digits -> 1e-4), and L -> R_in tau / 2 for R_out -> inf.
  - The entropic inversion stretch 1.057 (physics.md 1.3c) from dN/dtheta = 0 by bisection.
  - The Mylar/Al laminate expansion alpha* = 1.91e-5 /K (physics.md 1.3d; 3 digits).

Helpers: `solve()` runs build/bin/velum-solve on a spec in a temporary folder and returns the
result.h5 arrays and report.json; `solve_many()` runs several at once (2 processes); `Checks`
collects failures and ends the test with exit status 1 and a list of what failed.

Run with /usr/bin/python3 (Debian's, with h5py and numpy). Exit 0 pass, 77 skip, 1 fail.
"""

import copy
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SPECS = os.path.join(HERE, "specs")


def skip(reason):
    print(reason)
    sys.exit(77)


try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    skip("h5py/numpy not available to %s: %s" % (sys.executable, e))


def solver_path():
    build = os.environ.get("VELUM_BUILD", "build")
    exe = os.path.join(ROOT, build, "bin", "velum-solve")
    if not os.access(exe, os.X_OK):
        skip("%s is not built (make build/bin/velum-solve)" % exe)
    return exe


# ---- checks -------------------------------------------------------------------------------

class Checks:
    """Collects failures; `done()` prints a summary and exits 1 if any check failed."""

    def __init__(self, name):
        self.name = name
        self.failures = []
        self.n = 0

    def check(self, cond, what):
        self.n += 1
        if not cond:
            self.failures.append(what)
            print("FAIL:", what)
        return cond

    def close(self, value, ref, rtol, what):
        """|value - ref| <= rtol |ref|; prints the relative error either way."""
        err = abs(value - ref) / abs(ref)
        ok = err <= rtol
        print("  %-58s %.10g vs %.10g  rel err %.3e (tol %.1e) %s"
              % (what, value, ref, err, rtol, "ok" if ok else "FAIL"))
        self.check(ok, "%s: %.10g vs reference %.10g, relative error %.3e > %.1e"
                   % (what, value, ref, err, rtol))
        return err

    def done(self):
        if self.failures:
            print("%s: %d of %d checks failed:" % (self.name, len(self.failures), self.n))
            for f in self.failures:
                print("  -", f)
            sys.exit(1)
        print("%s: all %d checks passed" % (self.name, self.n))
        sys.exit(0)


# ---- running the solver -------------------------------------------------------------------

def load_spec(name):
    with open(os.path.join(SPECS, name)) as f:
        return json.load(f)


def variant(spec, **changes):
    """A deep copy of spec with dotted-path keys replaced: variant(s, **{"geometry.cells": [8, 4]})."""
    s = copy.deepcopy(spec)
    for path, value in changes.items():
        d = s
        keys = path.split(".")
        for k in keys[:-1]:
            d = d.setdefault(k, {})
        d[keys[-1]] = value
    return s


class Result:
    """result.h5 (last frame unless noted) and report.json of one run."""

    def __init__(self, out, wall):
        self.wall = wall  # wall seconds of the whole velum-solve process, measured here
        with open(os.path.join(out, "report.json")) as f:
            self.report = json.load(f)
        with h5py.File(os.path.join(out, "result.h5"), "r") as f:
            self.X = f["/mesh/reference"][...]
            self.cells = f["/mesh/cells"][...]
            fl = f["/fields"]
            self.fields = {k: fl[k][...] for k in fl}
            self.time = f["/time"][...]
            self.history = f["/history"][...]
        self.x = self.fields["position"][-1] if "position" in self.fields else None
        self.state = self.fields["state"][-1] if "state" in self.fields else None
        self.tension = self.fields["tension"][-1] if "tension" in self.fields else None
        self.stretch = self.fields["stretch"][-1] if "stretch" in self.fields else None
        self.steps = self.report.get("steps")
        self.residual = self.report.get("residual")
        self.reason = self.report.get("termination", {}).get("reason")

    def cell_centres(self, current=False):
        """Mean of each cell's node coordinates (reference XY, or current XYZ)."""
        P = self.x if current else self.X
        return P[self.cells].mean(axis=1)


def solve(spec, label="run", keep=None):
    """Run velum-solve on spec (a dict); returns a Result. Raises RuntimeError with the log's
    tail if the solver exits non-zero or does not converge."""
    exe = solver_path()
    tmp = tempfile.mkdtemp(prefix="velum-mem-")
    try:
        path = os.path.join(tmp, "spec.json")
        with open(path, "w") as f:
            json.dump(spec, f)
        out = os.path.join(tmp, "out")
        t0 = time.perf_counter()
        p = subprocess.run([exe, path, "--out", out, "--quiet"], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            log = ""
            try:
                with open(os.path.join(out, "log.txt")) as f:
                    log = f.read()[-2000:]
            except OSError:
                pass
            raise RuntimeError("%s: velum-solve exited %d\nstderr: %s\nlog: %s\nspec: %s"
                               % (label, p.returncode, p.stderr[-2000:], log, json.dumps(spec)))
        r = Result(out, wall)
        if r.reason != "converged":
            raise RuntimeError("%s: termination %s (%s)\nspec: %s"
                               % (label, r.reason, r.report.get("termination"), json.dumps(spec)))
        if keep:
            shutil.copytree(out, keep, dirs_exist_ok=True)
        return r
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def solve_many(specs, labels=None, workers=2):
    """Run several specs, `workers` solver processes at a time; results in the same order. A run
    that fails gives its RuntimeError in place of a Result (see `failed()`)."""
    labels = labels or ["run %d" % i for i in range(len(specs))]

    def one(a):
        try:
            return solve(a[0], a[1])
        except RuntimeError as e:
            return e
    with ThreadPoolExecutor(max_workers=workers) as ex:
        return list(ex.map(one, zip(specs, labels)))


def failed(checks, r):
    """True (and a failed check with the solver's message) when r is a failed run."""
    if isinstance(r, Exception):
        checks.check(False, str(r))
        return True
    return False


def run_or_fail(checks, fn, *args):
    """Call fn(*args); a solver failure becomes a check failure (and ends the test)."""
    try:
        return fn(*args)
    except RuntimeError as e:
        checks.check(False, str(e))
        checks.done()


def observed_order(e1, e2, e3=None, ratio=2.0):
    """Order from errors on grids refined by `ratio` (two errors), or from three solutions'
    differences (Richardson; pass the values, not errors, as e1, e2, e3)."""
    if e3 is None:
        return math.log(abs(e1) / abs(e2)) / math.log(ratio)
    return math.log(abs(e1 - e2) / abs(e2 - e3)) / math.log(ratio)


# ---- independent references ---------------------------------------------------------------

def hencky_shoot(nu, n=500, rho0=1e-3):
    """Foeppl-Hencky clamped disk under a uniform transverse load, by RK4 shooting.

    Scaling (membrane-anchors 2.2, derived again here from B6): r = a rho, N_r = E h q^(2/3) s_r,
    w = a q^(1/3) W, q = p a/(E h), F = rho s_r. Then N_r w' = -p r/2 gives W' = -rho/(2 s_r);
    (r N_r)' = N_th gives s_th = F'; compatibility r (N_r + N_th)' + (E h/2) w'^2 = 0 gives
        rho F'' + F' - F/rho = -rho^4 / (8 F^2),
    regular at 0 with F = s0 rho - rho^3/(64 s0^2) + O(rho^5), and u(a) = 0, i.e.
    eps_th = (N_th - nu N_r)/(E h) = 0: F'(1) - nu F(1) = 0. Centre deflection
    W(0) = int_0^1 rho^2/(2F) drho. Returns (C_w, s0): w0 = C_w a q^(1/3), sigma(0) = s0 E q^(2/3).
    """

    def rhs(r, y):
        F, G = y  # G = F'
        return np.array([G, (-r ** 4 / (8 * F * F) - G + F / r) / r])

    def integrate(s0):
        r = rho0
        y = np.array([s0 * r - r ** 3 / (64 * s0 * s0), s0 - 3 * r * r / (64 * s0 * s0)])
        hstep = (1 - rho0) / n
        # W integral: Simpson on the RK4 nodes, plus the analytic bit on [0, rho0]
        fvals = [r * r / (2 * y[0])]
        for _ in range(n):
            k1 = rhs(r, y)
            k2 = rhs(r + hstep / 2, y + hstep / 2 * k1)
            k3 = rhs(r + hstep / 2, y + hstep / 2 * k2)
            k4 = rhs(r + hstep, y + hstep * k3)
            y = y + hstep / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            r += hstep
            fvals.append(r * r / (2 * y[0]))
        fv = np.array(fvals)
        simpson = hstep / 3 * (fv[0] + fv[-1] + 4 * fv[1:-1:2].sum() + 2 * fv[2:-1:2].sum())
        W0 = simpson + rho0 ** 2 / (4 * s0)  # int_0^rho0 rho/(2 s0) drho
        return y[1] - nu * y[0], W0

    # secant on g(s0) = F'(1) - nu F(1), from the bracket [0.3, 0.6] of s0 = sigma(0)/(E q^(2/3))
    # (0.42..0.47 for nu in [0.2, 0.5]); g is smooth and monotone there, so it converges in a few
    # steps; stop when s0 changes by less than 1e-13
    a, b = 0.3, 0.6
    ga, gb = integrate(a)[0], integrate(b)[0]
    if ga * gb > 0:
        raise ValueError("Hencky shooting: no sign change of F'(1) - nu F(1) on [%g, %g]" % (a, b))
    for _ in range(40):
        s0 = b - gb * (b - a) / (gb - ga)
        a, ga = b, gb
        b, gb = s0, integrate(s0)[0]
        if abs(b - a) < 1e-13 or gb == 0:
            break
    else:
        raise ValueError("Hencky shooting: secant did not converge")
    s0 = b
    return integrate(s0)[1], s0


def hencky_svk_shoot(q, nu, n=1000, eps=1e-6):
    """The clamped disk under a dead uniform load q = p a/(E h) for the finite-strain
    Saint-Venant-Kirchhoff membrane the solver models (not Foeppl's small-rotation theory), by RK4
    shooting; returns w0/a. Reference radius R in [0, 1] (a = E = h = 1), current position
    (r(R), z(R)), l1 = |(r', z')|, l2 = r/R, Green strains E_i = (l_i^2 - 1)/2, second Piola
    S1 = (2 mu + ls) E1 + ls E2, S2 = (2 mu + ls) E2 + ls E1 (ls = E nu/(1 - nu^2), plane stress).
    Equilibrium of the dead load: (R S1 r')' = S2 r/R and R S1 z' = -q R^2/2; with A = R S1 r'
    the unknowns are (r, z, A) and S1 l1 = |(A/R, -q R/2)| fixes l1 (a cubic, by Newton). The
    centre stretch lam0 is shot for r(1) = 1. The same equations as the anchors' ref_axisym.py
    (scipy, DOP853, rtol 1e-12), which gives w0/a = 3.0329498e-2 at q = 1e-4, nu = 0.3."""
    mu, ls = 1 / (2 * (1 + nu)), nu / (1 - nu * nu)
    c1 = (2 * mu + ls) / 2

    def rhs(R, y):
        r, z, A = y
        l2 = r / R
        E2 = 0.5 * (l2 * l2 - 1)
        a_, b_ = A / R, -0.5 * q * R
        N = math.hypot(a_, b_)
        c0 = ls * E2 - c1  # S1 l1 = c1 l1^3 + c0 l1
        l1 = max(1.0, l2)
        for _ in range(60):
            dl = (c1 * l1 ** 3 + c0 * l1 - N) / (3 * c1 * l1 * l1 + c0)
            l1 -= dl
            if abs(dl) < 1e-16 * l1:
                break
        S1 = N / l1
        S2 = 2 * mu * E2 + ls * (0.5 * (l1 * l1 - 1) + E2)
        return (a_ / S1, b_ / S1, S2 * r / R)

    def shoot(lam0):
        S0 = (2 * mu + 2 * ls) * 0.5 * (lam0 * lam0 - 1)
        R, y = eps, (lam0 * eps, 0.0, eps * S0 * lam0)
        hstep = (1 - eps) / n
        for _ in range(n):
            k1 = rhs(R, y)
            k2 = rhs(R + hstep / 2, tuple(v + hstep / 2 * k for v, k in zip(y, k1)))
            k3 = rhs(R + hstep / 2, tuple(v + hstep / 2 * k for v, k in zip(y, k2)))
            k4 = rhs(R + hstep, tuple(v + hstep * k for v, k in zip(y, k3)))
            y = tuple(v + hstep / 6 * (a + 2 * b + 2 * c + d) for v, a, b, c, d in zip(y, k1, k2, k3, k4))
            R += hstep
        return y[0] - 1, -y[1]

    # bisection on the clamp residual r(1) - 1 over the centre strain bracket (strains ~ q^(2/3)),
    # then secant steps to full precision
    s = q ** (2.0 / 3.0)
    lo, hi = 1 + 1e-3 * s, 1 + 10 * s
    flo, fhi = shoot(lo)[0], shoot(hi)[0]
    if flo * fhi > 0:
        raise ValueError("SVK Hencky shooting: no sign change on the centre-stretch bracket")
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        fm = shoot(mid)[0]
        if fm * flo > 0:
            lo, flo = mid, fm
        else:
            hi, fhi = mid, fm
    for _ in range(30):
        nxt = hi - fhi * (hi - lo) / (fhi - flo)
        lo, flo = hi, fhi
        hi, fhi = nxt, shoot(nxt)[0]
        if abs(hi - lo) < 1e-15 or fhi == 0:
            break
    return shoot(hi)[1]


def lame_wrinkle_radius(r_in, r_out, t_in, t_out):
    """Tension-field Lame annulus (B7): wrinkled for r_in < r < L with sigma_rr = t_in r_in / r and
    sigma_tt = 0; taut Lame sigma_rr = A + B/r^2, sigma_tt = A - B/r^2 outside. sigma_tt(L) = 0
    gives B = A L^2; sigma_rr(L) = 2A = t_in r_in / L; sigma_rr(r_out) = t_out gives
    L^2 - (2 t_out r_out^2/(t_in r_in)) L + r_out^2 = 0, whose smaller root is L."""
    b = t_out * r_out ** 2 / (t_in * r_in)
    return b - math.sqrt(b * b - r_out ** 2)


def lame_wrinkle_radius_svk(r_in, r_out, t_in, t_out, E, nu, h, n=400):
    """The same annulus for the finite-strain SVK membrane that the solver models (dead tractions
    per reference length), by our own shooting; returns L in reference coordinates.

    Axisymmetric x = r(R) e_r. Wrinkled zone R_in < R < L: tension rays radial, P = P_r e_r (x) E_R,
    Div P = 0 gives d(R P_r)/dR = 0, so R P_r = t_in R_in exactly. Taut zone: with lr = r', lt = r/R,
    Green strains E_i = (l_i^2 - 1)/2, P_r = W1 = h lr [(2mu + lam) E_r + lam E_t],
    P_t = W2 = h lt [(2mu + lam) E_t + lam E_r] (plane-stress lam = E nu/(1 - nu^2)), and
    d(R P_r)/dR = P_t, dr/dR = lr. At R = L the hoop stress vanishes: lt = w(lr), the SVK natural
    width w^2 = 1 - nu (lr^2 - 1), and P_r = E h lr (lr^2 - 1)/2 = t_in R_in / L. Shoot (RK4, n
    steps) from L to R_out and find L (secant) with P_r(R_out) = t_out."""
    mu = E / (2 * (1 + nu))
    lam = E * nu / (1 - nu * nu)

    def lr_of(Pr, lt):
        # solve h lr [(2mu+lam)(lr^2-1)/2 + lam (lt^2-1)/2] = Pr for lr (increasing in lr here)
        x = 1 + Pr / (E * h)
        for _ in range(50):
            f = h * x * ((2 * mu + lam) * (x * x - 1) / 2 + lam * (lt * lt - 1) / 2) - Pr
            df = h * ((2 * mu + lam) * (3 * x * x - 1) / 2 + lam * (lt * lt - 1) / 2)
            dx = f / df
            x -= dx
            if abs(dx) < 1e-15:
                break
        return x

    def rhs(R, y):
        r, Q = y
        lt = r / R
        lr = lr_of(Q / R, lt)
        Pt = h * lt * ((2 * mu + lam) * (lt * lt - 1) / 2 + lam * (lr * lr - 1) / 2)
        return np.array([lr, Pt])

    def miss(L):
        Q = t_in * r_in
        lr = lr_of(Q / L, math.sqrt(1 - nu * ((1 + Q / (L * E * h)) ** 2 - 1)))
        # the uniaxial state: iterate lr with lt = w(lr) (a fixed point; converges fast)
        for _ in range(50):
            lr_new = lr_of(Q / L, math.sqrt(1 - nu * (lr * lr - 1)))
            if abs(lr_new - lr) < 1e-15:
                break
            lr = lr_new
        y = np.array([L * math.sqrt(1 - nu * (lr * lr - 1)), Q])
        R = L
        dR = (r_out - L) / n
        for _ in range(n):
            k1 = rhs(R, y)
            k2 = rhs(R + dR / 2, y + dR / 2 * k1)
            k3 = rhs(R + dR / 2, y + dR / 2 * k2)
            k4 = rhs(R + dR, y + dR * k3)
            y = y + dR / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            R += dR
        return y[1] / r_out - t_out

    a = lame_wrinkle_radius(r_in, r_out, t_in, t_out)
    b = a * (1 + 1e-3)
    fa, fb = miss(a), miss(b)
    for _ in range(30):
        c = b - fb * (b - a) / (fb - fa)
        a, fa = b, fb
        b, fb = c, miss(c)
        if abs(b - a) < 1e-14 * b:
            break
    return b


def entropic_N(lam, theta, mu0h, alpha, theta0):
    """Nominal uniaxial tension of the entropic neo-Hookean strip at its natural width (1.3c)."""
    lt = 1 + alpha * (theta - theta0)
    le = lam / lt
    return theta / theta0 * mu0h * lt * lt * (le - le ** -2)


def entropic_inversion(alpha, theta0):
    """Stretch at which dN/dtheta = 0 at theta0 (fixed length), by bisection on a central
    difference of entropic_N (independent of the closed-form condition in physics.md 1.3c)."""
    def dN(lam):
        d = 1e-3
        return entropic_N(lam, theta0 + d, 1, alpha, theta0) - entropic_N(lam, theta0 - d, 1, alpha, theta0)
    lo, hi = 1.0001, 1.5
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if dN(mid) * dN(lo) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def svk_Q(layer):
    return layer["young"] * layer["thickness"] / (1 - layer["poisson"])


def laminate_equibiaxial_tension(layers, lp, theta):
    """SVK laminate held at equibiaxial stretch lp, uniform theta: S = sum_k h_k [lam*_k tr E_k +
    2 mu_k E_k] with E_k = (lp^2 - lt_k^2)/2 I gives S = sum_k Q_k (lp^2 - lt_k^2)/2,
    Q_k = E_k h_k/(1 - nu_k); the Cauchy tension per current length is P/lp = lp S/lp = S (the
    slack relaxed value 0 once negative)."""
    s = 0.0
    for L in layers:
        lt = 1 + L["expansion"] * (theta - L["reference_temperature"])
        s += svk_Q(L) * (lp * lp - lt * lt) / 2
    return s


def laminate_onset(layers, lp):
    """Temperature at which the laminate tension above vanishes: sum_k Q_k (1 + a_k d)^2 =
    lp^2 sum_k Q_k with d = theta - theta0 (all layers share theta0), the smaller positive root."""
    th0 = layers[0]["reference_temperature"]
    a = sum(svk_Q(L) * L["expansion"] ** 2 for L in layers)
    b = sum(2 * svk_Q(L) * L["expansion"] for L in layers)
    c = sum(svk_Q(L) for L in layers) * (1 - lp * lp)
    d = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return th0 + d


MYLAR_AL = [
    {"law": "saint_venant_kirchhoff", "young": 4.8e9, "poisson": 0.38, "thickness": 2.5e-6,
     "density": 1390, "expansion": 1.7e-5, "reference_temperature": 293.0},
    {"law": "saint_venant_kirchhoff", "young": 70e9, "poisson": 0.33, "thickness": 0.1e-6,
     "density": 2700, "expansion": 2.3e-5, "reference_temperature": 293.0},
]


def main():
    c = Checks("test_mem_common (reference self-check)")
    print("Foeppl-Hencky shooting vs membrane-anchors 2.2 table (6 digits -> tol 2e-6):")
    table = {0.25: 0.665791, 0.30: 0.653443, 1 / 3: 0.644776, 0.38: 0.631990, 0.50: 0.594879}
    for nu, cw_ref in table.items():
        cw, s0 = hencky_shoot(nu)
        c.check(abs(cw - cw_ref) <= 2e-6, "C_w(nu=%.4f) = %.7f, table %.6f" % (nu, cw, cw_ref))
        print("  nu %.4f: C_w %.7f (table %.6f), C_sigma %.6f" % (nu, cw, cw_ref, s0))
    cw_a = hencky_shoot(0.3, n=250)[0]
    cw_b = hencky_shoot(0.3, n=1000)[0]
    c.check(abs(cw_a - cw_b) < 1e-8, "Hencky shooting converged in n: %.10f vs %.10f" % (cw_a, cw_b))
    print("Lame tension-field wrinkle radius vs membrane-anchors 2.4 (4 digits -> tol 1e-4):")
    for ratio, ref in ((10, 2.0871), (5, 2.5000)):
        L = lame_wrinkle_radius(1.0, ratio, 4.0, 1.0)
        print("  R_out/R_in %g, tau 4: L/R_in = %.5f (anchors %.4f)" % (ratio, L, ref))
        c.check(abs(L - ref) < 1e-4, "L/R_in(R_out/R_in=%g) = %.6f, anchors %.4f" % (ratio, L, ref))
    L = lame_wrinkle_radius(1.0, 1e5, 4.0, 1.0)
    c.check(abs(L - 2.0) < 1e-6, "L -> R_in tau/2 for R_out -> inf: %.8f" % L)
    # the note's closed form (physics.md B7) agrees with the quadratic's root
    tin, tout, ri, ro = 0.4, 0.1, 0.1, 0.47
    Lnote = tout * ro ** 2 / (tin * ri) * (1 - math.sqrt(1 - (tin * ri / (tout * ro)) ** 2))
    c.check(abs(Lnote - lame_wrinkle_radius(ri, ro, tin, tout)) < 1e-12, "B7 closed form = quadratic root")
    lam = entropic_inversion(2.2e-4, 293.0)
    # physics.md 1.3c's closed-form condition (l - l^-2) = alpha theta0 (4 l^-2 - l)
    resid = (lam - lam ** -2) - 2.2e-4 * 293 * (4 * lam ** -2 - lam)
    print("Entropic inversion stretch: %.6f (physics.md 1.3c: ~1.057); closed-form residual %.2e" % (lam, resid))
    c.check(abs(lam - 1.057) < 5e-4, "inversion stretch %.6f vs 1.057" % lam)
    c.check(abs(resid) < 1e-6, "inversion satisfies physics.md 1.3c's condition (residual %.2e)" % resid)
    Q = [svk_Q(L) for L in MYLAR_AL]
    astar = sum(q * L["expansion"] for q, L in zip(Q, MYLAR_AL)) / sum(Q)
    print("Mylar/Al alpha* = %.5e /K (physics.md 1.3d: 1.91e-5)" % astar)
    c.check(abs(astar - 1.91e-5) < 0.005e-5, "laminate alpha* %.5e vs 1.91e-5" % astar)
    c.done()


if __name__ == "__main__":
    main()
