"""Time-step error: eta_r over a strain window for each integrator and step.

From one sheared state (Euler at LF_DEM's disp_max 1e-3 up to ``--from``
strain), the same window (``--window`` strain) is rerun with Euler and
Adams-Bashforth 2 at several disp_max and compared with Euler at
disp_max 1.25e-4 (or 2.5e-4 for the dense state): eta_r over the window
(stress x time / strain), the steps it took (a step past its stability limit
amplifies the stiff spring modes and needs more steps than disp_max predicts)
and the mean largest overlap.  Writes ``benchmarks/results/timestep.csv``.

    python benchmarks/timestep.py --state reference   # delta 4, alpha 0.25, phi 0.55, stress 1885, k_n 2e5
    python benchmarks/timestep.py --state dense       # delta 4, alpha 0.4, phi 0.58, stress 100, k_n 1e4
"""

from __future__ import annotations

import argparse
import copy
import os
from pathlib import Path

from _results import append_rows

import numpy as np

OUT = Path(__file__).resolve().parent / "results" / "timestep.csv"
STATES = {
    "reference": dict(delta=4, alpha=0.25, phi=0.55, stress=1885, kn=2e5),
    "dense": dict(delta=4, alpha=0.4, phi=0.58, stress=100, kn=1e4),
}
CASES = [("euler", 2.5e-4), ("euler", 5e-4), ("euler", 1e-3), ("euler", 2e-3), ("euler", 3e-3), ("euler", 4e-3),
         ("ab2", 1e-3), ("ab2", 2e-3), ("ab2", 2.5e-3), ("ab2", 3e-3)]


def main() -> None:
    from susp_cli.sim.engine import Simulation
    from susp_cli.sim.params import SimParams

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--state", choices=sorted(STATES), default="reference")
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--from", dest="start", type=float, default=1.5, help="strain of the shared state")
    ap.add_argument("--window", type=float, default=0.03)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    base = SimParams(**STATES[args.state], n_particles=args.n, seed=1, strain=100.0, transient_strain=2.0,
                     disp_max=1e-3)
    sim = Simulation(base)
    while sim.s.strain < args.start:
        sim.step()
    s0 = copy.deepcopy(sim.s)

    def window(integrator: str, disp_max: float) -> dict:
        p = base.model_copy(update=dict(integrator=integrator, disp_max=disp_max))
        st = copy.deepcopy(s0)
        st.ab_dt = 0.0
        sm = Simulation(p, state=st)
        steps, ov = 0, []
        while sm.s.strain < s0.strain + args.window:
            sm.step()
            steps += 1
            touching = sm._gap < 0
            ov.append(float(np.max(-sm._gap[touching], initial=0.0)))
        eta = p.stress * (sm.s.time - s0.time) / (sm.s.strain - s0.strain)
        return {"integrator": integrator, "disp_max": disp_max, "steps": steps,
                "steps_per_strain": steps / (sm.s.strain - s0.strain), "eta_r": eta, "mean_max_overlap": np.mean(ov)}

    ref = window("euler", 1.25e-4 if args.state == "reference" else 2.5e-4)
    rows = []
    print(f"{args.state}: N {args.n}, window {args.window} strain from {s0.strain:.3f}; reference Euler "
          f"{ref['disp_max']:.3g}: eta_r {ref['eta_r']:.4f}, {ref['steps']} steps")
    for integ, dm in CASES:
        r = window(integ, dm)
        r["rel_err_eta_r"] = abs(r["eta_r"] / ref["eta_r"] - 1.0)
        r["state"] = args.state
        rows.append(r)
        print(f"{integ:5s} {dm:.2e}: {r['steps']:5d} steps, eta_r {r['eta_r']:.4f} (rel. error "
              f"{r['rel_err_eta_r']:.1e}), mean max overlap {r['mean_max_overlap']:.4f}", flush=True)
    append_rows(args.out, rows)


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    main()
