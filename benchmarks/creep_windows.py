"""How a creeping run creeps: step a job's checkpoint and print, per window of
steps, the strain gained and the creep viscosity stress x time / strain (the
number both jam tests of ``susp_cli/sim/engine.py`` judge; jam_eta_r is 1e5).

    python benchmarks/creep_windows.py JOB.ckpt [WINDOWS] [STEPS_PER_WINDOW]

Reads the checkpoint (its parameters are in it), writes nothing: the job's
own files are left as they are.  One numba thread by default.  Used for
claim 5 at phi 0.65 (docs/validation.md, "Fig. 2 and claim 5 at N = 1000").
"""

from __future__ import annotations

import os
import sys
import time


def main(argv: list[str]) -> None:
    import numpy as np

    from susp_cli.jobrun import load_checkpoint
    from susp_cli.sim.engine import Simulation
    from susp_cli.sim.params import params_from_json

    path = argv[0]
    windows = int(argv[1]) if len(argv) > 1 else 6
    steps = int(argv[2]) if len(argv) > 2 else 5000
    with np.load(path) as z:  # as the job file's reader does: fields the checkpoint predates keep their old values
        params = params_from_json(str(z["params_json"]))
    state = load_checkpoint(path, params)
    if state is None:
        sys.exit(f"{path}: not a checkpoint of these parameters")
    sim = Simulation(params, state=state, solver="auto", solver_threads=1)
    s = sim.s
    print(f"{path}: strain {s.strain:.4f}, step {s.step}, k_n {s.kn:.3g}", flush=True)
    for _ in range(windows):
        g0, t0, w0 = s.strain, s.time, time.perf_counter()
        for _ in range(steps):
            sim.step()
        gained, dt = s.strain - g0, s.time - t0
        eta = sim.stress * dt / gained if gained > 0 else float("inf")
        print(f"step {s.step}: strain {s.strain:.5f} (+{gained:.3e}), creep eta_r {eta:.3g}, "
              f"{gained / steps:.2e} strain per step, {time.perf_counter() - w0:.0f} s", flush=True)


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    main(sys.argv[1:])
