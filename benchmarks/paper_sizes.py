"""The paper's system sizes: delta 6 at N = 6000 and delta 12 at N = 12000.

alpha 0.5, phi 0.5 (issue: each must build a packing, run and write a job
file).  Each case builds the packing, runs ``--steps`` time steps through the
same ``run_job`` path as ``susp simulate`` (a job file is written), and
reports ms per step (after the first ``--warmup`` steps: numba compilation,
first ordering), the steps per unit strain in that window and so seconds per
unit strain, the phase profile and the peak memory of the process.  Writes
``benchmarks/results/paper_sizes.csv`` (one row per case, appended).

    python benchmarks/paper_sizes.py [--cases 6:6000 12:12000] [--stress 10] [--steps 20]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

from _results import append_rows

OUT = Path(__file__).resolve().parent / "results" / "paper_sizes.csv"


def run_case(delta: float, n: int, stress: float, steps: int, warmup: int) -> dict:
    from susp_cli.jobrun import job_dataset
    from susp_cli.sim.engine import PROFILE_PHASES, Simulation
    from susp_cli.sim.packing import species_counts
    from susp_cli.sim.params import SimParams

    p = SimParams(delta=delta, alpha=0.5, phi=0.5, stress=stress, n_particles=n, seed=1, strain=1.0,
                  transient_strain=0.5)
    t0 = time.perf_counter()
    sim = Simulation(p)
    t_pack = time.perf_counter() - t0
    for _ in range(warmup):
        sim.step()
    sim.profile = dict.fromkeys(PROFILE_PHASES, 0.0)
    g0, t1 = sim.s.strain, time.perf_counter()
    for _ in range(steps):
        sim.step()
    wall = time.perf_counter() - t1
    dg = sim.s.strain - g0
    sim._close_sample()  # so that the job file has a sample
    with tempfile.TemporaryDirectory() as tmp:
        from susp_cli.jobrun import write_dataset

        path = Path(tmp) / "job.nc"
        write_dataset(job_dataset(p, sim.s, sim.solver.name), path)
        job_bytes = path.stat().st_size
    n_small, n_large, _ = species_counts(n, 0.5, delta)
    row = {"delta": delta, "n_particles": n, "n_large": n_large, "stress": stress, "solver": sim.solver.name,
           "packing_s": t_pack, "steps": steps, "ms_per_step": 1000 * wall / steps,
           "steps_per_strain": steps / dg, "s_per_strain": wall / dg, "pairs": len(sim.s.pi),
           "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6, "job_file_bytes": job_bytes}
    for k in PROFILE_PHASES[:-2]:
        row[f"ms_{k}"] = 1000 * sim.profile[k] / steps
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=["6:6000", "12:12000"], help="delta:N pairs")
    ap.add_argument("--stress", type=float, default=10.0)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    rows = []
    for case in args.cases:
        d, n = case.split(":")
        r = run_case(float(d), int(n), args.stress, args.steps, args.warmup)
        rows.append(r)
        print(f"delta {r['delta']:g} N {r['n_particles']} ({r['n_large']} large): {r['ms_per_step']:.0f} ms/step, "
              f"{r['steps_per_strain']:.0f} steps/strain -> {r['s_per_strain']:.0f} s/strain; packing "
              f"{r['packing_s']:.1f} s; peak memory {r['peak_rss_gb']:.2f} GB; "
              + ", ".join(f"{k[3:]} {r[k]:.1f}" for k in r if k.startswith("ms_") and k != "ms_per_step"),
              flush=True)
    append_rows(args.out, rows)


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    main()
