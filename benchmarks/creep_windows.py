"""How a creeping run creeps: step a job's checkpoint and print, per window of
steps, the strain gained and the creep viscosity stress x time / strain (the
number both jam tests of ``susp_cli/sim/engine.py`` judge; jam_eta_r is 1e5).

    python benchmarks/creep_windows.py JOB.ckpt [WINDOWS] [STEPS_PER_WINDOW] [--as-run]

Reads the checkpoint (its parameters are in it), writes nothing: the job's
own files are left as they are.  One numba thread by default.  Plain, it
only steps (no samples, so k_n stays as it was); with ``--as-run`` it goes
through the engine's own driver, samples and k_n steering included, with
both jam tests switched off, so that it shows what a run that the jam tests
ended would have done next.  Used for claim 5 at phi 0.65
(docs/validation.md, "Fig. 2 and claim 5 at N = 1000").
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

    as_run = "--as-run" in argv
    argv = [a for a in argv if a != "--as-run"]
    path = argv[0]
    windows = int(argv[1]) if len(argv) > 1 else 6
    steps = int(argv[2]) if len(argv) > 2 else 5000
    with np.load(path) as z:  # as the job file's reader does: fields the checkpoint predates keep their old values
        params = params_from_json(str(z["params_json"]))
    state = load_checkpoint(path, params)
    if state is None:
        sys.exit(f"{path}: not a checkpoint of these parameters")
    mark = {}

    class Windows(Simulation):
        """Prints a line every ``steps`` steps and stops after ``windows`` of them."""

        def step(self):
            super().step()
            s = self.s
            if not mark:
                mark.update(g=s.strain, t=s.time, w=time.perf_counter(), n=0)
            if (s.step - start) % steps == 0:
                gained, dt = s.strain - mark["g"], s.time - mark["t"]
                eta = self.stress * dt / gained if gained > 0 else float("inf")
                print(f"step {s.step}: strain {s.strain:.5f} (+{gained:.3e}), creep eta_r {eta:.3g}, "
                      f"{gained / steps:.2e} strain per step, k_n {s.kn:.3g}, "
                      f"{time.perf_counter() - mark['w']:.0f} s", flush=True)
                mark.update(g=s.strain, t=s.time, w=time.perf_counter(), n=mark["n"] + 1)
                if mark["n"] >= windows:
                    raise StopIteration

        def _check_jammed(self):
            return not as_run and super()._check_jammed()

    if as_run:  # nor can the pace check (inline in run()): to it, every pace reaches the target at once
        from susp_cli.sim import engine

        engine.pace = lambda step, strain, step0, strain0, target: (0.0, 0)
    sim = Windows(params, state=state, solver="auto", solver_threads=1)
    s = sim.s
    start = s.step
    print(f"{path}: strain {s.strain:.4f}, step {s.step}, k_n {s.kn:.3g}{' (as run)' if as_run else ''}",
          flush=True)
    try:
        if as_run:
            sim.run()
        else:
            while True:
                sim.step()
    except StopIteration:
        pass


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    main(sys.argv[1:])
