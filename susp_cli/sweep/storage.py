"""Per-job storage and the combined ``results.nc`` of a campaign.

Layout of an output folder (``runs/<name>/`` by default)::

    jobs/<job_id>.nc           finished job (written atomically by the engine's run_job)
    jobs/<job_id>.ckpt         checkpoint of an unfinished job (the engine continues from it)
    jobs/<job_id>.xyz          configuration snapshots, when run.snapshot_interval is set
    jobs/<job_id>.failed.json  the error and traceback of a job that raised (removed once it succeeds)
    results.nc                 the campaign's grid (susp_cli.schema), rebuilt from jobs/
    run.log                    what happened, with tracebacks of failed jobs
    susp-run.lock              the lock of the runner working on this folder

Every file is written to a temporary file in the same folder and renamed over
its final name, so a killed writer leaves the old file or the new one, never a
half-written one.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import socket
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from typing import TYPE_CHECKING


if TYPE_CHECKING:  # the heavy imports stay out of the workers, which only record failures from here
    import xarray as xr

    from susp_cli.spec import SweepSpec
    from susp_cli.sweep.grid import Job

RESULTS_NAME = "results.nc"
LOG_NAME = "run.log"
JOBS_DIR = "jobs"
from susp_cli.atomic import TMP_PREFIX, atomic_path, atomic_write_text  # noqa: F401  (re-exported)
from susp_cli.provenance import LIBRARIES, code_version, library_versions  # noqa: F401  (re-exported)


def atomic_to_netcdf(ds: "xr.Dataset", path: str | Path) -> None:
    """Write ``ds`` to NetCDF at ``path`` atomically and in CF form (:func:`susp_cli.io.netcdf.write_netcdf`)."""
    from susp_cli.io.netcdf import write_netcdf

    write_netcdf(ds, path)


def remove_stale_temporaries(folder: Path, older_than_s: float = 0.0, pattern: str = f"{TMP_PREFIX}*") -> int:
    """Delete temporary files (``pattern``) a killed writer left behind; return how many."""
    n = 0
    now = time.time()
    for p in folder.glob(pattern):
        with contextlib.suppress(OSError):
            if now - p.stat().st_mtime >= older_than_s:
                p.unlink()
                n += 1
    return n


# ----------------------------------------------------------------------------- per-job files


@dataclass(frozen=True)
class JobPaths:
    """Where one job's files live."""

    output: Path
    checkpoint: Path
    snapshots: Path
    failure: Path


class CampaignDir:
    """The output folder of a campaign."""

    def __init__(self, root: str | Path):
        self.root = Path(root).absolute()
        self.jobs = self.root / JOBS_DIR
        self.results = self.root / RESULTS_NAME
        self.log = self.root / LOG_NAME

    def create(self) -> None:
        self.jobs.mkdir(parents=True, exist_ok=True)

    def paths(self, job_id: str) -> JobPaths:
        return JobPaths(output=self.jobs / f"{job_id}.nc", checkpoint=self.jobs / f"{job_id}.ckpt",
                        snapshots=self.jobs / f"{job_id}.xyz", failure=self.jobs / f"{job_id}.failed.json")

    def state(self, job: Job) -> str:
        """``done``, ``checkpoint``, ``failed`` (will be retried) or ``todo``, from the files alone.

        A job file only ever appears complete (atomic rename), so its
        existence means the job finished.
        """
        p = self.paths(job.job_id)
        if p.output.exists():
            return "done"
        if p.checkpoint.exists():
            return "checkpoint"
        if p.failure.exists():
            return "failed"
        return "todo"

    def checkpoint_progress(self, job_id: str) -> tuple[float, float] | None:
        """(strain [1] reached, wall time [s] spent so far) of the job's
        checkpoint, read without loading its state (the job resumes there);
        None without a readable checkpoint."""
        import numpy as np

        try:
            with np.load(self.paths(job_id).checkpoint, allow_pickle=False) as z:
                strain, wall = float(z["strain"]), float(z["wall_time"])
        except (OSError, KeyError, ValueError, EOFError):
            return None
        if not (math.isfinite(strain) and strain >= 0):
            return None
        return strain, wall if math.isfinite(wall) and wall >= 0 else math.nan

    def foreign_job_files(self, job_ids) -> list[Path]:
        """Finished job files (``jobs/<id>.nc``) whose id is none of ``job_ids``.

        A job's id hashes every parameter it was run with, so such a file is
        a job of another spec, or of one the spec no longer expands to (a
        default changed since, and the spec does not pin the old value).
        ``results.nc`` leaves it out.
        """
        ids = set(job_ids)
        if not self.jobs.is_dir():
            return []
        return sorted(f for f in self.jobs.glob("*.nc") if not f.name.startswith(".") and f.stem not in ids)


def write_failure(path: str | Path, error: str, traceback_text: str, *, job_id: str, point: dict,
                  params_json: str, **extra) -> None:
    """Record a failed job (its error line, traceback and parameters) atomically as JSON."""
    record = {"job_id": job_id, "error": error, "traceback": traceback_text,
              "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "host": socket.gethostname(), "pid": os.getpid(),
              "point": point, "params": json.loads(params_json)}
    record.update(extra)
    atomic_write_text(path, json.dumps(record, indent=1))


def read_failure(path: str | Path) -> dict | None:
    """The failure record of a job, or None if there is none (or it cannot be read)."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


@dataclass
class JobSummary:
    """What the combine step takes from a finished job file."""

    status: str
    values: dict[str, float]
    code_version: str | None


class JobFileError(Exception):
    """A job file that cannot be read or does not belong to its job."""


def read_job_summary(path: str | Path, expected_id: str | None = None) -> JobSummary:
    """Read the status and the steady-state scalars of one job file.

    Raises JobFileError if the file is unreadable, or if its ``params_json``
    hashes to another id than ``expected_id``.
    """
    import numpy as np
    import xarray as xr

    from susp_cli.schema import SUMMARY_VARS, upgrade_dataset
    from susp_cli.sim.params import params_from_json
    from susp_cli.sweep.grid import job_id

    try:
        with xr.open_dataset(path, cache=False) as raw:
            ds = upgrade_dataset(raw)
            attrs = dict(ds.attrs)
            if "status" in ds.variables:
                status = str(np.asarray(ds["status"].values).item())
            else:
                status = str(attrs.get("status", ""))
            values = {}
            for name in SUMMARY_VARS:
                if name in ds.variables and ds[name].ndim == 0:
                    values[name] = float(ds[name].values)
    except (OSError, ValueError, RuntimeError, KeyError) as exc:
        raise JobFileError(f"{path}: cannot be read ({exc})") from exc
    if status not in ("ok", "jammed"):
        raise JobFileError(f"{path}: status {status!r} is neither 'ok' nor 'jammed'")
    if expected_id is not None:
        pj = attrs.get("params_json")
        try:
            got = job_id(params_from_json(pj)) if pj else None
        except ValueError:
            got = None
        if got != expected_id:
            raise JobFileError(f"{path}: its params_json does not hash to job id {expected_id}")
    if "n_particles" not in values or "n_large" not in values:
        _composition_from_params(values, attrs.get("params_json"))
    return JobSummary(status=status, values=values, code_version=attrs.get("code_version"))


def _composition_from_params(values: dict, params_json: str | None) -> None:
    """N and the number of large spheres of a job file written before they were
    summary variables: both follow exactly from its parameters (the packing
    draws species_counts)."""
    from susp_cli.sim.composition import species_counts
    from susp_cli.sim.params import params_from_json

    try:
        p = params_from_json(params_json)
    except (TypeError, ValueError):
        return
    values.setdefault("n_particles", float(p.n_particles))
    if p.psd is None:
        values.setdefault("n_large", float(species_counts(p.n_particles, p.alpha, p.delta)[1]))


# ----------------------------------------------------------------------------- reuse


def reusable_jobs(jobs: "list[Job]", campdir: CampaignDir, sources: "list[CampaignDir]",
                  cache: "SummaryCache | None" = None) -> tuple[dict[str, Path], list[str]]:
    """Finished job files of other campaign folders that are jobs of this one.

    A job whose id has no job file (nor checkpoint) here takes the first
    source holding ``jobs/<id>.nc`` that reads as a finished job (ok or
    jammed) whose ``params_json`` hashes to that id: the same parameters and
    seed, so the same simulation.  Returns ``{job id: source file}`` and one
    line per source file that has the name but cannot serve (unreadable, or
    another job's parameters).
    """
    cache = cache if cache is not None else SummaryCache()
    found: dict[str, Path] = {}
    refused: list[str] = []
    for job in jobs:
        if campdir.state(job) not in ("todo", "failed"):
            continue  # finished here, or part-way here (its checkpoint continues)
        for src in sources:
            path = src.paths(job.job_id).output
            if not path.exists():
                continue
            try:
                cache.get(path, job.job_id)
            except (JobFileError, OSError) as exc:
                refused.append(f"not reused: {exc}")
                continue
            found[job.job_id] = path
            break
    return found, refused


def reuse_jobs(found: dict[str, Path], campdir: CampaignDir) -> int:
    """Copy the job files of :func:`reusable_jobs` into this folder's ``jobs/``
    (atomically; a job file already here is never replaced); return how many."""
    import shutil

    n = 0
    for jid, src in found.items():
        target = campdir.paths(jid).output
        if target.exists():
            continue
        with atomic_path(target) as tmp:
            shutil.copyfile(src, tmp)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(campdir.paths(jid).failure)  # this job's earlier failure here is history now
        n += 1
    return n


# ----------------------------------------------------------------------------- combine


class SummaryCache:
    """Job summaries read once per file version (keyed by path, size and mtime)."""

    def __init__(self):
        self._cache: dict[str, tuple[tuple, JobSummary]] = {}

    def get(self, path: Path, expected_id: str) -> JobSummary:
        st = path.stat()
        key = (st.st_size, st.st_mtime_ns)
        hit = self._cache.get(str(path))
        if hit is not None and hit[0] == key:
            return hit[1]
        summary = read_job_summary(path, expected_id)
        self._cache[str(path)] = (key, summary)
        return summary


def combine(spec: SweepSpec, spec_text: str, jobs: list[Job], campdir: CampaignDir,
            cache: SummaryCache | None = None, log=None, extra_attrs: dict | None = None,
            failed_now: dict[str, str] | None = None) -> "xr.Dataset":
    """Build ``results.nc`` from the job files and write it atomically; return the dataset.

    Each grid point gets ``ok`` / ``jammed`` (from its job file), ``failed``
    (a failure record and no job file, or listed in ``failed_now``: job id ->
    error of the jobs that failed in the running campaign, known even where
    their record could not be written) or ``missing``.  A job file that cannot
    be read is moved aside to ``<id>.nc.corrupt`` (so the next run redoes the
    job) and its point is ``missing``.
    """
    from susp_cli.sim.params import limit_of
    from susp_cli.schema import (F0_UNIT_VARS, NOT_IN_GRID, RATIO_OF, RATIO_VARS, RESULT_STRINGS, SUMMARY_VARS,
                                 add_history, empty_psd_results, empty_results, results_dims)

    cache = cache or SummaryCache()
    g = spec.grid
    if spec.is_psd:
        from susp_cli.sim.polydisperse import psd_summary

        ds = empty_psd_results([{"name": pt.name, **psd_summary(pt.distribution)} for pt in spec.psd_points],
                               g.phi, g.stress, list(g.realization_indices))
    else:
        ds = empty_results(g.delta, g.alpha, g.phi, g.stress, list(g.realization_indices))
    dims = results_dims(ds)

    def key(d, v):
        return str(v) if d == "psd" else int(v) if d == "realization" else float(v)

    index = {d: {key(d, v): i for i, v in enumerate(ds[d].values)} for d in dims}
    arrays = {name: ds[name].values for name in list(SUMMARY_VARS) + list(RATIO_VARS) + list(RESULT_STRINGS)}
    if spec.grid_blocks is not None:  # the union of the grids: a point is missing only if a job is there
        arrays["status"][...] = NOT_IN_GRID
    counts = {"ok": 0, "jammed": 0, "failed": 0, "missing": 0}
    failed: dict[str, str] = {}
    job_versions: set[str] = set()
    for job in jobs:
        pt = job.point
        idx = tuple(index[d][pt[d]] for d in dims)
        arrays["job_id"][idx] = job.job_id
        paths = campdir.paths(job.job_id)
        status = "missing"
        if paths.output.exists():
            try:
                summary = cache.get(paths.output, job.job_id)
            except (JobFileError, OSError) as exc:
                if log is not None:
                    log.warning("job %s: %s; moved aside, it will be rerun", job.job_id, exc)
                with contextlib.suppress(OSError):
                    os.replace(paths.output, paths.output.with_name(paths.output.name + ".corrupt"))
            else:
                status = summary.status
                for name, value in summary.values.items():
                    arrays[name][idx] = value
                # a run at stress 0 or inf has its stresses in units of sigma, there being no F0
                stress = float(pt["stress"])
                limit = limit_of(stress) is not None
                for ratio, of in RATIO_OF.items():
                    value = summary.values.get(of, math.nan)
                    arrays[ratio][idx] = value if limit else value / stress
                if limit:
                    for name in F0_UNIT_VARS:
                        arrays[name][idx] = math.nan
                if summary.code_version:
                    job_versions.add(summary.code_version)
                    arrays["code_version"][idx] = summary.code_version
        if status == "missing" and failed_now and job.job_id in failed_now:
            # failed in this run: known here even where its failure record could
            # not be written (permissions, a full disk)
            status = "failed"
            failed[job.job_id] = failed_now[job.job_id]
        elif status == "missing" and paths.failure.exists():
            status = "failed"
            rec = read_failure(paths.failure) or {}
            failed[job.job_id] = str(rec.get("error", "unknown error"))
        arrays["status"][idx] = status
        counts[status] += 1
    attrs = {
        "spec_name": spec.name,
        "spec_yaml": spec_text,
        "spec_json": spec.model_dump_json(),
        "code_version": code_version(),
        "job_code_versions": " ".join(sorted(job_versions)),
        "library_versions": json.dumps(library_versions()),
        "job_ids": " ".join(j.job_id for j in jobs),
        "failed_jobs": json.dumps(failed),
        "n_jobs": len(jobs),
        **{f"n_{k}": v for k, v in counts.items()},
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "host": socket.gethostname(),
        "jobs_folder": str(campdir.jobs),
        "command": " ".join(sys.argv),
    }
    if extra_attrs:
        attrs.update(extra_attrs)
    ds.attrs.update(attrs)
    add_history(ds.attrs, f"combined {counts['ok'] + counts['jammed']} of {len(jobs)} job files of campaign "
                          f"{spec.name} ({attrs['command']})")
    atomic_to_netcdf(ds, campdir.results)
    return ds
