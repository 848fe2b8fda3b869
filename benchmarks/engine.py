"""Engine speed on the reference state point of docs/validation_targets.md (section 3).

delta 4, alpha 0.25, phi 0.55, stress 1885, k_n 2e5 (k_t = 0.5 k_n), at
N = 250, 500, 1000, 2000: each run starts from a fresh packing, is sheared to
strain 0.1 (start-up, not timed), then timed from strain 0.1 to 0.2, the
window LF_DEM's figures use (9.5 s at N = 500, 89 s at N = 2000 on this
machine kind).  Writes ``benchmarks/results/engine.csv`` (one row per N and
solver: wall seconds from strain 0.1 to 0.2, ms per step, steps per strain in
that window, seconds per unit strain at the steady-state step count, seconds
per strain per particle) and ``engine.png``.

    python benchmarks/engine.py [--n 250 500 1000 2000] [--solver pardiso] [--threads 2]
    python benchmarks/cost_model.py   # refit the cost model shipped in susp_cli/data/ from it

The steady-state seconds per unit strain multiply the measured ms per step by
the steady-state steps per strain of the reference run (about 13,200 at
N = 500, the same as LF_DEM's 13,500), as docs/validation_targets.md (section 4) does for LF_DEM.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import time
from pathlib import Path

# LF_DEM on this machine kind, single-threaded (docs/validation_targets.md section 4)
LFDEM_MS_PER_STEP = {250: 3.7, 500: 9.9, 1000: 31.6, 2000: 100.6}
LFDEM_S_PER_STRAIN = {250: 49.0, 500: 124.0, 1000: 430.0, 2000: 1360.0}
LFDEM_WINDOW_S = {500: 9.5, 2000: 89.0}
# measured: susp reference run, N = 500, strain 2 to 7.2, at disp_max 1e-3; steps
# per strain scale as 1/disp_max (6,560 measured at the default 2e-3)
STEADY_STEPS_PER_STRAIN_1E3 = 13_200

OUT = Path(__file__).resolve().parent / "results"


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run_one(n: int, solver: str, threads: int | None, seed: int = 1) -> dict:
    from susp_cli.sim.engine import Simulation
    from susp_cli.sim.params import SimParams
    p = SimParams(delta=4, alpha=0.25, phi=0.55, stress=1885, kn=2e5, n_particles=n, seed=seed,
                  strain=10.0, transient_strain=2.0)
    sim = Simulation(p, solver=solver, solver_threads=threads)
    steady = STEADY_STEPS_PER_STRAIN_1E3 * 1e-3 / p.disp_max
    while sim.s.strain < 0.1:
        sim.step()
    s0, n0, t0 = sim.s.strain, sim.s.step, time.perf_counter()
    c0 = time.process_time()
    while sim.s.strain < 0.2:
        sim.step()
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    steps = sim.s.step - n0
    dstrain = sim.s.strain - s0
    ms_step = 1000 * wall / steps
    return {
        "n_particles": n, "solver": sim.solver.name, "threads": threads if threads is not None else "default",
        "window_wall_s": wall * 0.1 / dstrain, "window_cpu_s": cpu * 0.1 / dstrain,
        "steps": steps, "ms_per_step": ms_step, "s_per_step": ms_step / 1000,
        "steps_per_strain": steps / dstrain,
        "s_per_strain": ms_step / 1000 * steady,
        "s_per_strain_per_particle": ms_step / 1000 * steady / n, "disp_max": p.disp_max,
        "lfdem_ms_per_step": LFDEM_MS_PER_STEP.get(n, float("nan")),
        "lfdem_s_per_strain": LFDEM_S_PER_STRAIN.get(n, float("nan")),
        "lfdem_window_s": LFDEM_WINDOW_S.get(n, float("nan")),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[250, 500, 1000, 2000])
    ap.add_argument("--solver", nargs="+", default=["auto"])
    ap.add_argument("--threads", type=int, default=None, help="PARDISO threads (default: MKL's)")
    ap.add_argument("--out", type=Path, default=OUT / "engine.csv")
    args = ap.parse_args()
    rows = []
    print(f"machine: {os.cpu_count()} cores, {cpu_model()}, python {platform.python_version()}")
    print(f"{'N':>6} {'solver':>9} {'win s':>8} {'LF_DEM':>7} {'ms/step':>8} {'LF_DEM':>7} {'steps/str':>9} "
          f"{'s/strain':>9} {'LF_DEM':>7} {'ratio':>6}")
    for solver in args.solver:
        for n in args.n:
            r = run_one(n, solver, args.threads)
            rows.append(r)
            ratio = r["s_per_strain"] / r["lfdem_s_per_strain"]
            print(f"{n:>6} {r['solver']:>9} {r['window_wall_s']:>8.2f} {r['lfdem_window_s']:>7.1f} "
                  f"{r['ms_per_step']:>8.2f} {r['lfdem_ms_per_step']:>7.1f} {r['steps_per_strain']:>9.0f} "
                  f"{r['s_per_strain']:>9.1f} {r['lfdem_s_per_strain']:>7.0f} {ratio:>6.2f}", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {args.out}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 4))
        for solver in sorted({r["solver"] for r in rows}):
            sel = [r for r in rows if r["solver"] == solver]
            ax.loglog([r["n_particles"] for r in sel], [r["s_per_strain"] for r in sel], "o-",
                      label=f"susp ({solver})")
        ns = sorted(LFDEM_S_PER_STRAIN)
        ax.loglog(ns, [LFDEM_S_PER_STRAIN[n] for n in ns], "k--", label="LF_DEM (1 core)")
        ax.set_xlabel("N particles")
        ax.set_ylabel("wall seconds per unit strain (steady state)")
        ax.set_title("delta 4, alpha 0.25, phi 0.55, stress 1885, k_n 2e5", fontsize=9)
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.out.with_suffix(".png"), dpi=150)
        print(f"wrote {args.out.with_suffix('.png')}")
    except Exception as exc:  # the CSV is the result; a figure failure is not fatal
        print(f"figure not written: {exc}")


if __name__ == "__main__":
    main()
