"""Stand-in job functions for the runner tests (tests/test_sweep_*.py).

They follow the engine contract (ENGINE_CONTRACT: ``run_job(params, output,
checkpoint=, snapshots=, progress=)``, atomic job file with the summary
variables, ``status``, ``params_json``; checkpoints continued and removed)
without any physics, so the runner's bookkeeping can be tested in
milliseconds.  Special stresses trigger the failure modes:

* ``stress == FAIL_STRESS``: raises ValueError (a job that fails);
* ``stress == CRASH_STRESS``: the worker process dies (``os._exit``);
* ``stress == PERMISSION_STRESS``: raises PermissionError, and its failure
  record cannot be written either (a folder stands in its place);
* ``phi >= JAM_PHI``: status "jammed", eta_r = inf.

Every call appends ``<job file stem> <first step>`` to ``calls.log`` next to
``jobs/`` so tests can count which jobs ran and where they started.
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np
import xarray as xr

from susp_cli.schema import SUMMARY_VARS
from susp_cli.sweep.storage import atomic_to_netcdf, atomic_write_text

FAIL_STRESS = 13.0
CRASH_STRESS = 66.0
PERMISSION_STRESS = 17.0
JAM_PHI = 0.6
STEPS = 5


def fake_eta_r(params) -> float:
    """A deterministic stand-in viscosity of the parameters (seed included)."""
    return (1 - params.phi / 0.64) ** -2 * (1 + params.alpha) * (1 + 0.01 * (params.seed % 97)) \
        * (1 + 0.1 * math.log10(params.stress))


def _log_call(output: Path, first_step: int) -> None:
    with open(output.parent.parent / "calls.log", "a") as fh:
        fh.write(f"{output.stem} {first_step}\n")


def fake_job(params, output, *, checkpoint=None, snapshots=None, progress=None):
    output = Path(output)
    step_s = float(os.environ.get("SUSP_FAKE_STEP_S", "0.02"))
    k0 = 0
    if checkpoint is not None and Path(checkpoint).exists():
        k0 = json.loads(Path(checkpoint).read_text())["k"]
    _log_call(output, k0)
    if params.stress == CRASH_STRESS:
        os._exit(3)
    for k in range(k0, STEPS):
        time.sleep(step_s)
        if progress is not None:
            progress({"strain": params.strain * (k + 1) / STEPS, "strain_target": params.strain,
                      "eta_r": np.float64(2.0), "eta_r_mean": np.float64(2.0), "shear_rate": 1.0,
                      "steps": k + 1, "wall": 0.0})
        if checkpoint is not None:
            atomic_write_text(checkpoint, json.dumps({"k": k + 1}))
    if params.stress == FAIL_STRESS:
        raise ValueError(f"fake failure at stress {params.stress}")
    if params.stress == PERMISSION_STRESS:
        (output.parent / f"{output.stem}.failed.json").mkdir(exist_ok=True)
        raise PermissionError(f"[Errno 13] Permission denied: '{output}'")
    jammed = params.phi >= JAM_PHI
    data = {name: ((), np.nan, {"units": u, "long_name": ln}) for name, (u, ln) in SUMMARY_VARS.items()}
    data["eta_r"] = ((), math.inf if jammed else fake_eta_r(params), {"units": "1", "long_name": "eta_r"})
    data["eta_r_sem"] = ((), math.nan if jammed else 0.01, {"units": "1", "long_name": "sem"})
    data["wall_time"] = ((), 0.1, {"units": "s", "long_name": "wall"})
    status = "jammed" if jammed else "ok"
    data["status"] = ((), status, {"units": "1", "long_name": "status"})
    ds = xr.Dataset(data, attrs={"status": status, "params_json": params.model_dump_json(),
                                 "code_version": "fake-1"})
    atomic_to_netcdf(ds, output)
    if checkpoint is not None and Path(checkpoint).exists():
        Path(checkpoint).unlink()
    return ds


class FakeClock:
    """A clock for ``CampaignProgress(clock=...)``: time [s] moves only when a test says so."""

    def __init__(self, t: float = 1000.0):
        self.t = t

    def __call__(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt
