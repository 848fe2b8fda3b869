"""Steps with and without the factor reuse (FactorReuseSolver), side by side.

For each state point and N: one packing, sheared 30 steps, then two copies
of that state are stepped ``--steps`` more, one factorizing every step
(``factor_reuse=False``, the engine before), one with the reuse (the
default).  Prints and appends to ``benchmarks/results/factor_reuse.csv``:
ms per step of each, their ratio, the factorization and solve phases,
factorizations and PCG iterations per step, and how far the two trajectories
are apart at the end (max |dx| [a_S]; the solves agree to the residual
1e-5 of the single-precision solver).  Single-threaded (solver threads 1).

    python benchmarks/factor_reuse.py [--n 500 1000 2000] [--steps 100]
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from pathlib import Path

from _results import append_rows
from engine import cpu_model

OUT = Path(__file__).resolve().parent / "results" / "factor_reuse.csv"

STATES = {
    # the reference state point of benchmarks/engine.py
    "delta4_a0.25_s1885": dict(delta=4.0, alpha=0.25, phi=0.55, stress=1885.0, kn=2e5),
    # the bidisperse twin of the Pednekar check (configs/psd_check_twin.yaml)
    "delta1.84_a0.29_s100": dict(delta=1.8414, alpha=0.2877, phi=0.55, stress=100.0),
}


def one(state: str, n: int, steps: int) -> dict:
    import numpy as np

    from susp_cli.sim.engine import PROFILE_PHASES, Simulation
    from susp_cli.sim.params import SimParams

    p = SimParams(n_particles=n, seed=1, strain=10.0, transient_strain=2.0, **STATES[state])
    warm = Simulation(p, solver="pardiso32", solver_threads=1, factor_reuse=False)
    for _ in range(30):
        warm.step()
    row = {"state": state, "n_particles": n, "steps": steps}
    final = {}
    for reuse in (False, True):
        sim = Simulation(p, state=copy.deepcopy(warm.s), solver="pardiso32", solver_threads=1, factor_reuse=reuse)
        sim.step()  # compile / first factorization outside the window
        sim.profile = dict.fromkeys(PROFILE_PHASES, 0.0)
        f0, i0 = getattr(sim.solver, "factorizations", 0), getattr(sim.solver, "iterations", 0)
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        wall = time.perf_counter() - t0
        tag = "reuse" if reuse else "direct"
        row[f"{tag}_ms_per_step"] = 1e3 * wall / steps
        row[f"{tag}_factorization_ms"] = 1e3 * sim.profile["factorization"] / steps
        row[f"{tag}_solves_ms"] = 1e3 * sim.profile["solves"] / steps
        if reuse:
            row["factorizations_per_step"] = (sim.solver.factorizations - f0) / steps
            row["pcg_iterations_per_step"] = (sim.solver.iterations - i0) / steps
            row["factor_cost_in_solves"] = sim.solver._cost_f
        final[tag] = sim.s.pos
    row["speedup"] = row["direct_ms_per_step"] / row["reuse_ms_per_step"]
    row["max_dx"] = float(np.abs(final["reuse"] - final["direct"]).max())
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[500, 1000, 2000])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--states", nargs="+", default=list(STATES), choices=list(STATES))
    args = ap.parse_args()
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    rows = []
    for state in args.states:
        for n in args.n:
            r = one(state, n, args.steps)
            r["cpu"] = cpu_model()
            rows.append(r)
            print(f"{state:22s} N {n:5d}: direct {r['direct_ms_per_step']:7.1f} ms/step "
                  f"(factorization {r['direct_factorization_ms']:6.1f}), reuse {r['reuse_ms_per_step']:7.1f} "
                  f"(factorization {r['reuse_factorization_ms']:5.1f}, solves {r['reuse_solves_ms']:5.1f}; "
                  f"{r['factorizations_per_step']:.2f} factorizations and {r['pcg_iterations_per_step']:.1f} PCG "
                  f"iterations per step, F = {r['factor_cost_in_solves']:.1f} solves): x{r['speedup']:.2f}; "
                  f"max |dx| {r['max_dx']:.1e}", flush=True)
    append_rows(OUT, rows)
    print(f"appended {len(rows)} rows to {OUT}")


if __name__ == "__main__":
    main()
