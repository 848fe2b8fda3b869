"""One simulation job, with its files: the per-job NetCDF dataset (written
atomically), checkpoints (continue bit for bit), extended-XYZ snapshots.

This is the function both ``susp simulate`` and the sweep runner call; the
physics lives in :mod:`susp_cli.sim`, which knows nothing of files.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

from susp_cli.atomic import atomic_path
from susp_cli.io.netcdf import write_netcdf
from susp_cli.ownership import CHECKPOINT_FORMAT
from susp_cli.provenance import code_version, library_versions
from susp_cli.schema import SUMMARY_VARS, add_history, at_limit_units, cf_header, upgrade_dataset, var_attrs
from susp_cli.sim.box import le_offset
from susp_cli.sim.engine import SAMPLE_FIELDS, Simulation, SimState, summarize
from susp_cli.sim.observables import PSD_ONLY_FIELDS, series_vars
from susp_cli.sim.params import SimParams, identity_json, params_from_json

# which force sets the scale of a run (recorded in its job file)
FORCE_SCALE = {
    None: "critical load F0 (stress = sigma/sigma0, kn in F0/a_S^2)",
    "frictionless": "imposed stress: the frictionless limit (stress 0, no tangential contact force) has no F0; "
                    "the engine imposes stress 1 with F0 := 6 pi a_S^2 sigma, kn in that unit (see stress_over_kn)",
    "frictional": "imposed stress: the frictional limit (stress inf, F0 = 0, Coulomb on every contact) has no "
                  "F0; the engine imposes stress 1 with 6 pi a_S^2 sigma as force unit, kn in that unit "
                  "(see stress_over_kn)",
}

# the time series of a job file: sample field -> (units, long_name), from the engine's table
SERIES_VARS: dict[str, tuple[str, str]] = series_vars()
#: the time-series variable that is the coordinate of the others (dimension ``sample``)
SERIES_COORD = "ts_strain"


# the sample columns of the checkpoints written before the polydisperse split was added
_BEFORE_PSD_FIELDS = tuple(f for f in SAMPLE_FIELDS if f not in PSD_ONLY_FIELDS)
# the per-step observables (AB2's ab_obs) of then: sigma (6), hydro and contact per SS LS LL, contact_driven
_BEFORE_PSD_N_OBS = 13


def _upgrade_bidisperse(d: dict, fields, params: SimParams) -> bool:
    """Bring a bidisperse checkpoint of before the polydisperse split up to date, in place:
    the PSD-only sample columns are NaN (as a bidisperse run writes them) and AB2's
    last per-step observables move SS, LS, LL to the FF, FC, CC entries.  False if
    the columns differ otherwise (or the run is polydisperse): refuse it."""
    if params.psd is not None or fields is None:
        return False
    missing = [f for f in SAMPLE_FIELDS if f not in fields]
    if any(f not in SAMPLE_FIELDS for f in fields) or any(f not in PSD_ONLY_FIELDS for f in missing):
        return False
    old = np.asarray(d["samples"], float).reshape(-1, len(fields))
    new = np.full((old.shape[0], len(SAMPLE_FIELDS)), np.nan)
    for k, f in enumerate(fields):
        new[:, SAMPLE_FIELDS.index(f)] = old[:, k]
    d["samples"] = new
    ab_obs = np.asarray(d.get("ab_obs", np.zeros(0)), float)
    if ab_obs.size == _BEFORE_PSD_N_OBS:
        from susp_cli.sim.engine import N_OBS, O_CON, O_HYD, O_LFDEM, O_SIG
        from susp_cli.sim.observables import BIDISPERSE_PAIR_INDEX

        obs = np.zeros(N_OBS)
        obs[O_SIG] = ab_obs[0:6]
        for k, idx in enumerate(BIDISPERSE_PAIR_INDEX.values()):
            obs[O_HYD.start + idx] = ab_obs[6 + k]
            obs[O_CON.start + idx] = ab_obs[9 + k]
        obs[O_LFDEM] = ab_obs[12]
        d["ab_obs"] = obs
    return True


def save_checkpoint(path: Path, params: SimParams, state: SimState) -> None:
    d = state.to_dict()
    d["params_json"] = params.model_dump_json()
    d["format"] = CHECKPOINT_FORMAT
    d["sample_fields"] = np.array(SAMPLE_FIELDS)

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
            # the same run: equal identities (floats to 10 digits), not equal strings, since a
            # computed radius may differ in its last bit on the machine that resumes
            try:
                same = identity_json(params_from_json(str(z["params_json"]))) == identity_json(params)
            except ValueError:
                same = False
            if not same:
                return None, "another run's checkpoint (other parameters)"
            # the samples' columns (checkpoints before they were stored: the layout of then, 31 columns)
            fields = tuple(str(f) for f in z["sample_fields"]) if "sample_fields" in z.files else None
            d = {k: z[k] for k in z.files}
            if fields is None:  # a checkpoint from before the columns were stored: known widths only
                width = z["samples"].shape[-1]
                fields = {len(SAMPLE_FIELDS): SAMPLE_FIELDS, len(_BEFORE_PSD_FIELDS): _BEFORE_PSD_FIELDS}.get(width)
            if fields != SAMPLE_FIELDS:
                # a bidisperse run of before the size-class split of polydisperse runs: those columns are NaN
                if not _upgrade_bidisperse(d, fields, params):
                    return None, "another version's checkpoint (other time-series columns)"
            return SimState.from_dict(d), ""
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


def _job_attrs(params: SimParams, units: str, long_name: str) -> dict:
    """A job variable's attributes: at stress 0 and inf the force unit is 6 pi a_S^2 sigma
    (there is no F0), so units built on F0 are given in that of the imposed stress."""
    return var_attrs(at_limit_units(units) if params.limit else units, long_name)


def job_dataset(params: SimParams, state: SimState, solver_name: str) -> xr.Dataset:
    """The per-job dataset: steady-state summary, time series, parameters."""
    summ = summarize(params, state)
    data = {}
    for name, (units, long_name) in SUMMARY_VARS.items():
        data[name] = ((), float(summ[name]), _job_attrs(params, units, long_name))
    data["status"] = ((), state.status, {"long_name": "job status: ok or jammed"})
    S = state.samples
    for k, name in enumerate(SAMPLE_FIELDS):
        units, long_name = SERIES_VARS[name]
        data[f"ts_{name}"] = (("sample",), S[:, k] if len(S) else np.zeros(0), _job_attrs(params, units, long_name))
    data["final_pos"] = (("particle", "xyz"), state.pos.copy(),
                         var_attrs("a_S", "final particle positions in [0, L)^3"))
    data["radius"] = (("particle",), state.radius.copy(), var_attrs("a_S", "particle radius"))
    if params.psd is None:
        data["species"] = (("particle",), state.species.astype(np.int8),
                           {"units": "1", "long_name": "species: 0 small, 1 large",
                            "flag_values": np.array([0, 1], np.int8), "flag_meanings": "small large"})
    else:
        data["species"] = (("particle",), state.species.astype(np.int16),
                           {"units": "1", "long_name": "species: index of the particle's radius among the "
                                                      "distinct radii drawn, from the finest"})
        data["size_class"] = (("particle",), state.size_class.astype(np.int8),
                              {"units": "1", "long_name": "size class of the stress split: thirds of the solids "
                                                          "volume, fine to coarse",
                               "flag_values": np.array([0, 1, 2], np.int8),
                               "flag_meanings": "fine_third medium_third coarse_third"})
    ds = xr.Dataset(data, coords={"sample": np.arange(len(S), dtype=np.int32)})
    ds["sample"].attrs.update({"units": "1", "long_name": "index of the strain interval (output_interval)"})
    ds = ds.set_coords(SERIES_COORD)  # the strain of each sample labels the time series
    version = code_version()
    ds.attrs.update(cf_header(job_title(params),
                              "particle simulation: lubrication + critical-load-model frictional contacts under "
                              "imposed shear stress in a Lees-Edwards box"))
    what = (f"PSD {params.psd.name}" if params.psd is not None
            else f"delta {params.delta:g}, alpha {params.alpha:g}")
    add_history(ds.attrs, f"simulated {what}, phi {params.phi:g}, "
                          f"stress {params.stress:g}, seed {params.seed} to strain {state.strain:.4g} "
                          f"({state.status})")
    if params.psd is not None:
        ds.attrs.update({
            "psd_name": params.psd.name,
            "psd_a_s": params.psd.a_s,
            "psd_length_unit": params.psd.length_unit,
            "psd_note": "polydisperse: radii drawn from the PSD in params_json (class radii in a_S, the small "
                        "radius of its equivalent bidisperse mixture, psd_a_s psd_length_unit); realised moments "
                        "in radius_moment_1..3 and volume_mean_radius; delta and alpha are those of the "
                        "equivalent bidisperse mixture; the per-class split is over size_class",
        })
    ds.attrs.update({
        "status": state.status,
        "params_json": params.model_dump_json(),
        "code_version": version,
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


def job_title(params) -> str:
    """The global title of a job file (its kind for ``ownership.netcdf_kind``, then what it holds)."""
    kind = "a polydisperse suspension (a PSD)" if params.psd is not None else "a bidisperse suspension"
    return f"susp simulation job: stress-controlled LF-DEM of {kind}"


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
        ds = upgrade_dataset(ds.load())
    if SERIES_COORD in ds.data_vars:  # a file from before the strain was the series' coordinate
        ds = ds.set_coords(SERIES_COORD)
    params = params_from_json(ds.attrs["params_json"])
    n = ds.sizes.get("sample", 0)
    # a series the file predates (an observable added since) is NaN
    samples = (np.column_stack([ds[f"ts_{name}"].values if f"ts_{name}" in ds.variables else np.full(n, np.nan)
                                for name in SAMPLE_FIELDS]) if n
               else np.zeros((0, len(SAMPLE_FIELDS))))
    psd_kw = ({"size_class": ds["size_class"].values.astype(np.int64), "size_classes": "FMC"}
              if params.psd is not None else {})
    state = SimState(pos=ds["final_pos"].values, radius=ds["radius"].values, species=ds["species"].values,
                     **psd_kw,
                     L=float(ds.attrs["box_length"]), strain=float(ds["strain_reached"]), step=int(ds["n_steps"]),
                     kn=float(ds["kn"]), samples=samples, max_overlap=float(ds["max_overlap"]),
                     status=str(np.asarray(ds["status"].values).item()),
                     alpha_realized=float(ds["alpha_realized"]), phi_realized=float(ds["phi_realized"]),
                     wall_time=float(ds["wall_time"]),
                     # a final value, not in the series: NaN where the file predates it (jam_reason has it)
                     jam_creep_eta_r=float(ds["eta_r_creep"]) if "eta_r_creep" in ds else float("nan"))
    summ = summarize(params, state)
    changed = {}
    for name, (units, long_name) in SUMMARY_VARS.items():
        new = float(summ[name])
        if name not in ds:  # a file from before this variable existed
            ds[name] = ((), new, _job_attrs(params, units, long_name))
            changed[name] = (float("nan"), new)
            continue
        old = float(ds[name])
        if not (old == new or (np.isnan(old) and np.isnan(new))):
            ds[name] = ds[name].copy(data=new)
            changed[name] = (old, new)
    # a PSD job written by a build that titled every job bidisperse (the summary's units and
    # names come from params, so the title is the one label that could be stale)
    retitled = ds.attrs.get("title") != job_title(params)
    if retitled:
        ds.attrs["title"] = job_title(params)
        add_history(ds.attrs, "title corrected to what the job's parameters say it holds")
    if changed:
        ds.attrs["summary_code_version"] = code_version()
        add_history(ds.attrs, "steady-state summary recomputed from the time series (" +
                    ", ".join(sorted(changed)) + ")")
    if changed or retitled:
        write_dataset(ds, path)
    return changed


def write_dataset(ds: xr.Dataset, path: Path) -> None:
    """Write a job file (atomically, CF-1.8: :func:`susp_cli.io.netcdf.write_netcdf`)."""
    write_netcdf(ds, path)


def _trim_snapshots(path: Path, strain: float) -> None:
    """Keep only frames up to ``strain`` (frames past a checkpoint are redone on resume)."""
    from susp_cli.io.xyz import read_extxyz, write_extxyz

    if not path.exists():
        return
    frames = [f for f in read_extxyz(path) if f["strain"] <= strain + 1e-12]
    if not frames:
        path.unlink()
        return
    with atomic_path(path) as tmp:
        for f in frames:
            write_extxyz(tmp, f["pos"], f["radius"], f["L"], f["strain"], f["le_offset"],
                         f["is_large"].astype(int), append=True, extra={"time": f["info"].get("time", 0.0)})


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
    ds = job_dataset(params, final, sim.solver.provenance)
    if sim.jam_reason:
        ds.attrs["jam_reason"] = sim.jam_reason
    if sim.image_note:
        ds.attrs["minimum_image_note"] = sim.image_note
    write_dataset(ds, output)
    if ck is not None and ck.exists():
        ck.unlink()
    return ds
