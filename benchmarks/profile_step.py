"""Where the time of a step goes, per phase, on the reference state point.

delta 4, alpha 0.25, phi 0.55, stress 1885, k_n 2e5 (benchmarks/engine.py),
sheared to strain 0.1 (not timed), then timed over ``--strain-window`` strain
(0.1 to 0.2 by default).  Phases are those of ``Simulation.step``
(``Simulation.profile``): neighbour list, assembly (pair geometry, resistance
values and strain forcing), contacts, factorization, solves, stress
(stresslets and virial), update (shear rate, time step, observables, Euler
move).  Prints a table of ms per step per phase and writes
``benchmarks/results/profile.csv`` (appends one row per N and label).

    python benchmarks/profile_step.py --n 500 2000 6000 --label before
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from _results import append_rows

OUT = Path(__file__).resolve().parent / "results" / "profile.csv"


def profile_one(n: int, window: float, solver: str, threads, seed: int = 1, **overrides) -> dict:
    from susp_cli.sim.engine import PROFILE_PHASES, Simulation
    from susp_cli.sim.params import SimParams
    kw = dict(delta=4, alpha=0.25, phi=0.55, stress=1885, kn=2e5, n_particles=n, seed=seed,
              strain=10.0, transient_strain=2.0)
    kw.update(overrides)
    sim = Simulation(SimParams(**kw), solver=solver, solver_threads=threads)
    while sim.s.strain < 0.1:
        sim.step()
    sim.profile = dict.fromkeys(PROFILE_PHASES, 0.0)
    g0, t0 = sim.s.strain, time.perf_counter()
    while sim.s.strain < 0.1 + window:
        sim.step()
    wall = time.perf_counter() - t0
    steps = sim.profile["steps"]
    row = {"n_particles": n, "integrator": sim.p.integrator, "disp_max": sim.p.disp_max,
           "neighbor_skin": sim.p.neighbor_skin, "solver": sim.solver.name, "threads": threads or "default",
           "steps": int(steps), "strain": sim.s.strain - g0, "wall_s": wall,
           "s_per_0.1_strain": wall * 0.1 / (sim.s.strain - g0),
           "ms_per_step": 1000 * wall / steps, "pairs": len(sim.s.pi)}
    for k in PROFILE_PHASES[:-2]:
        row[f"ms_{k}"] = 1000 * sim.profile[k] / steps
    row["steps_per_rebuild"] = steps / max(1, sim.profile["rebuilds"])
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[500, 2000, 6000])
    ap.add_argument("--strain-window", type=float, default=0.1)
    ap.add_argument("--solver", default="auto")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--label", default="")
    ap.add_argument("--integrator", default=None, help="euler or ab2 (default: SimParams')")
    ap.add_argument("--disp-max", type=float, default=None)
    ap.add_argument("--neighbor-skin", type=float, default=None)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    rows = []
    for n in args.n:
        over = {k: v for k, v in (("integrator", args.integrator), ("disp_max", args.disp_max),
                                  ("neighbor_skin", args.neighbor_skin)) if v is not None}
        r = profile_one(n, args.strain_window, args.solver, args.threads, **over)
        r["label"] = args.label
        rows.append(r)
        phases = [k for k in r if k.startswith("ms_") and k != "ms_per_step"]
        print(f"N={n} {r['solver']} threads={r['threads']}: {r['ms_per_step']:.2f} ms/step, "
              f"{r['steps']} steps, {r['s_per_0.1_strain']:.2f} s per 0.1 strain; "
              + ", ".join(f"{k[3:]} {r[k]:.2f}" for k in phases), flush=True)
    append_rows(args.out, rows)


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    main()
