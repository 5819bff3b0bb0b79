# SPDX-License-Identifier: MIT
"""test_scene_all.py: stiff and extreme scenes (issue 5, "Stability on stiff and extreme cases").

Every scene in tests/stability/specs/ (scene_*.json and balloon_burst.json) is run by velum-solve
under a wall-clock limit. For each one the test checks
  - it ends within its limit (a hang is a failure, not a skip),
  - the exit status and termination reason are the expected ones (the reason why that reason is
    right is written next to each scene below),
  - no NaN or Inf in any number of report.json (Python's json reads NaN/Infinity tokens, so they
    would be seen) and no null except where the report documents one,
  - no NaN or Inf in any dataset of result.h5 (every dataset, the /history table included), and no
    result.h5 at all for a run that did not finish (contract 1 and docs/membrane.md),
  - one scene-specific physical check that a wrong but finite answer would fail.
It prints a table: scene, reason, steps, wall seconds. Total wall time about 15 s on one loaded
core; the per-scene limits are about 10 x the measured times."""
import json, math, os, subprocess, sys, tempfile, time

import h5py
import numpy as np

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BUILD = os.environ.get("VELUM_BUILD", os.path.join(ROOT, "build"))
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
SPECS = os.path.join(ROOT, "tests", "stability", "specs")

# nulls that the report documents: the membrane has no energy balance (dynamic relaxation is not
# a physical motion: balance_error is null); a study row's first order is null.
ALLOWED_NULL = {"balance_error", "order"}


def bad_numbers(obj, path=""):
    """Paths of every non-finite number (or undocumented null) in a JSON value."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            if v is None:
                if k not in ALLOWED_NULL:
                    out.append(path + "/" + k + " = null")
            else:
                out += bad_numbers(v, path + "/" + k)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += bad_numbers(v, "%s/%d" % (path, i))
    elif isinstance(obj, float) and not math.isfinite(obj):
        out.append(path + " = " + repr(obj))
    return out


def bad_datasets(h5path):
    """Names of datasets with a non-finite value (compound tables field by field)."""
    bad = []

    def visit(name, obj):
        if not isinstance(obj, h5py.Dataset):
            return
        a = obj[()]
        if a.dtype.names:
            cols = [a[f] for f in a.dtype.names]
        else:
            cols = [a]
        for c in cols:
            c = np.asarray(c)
            if c.dtype.kind in "fc" and not np.all(np.isfinite(c)):
                bad.append(name)
                return

    with h5py.File(h5path, "r") as h:
        h.visititems(visit)
    return bad


# ---- scene-specific checks: each gets (report, out dir, stderr) and returns an error or None

def h5(out):
    return h5py.File(os.path.join(out, "result.h5"), "r")


def mid_cells(f):
    """Cells whose centre lies in the middle third of the rectangle along x."""
    X = f["mesh/reference"][:]
    xc = X[f["mesh/cells"][:]].mean(axis=1)[:, 0]
    W = X[:, 0].max()
    return (xc > W / 3) & (xc < 2 * W / 3)


def check_laminate(r, out, err):
    # the soft layer carries 1e-4 of the stiff one: the sheet must still deform smoothly, every
    # cell between the clamp's 1 and the pull's 1.2 in its larger stretch (+/- what the shear adds)
    with h5(out) as f:
        s = f["fields/stretch"][-1]
    if not (s[:, 0].max() < 1.4 and s[:, 1].min() > 0.8):
        return "stretches out of the plausible range: %g .. %g" % (s[:, 1].min(), s[:, 0].max())


def check_stretch6(r, out, err):
    # clamped ends, length x 6: the middle third is uniaxial, lambda1 = 6 (to 1%: the clamps
    # spread the stretch only near the ends) and the incompressible natural width 1/sqrt(6)
    with h5(out) as f:
        s = f["fields/stretch"][-1]
        m = mid_cells(f)
    l1, l2 = s[m, 0].mean(), s[m, 1].mean()
    if abs(l1 / 6 - 1) > 0.01 or abs(l2 * math.sqrt(6) - 1) > 0.01:
        return "middle stretches %g, %g (expected 6, %g)" % (l1, l2, 1 / math.sqrt(6))


def check_cold(r, out, err):
    # at 5 K the film shrinks by 6.3% against its clamps: every cell taut (stretch above its
    # thermal stretch 0.937 in both directions) and the modulus (1.7% of the reference) no
    # obstacle to convergence
    if r["states"]["taut"] != 1.0:
        return "not all taut: %s" % r["states"]
    with h5(out) as f:
        if f["fields/tension"][-1][:, 1].min() <= 0:
            return "a non-positive tension in a clamped, cooled film"


def check_hot(r, out, err):
    # Gough-Joule strip at 600 K under a dead load N = 300 N/m: the middle third must have the
    # closed-form uniaxial stretch of the entropic law, N = mu(T) h lt^2 (le - le^-2),
    # le = lambda / lt, mu(T) = mu0 T / T0, lt = 1 + alpha (T - T0) (to 0.5%: the clamped end
    # disturbs only the first third)
    mu, h, a, T0, T, N = 4e5 * 600 / 293.15, 1e-3, 2.2e-4, 293.15, 600.0, 300.0
    lt = 1 + a * (T - T0)
    lo, hi = lt, 10 * lt
    for _ in range(200):
        lam = 0.5 * (lo + hi)
        le = lam / lt
        if mu * h * lt * lt * (le - le ** -2) < N:
            lo = lam
        else:
            hi = lam
    with h5(out) as f:
        l1 = f["fields/stretch"][-1][mid_cells(f), 0].mean()
    if abs(l1 / lam - 1) > 0.005:
        return "middle stretch %g, closed form %g" % (l1, lam)


def check_slack(r, out, err):
    # 100 K of heating expands the film by 0.17%, more than its 0.1% prestretch: every cell slack,
    # every tension exactly zero (the thermal_slack reference is zero too)
    if r["states"]["slack"] != 1.0:
        return "not all slack: %s" % r["states"]
    with h5(out) as f:
        if np.abs(f["fields/tension"][-1]).max() != 0.0:
            return "a slack sheet with nonzero tension"


def check_balloon(r, out, err):
    # p a / (mu h) = 5 is past the limit point of the inflated disk (p_max a/(mu h) ~ 1.5): no
    # equilibrium; the solver must say so, having tried its remedy (doubled masses) three times
    d = r["termination"]["detail"]
    if "limit point" not in d or r["stability"]["retries"] != 3:
        return "detail %r, retries %s" % (d, r["stability"]["retries"])


def check_coarse(r, out, err):
    with h5(out) as f:
        if f["mesh/cells"].shape[0] != 1:
            return "not one cell"


def check_hencky(r, out, err):
    # a [2, 4] O-grid (5 nodes across a radius) still reports its (large) true error
    e = r["error"]["l2"]
    if not (0 < e < 1):
        return "hencky error %r" % e


def check_fine(r, out, err):
    # 65536 cells: 60 steps are far from converged; the run must stop at exactly the limit
    if r["steps"] != 60 or "step limit" not in r["termination"]["detail"]:
        return "steps %s, detail %r" % (r["steps"], r["termination"]["detail"])


def check_energy(r, out, err):
    # smooth elastic motion: velocity Verlet's energy balance error is (omega dt)^2-small
    if not (r["energy"]["balance_error"] < 1e-2):
        return "balance error %g" % r["energy"]["balance_error"]


def check_dt(r, out, err):
    # the validator must name /solver/dt, the requested dt and the bound; the bound it names
    # must be the one a run with dt "auto" reports, and the request ten times it
    line = [l for l in err.splitlines() if l.startswith("/solver/dt:")]
    if len(line) != 1:
        return "no /solver/dt problem in %r" % err
    words = line[0].replace("(", " ").split()
    bound = float(words[words.index("bound") + 1])
    spec = json.load(open(os.path.join(SPECS, "scene_peri_dt_10x.json")))
    dt = spec["solver"]["dt"]
    if "dt = %g" % dt not in line[0]:
        return "requested dt not named: %r" % line[0]
    spec["solver"]["dt"] = "auto"
    spec["solver"]["end_time"] = 1e-6
    with tempfile.TemporaryDirectory() as tmp:
        json.dump(spec, open(os.path.join(tmp, "s.json"), "w"))
        subprocess.run([SOLVE, os.path.join(tmp, "s.json"), "--out", os.path.join(tmp, "o"),
                        "--quiet"], check=True, timeout=60)
        stable = json.load(open(os.path.join(tmp, "o", "report.json")))["stability"]["dt_stable"]
    if abs(bound / stable - 1) > 1e-5 or not (9.9 < dt / stable < 10.1):
        return "bound %g, run's dt_stable %g, requested %g" % (bound, stable, dt)


def check_impact(r, out, err):
    # a 1 g sphere of radius R = 3 mm at v = 10 km/s punches out the sheet in front of it: the
    # sheet's z-momentum must be that of the plug, rho h pi R^2 times a speed between v (carried
    # along) and 2 v (bounced off a rigid sphere); allow 0.5 .. 2.5 for the lateral spreading
    rho, h, R, v = 1400.0, 2e-4, 0.003, 1e4
    with h5(out) as f:
        vz = f["fields/velocity"][-1][:, 2]
        A = f["mesh/area"][:]
    pz = -(rho * h * A * vz).sum()
    plug = rho * h * math.pi * R * R * v
    if not (0.5 < pz / plug < 2.5):
        return "sheet momentum %g = %.3g x the plug's %g" % (pz, pz / plug, plug)
    if not (r["damage"]["broken_fraction"] > 0):
        return "no bond broke under a 10 km/s impact"
    return check_energy(r, out, err)


def check_one_percent(r, out, err):
    # the notches leave 120 of the lattice's 12,380 directed bonds (0.97%); most nodes have none,
    # and their pressure (no spanning bonds, no tangent map) must be zero, not NaN
    left = r["bonds"]["directed"]
    total = left + r["damage"]["bonds_removed_by_notches"]
    if not (0.009 < left / total < 0.011):
        return "%d of %d bonds left" % (left, total)


def check_wave(r, out, err):
    # the front speed against sqrt(9E/(8 rho)) within 3%: the lattice sum at m = 3.015 makes the
    # lattice's plate modulus E/(1 - nu^2) about 2.4% stiff (P2: E +4%, nu 0.312), so the
    # long waves about 1.2% fast; the front's dispersive lag and its formation near the piston
    # move the fitted slope by about 1% either way (docs/accuracy.md)
    e = r["error"]
    if not (e["reference"] == "wave_speed" and e["l2"] < 0.03 and e["quantities"]["front_samples"] >= 3):
        return "wave_speed error %s" % e
    if not any("error" in h for h in r["history"]):
        return "no running error in the history"


def check_misfit(r, out, err):
    # one problem line, at /reference/solution, saying what the reference needs
    lines = [l for l in err.splitlines() if l.startswith("/")]
    if len(lines) != 1 or not lines[0].startswith("/reference/solution: wave_speed needs"):
        return "problems %r" % lines


# (scene, expected exit, expected reason, limit s, check, why that reason is right)
SCENES = [
    ("scene_laminate_contrast", 0, "converged", 30, check_laminate,
     "a laminate of moduli 1e9 and 1e5 Pa has a unique smooth equilibrium; the Gerschgorin masses "
     "follow the stiff layer, so DR converges"),
    ("scene_nh_stretch6", 0, "converged", 60, check_stretch6,
     "a neo-Hookean strip has an equilibrium at any stretch; 10 load steps keep each step small"),
    ("scene_entropic_5K", 0, "converged", 30, check_cold,
     "cooling only lowers the modulus (theta/theta0) and shrinks the film: still a stiff, taut "
     "equilibrium"),
    ("scene_entropic_600K", 0, "converged", 30, check_hot,
     "heating stiffens an entropic sheet; a dead load below any limit has an equilibrium"),
    ("scene_slack_heated", 0, "converged", 30, check_slack,
     "a fully slack sheet is in equilibrium with zero force: the residual is exactly 0"),
    ("balloon_burst", 3, "diverged", 30, check_balloon,
     "the pressure exceeds the inflation limit point: there is no equilibrium to converge to"),
    ("scene_coarse_rect", 0, "converged", 30, check_coarse,
     "one cell is a valid discretisation: DR converges on its equilibrium"),
    ("scene_coarse_disk", 0, "converged", 30, check_hencky,
     "a [2, 4] O-grid has an equilibrium, however inaccurate"),
    ("scene_fine_lame", 3, "not_converged", 90, check_fine,
     "a 128 x 512 annulus needs thousands of steps; max_steps 60 stops it first, by design"),
    ("scene_peri_horizon_1.1", 0, "completed", 30, check_energy,
     "a horizon of 1.1 spacings keeps nearest and (partly) diagonal bonds: a stable lattice"),
    ("scene_peri_horizon_12", 0, "completed", 60, check_energy,
     "452 bonds per node only make the step bound larger (dt ~ horizon); end time is reached"),
    ("scene_peri_dt_10x", 2, None, 30, check_dt,
     "a dt above the stable bound is refused at validation (design: never silently used)"),
    ("scene_peri_impact_10kms", 0, "completed", 60, check_impact,
     "the contact penalty and the step follow the impact speed: a resolved perforation"),
    ("scene_peri_one_percent_bonds", 0, "completed", 30, check_one_percent,
     "isolated nodes are force-free, not singular: the end time is reached"),
    ("scene_peri_wave_speed", 0, "completed", 30, check_wave,
     "an elastic lattice driven by a piston: smooth motion to the end time"),
    ("scene_peri_wave_misfit", 2, None, 30, check_misfit,
     "a reference whose problem does not match the scene is a validation error (contract 3)"),
]


def main():
    if not os.access(SOLVE, os.X_OK):
        print("velum-solve not built (%s)" % SOLVE)
        sys.exit(77)
    fails = []
    rows = []
    t_all = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        for name, want_rc, want_reason, limit, check, why in SCENES:
            out = os.path.join(tmp, name)
            t0 = time.monotonic()
            try:
                p = subprocess.run([SOLVE, os.path.join(SPECS, name + ".json"), "--out", out,
                                    "--quiet"], capture_output=True, text=True, timeout=limit)
            except subprocess.TimeoutExpired:
                fails.append("%s: no end within %d s" % (name, limit))
                rows.append((name, "HANG", "-", limit))
                continue
            wall = time.monotonic() - t0
            problems = []
            if p.returncode != want_rc:
                problems.append("exit %d, expected %d (%s)" % (p.returncode, want_rc,
                                                               p.stderr.strip()[-300:]))
            reason, steps = "invalid spec (exit 2)", "-"
            rep_path = os.path.join(out, "report.json")
            r = None
            if want_rc == 2:
                if os.path.exists(out):
                    problems.append("an output folder was made for an invalid spec")
            elif not os.path.exists(rep_path):
                problems.append("no report.json")
            else:
                r = json.load(open(rep_path))
                reason, steps = r["termination"]["reason"], r.get("steps", "-")
                if reason != want_reason:
                    problems.append("reason %s (%s), expected %s"
                                    % (reason, r["termination"].get("detail"), want_reason))
                problems += ["report " + b for b in bad_numbers(r)]
                h5p = os.path.join(out, "result.h5")
                if want_rc == 0:
                    if not os.path.exists(h5p):
                        problems.append("no result.h5")
                    else:
                        problems += ["result.h5 " + b + " not finite" for b in bad_datasets(h5p)]
                elif os.path.exists(h5p):
                    problems.append("result.h5 written for a run that did not finish")
            if not problems and (r is not None or want_rc == 2):
                msg = check(r, out, p.stderr)
                if msg:
                    problems.append(msg)
            rows.append((name, reason, steps, wall))
            for m in problems:
                fails.append("%s: %s" % (name, m))
    print("%-30s %-22s %8s %7s" % ("scene", "reason", "steps", "wall s"))
    for name, reason, steps, wall in rows:
        print("%-30s %-22s %8s %7.2f" % (name, reason, steps, wall))
    print("total %.1f s" % (time.monotonic() - t_all))
    for name, _, reason, _, _, why in SCENES:
        print("  %s -> %s: %s" % (name, reason or "exit 2", why))
    for f in fails:
        print("FAIL " + f)
    if fails:
        sys.exit(1)
    print("ok   %d stability scenes end with the expected reason, nothing non-finite" % len(rows))


main()
