# SPDX-License-Identifier: MIT
"""test_report_error.py: report.json's `error` checked against an independent computation, for
every reference solution (uniaxial, equibiaxial, thermal_slack, lame_annulus, hencky, wave_speed,
griffith).

Each case runs a small scene with its `reference`, then computes the error again here from
result.h5 and a reference written in this file from the formulas (docs/job-spec.md "Reference
solution", contract section 4), never from the solver's code, and compares with error.l2 and
error.linf. The norms are the solver's definitions, read from the documentation and matched
exactly:
  - tension references: per cell, the two principal tensions of /fields/tension (larger first)
    against the reference at the cell's centre (the mean of its four reference nodes); l2 =
    sqrt(sum A_c |t_h - t|^2 / sum A_c |t|^2) with A_c the cell's reference area; linf = max over
    cells and components of |t_h - t| over the largest |t|;
  - hencky: per node, the three components of /fields/displacement against the Foeppl-Hencky
    field, weighted by the node's lumped area (each of the cell's four triangles corner-corner-
    centre gives a third of its area to its two corners and a twelfth to each of the four nodes);
  - wave_speed and griffith: l2 = linf = the relative error of the single number.
Where the definitions coincide the figures must agree to relative 1e-6, plus an absolute floor of
1e-13 for the homogeneous scenes, whose discrete solution is exact and whose error is rounding of
the tensions (1e-16 relative) made relative, so two evaluations in different order differ by
~1e-15. Where they cannot coincide exactly, the test says why and what it allows:
  - hencky: the solver tabulates its reference (RK4 over 4000 steps, trapezoid rule for w,
    linear interpolation between points h = 2.5e-4 apart); this test integrates the same ODE
    with RK4 and interpolates F, F' and w with cubic Hermite polynomials (w integrated exactly
    over each interval's cubic), accurate to h^4 ~ 1e-14. The table's interpolation error is
    h^2/8 |F''| (|F''| < 3), about 2.3e-8 of the field, and its trapezoid error about h^2/12 of
    w, so the two errors may differ by 1e-7 absolute; allowed 1e-7 + 1e-6 relative.
  - wave_speed: the solver tracks the half-piston-speed front on the centre row at every history
    sample; with one frame per step (output.frames above the steps: every step is then both a
    frame and a sample) this test tracks the same front in /fields/velocity frame by frame and
    fits its least-squares speed: the same definition, so 1e-6.
  - griffith: the growth instant is a bond-level event (the first broken bond crossing the crack
    line more than a spacing past a tip) that result.h5 does not hold, so this test takes
    growth_step from the report, checks it against /time (t = step dt) and that the damage
    field shows the crack past the tip by then, and computes the remote stress there and the
    Griffith-Feddersen critical stress itself: 1e-6.
Finally each case's comparison is run once more against a copy of the report whose error was
computed with a deliberately wrong reference (its parameter off by 0.1 %): that must fail, so
the comparison can tell a wrong reference from a right one."""
import copy, json, math, os, subprocess, sys, tempfile
import h5py, numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD = os.environ.get("VELUM_BUILD", "build")
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
SPECS = os.path.join(HERE, "specs")
RTOL, FLOOR = 1e-6, 1e-13
FAILS = []


def check(desc, cond):
    print(("ok   " if cond else "FAIL ") + desc)
    if not cond:
        FAILS.append(desc)
    return cond


def run(spec, tmp, tag):
    path = os.path.join(tmp, tag + ".json")
    json.dump(spec, open(path, "w"))
    out = os.path.join(tmp, tag)
    p = subprocess.run([SOLVE, path, "--out", out, "--quiet"], capture_output=True, text=True,
                       timeout=300)
    if not check("%s: velum-solve exits 0%s" % (tag, "" if p.returncode == 0 else ": " + p.stderr[-300:]),
                 p.returncode == 0):
        return None, None
    rep = json.load(open(os.path.join(out, "report.json")))
    return rep, h5py.File(os.path.join(out, "result.h5"), "r")


def agree(mine, theirs, atol):
    return theirs is not None and abs(mine - theirs) <= RTOL * abs(theirs) + atol


def compare(tag, rep, l2, linf, atol=FLOOR):
    """True when report.error's l2 and linf agree with the ones computed here."""
    e = rep.get("error") or {}
    return agree(l2, e.get("l2"), atol) and agree(linf, e.get("linf"), atol)


def verdict(tag, rep, right, wrong, atol=FLOOR, ref=None):
    e = rep.get("error") or {}
    check("%s: report names the reference %s" % (tag, ref or tag), e.get("reference") == (ref or tag))
    check("%s: l2 %.10e, linf %.10e here; report %s, %s" % (tag, right[0], right[1], e.get("l2"), e.get("linf")),
          compare(tag, rep, right[0], right[1], atol))
    bad = copy.deepcopy(rep)
    bad["error"]["l2"], bad["error"]["linf"] = wrong
    check("%s: a copy of the report with the error of a 0.1%%-wrong reference (l2 %.6e) fails" % (tag, wrong[0]),
          not compare(tag, bad, right[0], right[1], atol))


# ---- membrane: tension fields --------------------------------------------------------------

def cell_geometry(X, cells):
    """Reference centre (mean of the four nodes) and area of each quad (its four triangles
    corner-corner-centre), and the lumped node areas (a third of each triangle to its two corners
    and a twelfth to each of the four nodes)."""
    P = X[cells]                      # M x 4 x 2
    C = P.mean(axis=1)
    tri = []
    for q in range(4):
        A, B = P[:, q], P[:, (q + 1) % 4]
        tri.append(0.5 * ((B[:, 0] - A[:, 0]) * (C[:, 1] - A[:, 1]) - (C[:, 0] - A[:, 0]) * (B[:, 1] - A[:, 1])))
    tri = np.array(tri)               # 4 x M
    node = np.zeros(len(X))
    for q in range(4):
        np.add.at(node, cells[:, q], tri[q] / 3)
        np.add.at(node, cells[:, (q + 1) % 4], tri[q] / 3)
        for k in range(4):
            np.add.at(node, cells[:, k], tri[q] / 12)
    return C, tri.sum(axis=0), node


def tension_errors(th, tr, area):
    d = th - tr
    l2 = math.sqrt(np.sum(area * np.sum(d * d, axis=1)) / np.sum(area * np.sum(tr * tr, axis=1)))
    linf = np.max(np.abs(d)) / np.max(np.abs(tr))
    return l2, linf


def tension_case(tag, spec, tmp, reference):
    """reference(centres, scale) -> M x 2 tensions; scale 1 is right, 1.001 the wrong one."""
    rep, h = run(spec, tmp, tag)
    if rep is None:
        return
    X, cells, th = h["mesh/reference"][()], h["mesh/cells"][()], h["fields/tension"][-1]
    h.close()
    C, area, _ = cell_geometry(X, cells)
    verdict(tag, rep, tension_errors(th, reference(C, 1.0), area),
            tension_errors(th, reference(C, 1.001), area))


def bisect(f, lo, hi, n=200):
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def uniaxial(tmp):
    # neo-Hookean strip, dead normal traction N per reference length on left and right: the
    # nominal tension mu h (lam - lam^-2) = N, the natural width lam^-1/2, so the Cauchy tension
    # along the load is N / lam^-1/2 and 0 across (Treloar)
    s = json.load(open(os.path.join(SPECS, "mem_uniaxial.json")))
    s["reference"] = {"solution": "uniaxial"}
    mu, h, N = s["material"]["shear_modulus"], s["material"]["thickness"], s["loads"][0]["normal"]

    def ref(C, scale):
        lam = bisect(lambda l: mu * h * (l - l ** -2) - N * scale, 1.0, 100.0)
        t = np.zeros((len(C), 2))
        t[:, 0] = N * scale * math.sqrt(lam)
        return t
    tension_case("uniaxial", s, tmp, ref)


def equibiaxial(tmp):
    # incompressible neo-Hookean, equibiaxial stretch lam: Cauchy stress mu (lam^2 - lam^-4) on
    # the current thickness h lam^-2, so t = mu h (1 - lam^-6) in both directions
    s = json.load(open(os.path.join(SPECS, "mem_equibiaxial.json")))
    s["reference"] = {"solution": "equibiaxial"}
    mu, h = s["material"]["shear_modulus"], s["material"]["thickness"]
    lam = s["boundary"][0]["value"][0]

    def ref(C, scale):
        return np.full((len(C), 2), scale * mu * h * (1 - lam ** -6))
    tension_case("equibiaxial", s, tmp, ref)


def thermal_slack(tmp):
    # clamped SVK laminate at equibiaxial stretch lam, heated to theta: every layer has the same
    # strain, t = max(0, sum_k h_k E_k (lam^2 - lt_k^2) / (2 (1 - nu_k))), lt = 1 + alpha dT
    s = json.load(open(os.path.join(SPECS, "mem_thermal_laminate.json")))
    s["reference"] = {"solution": "thermal_slack"}
    lam, theta = s["boundary"][0]["value"][0], s["temperature"]["value"]
    t = 0.0
    for L in s["material"]["layers"]:
        lt = 1 + L["expansion"] * (theta - L["reference_temperature"])
        t += L["thickness"] * L["young"] * (lam * lam - lt * lt) / (2 * (1 - L["poisson"]))
    print("thermal_slack: reference tension %.6e N/m (taut: %s)" % (t, t > 0))

    def ref(C, scale):
        return np.full((len(C), 2), scale * max(t, 0.0))
    tension_case("thermal_slack", s, tmp, ref)


def lame_annulus(tmp):
    # tension-field Lame annulus (Davidovitch et al. 2011): taut Lame when Ti/To <= 2 b^2/(b^2+a^2),
    # else wrinkled for r < L with sigma_rr = Ti a / r, sigma_tt = 0, and taut Lame outside with
    # sigma_tt(L) = 0: sigma_rr = A + A L^2/r^2, 2 A = Ti a / L, and sigma_rr(b) = To gives
    # L = b^2 (To - sqrt(To^2 - (Ti a / b)^2)) / (Ti a)
    s = json.load(open(os.path.join(SPECS, "mem_lame.json")))
    s["reference"] = {"solution": "lame_annulus"}
    s["geometry"]["cells"] = [8, 32]
    a, b = s["geometry"]["inner_radius"], s["geometry"]["outer_radius"]
    Ti = [l["normal"] for l in s["loads"] if l["edge"] == "inner"][0]
    To = [l["normal"] for l in s["loads"] if l["edge"] == "outer"][0]

    def ref(C, scale):
        ti = Ti * scale
        r = np.hypot(C[:, 0], C[:, 1])
        t = np.zeros((len(C), 2))
        if ti / To <= 2 * b * b / (b * b + a * a):
            B = (ti - To) / (1 / a ** 2 - 1 / b ** 2)
            A, L = To - B / b ** 2, a
        else:
            L = b * b * (To - math.sqrt(To * To - (ti * a / b) ** 2)) / (ti * a)
            A = ti * a / (2 * L)
            B = A * L * L
        w = r < L
        t[w, 0] = ti * a / r[w]
        srr, stt = A + B / r[~w] ** 2, A - B / r[~w] ** 2
        t[~w, 0], t[~w, 1] = np.maximum(srr, stt), np.minimum(srr, stt)
        return t
    tension_case("lame_annulus", s, tmp, ref)


# ---- membrane: Foeppl-Hencky displacement --------------------------------------------------

def hencky_profile(nu, n=4000, rho0=1e-4):
    """F(rho) = rho s_r of rho F'' + F' - F/rho = -rho^4/(8 F^2), F'(1) = nu F(1) (u(a) = 0), by
    RK4 from rho0 with the regular series F = s0 rho - rho^3/(64 s0^2), and W(rho) =
    int_rho^1 t^2/(2F) dt (w = a q^(1/3) W); returned as a function of rho giving F, F', W by
    cubic Hermite interpolation (W' = -rho^2/(2F))."""
    def rhs(r, y):
        return np.array([y[1], (-r ** 4 / (8 * y[0] ** 2) - y[1] + y[0] / r) / r])

    def shoot(s0, keep=False):
        r, hs = rho0, (1 - rho0) / n
        y = np.array([s0 * r - r ** 3 / (64 * s0 * s0), s0 - 3 * r * r / (64 * s0 * s0)])
        ys = [y]
        for i in range(n):
            k1 = rhs(r, y)
            k2 = rhs(r + hs / 2, y + hs / 2 * k1)
            k3 = rhs(r + hs / 2, y + hs / 2 * k2)
            k4 = rhs(r + hs, y + hs * k3)
            y = y + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            r = rho0 + (i + 1) * hs
            if keep:
                ys.append(y)
        return (y[1] - nu * y[0]) if not keep else np.array(ys)

    # secant on F'(1) - nu F(1) from s0 = sigma(0) / (E q^(2/3)) in 0.3..0.6 (0.42..0.47 for nu
    # in 0.2..0.5), to 1e-14
    a, b = 0.3, 0.6
    ga, gb = shoot(a), shoot(b)
    for _ in range(50):
        a, ga, b = b, gb, b - gb * (b - a) / (gb - ga)
        gb = shoot(b)
        if abs(b - a) < 1e-14 or gb == 0:
            break
    ys = shoot(b, keep=True)
    rho = rho0 + np.arange(n + 1) * (1 - rho0) / n
    F, dF = ys[:, 0], ys[:, 1]
    g = rho ** 2 / (2 * F)
    # W interval by interval: the integral of g's cubic Hermite interpolant (error h^4)
    hs = rho[1] - rho[0]
    gp = g_prime(rho, F, dF)
    seg = hs / 2 * (g[:-1] + g[1:]) + hs * hs / 12 * (gp[:-1] - gp[1:])
    W = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])

    d2F = (-rho ** 4 / (8 * F ** 2) - dF + F / rho) / rho

    def at(r):
        r = np.clip(r, rho0, 1.0)
        i = np.minimum(((r - rho0) / hs).astype(int), n - 1)
        t = (r - rho[i]) / hs
        h00, h10, h01, h11 = 2 * t ** 3 - 3 * t ** 2 + 1, t ** 3 - 2 * t ** 2 + t, -2 * t ** 3 + 3 * t ** 2, t ** 3 - t ** 2

        def herm(v, dv):
            return h00 * v[i] + h10 * hs * dv[i] + h01 * v[i + 1] + h11 * hs * dv[i + 1]
        return herm(F, dF), herm(dF, d2F), herm(W, -g)
    return at


def g_prime(r, F, dF):
    """d/drho of rho^2 / (2F)."""
    return r / F - r * r * dF / (2 * F * F)


def hencky(tmp):
    s = json.load(open(os.path.join(SPECS, "mem_hencky.json")))
    s["reference"] = {"solution": "hencky"}
    m = s["material"]
    E, nu, h, a = m["young"], m["poisson"], m["thickness"], s["geometry"]["radius"]
    p = m["density"] * h * s["loads"][0]["value"][2]   # gravity: a load per area rho h g_z
    sign, p = (-1.0 if p < 0 else 1.0), abs(p)
    rep, f = run(s, tmp, "hencky")
    if rep is None:
        return
    X, cells, uh = f["mesh/reference"][()], f["mesh/cells"][()], f["fields/displacement"][-1]
    f.close()
    _, _, node = cell_geometry(X, cells)
    prof = hencky_profile(nu)

    def errors(scale):
        q = p * scale * a / (E * h)
        r = np.hypot(X[:, 0], X[:, 1])
        rho = r / a
        F, dF, W = prof(rho)
        ur = np.where(rho > 1e-4, a * rho * q ** (2 / 3) * (dF - nu * F / np.maximum(rho, 1e-300)), 0.0)
        u = np.zeros((len(X), 3))
        nz = r > 0
        u[nz, 0] = ur[nz] * X[nz, 0] / r[nz]
        u[nz, 1] = ur[nz] * X[nz, 1] / r[nz]
        u[:, 2] = sign * a * q ** (1 / 3) * W
        d = uh - u
        l2 = math.sqrt(np.sum(node * np.sum(d * d, axis=1)) / np.sum(node * np.sum(u * u, axis=1)))
        return l2, np.max(np.abs(d)) / np.max(np.abs(u))
    verdict("hencky", rep, errors(1.0), errors(1.001), atol=1e-7)


# ---- peridynamic: wave speed and Griffith ----------------------------------------------------

def wave_speed(tmp):
    # plate P-wave speed of the bond-based membrane (nu = 1/3): c_p = sqrt(9 E / (8 rho))
    E, RHO, DX, V = 1e9, 1000.0, 1e-3, 0.1
    s = {"model": "peridynamic",
         "geometry": {"shape": "rectangle", "width": 0.06, "height": 0.02, "spacing": DX},
         "material": {"law": "bond_based", "young": E, "density": RHO, "thickness": 1e-3},
         "boundary": [{"edge": "left", "type": "velocity", "value": [V, 0, 0], "depth": 3 * DX}],
         "solver": {"end_time": 3.5e-5},
         "output": {"fields": ["velocity"], "frames": 1000},
         "reference": {"solution": "wave_speed"}}
    rep, f = run(s, tmp, "wave_speed")
    if rep is None:
        return
    X, vel, t = f["mesh/reference"][()], f["fields/velocity"][()], f["time"][()]
    f.close()
    steps = rep["steps"]
    if not check("wave_speed: one frame per step (%d frames, %d steps)" % (len(t), steps), len(t) == steps + 1):
        return
    horizon = 3.015 * DX  # the default horizon_factor
    x_lo = max(3 * DX, DX) + 3 * horizon   # past the piston, 3 horizons for the front to form
    x_hi = 0.06 - 3 * horizon
    yc = 0.01
    best = np.min(np.abs(X[:, 1] - yc))
    y_row = np.min(X[np.abs(X[:, 1] - yc) <= best + 1e-9 * DX, 1])  # of two rows, the lower
    row = np.nonzero(np.abs(X[:, 1] - y_row) <= 1e-9 * DX)[0]
    row = row[np.argsort(X[row, 0], kind="stable")]
    ts, xs = [], []
    for k in range(len(t)):
        u = vel[k][row, 0] / V
        above = np.nonzero(u >= 0.5)[0]
        if len(above) == 0 or above[-1] + 1 >= len(row):
            continue
        i, j = row[above[-1]], row[above[-1] + 1]
        ui, uj = u[above[-1]], u[above[-1] + 1]
        xf = X[i, 0] + (X[j, 0] - X[i, 0]) * (ui - 0.5) / (ui - uj)
        if x_lo < xf < x_hi:
            ts.append(t[k])
            xs.append(xf)
    ts, xs = np.array(ts), np.array(xs)
    check("wave_speed: the front tracked at %d steps (>= 3)" % len(ts), len(ts) >= 3)
    c = np.sum((ts - ts.mean()) * (xs - xs.mean())) / np.sum((ts - ts.mean()) ** 2)
    cp = math.sqrt(9 * E / (8 * RHO))
    e, wrong = abs(c / cp - 1), abs(c / (1.001 * cp) - 1)
    print("wave_speed: front speed %.3f m/s from the frames, c_p %.3f m/s" % (c, cp))
    verdict("wave_speed", rep, (e, e), (wrong, wrong))


def griffith(tmp):
    # plane-stress Griffith with Feddersen's width factor: sigma_c = sqrt(E G0 / (pi a)) *
    # sqrt(cos(pi a / W)), a the half length of the centre crack, W the width across the load
    E, RHO, H, G0, W, A = 1e9, 1000.0, 1e-3, 100.0, 0.08, 0.02001
    DX, RAMP = 2e-3, 8e-3
    sigc = math.sqrt(E * G0 / (math.pi * A)) * math.sqrt(math.cos(math.pi * A / W))
    t = 1.5 * sigc * H
    s = {"model": "peridynamic",
         "geometry": {"shape": "rectangle", "width": W, "height": W, "spacing": DX,
                      "notches": [{"from": [W / 2 - A, W / 2], "to": [W / 2 + A, W / 2]}]},
         "material": {"law": "bond_based", "young": E, "density": RHO, "thickness": H,
                      "fracture_energy": G0},
         "loads": [{"type": "traction", "edge": "top", "normal": t, "ramp": RAMP},
                   {"type": "traction", "edge": "bottom", "normal": t, "ramp": RAMP}],
         "solver": {"end_time": 6e-3, "damping": 2e4},
         "output": {"fields": ["damage"], "frames": 61},
         "reference": {"solution": "griffith"}}
    rep, f = run(s, tmp, "griffith")
    if rep is None:
        return
    X, dmg, tt = f["mesh/reference"][()], f["fields/damage"][()], f["time"][()]
    f.close()
    q = (rep.get("error") or {}).get("quantities", {})
    step = q.get("growth_step")
    if not check("griffith: the crack grew (growth_step %s)" % step, isinstance(step, int) and step > 0):
        return
    dt = s["solver"]["end_time"] / rep["steps"]
    tg = step * dt
    check("griffith: growth_time = growth_step x dt (%.9e s, %.9e s)" % (q.get("growth_time"), tg),
          abs(q.get("growth_time") - tg) <= 1e-9 * tg)
    past = (np.abs(X[:, 0] - W / 2) > A + DX) & (np.abs(X[:, 1] - W / 2) < 3.015 * DX)
    k0 = int(np.searchsorted(tt, tg))  # the first frame at or after the growth
    check("griffith: damage past the tip + one spacing in the first frame after growth (frame %d)" % k0,
          k0 < len(tt) and np.any(dmg[k0][past] > 0))
    sigma = t / H * min(tg / RAMP, 1.0)
    e, wrong = abs(sigma / sigc - 1), abs(sigma / (1.001 * sigc) - 1)
    print("griffith: remote stress %.6e Pa at growth, sigma_c %.6e Pa" % (sigma, sigc))
    verdict("griffith", rep, (e, e), (wrong, wrong))


with tempfile.TemporaryDirectory() as tmp:
    for case in (uniaxial, equibiaxial, thermal_slack, lame_annulus, hencky, wave_speed, griffith):
        case(tmp)
if FAILS:
    print("%d check(s) failed" % len(FAILS))
    sys.exit(1)
print("all checks passed")
