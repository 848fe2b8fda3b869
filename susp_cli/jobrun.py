"""One simulation job, with its files: the per-job NetCDF dataset (written
atomically), checkpoints (continue bit for bit), extended-XYZ snapshots.

This is the function both ``susp simulate`` and the sweep runner call; the
physics lives in :mod:`susp_cli.sim`, which knows nothing of files.
"""

from __future__ import annotations

import json
import os
import platform
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

import susp_cli
from susp_cli.atomic import atomic_path
from susp_cli.schema import SUMMARY_VARS, upgrade_names
from susp_cli.sim.box import le_offset
from susp_cli.sim.engine import SAMPLE_FIELDS, Simulation, SimState, summarize
from susp_cli.sim.params import SimParams, params_from_json

CHECKPOINT_FORMAT = "susp-checkpoint-1"

# which force sets the scale of a run (recorded in its job file)
FORCE_SCALE = {
    None: "critical load F0 (stress = sigma/sigma0, kn in F0/a_S^2)",
    "frictionless": "imposed stress: the frictionless limit (stress 0, no tangential contact force) has no F0; "
                    "the engine imposes stress 1 with F0 := 6 pi a_S^2 sigma, kn in that unit (see stress_over_kn)",
    "frictional": "imposed stress: the frictional limit (stress inf, F0 = 0, Coulomb on every contact) has no "
                  "F0; the engine imposes stress 1 with 6 pi a_S^2 sigma as force unit, kn in that unit "
                  "(see stress_over_kn)",
}

SAMPLE_ATTRS: dict[str, tuple[str, str]] = {
    "strain": ("1", "strain at the end of the sample"),
    "time": ("6 pi eta0 a_S^2 / F0", "time at the end of the sample"),
    "shear_rate": ("F0/(6 pi eta0 a_S^2)", "mean shear rate over the sample"),
    "sigma_xx": ("sigma0", "particle stress xx (lubrication + contacts), time mean"),
    "sigma_xy": ("sigma0", "particle stress xy (lubrication + contacts), time mean"),
    "sigma_xz": ("sigma0", "particle stress xz, time mean"),
    "sigma_yy": ("sigma0", "particle stress yy, time mean"),
    "sigma_yz": ("sigma0", "particle stress yz, time mean"),
    "sigma_zz": ("sigma0", "particle stress zz, time mean"),
    "contacts_SS": ("1", "mean number of small-small contacts"),
    "contacts_LS": ("1", "mean number of large-small contacts"),
    "contacts_LL": ("1", "mean number of large-large contacts"),
    "n_steps": ("1", "time steps in the sample"),
}


def library_versions() -> dict[str, str]:
    import numba
    import scipy

    return {"numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
            "xarray": xr.__version__, "python": platform.python_version()}


def save_checkpoint(path: Path, params: SimParams, state: SimState) -> None:
    d = state.to_dict()
    d["params_json"] = params.model_dump_json()
    d["format"] = CHECKPOINT_FORMAT

    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **d)


def load_checkpoint(path: Path, params: SimParams) -> SimState | None:
    """The state saved at ``path`` if it belongs to these params, else None."""
    return inspect_checkpoint(path, params)[0]


def inspect_checkpoint(path: Path, params: SimParams) -> tuple[SimState | None, str]:
    """(state, "") for a checkpoint of these params; (None, why) otherwise:
    "missing", "not a susp checkpoint", "another run's checkpoint" or
    "unreadable checkpoint"."""
    path = Path(path)
    if not path.exists():
        return None, "missing"
    try:
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z.files or str(z["format"]) != CHECKPOINT_FORMAT:
                return None, "not a susp checkpoint"
            if str(z["params_json"]) != params.model_dump_json():
                return None, "another run's checkpoint (other parameters)"
            return SimState.from_dict({k: z[k] for k in z.files}), ""
    except (KeyError, EOFError):
        return None, "unreadable checkpoint"  # one of ours, cut short: safe to start again
    except (OSError, ValueError):
        return None, "not a susp checkpoint"


class CheckpointRefused(ValueError):
    """The checkpoint path names a file this run must not overwrite."""


def check_job_paths(params: SimParams, output: Path, checkpoint: Path | None) -> SimState | None:
    """Refuse, before any computation, a checkpoint path that would overwrite or
    delete a file that is not this run's checkpoint; return its state if it is one.

    Raises CheckpointRefused with a one-line reason (the CLI names the option).
    """
    if checkpoint is None:
        return None
    ck, out = Path(checkpoint), Path(output)
    if ck.resolve() == out.resolve():
        raise CheckpointRefused(f"{ck}: the same file as the output")
    if ck.is_dir():
        raise CheckpointRefused(f"{ck}: is a folder")
    state, why = inspect_checkpoint(ck, params)
    if state is None and why not in ("missing", "unreadable checkpoint"):
        raise CheckpointRefused(f"{ck}: exists and is {why}; it would be overwritten and deleted: "
                                "remove it or name another file")
    return state


def job_dataset(params: SimParams, state: SimState, solver_name: str) -> xr.Dataset:
    """The per-job dataset: steady-state summary, time series, parameters."""
    summ = summarize(params, state)
    data = {}
    for name, (units, long_name) in SUMMARY_VARS.items():
        data[name] = ((), float(summ[name]), {"units": units, "long_name": long_name})
    data["status"] = ((), state.status, {"units": "1", "long_name": "job status: ok or jammed"})
    S = state.samples
    for k, name in enumerate(SAMPLE_FIELDS):
        units, long_name = SAMPLE_ATTRS.get(name) or SUMMARY_VARS.get(name, ("1", name))
        data[f"ts_{name}"] = (("sample",), S[:, k] if len(S) else np.zeros(0),
                              {"units": units, "long_name": f"time series: {long_name}"})
    data["final_pos"] = (("particle", "xyz"), state.pos.copy(),
                         {"units": "a_S", "long_name": "final particle positions in [0, L)^3"})
    data["radius"] = (("particle",), state.radius.copy(), {"units": "a_S", "long_name": "particle radius"})
    data["species"] = (("particle",), state.species.astype(np.int8),
                       {"units": "1", "long_name": "species: 0 small, 1 large"})
    ds = xr.Dataset(data, coords={"sample": np.arange(len(S))})
    ds["sample"].attrs.update({"units": "1", "long_name": "index of the strain interval (output_interval)"})
    ds.attrs.update({
        "title": "susp simulation job: stress-controlled LF-DEM of a bidisperse suspension",
        "status": state.status,
        "params_json": params.model_dump_json(),
        "code_version": susp_cli.__version__,
        "library_versions": json.dumps(library_versions()),
        "solver": solver_name,
        "stress_unit": "sigma0 = F0/(6 pi a_S^2) (critical-load units of LF_DEM; the paper writes F0/a_S^2)",
        "length_unit": "a_S",
        "eta_r_definition": "stress * total time / total strain over the steady state (strain-weighted mean of "
                            "sigma/(eta0 shear_rate)); contributions solvent + hydro + contact sum to it exactly",
        "contact_viscosity_note": "eta_r_contact counts contact forces only; eta_r_contact_driven adds the "
                                  "lubrication stresslets of the contact-driven velocities (LF_DEM's contact "
                                  "viscosity books touching pairs' dashpot from the full velocities instead)",
        "limit": params.limit or "none",
        "force_scale": FORCE_SCALE[params.limit],
        "n_particles": params.n_particles,
        "box_length": state.L,
        "final_le_offset": le_offset(state.strain, state.L),
    })
    return ds


def refresh_summary(path: str | Path) -> dict[str, tuple[float, float]]:
    """Recompute a finished job file's steady-state summary from its stored time series.

    The summary scalars (``SUMMARY_VARS``) are derived from the ``ts_*``
    series and a few final-state scalars, so a later version of the analysis
    (e.g. of the standard errors) can be applied to old job files without
    rerunning them.  The file is rewritten atomically, only if a value
    changed; returns ``{name: (old, new)}`` of the changed values.
    """
    path = Path(path)
    with xr.open_dataset(path) as ds:
        ds = upgrade_names(ds.load())
    params = params_from_json(ds.attrs["params_json"])
    n = ds.sizes.get("sample", 0)
    samples = (np.column_stack([ds[f"ts_{name}"].values for name in SAMPLE_FIELDS]) if n
               else np.zeros((0, len(SAMPLE_FIELDS))))
    state = SimState(pos=ds["final_pos"].values, radius=ds["radius"].values, species=ds["species"].values,
                     L=float(ds.attrs["box_length"]), strain=float(ds["strain_reached"]), step=int(ds["n_steps"]),
                     kn=float(ds["kn"]), samples=samples, max_overlap=float(ds["max_overlap"]),
                     status=str(np.asarray(ds["status"].values).item()),
                     alpha_realized=float(ds["alpha_realized"]), phi_realized=float(ds["phi_realized"]),
                     wall_time=float(ds["wall_time"]))
    summ = summarize(params, state)
    changed = {}
    for name, (units, long_name) in SUMMARY_VARS.items():
        new = float(summ[name])
        if name not in ds:  # a file from before this variable existed
            ds[name] = ((), new, {"units": units, "long_name": long_name})
            changed[name] = (float("nan"), new)
            continue
        old = float(ds[name])
        if not (old == new or (np.isnan(old) and np.isnan(new))):
            ds[name] = ds[name].copy(data=new)
            changed[name] = (old, new)
    if changed:
        ds.attrs["summary_code_version"] = susp_cli.__version__
        write_dataset(ds, path)
    return changed


def write_dataset(ds: xr.Dataset, path: Path) -> None:
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")


def _trim_snapshots(path: Path, strain: float) -> None:
    """Keep only frames up to ``strain`` (frames past a checkpoint are redone on resume)."""
    from susp_cli.io.xyz import read_extxyz, write_extxyz

    if not path.exists():
        return
    frames = [f for f in read_extxyz(path) if f["strain"] <= strain + 1e-12]
    tmp = path.with_name(f".{path.name}.tmp")
    if tmp.exists():
        tmp.unlink()
    for f in frames:
        write_extxyz(tmp, f["pos"], f["radius"], f["L"], f["strain"], f["le_offset"],
                     f["is_large"].astype(int), append=True, extra={"time": f["info"].get("time", 0.0)})
    if frames:
        os.replace(tmp, path)
    else:
        path.unlink()


def run_job(params: SimParams, output: str | Path, *, checkpoint: str | Path | None = None,
            snapshots: str | Path | None = None, progress: Callable[[dict], None] | None = None,
            solver: str = "auto") -> xr.Dataset:
    """Simulate one state point and realization; write its dataset to ``output``.

    Checkpoints every ``params.checkpoint_interval``
    strain (resumed when present and matching), XYZ snapshots every
    ``params.snapshot_interval``, ``progress(info)`` about twice a second.
    Returns the dataset (status "ok" or "jammed"); raises on failure.
    """
    from susp_cli.io.xyz import write_extxyz

    output = Path(output)
    ck = Path(checkpoint) if checkpoint is not None else None
    # the checkpoint path is the caller's to vouch for (the sweep runner's own
    # files; `susp simulate` refuses foreign ones first with check_job_paths):
    # one of another run is started over and replaced
    state = load_checkpoint(ck, params) if ck is not None and ck.exists() else None
    snap = Path(snapshots) if snapshots is not None else None
    if snap is not None:
        if state is None and snap.exists():
            snap.unlink()
        elif state is not None:
            _trim_snapshots(snap, state.strain)
    sim = Simulation(params, state=state, solver=solver)

    def on_checkpoint(st: SimState) -> None:
        save_checkpoint(ck, params, st)

    def on_snapshot(st: SimState) -> None:
        write_extxyz(snap, st.pos, st.radius, st.L, st.strain, le_offset(st.strain, st.L),
                     st.species, append=True, extra={"time": st.time})

    final = sim.run(progress=progress, checkpoint=on_checkpoint if ck is not None else None,
                    snapshot=on_snapshot if snap is not None else None)
    ds = job_dataset(params, final, sim.solver.name)
    if sim.jam_reason:
        ds.attrs["jam_reason"] = sim.jam_reason
    if sim.image_note:
        ds.attrs["minimum_image_note"] = sim.image_note
    write_dataset(ds, output)
    if ck is not None and ck.exists():
        ck.unlink()
    return ds
