#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Linear solvers on the tangent stiffness of a converged membrane (issue 20, item 2).

Reads the files bench/mem_tangent.c writes (the finite-difference tangent K of the discrete
relaxed energy over the in-plane components, at the converged state of a structured grid) and
counts the preconditioned conjugate-gradient iterations that reduce the residual of K u = b by
TOL (b random, orthogonal to the rigid motions on a sheet without supports) with each of:

  jacobi     the diagonal of K: the linear limit of a nonlinear CG or L-BFGS minimisation with a
             diagonal (mass) preconditioner;
  masses     DR's own fictitious masses, as written by mem_tangent;
  line       block Jacobi over whole grid lines of the first index (the radial fibres of an
             annulus), one level;
  mg-point   a V(2,2)-cycle, full coarsening, Galerkin coarse operators P^T K P (P bilinear on
             the index grid, per Cartesian component), damped 2 x 2 nodal block Jacobi smoothing;
  mg-line    the same with one symmetric zebra line Gauss-Seidel sweep along the first index;
  mg-alt     ... with zebra line sweeps along both indices, alternating;
  semi       coarsening along the first index only, point smoothing (the third round's radial
             semi-coarsening, here with Galerkin operators);
  semi-line  ... with zebra line sweeps along the second index.

Levels coarsen until at most COARSE_DOFS unknowns remain, which are solved directly.

With --newton, the files come in pairs, START CONVERGED (mem_tangent ... start, and the same spec
converged): one exact Newton step from the start, u = K_start^-1 r_start (a direct solve; on a
free sheet with three unknowns pinned and the rigid motions projected out of u), and the distance
to the converged state before and after it (after an exact rigid fit on a free sheet), and after
the best fraction of the step.

With --npcg TANGENT SPEC (mem_tangent built as MEM_TANGENT, default /tmp/mem_tangent): a nonlinear
preconditioned CG on the true residual from the fine level's start, the preconditioner one
V-cycle (--methods, first name) of the tangent in TANGENT (by default the start's own, which
mem_tangent writes to TANGENT.start): each iteration takes the model's step length along the
search direction, corrects it by the secant of the residual there (two force evaluations), and
takes the Polak-Ribiere direction; it stops at the spec's relative residual 1e-9 (velum-solve's
measure). Prints the iterations, force evaluations and residual history.

    python3 bench/membrane_tangent.py annulus K_16x64.bin K_32x128.bin [--methods jacobi,mg-line]
    python3 bench/membrane_tangent.py square K_32.bin ...
    python3 bench/membrane_tangent.py annulus --newton S_16x64.bin K_16x64.bin ...

Needs numpy and scipy (config/packages/bench.txt)."""
import argparse
import os
import subprocess
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

TOL = 1e-8
MAXIT = 3000
COARSE_DOFS = 2000
OMEGA = 0.7  # damping of the point smoother (2x2 block Jacobi)


def load(path):
    b = open(path, "rb").read()
    o = 0

    def take(dtype, count):
        nonlocal o
        a = np.frombuffer(b, dtype, count, o)
        o += a.nbytes
        return a

    n = int(take(np.int64, 1)[0])
    X = take(np.float64, 2 * n).reshape(n, 2)
    x = take(np.float64, 3 * n).reshape(n, 3)
    take(np.float64, 3 * n)  # residual
    m = take(np.float64, n)
    held = take(np.uint8, 3 * n).reshape(n, 3)
    nc = int(take(np.int64, 1)[0])
    take(np.int32, 4 * nc)
    rec = np.frombuffer(b, np.dtype([("i", np.int32), ("j", np.int32), ("v", np.float64)]), offset=o)
    K = sp.coo_matrix((rec["v"], (rec["i"], rec["j"])), shape=(2 * n, 2 * n)).tocsr()
    return dict(n=n, X=X, x=x, m=m, held=held, K=K)


def index_grid(D, shape):
    """Each node's (i, j) on the structured grid: (radius, angle) rings of an annulus, else (x, y)."""
    X = D["X"]
    if shape == "annulus":
        a = np.round(np.hypot(X[:, 0], X[:, 1]), 9)
        t = np.arctan2(X[:, 1], X[:, 0]) % (2 * np.pi)
        rings = np.unique(a)
        n2 = D["n"] // len(rings)
        return np.searchsorted(rings, a), np.round(t / (2 * np.pi) * n2).astype(int) % n2, len(rings), n2, True
    xs, ys = np.unique(np.round(X[:, 0], 9)), np.unique(np.round(X[:, 1], 9))
    return (np.searchsorted(xs, np.round(X[:, 0], 9)), np.searchsorted(ys, np.round(X[:, 1], 9)),
            len(xs), len(ys), False)


def interp1(nf, periodic):
    nc = nf // 2 if periodic else (nf - 1) // 2 + 1
    rows, cols, vals = [], [], []
    for f in range(nf):
        if f % 2 == 0:
            rows.append(f), cols.append(f // 2), vals.append(1.0)
        else:
            rows += [f, f]
            cols += [f // 2, (f // 2 + 1) % nc if periodic else f // 2 + 1]
            vals += [0.5, 0.5]
    return sp.csr_matrix((vals, (rows, cols)), shape=(nf, nc))


def hierarchy(A, n1, n2, per, semi):
    """[(A_l, n1_l, n2_l, P_l)]: P_l prolongs level l + 1 to l (None on the coarsest)."""
    H = [[A, n1, n2, None]]
    while H[-1][0].shape[0] > COARSE_DOFS:
        A, n1, n2, _ = H[-1]
        c1 = (n1 - 1) % 2 == 0 and n1 > 4
        c2 = not semi and (n2 % 2 == 0 if per else (n2 - 1) % 2 == 0) and n2 > 4
        if semi and not c1:  # the first index is down to a few lines: coarsen the other
            c2 = (n2 % 2 == 0 if per else (n2 - 1) % 2 == 0) and n2 > 4
        if not (c1 or c2):
            break
        P1 = interp1(n1, False) if c1 else sp.identity(n1, format="csr")
        P2 = interp1(n2, per) if c2 else sp.identity(n2, format="csr")
        P = sp.kron(sp.kron(P1, P2), sp.identity(2), format="csr")
        H[-1][3] = P
        H.append([(P.T @ A @ P).tocsr(), P1.shape[1], P2.shape[1], None])
    return H


class Blocks:
    """Exact solves on disjoint groups of unknowns (the rest of K dropped)."""

    def __init__(self, A, groups):
        self.idx = np.concatenate(groups)
        owner = np.repeat(np.arange(len(groups)), [len(g) for g in groups])
        B = A[self.idx][:, self.idx].tocoo()
        keep = owner[B.row] == owner[B.col]
        self.lu = spl.splu(sp.csc_matrix((B.data[keep], (B.row[keep], B.col[keep])), shape=B.shape))

    def solve(self, r):
        z = np.zeros_like(r)
        z[self.idx] = self.lu.solve(r[self.idx])
        return z


def lines(n1, n2, axis):
    if axis == 0:
        return [np.array([2 * (i * n2 + j) + d for i in range(n1) for d in (0, 1)]) for j in range(n2)]
    return [np.array([2 * (i * n2 + j) + d for j in range(n2) for d in (0, 1)]) for i in range(n1)]


class Smoother:
    """A sweep x <- x + w B^-1 (b - A x) per block set; post-smoothing runs the sets reversed."""

    def __init__(self, A, n1, n2, kind):
        self.A = A
        if kind == "point":
            self.sets = [(Blocks(A, [np.array([2 * k, 2 * k + 1]) for k in range(n1 * n2)]), OMEGA)]
        else:  # zebra sweeps along the axes named
            axes = {"line0": [0], "line1": [1], "alt": [0, 1]}[kind]
            self.sets = [(Blocks(A, lines(n1, n2, ax)[p::2]), 1.0) for ax in axes for p in (0, 1)]

    def sweep(self, x, b, reverse=False):
        for blocks, w in (self.sets[::-1] if reverse else self.sets):
            x = x + w * blocks.solve(b - self.A @ x)
        return x


def vcycle(H, S, coarse, l, b, nu):
    if l == len(H) - 1:
        return coarse(b)
    A, P = H[l][0], H[l][3]
    x = np.zeros_like(b)
    for _ in range(nu):
        x = S[l].sweep(x, b)
    x = x + P @ vcycle(H, S, coarse, l + 1, P.T @ (b - A @ x), nu)
    for _ in range(nu):
        x = S[l].sweep(x, b, reverse=True)
    return x


def pcg(A, b, prec):
    x, r = np.zeros_like(b), b.copy()
    z = prec(r)
    p, rz, n0 = z.copy(), r @ z, np.linalg.norm(b)
    for k in range(1, MAXIT + 1):
        Ap = A @ p
        a = rz / (p @ Ap)
        x += a * p
        r -= a * Ap
        if np.linalg.norm(r) < TOL * n0:
            return k
        z = prec(r)
        rz, rz_old = r @ z, rz
        p = z + (rz / rz_old) * p
    return None


METHODS = {  # name: (coarsening: None one level, "full", "semi"; smoother; sweeps)
    "jacobi": (None, "diag", 0), "masses": (None, "masses", 0), "line": (None, "line0", 0),
    "mg-point": ("full", "point", 2), "mg-line": ("full", "line0", 1), "mg-alt": ("full", "alt", 1),
    "semi": ("semi", "point", 2), "semi-line": ("semi", "line1", 1),
}


def preconditioner(A, m2, n1, n2, per, method):
    coarsen, kind, nu = METHODS[method]
    if kind == "diag":
        d = A.diagonal()
        return lambda r: r / d
    if kind == "masses":
        return lambda r: r / m2
    if coarsen is None:
        return Blocks(A, lines(n1, n2, 0)).solve
    H = hierarchy(A, n1, n2, per, coarsen == "semi")
    S = [Smoother(Al, a1, a2, kind) for Al, a1, a2, _ in H[:-1]]
    Ac = H[-1][0]
    # the coarsest level of a free sheet is singular up to its rigid motions: a shift of 1e-10
    lu = spl.splu((Ac + 1e-10 * abs(Ac.diagonal()).mean() * sp.identity(Ac.shape[0])).tocsc())
    return lambda r: vcycle(H, S, lu.solve, 0, r, nu)


def problem(path, shape):
    """K on the structured ordering (unknown 2 (i n2 + j) + d), supports as identity rows, and b."""
    D = load(path)
    i, j, n1, n2, per = index_grid(D, shape)
    Pn = sp.csr_matrix((np.ones(D["n"]), (np.arange(D["n"]), i * n2 + j)), shape=(D["n"], n1 * n2))
    P2 = sp.kron(Pn, sp.identity(2), format="csr")
    A = (P2.T @ D["K"] @ P2).tocsr()
    A = 0.5 * (A + A.T)  # the differences' rounding: K is symmetric (r is an energy's gradient)
    held = (P2.T @ D["held"][:, :2].reshape(-1).astype(float)) > 0
    keep = sp.diags((~held).astype(float))
    A = (keep @ A @ keep + sp.diags(held.astype(float))).tocsr()
    b = np.random.default_rng(1).standard_normal(A.shape[0])
    b[held] = 0
    if not held.any():  # a free sheet: b orthogonal to the translations and the rotation
        xs = P2.T @ D["x"][:, :2].reshape(-1)
        Z = np.zeros((A.shape[0], 3))
        Z[0::2, 0] = Z[1::2, 1] = 1
        Z[0::2, 2], Z[1::2, 2] = -xs[1::2], xs[0::2]
        Q, _ = np.linalg.qr(Z)
        b -= Q @ (Q.T @ b)
    m2 = np.repeat(Pn.T @ D["m"], 2)
    return A, b, m2, n1, n2, per


def rigid_modes(x):
    Z = np.zeros((2 * len(x), 3))
    Z[0::2, 0] = Z[1::2, 1] = 1
    Z[0::2, 2], Z[1::2, 2] = -x[:, 1], x[:, 0]
    return np.linalg.qr(Z)[0]


def distance(y, x, free):
    """|y - x| over the nodes (n x 2 each), after the best rigid motion of y on a free sheet."""
    if not free:
        return np.linalg.norm(y - x)
    yc, xc = y - y.mean(0), x - x.mean(0)
    U, _, Vt = np.linalg.svd(yc.T @ xc)
    return np.linalg.norm(yc @ (U @ Vt) - xc)


def newton_step(start, converged):
    S, C = load(start), load(converged)
    b = open(start, "rb").read()
    r = np.frombuffer(b, np.float64, 3 * S["n"], 8 + 40 * S["n"]).reshape(-1, 3)[:, :2].reshape(-1).copy()
    held = S["held"][:, :2].reshape(-1) > 0
    free = not held.any()
    pin = held.copy()
    if free:  # pin a translation and the rotation: node 0 and the y of the node a quarter on
        pin[[0, 1, 2 * (S["n"] // 4) + 1]] = True
    keep = sp.diags((~pin).astype(float))
    K = 0.5 * (S["K"] + S["K"].T)
    r[pin] = 0
    u = spl.spsolve((keep @ K @ keep + sp.diags(pin.astype(float))).tocsc(), r)
    xs, xc = S["x"][:, :2], C["x"][:, :2]
    if free:
        Q = rigid_modes(xs)
        u -= Q @ (Q.T @ u)
    e = (xs - xc).reshape(-1)
    alpha = -(e @ u) / (u @ u)
    d0 = distance(xs, xc, free)
    d1 = distance(xs + u.reshape(-1, 2), xc, free)
    da = distance(xs + alpha * u.reshape(-1, 2), xc, free)
    return d0, d1, alpha, da


class Residuals:
    """mem_tangent ... start serve: the start's tangent written to path, then residuals on demand."""

    def __init__(self, spec, path):
        exe = os.environ.get("MEM_TANGENT", "/tmp/mem_tangent")
        self.p = subprocess.Popen([exe, spec, path, "1e-9", "start", "serve"], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ, OMP_NUM_THREADS="1"))
        line = "-"
        while line and not line.startswith("tangent"):
            line = self.p.stderr.readline().decode()
        self.start = load(path)
        self.calls = 0

    def __call__(self, u):
        """The in-plane residual (2 per node) and the relative residual at in-plane positions u."""
        n = self.start["n"]
        x = self.start["x"].copy()
        x[:, :2] = u.reshape(n, 2)
        self.p.stdin.write(x.tobytes())
        self.p.stdin.flush()
        a = np.frombuffer(self.p.stdout.read(8 * (3 * n + 1)), np.float64)
        self.calls += 1
        return a[:3 * n].reshape(n, 3)[:, :2].reshape(-1).copy(), a[3 * n]

    def close(self):
        self.p.stdin.close()
        self.p.wait()


def npcg(spec, tangent, shape, method, tol=1e-9, maxit=400):
    R = Residuals(spec, tangent + ".start")
    prec_file = tangent if os.path.exists(tangent) else tangent + ".start"
    D = R.start
    n = D["n"]
    A, _, m2, n1, n2, per = problem(prec_file, shape)
    i, j, _, _, _ = index_grid(D, shape)
    Pn = sp.csr_matrix((np.ones(n), (np.arange(n), i * n2 + j)), shape=(n, n1 * n2))
    P2 = sp.kron(Pn, sp.identity(2), format="csr")
    B = preconditioner(A, m2, n1, n2, per, method)
    K = P2 @ A @ P2.T
    held = D["held"][:, :2].reshape(-1) > 0
    u = D["x"][:, :2].reshape(-1).copy()

    def prec(r):
        z = P2 @ B(P2.T @ r)
        z[held] = 0
        if not held.any():  # the free sheet's rigid motions stay out of the search
            Q = rigid_modes(u.reshape(n, 2))
            z -= Q @ (Q.T @ z)
        return z

    r, res = R(u)
    hist = [res]
    z = prec(r)
    p, rz = z.copy(), r @ z
    it = 0
    while res >= tol and it < maxit:
        it += 1
        a0 = (p @ r) / (p @ (K @ p))
        r1, _ = R(u + a0 * p)
        den = p @ r - p @ r1
        u = u + (a0 * (p @ r) / den if den > 0 else a0) * p
        rn, res = R(u)
        hist.append(res)
        zn = prec(rn)
        beta = max(0.0, (zn @ (rn - r)) / rz)
        r, z, rz = rn, zn, rn @ zn
        p = z + beta * p
    R.close()
    return it, R.calls - 1, hist, u


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("shape", choices=["annulus", "square"])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--newton", action="store_true", help="files in pairs START CONVERGED: one Newton step")
    ap.add_argument("--npcg", action="store_true", help="files in pairs TANGENT SPEC: nonlinear PCG")
    a = ap.parse_args()
    if a.npcg:
        print("nonlinear PCG from the fine level's start, %s V-cycle" % a.methods.split(",")[0])
        for tangent, spec in zip(a.files[0::2], a.files[1::2]):
            it, calls, hist, _ = npcg(spec, tangent, a.shape, a.methods.split(",")[0])
            print("  %-22s iterations %4d, force evaluations %4d, relative residual %s" % (
                spec.split("/")[-1], it, calls, " ".join("%.1e" % h for h in hist[::max(1, len(hist) // 8)] + hist[-1:])),
                flush=True)
        return
    if a.newton:
        print("one Newton step from the start: distance to the converged state (m)")
        print("  %-22s %10s %10s %8s %8s %10s" % ("start", "before", "after", "ratio", "best a", "ratio"))
        for start, converged in zip(a.files[0::2], a.files[1::2]):
            d0, d1, alpha, da = newton_step(start, converged)
            print("  %-22s %10.3e %10.3e %8.2f %8.3f %10.3f" % (start.split("/")[-1], d0, d1, d1 / d0, alpha, da / d0),
                  flush=True)
        return
    names = a.methods.split(",")
    print("PCG iterations to %g (none: more than %d)" % (TOL, MAXIT))
    print("  %-22s %9s " % ("file", "grid") + " ".join("%9s" % n for n in names))
    for path in a.files:
        A, b, m2, n1, n2, per = problem(path, a.shape)
        its = [pcg(A, b, preconditioner(A, m2, n1, n2, per, n)) for n in names]
        print("  %-22s %9s " % (path.split("/")[-1], "%dx%d" % (n1, n2)) +
              " ".join("%9s" % ("-" if k is None else k) for k in its), flush=True)


if __name__ == "__main__":
    main()
