"""Benchmark of the SPD solver backends on resistance matrices.

Usage:  python benchmarks/solvers.py [--sizes 250 500 1000 2000] [--repeat 7]
        [--backends pardiso cholmod ...] [--synthetic]

For each N it builds a bidisperse packing (delta 4, alpha 0.25, phi 0.55), the
6N x 6N resistance matrix, and a few value sets with the same pattern (the
particles moved by ~1e-3 a_S, as between two time steps). It times
``set_pattern`` (once per neighbour-list rebuild), ``factorize`` and ``solve``
with two right-hand sides (every step) for every backend, and writes
benchmarks/results/solvers.csv and solvers.png.

Matrices: ``susp_cli.sim.assembly.resistance_matrix_csr`` on
``susp_cli.sim.packing.random_packing`` when both exist (``real``), otherwise
a lubrication-like synthetic matrix built here (``synthetic``): pairs with gap
h < 0.5 * (pair length), squeeze ``a g1(beta) / (xi + 1e-3)`` on the normal
relative velocity, ``a g2(beta) log(1/(xi + 1e-3))`` on the tangential
relative surface velocity (couples translation and rotation, so the 6x6 pair
blocks are dense) and ``a^3 g2 log(...)`` on the relative rotation, plus the
Stokes drag diagonal (a, 4/3 a^3).
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from susp_cli.sim.solver import SPDSolver, SolverError, available_backends  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
LFDEM_MS = {250: 3.7, 500: 9.9, 1000: 31.6, 2000: 100.6}  # docs/validation_targets.md section 4, whole step, 1 core
LUB_REG = 1e-3
LUB_MAX_GAP = 0.5


# ----------------------------------------------------------------------------- configurations


def bidisperse_radii(n: int, delta: float, alpha: float) -> np.ndarray:
    """Radii (units a_S): N_S/N_L = alpha/(1-alpha) delta^3, large ones first."""
    ratio = alpha / (1.0 - alpha) * delta**3
    n_l = max(1, int(round(n / (1.0 + ratio))))
    r = np.ones(n)
    r[:n_l] = delta
    return r


def soft_packing(n: int, phi: float, delta: float, alpha: float, seed: int, iters: int = 300):
    """Random positions relaxed by soft repulsion (overlaps of a few % remain,
    like a sheared dense suspension). Returns pos, radius, L."""
    rng = np.random.default_rng(seed)
    radius = bidisperse_radii(n, delta, alpha)
    L = (np.sum(4.0 / 3.0 * np.pi * radius**3) / phi) ** (1.0 / 3.0)
    pos = rng.random((n, 3)) * L
    for _ in range(iters):
        pairs = cKDTree(pos, boxsize=L).query_pairs(2 * radius.max(), output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        d = pos[j] - pos[i]
        d -= L * np.round(d / L)
        r = np.linalg.norm(d, axis=1)
        ov = radius[i] + radius[j] - r
        m = ov > 0
        if not m.any():
            break
        f = (ov[m] / r[m])[:, None] * d[m] * 0.5
        disp = np.zeros_like(pos)
        np.add.at(disp, i[m], -f)
        np.add.at(disp, j[m], f)
        pos = (pos + disp / radius[:, None]) % L
    return pos, radius, L


def lubricated_pairs(pos, radius, L):
    """Pairs (i < j) with gap below LUB_MAX_GAP times the pair's length."""
    cut = 2 * radius.max() + LUB_MAX_GAP * radius.max()
    pairs = cKDTree(pos, boxsize=L).query_pairs(cut, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = pos[j] - pos[i]
    d -= L * np.round(d / L)
    r = np.linalg.norm(d, axis=1)
    ai, aj = radius[i], radius[j]
    ratio = ai / aj
    length = np.where((ratio > 0.5) & (ratio < 2.0), 0.5 * (ai + aj), np.minimum(ai, aj))
    keep = r - ai - aj < LUB_MAX_GAP * length
    return i[keep], j[keep]


# ----------------------------------------------------------------------------- synthetic matrix


def _skew(n):
    z = np.zeros(n.shape[0])
    return np.stack([np.stack([z, -n[:, 2], n[:, 1]], -1),
                     np.stack([n[:, 2], z, -n[:, 0]], -1),
                     np.stack([-n[:, 1], n[:, 0], z], -1)], 1)


def synthetic_resistance(pos, radius, L, i, j) -> sp.csr_matrix:
    """Full symmetric 6N x 6N lubrication-like resistance matrix for pairs (i, j)."""
    n = radius.size
    d = pos[j] - pos[i]
    d -= L * np.round(d / L)
    r = np.linalg.norm(d, axis=1)
    nv = d / r[:, None]
    ai, aj = radius[i], radius[j]
    xi = np.maximum(2 * (r - ai - aj) / (ai + aj), 0.0) + LUB_REG
    beta = aj / ai
    g1 = 2 * beta**2 / (1 + beta) ** 3
    g2 = 4 * beta * (2 + beta + 2 * beta**2) / (15 * (1 + beta) ** 3)
    c_sq = ai * g1 / xi
    c_t = ai * g2 * np.log(1 / xi)
    c_r = ai**3 * g2 * np.log(1 / xi)
    # Linear maps from (u_i, w_i, u_j, w_j) to the relative velocities, 3 x 12.
    eye = np.broadcast_to(np.eye(3), (r.size, 3, 3))
    N = _skew(nv)
    zero = np.zeros_like(eye)
    G_n = np.concatenate([eye, zero, -eye, zero], 2)           # u_i - u_j
    G_t = np.concatenate([eye, -ai[:, None, None] * N, -eye, -aj[:, None, None] * N], 2)
    G_r = np.concatenate([zero, eye, zero, -eye], 2)           # w_i - w_j
    nn = nv[:, :, None] * nv[:, None, :]
    P = eye - nn
    M = (np.einsum("pki,pkl,plj->pij", G_n, c_sq[:, None, None] * nn, G_n)
         + np.einsum("pki,pkl,plj->pij", G_t, c_t[:, None, None] * P, G_t)
         + np.einsum("pki,pkl,plj->pij", G_r, c_r[:, None, None] * P, G_r))
    # Blocks: diagonal (drag + self terms) and one (i, j) and (j, i) per pair.
    diag = np.zeros((n, 6, 6))
    drag = np.stack([radius] * 3 + [4.0 / 3.0 * radius**3] * 3, 1)
    diag[:, np.arange(6), np.arange(6)] = drag
    np.add.at(diag, i, M[:, :6, :6])
    np.add.at(diag, j, M[:, 6:, 6:])
    brow = np.concatenate([np.arange(n), i, j])
    bcol = np.concatenate([np.arange(n), j, i])
    blocks = np.concatenate([diag, M[:, :6, 6:], M[:, 6:, :6]])
    order = np.lexsort((bcol, brow))
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(brow, minlength=n), out=indptr[1:])
    A = sp.bsr_matrix((blocks[order], bcol[order], indptr), shape=(6 * n, 6 * n))
    return A.tocsr()


# ----------------------------------------------------------------------------- test systems


def _real_builders():
    try:
        from susp_cli.sim.assembly import resistance_matrix_csr
        from susp_cli.sim.packing import random_packing

        # Its dependencies are imported lazily: one tiny call proves it works.
        resistance_matrix_csr(np.array([[0.0, 0, 0], [2.2, 0, 0]]), np.ones(2), 10.0, 0.0,
                              LUB_MAX_GAP, LUB_REG)
    except ImportError as e:
        print(f"(real matrices not available yet: {e}; using synthetic ones)")
        return None
    return resistance_matrix_csr, random_packing


def upper_pattern(A: sp.csr_matrix):
    """Upper triangle (incl. diagonal) of a full symmetric CSR, explicit zeros kept."""
    A = A.tocoo()
    keep = A.row <= A.col
    U = sp.coo_matrix((A.data[keep], (A.row[keep], A.col[keep])), shape=A.shape).tocsr()
    U.sort_indices()
    return U


def build_system(n: int, seed: int, nvariants: int, synthetic: bool, state: str | None = None):
    """(kind, U0, [data_k], [b_k]) with U0 the upper CSR pattern, data_k the
    values of nvariants successive steps, b_k (6N, 2) right-hand sides.
    state: a `susp simulate` checkpoint (.npz) whose sheared configuration
    replaces the fresh packing (n is then ignored)."""
    real = None if synthetic else _real_builders()
    rng = np.random.default_rng(seed + 1)
    if state is not None:
        if real is None:
            raise SystemExit("--state needs susp_cli.sim.lubrication")
        from susp_cli.sim.box import le_offset

        resistance_matrix_csr = real[0]
        with np.load(state, allow_pickle=False) as z:
            pos, radius, L = z["pos"].copy(), z["radius"].copy(), float(z["L"])
            offset = le_offset(float(z["strain"]), L)
            strain = float(z["strain"])

        def matrix(p):
            return resistance_matrix_csr(p, radius, L, offset, LUB_MAX_GAP, LUB_REG)
        kind = f"sheared (strain {strain:.2f})"
    elif real is not None:
        resistance_matrix_csr, random_packing = real
        pk = random_packing(n, 0.55, 4.0, 0.25, seed)
        pos, radius, L = pk["pos"], pk["radius"], pk["L"]

        def matrix(p):
            return resistance_matrix_csr(p, radius, L, 0.0, LUB_MAX_GAP, LUB_REG)
        kind = "real"
    else:
        pos, radius, L = soft_packing(n, 0.55, 4.0, 0.25, seed)
        i, j = lubricated_pairs(pos, radius, L)

        def matrix(p):
            return synthetic_resistance(p, radius, L, i, j)
        kind = "synthetic"
    U0 = upper_pattern(matrix(pos))
    datas, rhs = [], []
    p = pos.copy()
    b2 = rng.standard_normal(6 * radius.size) * np.repeat(radius, 6)
    for _ in range(nvariants):
        A = matrix(p)
        U = upper_pattern(A)
        if U.nnz == U0.nnz and np.array_equal(U.indices, U0.indices) and np.array_equal(U.indptr, U0.indptr):
            data = U.data.copy()
        else:  # a pair crossed the cut-off: read the values on the first pattern
            rows = np.repeat(np.arange(U0.shape[0]), np.diff(U0.indptr))
            data = np.asarray(U[rows, U0.indices]).ravel()
        datas.append(data)
        # b1 ~ R_FE:E (forces from the affine shear), b2 ~ contact forces.
        u_aff = np.zeros((radius.size, 6))
        u_aff[:, 0] = p[:, 1]
        u_aff[:, 5] = -0.5
        b1 = A @ u_aff.ravel()
        rhs.append(np.column_stack([b1, b2]))
        p = (p + 0.5e-3 * rng.standard_normal(p.shape)) % L  # one step: disp_max = 1e-3
    return kind, U0, datas, rhs


# ----------------------------------------------------------------------------- timing


def _median_ms(fn, repeat):
    ts = []
    for k in range(repeat):
        t = time.perf_counter()
        fn(k)
        ts.append(time.perf_counter() - t)
    return 1e3 * float(np.median(ts))


def bench_backend(name, threads, U0, datas, rhs, repeat):
    """Times (ms, medians) of set_pattern, then of a sequence of steps, each a
    factorize + solve(2 rhs) on the next value set (CG warm-starts from the
    previous step, as in the engine)."""
    s = SPDSolver(name, threads=threads)
    n = U0.shape[0]
    t_pat = _median_ms(lambda k: s.set_pattern(U0.indptr, U0.indices, n), max(3, repeat // 2))
    t_fac, t_sol, cpu, its = [], [], [], []
    for k in range(len(datas)):
        c0 = time.process_time()
        t0 = time.perf_counter()
        s.factorize(datas[k])
        t1 = time.perf_counter()
        x = s.solve(rhs[k])
        t2 = time.perf_counter()
        cpu.append(time.process_time() - c0)
        t_fac.append(t1 - t0)
        t_sol.append(t2 - t1)
        if name == "cg":
            its.append(max(s.backend.iterations))
    A = U0.copy()
    A.data = datas[-1]
    full = A + sp.triu(A, 1).T
    b = rhs[-1]
    res = float(np.max(np.linalg.norm(full @ x - b, axis=0) / np.linalg.norm(b, axis=0)))
    iters = f"{its[0]} cold, {int(np.median(its[1:]))} warm" if its else ""
    # The first step pays one-off costs (library start-up, cold caches): drop it.
    return (t_pat, 1e3 * float(np.median(t_fac[1:])), 1e3 * float(np.median(t_sol[1:])),
            1e3 * float(np.median(cpu[1:])), res, iters)


def condition_number(U0, data):
    """2-norm condition number from the extreme eigenvalues (Lanczos)."""
    from scipy.sparse.linalg import eigsh

    U = U0.copy()
    U.data = data
    A = (U + sp.triu(U, 1).T).tocsc()
    hi = eigsh(A, 1, which="LA", return_eigenvectors=False)[0]
    lo = eigsh(A, 1, sigma=0, which="LM", return_eigenvectors=False)[0]
    return hi / lo


def machine_info():
    model = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    return f"nproc={nproc}, CPU={model}, python={platform.python_version()}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--backends", nargs="+", default=None)
    ap.add_argument("--synthetic", action="store_true", help="use the synthetic matrix even if the real one exists")
    ap.add_argument("--state", default=None,
                    help="benchmark on the sheared configuration of this simulation checkpoint instead")
    ap.add_argument("--max-ms", type=float, default=1000.0,
                    help="skip a backend at larger N once one step took longer than this")
    ap.add_argument("--out", default=str(RESULTS / "solvers.csv"))
    ap.add_argument("--replot", action="store_true", help="only redraw table and figure from --out")
    args = ap.parse_args(argv)
    if args.replot:
        replot(args.out)
        return

    avail = available_backends()
    names = args.backends or avail
    configs = []
    for name in names:
        if name not in avail:
            print(f"skip {name}: not importable here")
            continue
        if name in ("pardiso", "pardiso32"):  # MKL threads matter: time one and two
            configs += [(name, 1), (name, 2)]
        else:
            configs.append((name, None))
    info = machine_info()
    info += ", load average before=%.2f" % os.getloadavg()[0]
    print(info)
    rows, slow = [], set()
    for n in args.sizes if args.state is None else [0]:
        t = time.perf_counter()
        kind, U0, datas, rhs = build_system(n, seed=n, nvariants=args.repeat + 1, synthetic=args.synthetic,
                                            state=args.state)
        n = U0.shape[0] // 6
        npairs = (U0.nnz - 21 * n) // 36
        print(f"N={n}: {kind} matrix 6N={6 * n}, nnz(upper)={U0.nnz}, ~{npairs} pairs "
              f"({2 * npairs / n:.1f} per particle), cond ~ {condition_number(U0, datas[0]):.1e}, "
              f"built in {time.perf_counter() - t:.1f} s")
        for name, threads in configs:
            label = name if threads is None else f"{name}-{threads}t"
            if label in slow:
                continue
            try:
                t_pat, t_fac, t_sol, t_cpu, res, iters = bench_backend(name, threads, U0, datas, rhs, args.repeat)
            except SolverError as e:
                print(f"  {label}: failed: {e}")
                continue
            step = t_fac + t_sol
            rows.append(dict(N=n, matrix=kind, backend=label, set_pattern_ms=round(t_pat, 3),
                             factorize_ms=round(t_fac, 3), solve2_ms=round(t_sol, 3),
                             step_ms=round(step, 3), step_cpu_ms=round(t_cpu, 3),
                             rel_residual=f"{res:.1e}", cg_iterations=iters))
            print(f"  {label:12s} pattern {t_pat:9.2f} ms  factorize {t_fac:9.2f} ms  "
                  f"solve(2) {t_sol:8.2f} ms  step {step:9.2f} ms  (cpu {t_cpu:8.2f} ms)  res {res:.1e} {iters}", flush=True)
            if step > args.max_ms:
                slow.add(label)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as f:
        f.write(f"# {info}\n")
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out} (load average after: {os.getloadavg()[0]:.2f})")
    print_table(rows)
    plot(rows, out.with_suffix(".png"), info)


def print_table(rows):
    print("\n| N | backend | set_pattern ms | factorize ms | solve (2 rhs) ms | step ms | step CPU ms "
          "| rel. residual | CG iterations |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['N']} | {r['backend']} | {r['set_pattern_ms']:.2f} | {r['factorize_ms']:.2f} | "
              f"{r['solve2_ms']:.2f} | {r['step_ms']:.2f} | {r['step_cpu_ms']:.2f} | {r['rel_residual']} "
              f"| {r['cg_iterations']} |")


def plot(rows, path, info):
    """Log-log time per step vs N: wall time (left) and process CPU time (right;
    robust to other load on the machine for the single-threaded backends)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, key, what in ((axes[0], "step_ms", "wall"), (axes[1], "step_cpu_ms", "process CPU")):
        for label in dict.fromkeys(r["backend"] for r in rows):
            pts = [(int(r["N"]), float(r[key])) for r in rows if r["backend"] == label]
            ax.plot(*zip(*pts), "o-", label=label)
        nn = sorted(LFDEM_MS)
        ax.plot(nn, [LFDEM_MS[k] for k in nn], "k--", label="LF_DEM whole step (1 core)")
        ax.plot(nn, [LFDEM_MS[k] / 2 for k in nn], "k:", label="target: half of LF_DEM step")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("N particles")
        ax.set_title(f"{what} time", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("factorize + solve(2 rhs) per step [ms]")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"SPD solver per step ({rows[0]['matrix']} matrices, delta 4, alpha 0.25, phi 0.55)\n{info}",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def replot(csv_path):
    """Table and figure again from a CSV written by this script."""
    with open(csv_path) as f:
        info = f.readline().lstrip("# ").strip()
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("set_pattern_ms", "factorize_ms", "solve2_ms", "step_ms", "step_cpu_ms"):
            r[k] = float(r[k])
    print_table(rows)
    plot(rows, Path(csv_path).with_suffix(".png"), info)


if __name__ == "__main__":
    main()
