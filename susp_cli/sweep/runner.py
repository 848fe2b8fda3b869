"""The campaign runner behind ``susp run``: resume, execute, record, combine.

:func:`run_campaign` takes the lock of the output folder, skips finished jobs,
submits the others (checkpointed ones first, then the costliest first, or in
the spec's order with ``execution.order: grid``) to one
executor (local pool or dask: the same code path), shows progress, records
failures with their tracebacks, and rebuilds ``results.nc`` from the job files
at the end (and every few minutes on the way).

Exit codes: 0 every job finished (ok or jammed); 1 some jobs failed; 130
interrupted with Ctrl-C (SIGINT); 143 stopped with SIGTERM (e.g. a Slurm time
limit).  After an interruption ``results.nc`` is still rebuilt from what
finished, and rerunning the same command continues.

Ctrl-C once: no new job starts; the running ones finish.  Ctrl-C twice (or
SIGTERM): the running ones are stopped now and continue from their last
checkpoint next time.
"""

from __future__ import annotations

import logging
import math
import signal
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from susp_cli.errors import InputError
from susp_cli.sim.composition import species_counts
from susp_cli.spec import SweepSpec
from susp_cli.sweep.cost import CostModel, describe_model, load_cost_model
from susp_cli.sweep.display import CampaignProgress, Display, fmt_duration, fmt_eta_r
from susp_cli.sweep.executors import (DaskExecutor, Executor, JobFn, JobTask, LocalPoolExecutor, WorkerLost,
                                      plan_local)
from susp_cli.sweep.grid import Job, expand
from susp_cli.sweep.lock import RunLock
from susp_cli.sweep.storage import (CampaignDir, JobFileError, SummaryCache, combine, remove_stale_temporaries,
                                    reusable_jobs, reuse_jobs, write_failure)

EXIT_OK, EXIT_FAILED, EXIT_SIGINT, EXIT_SIGTERM = 0, 1, 130, 143
COMBINE_EVERY_S = 300.0
MAX_LOST = 2  # a job whose worker dies this many times is recorded as failed


def default_output(spec: SweepSpec) -> Path:
    """``runs/<spec name>/`` in the current directory."""
    return Path("runs") / spec.name


def _task(job: Job, campdir: CampaignDir) -> JobTask:
    p = campdir.paths(job.job_id)
    return JobTask(job_id=job.job_id, params_json=job.params.model_dump_json(), point=job.point,
                   output=str(p.output), checkpoint=str(p.checkpoint),
                   snapshots=str(p.snapshots) if job.params.snapshot_interval else None, failure=str(p.failure))


def _logger(campdir: CampaignDir) -> tuple[logging.Logger, logging.Handler]:
    log = logging.getLogger(f"susp.run.{id(campdir)}")
    log.setLevel(logging.INFO)
    log.propagate = False
    handler = logging.FileHandler(campdir.log)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(handler)
    return log, handler


def _point_key(job: Job) -> tuple:
    """A job's state point and run size: realizations of one key cost about the same."""
    return (job.psd, job.delta, job.alpha, job.phi, job.stress, job.params.n_particles, job.params.strain)


@dataclass
class RunContext:
    """What one ``susp run`` works with, from taking the lock to the last combine.

    Built once by :func:`run_campaign` and handed down instead of a long row of
    positional arguments; the last two fields fill up as the run goes.
    """

    spec: SweepSpec
    spec_text: str
    campdir: CampaignDir
    log: logging.Logger
    console: Console
    workers: int | None                # local pool size (None: plan_local decides)
    threads: int | None                # numba/MKL threads per job
    cluster: DaskExecutor | None       # the dask executor, already connected, or None: the local pool
    job_fn: JobFn                      # runs one job (engine contract)
    poll_s: float                      # [s] between looks at the executor
    combine_every_s: float             # [s] between interim rebuilds of results.nc
    cost_csv: str | Path | None        # benchmark table of the cost model (None: the shipped one)
    run_jobs: bool = True              # False: --collect, only rebuild results.nc
    reuse_from: tuple[Path, ...] = ()  # other campaigns' folders whose finished jobs of this spec are copied in
    resummarize: bool = False          # recompute finished jobs' summaries first
    cache: SummaryCache = field(default_factory=SummaryCache)   # job summaries read so far
    failed_now: dict[str, str] = field(default_factory=dict)    # job id -> error, failed in this run

    def combine(self, jobs: list[Job]):
        """Rebuild results.nc from the job files (:func:`susp_cli.sweep.storage.combine`)."""
        return combine(self.spec, self.spec_text, jobs, self.campdir, self.cache, self.log,
                       failed_now=self.failed_now)


@dataclass
class _InFlight:
    """The jobs handed to an executor and not yet collected, with the live display."""

    executor: Executor
    pending: dict                      # executor handle -> Job
    queue: deque                       # jobs not yet submitted, in order
    started: set[str]                  # ids of the jobs that reported their start
    lost: dict[str, int]               # job id -> times its worker died under it
    state: CampaignProgress
    display: Display


@dataclass
class Plan:
    """The jobs of a spec and what the output folder already holds of them.

    ``measured``: wall times [s] of the finished (status ok) jobs in the
    folder.  They calibrate the estimate of the others: a job whose state
    point already ran in another realization costs the median of those runs;
    any other job costs the cost model (N and, with its state factor, the
    predicted eta_r and size ratio of the point) times the median ratio of
    measured to modelled time over the finished jobs.
    """

    jobs: list[Job]
    states: dict[str, str]      # job id -> done / checkpoint / failed / todo
    cost: CostModel
    measured: dict[str, float] = field(default_factory=dict)
    order: str = "cost"         # spec's execution.order: "cost" (costliest first), "grid" or "realization"
    # wall times [s] of the folder's jammed jobs: a point that jammed in one realization
    # costs what that run took in the others (they stop early too); not in the scale,
    # which compares flowing runs with the model's flowing cost
    jammed: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        by_id = {j.job_id: j for j in self.jobs}
        ratios, walls = [], {}
        for jid, wall in self.measured.items():
            job = by_id[jid]
            ratios.append(wall / self._model(job))
            walls.setdefault(_point_key(job), []).append(wall)
        for jid, wall in self.jammed.items():
            walls.setdefault(_point_key(by_id[jid]), []).append(wall)
        self.scale = float(np.median(ratios)) if ratios else 1.0
        self.by_point = {k: float(np.median(v)) for k, v in walls.items()}

    def _model(self, job: Job) -> float:
        return self.cost.job_seconds(job.params.n_particles, job.params.strain, job.params.disp_max,
                                     (job.delta, job.alpha, job.phi, job.stress))

    def seconds(self, job: Job) -> float:
        """Estimated wall time [s] of ``job`` (see the class docstring)."""
        same = self.by_point.get(_point_key(job))
        return same if same is not None else self._model(job) * self.scale

    def describe_cost(self) -> str:
        if not self.measured:
            return describe_model(self.cost)
        return (f"{describe_model(self.cost)}, calibrated by the {len(self.measured)} finished job(s) in this folder "
                f"(x{self.scale:.3g}; a point that ran in another realization costs what that run took)")

    def to_run(self) -> list[Job]:
        """Unfinished jobs: checkpointed ones first (they are part-way), then the
        costliest first, or in the spec's order with ``order="grid"``, or realization by
        realization in the spec's order with ``order="realization"``."""
        todo = [j for j in self.jobs if self.states[j.job_id] != "done"]
        # self.jobs is in spec order and sorted() is stable: "grid" keeps it, "realization" keeps it
        # within each realization
        then = {"grid": lambda j: 0, "realization": lambda j: j.realization,
                "cost": lambda j: -self.seconds(j)}[self.order]
        return sorted(todo, key=lambda j: (self.states[j.job_id] != "checkpoint", then(j)))


def _finished_walls(campdir: CampaignDir, jobs: list[Job], states: dict[str, str],
                    cache: SummaryCache) -> tuple[dict[str, float], dict[str, float]]:
    """Wall times [s] of the folder's finished jobs, flowing and jammed; a job
    whose file cannot be read is set back to "todo" in ``states`` (``cache``
    keeps what was read for the combine step)."""
    out, jammed = {}, {}
    for job in jobs:
        if states[job.job_id] != "done":
            continue
        try:
            summary = cache.get(campdir.paths(job.job_id).output, job.job_id)
        except (JobFileError, OSError):
            # unreadable (cut short, corrupted): not done; the run redoes it now
            # (the combine step moves the file aside)
            states[job.job_id] = "todo"
            continue
        wall = summary.values.get("wall_time", math.nan)
        if summary.status in ("ok", "jammed") and math.isfinite(wall) and wall > 0:
            (out if summary.status == "ok" else jammed)[job.job_id] = wall
    return out, jammed


def plan(spec: SweepSpec, output: str | Path, cost_csv: str | Path | None = None,
         cache: SummaryCache | None = None) -> Plan:
    """Expand the spec and look at the output folder: job states from the file
    names, wall times from the finished job files (for the cost estimate),
    read through ``cache`` so that the combine step does not read them again."""
    campdir = CampaignDir(output)
    jobs = expand(spec)
    states = {j.job_id: campdir.state(j) for j in jobs}
    walls, jammed = _finished_walls(campdir, jobs, states, cache if cache is not None else SummaryCache())
    return Plan(jobs, states, load_cost_model(cost_csv), walls, order=spec.execution.order, jammed=jammed)


# ----------------------------------------------------------------------------- dry run


DRY_RUN_ROWS = 200  # jobs listed one by one by --dry-run (rendering 1e5 rows takes minutes)


def dry_run(spec: SweepSpec, output: str | Path, *, workers: int | None = None, scheduler: str | None = None,
            console: Console | None = None, cost_csv: str | Path | None = None,
            reuse_from: tuple[Path, ...] = ()) -> int:
    """Print the jobs, which are done, and the cost estimate; start nothing, write nothing
    (jobs that ``reuse_from`` would serve are listed as such, not estimated)."""
    console = console or Console(highlight=False)
    workers, scheduler = resolve_execution(spec, workers, scheduler)
    # what the real run would refuse, the dry run refuses too
    check_results_owner(output, spec)
    p = plan(spec, output, cost_csv)
    reused, refused = reusable_jobs(p.jobs, CampaignDir(output), [CampaignDir(d) for d in reuse_from])
    table = Table(title=f"{spec.name}: {len(p.jobs)} jobs -> {output}", title_justify="left")
    # a campaign over PSDs: the PSD's name, then its equivalent bidisperse delta and alpha
    comp = ("psd", "delta_eq", "alpha_eq") if spec.is_psd else ("delta", "alpha")
    sizes = ("N",) if spec.is_psd else ("N", "large")  # large: the box's large spheres (species_counts)
    for col in ("start", "job id", *comp, "phi", "stress", "r", "seed", *sizes, "state", "estimate"):
        table.add_column(col, justify="right" if col not in ("job id", "state", "psd") else "left")
    # in the order the runner starts them (execution.order), the finished ones after
    todo = [j for j in p.to_run() if j.job_id not in reused]
    start = {j.job_id: k for k, j in enumerate(todo, 1)}
    ordered = todo + [j for j in p.jobs if j.job_id not in start]
    shown = ordered[:DRY_RUN_ROWS]
    table.caption = "in the order they start, finished jobs last"
    if len(shown) < len(p.jobs):
        table.caption += (f"; the first {len(shown)} of {len(p.jobs)} jobs (the counts and the estimate below "
                          "cover them all)")
    # a checkpointed job resumes part-way: its label says where, and only the strain left
    # counts (the share of its estimate, as the live ETA counts a resumed job)
    campdir = CampaignDir(output)
    resume_at = {j.job_id: got for j in todo if p.states[j.job_id] == "checkpoint"
                 and (got := campdir.checkpoint_progress(j.job_id)) is not None}

    def left_s(j: Job) -> float:
        got = resume_at.get(j.job_id)
        share = 1.0 if got is None else max(0.0, 1.0 - got[0] / j.params.strain)
        return p.seconds(j) * share

    for j in shown:
        state = p.states[j.job_id]
        label = {"done": "done", "checkpoint": "resume (checkpoint)", "failed": "retry (failed before)",
                 "todo": "to run"}[state]
        if (got := resume_at.get(j.job_id)) is not None:
            label = f"resume at strain {got[0]:.3g}" + (f", {fmt_duration(got[1])} in" if math.isfinite(got[1]) else "")
        if j.job_id in reused:
            state, label = "done", f"copy from {reused[j.job_id].parent.parent}"
        est = "-" if state == "done" else fmt_duration(left_s(j))
        cells = ((j.psd, f"{j.delta:.4g}", f"{j.alpha:.4g}") if spec.is_psd else (f"{j.delta:g}", f"{j.alpha:g}"))
        n = (str(j.params.n_particles),) if spec.is_psd else (
            str(j.params.n_particles), str(species_counts(j.params.n_particles, j.alpha, j.delta)[1]))
        table.add_row(str(start.get(j.job_id, "-")), j.job_id, *cells, f"{j.phi:g}", f"{j.stress:g}",
                      str(j.realization), str(j.params.seed), *n, label, est)
    console.print(table)
    states = {jid: "copy" if jid in reused else v for jid, v in p.states.items()}
    counts = {s: sum(1 for v in states.values() if v == s) for s in ("done", "copy", "checkpoint", "failed", "todo")}
    cpu = sum(left_s(j) for j in todo)
    console.print(f"done: {counts['done']}, "
                  + (f"to copy from --reuse-from: {counts['copy']}, " if reuse_from else "")
                  + f"to resume from a checkpoint: {counts['checkpoint']}, "
                  f"to retry (failed): {counts['failed']}, to run: {counts['todo']}")
    for line in refused:
        console.print(line, markup=False)
    console.print(f"cost model: {p.describe_cost()}")
    console.print("start order: checkpointed jobs, then " + {
        "grid": "the spec's order (execution.order: grid)",
        "realization": "realization 0 of every point in the spec's order, then realization 1, ... "
                       "(execution.order: realization)",
        "cost": "the costliest first (execution.order: cost)"}[p.order])
    if not todo:
        console.print("nothing to run: every job is done (susp run rebuilds results.nc)")
    elif scheduler:
        console.print(f"estimate: {fmt_duration(cpu)} of job time in total ({cpu / 3600:.1f} job-hours at the "
                      f"benchmark's threads per job), spread over the workers of {scheduler}")
    else:
        w, t, notes = plan_local(len(todo), workers, spec.execution.threads_per_worker)
        longest = max(left_s(j) for j in todo)
        wall = max(cpu / w, longest)  # costliest-first scheduling is within this bound plus one job
        console.print(f"estimate: {fmt_duration(cpu)} of job time ({cpu / 3600:.3g} job-hours); about "
                      f"{fmt_duration(wall)} on {w} worker(s) x "
                      f"{t} thread(s)" + (f" ({'; '.join(notes)})" if notes else ""))
    return EXIT_OK


# ----------------------------------------------------------------------------- the run


class _Signals:
    """SIGINT: level 1 then 2; SIGTERM: level 2. Installed only in the main thread."""

    def __init__(self):
        self.level = 0
        self.code = EXIT_OK
        self._old = {}

    def _handler(self, signum, frame):  # noqa: ARG002
        if signum == signal.SIGTERM:
            self.level, self.code = 2, EXIT_SIGTERM
        else:
            self.level = min(2, self.level + 1)
            self.code = self.code or EXIT_SIGINT

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


def resolve_execution(spec: SweepSpec, workers: int | None, scheduler: str | None) -> tuple[int | None, str | None]:
    """Workers and scheduler from the command line, else from the spec.

    A scheduler wins over workers; ``--workers`` alone means the local pool,
    even if the spec names a scheduler.
    """
    if scheduler:
        return None, scheduler
    if workers is not None:
        return workers, None
    return spec.execution.workers, spec.execution.scheduler


def make_executor(n_jobs: int, *, workers: int | None, threads: int | None, scheduler: str | None,
                  job_fn: JobFn) -> tuple[Executor, list[str]]:
    """The executor for this run: a dask Client if a scheduler is given, else the local pool."""
    if scheduler:
        return DaskExecutor(scheduler, job_fn=job_fn, threads=threads), []
    w, t, notes = plan_local(n_jobs, workers, threads)
    return LocalPoolExecutor(w, t, job_fn=job_fn), notes


def check_results_owner(output: str | Path, spec: SweepSpec) -> None:
    """Refuse a folder whose results.nc another campaign (another spec name) or
    another program wrote: ``susp run`` would replace it.  ``output`` as the user gave it."""
    import xarray as xr

    option = "--output" if Path(output) != default_output(spec) else "output folder"
    path = CampaignDir(output).results
    if not path.exists():
        return
    try:
        with xr.open_dataset(path) as ds:
            owner = ds.attrs.get("spec_name") if ds.attrs.get("schema") == "susp-results-1" else None
    except Exception:  # noqa: BLE001 - any unreadable file is not ours to replace
        owner = None
    if owner is None:
        raise InputError(f"{option} = {output}: holds a {path.name} that susp run did not write; "
                         "refusing to replace it: choose another folder")
    if owner != spec.name:
        raise InputError(f"{option} = {output}: holds the results.nc of campaign {owner!r}, not "
                         f"{spec.name!r}; refusing to replace it: choose another folder")


def run_campaign(spec: SweepSpec, spec_text: str, output: str | Path | None = None, *,
                 workers: int | None = None, scheduler: str | None = None, job_fn: JobFn | None = None,
                 console: Console | None = None, poll_s: float = 0.1,
                 combine_every_s: float = COMBINE_EVERY_S, cost_csv: str | Path | None = None,
                 run_jobs: bool = True, resummarize: bool = False, reuse_from: tuple[Path, ...] = ()) -> int:
    """Run (or continue) the campaign of ``spec`` in ``output``; return the exit code.

    ``workers``/``scheduler`` override ``spec.execution`` (see
    :func:`resolve_execution`); ``job_fn`` (a callable or 'module:attr',
    default the engine's run_job) runs one job with the engine contract's
    signature.  ``run_jobs=False`` (``--collect``) runs nothing and only
    rebuilds ``results.nc`` from the job files already in the folder;
    ``resummarize`` first recomputes each finished job file's summary from
    its time series (:func:`susp_cli.jobrun.refresh_summary`).  ``reuse_from``:
    other campaigns' output folders; a job of this spec that is finished
    there and has no file here is copied in (:func:`susp_cli.sweep.storage.reusable_jobs`)
    instead of run.
    """
    from susp_cli.sweep import executors

    console = console or Console(highlight=False)
    output = Path(output) if output is not None else default_output(spec)
    option = "--scheduler" if scheduler else "execution.scheduler"
    workers, scheduler = resolve_execution(spec, workers, scheduler)
    job_fn = job_fn if job_fn is not None else executors.DEFAULT_JOB_FN  # looked up now: tests may swap it
    threads = spec.execution.threads_per_worker
    campdir = CampaignDir(output)
    check_results_owner(output, spec)
    # Reach the cluster before touching the folder: a wrong address writes nothing.
    cluster = DaskExecutor(scheduler, job_fn=job_fn, threads=threads, option=option) \
        if scheduler and run_jobs else None
    try:
        with RunLock(campdir.root, spec.name) as lock:
            campdir.create()
            log, handler = _logger(campdir)
            ctx = RunContext(spec, spec_text, campdir, log, console, workers=workers, threads=threads,
                             cluster=cluster, job_fn=job_fn, poll_s=poll_s, combine_every_s=combine_every_s,
                             cost_csv=cost_csv, run_jobs=run_jobs, resummarize=resummarize,
                             reuse_from=tuple(Path(d) for d in reuse_from))
            try:
                return _run_locked(ctx, lock)
            finally:
                log.removeHandler(handler)
                handler.close()
    finally:
        if cluster is not None:
            cluster.close()


def _run_locked(ctx: RunContext, lock: RunLock) -> int:
    spec, campdir, log, console = ctx.spec, ctx.campdir, ctx.log, ctx.console
    if lock.took_over:
        msg = (f"took over the lock of a runner that is gone (pid {lock.took_over.get('pid')} on "
               f"{lock.took_over.get('host')})")
        log.warning(msg)
        console.print(msg, markup=False)
    remove_stale_temporaries(campdir.root, older_than_s=60)
    remove_stale_temporaries(campdir.jobs, older_than_s=60)
    # the engine's own temporaries ('.<name>.*.tmp'); an hour old is surely from a dead writer
    remove_stale_temporaries(campdir.jobs, older_than_s=3600, pattern=".*.tmp")
    if ctx.reuse_from:
        found, refused = reusable_jobs(expand(spec), campdir, [CampaignDir(d) for d in ctx.reuse_from], ctx.cache)
        n = reuse_jobs(found, campdir)
        for line in refused:
            log.warning(line)
            console.print(line, markup=False)
        for jid, src in found.items():
            log.info("job %s: finished in %s, copied in (not run)", jid, src)
        msg = f"{spec.name}: {n} finished job(s) copied from {', '.join(map(str, ctx.reuse_from))}"
        log.info(msg)
        console.print(msg, markup=False)
    p = plan(spec, campdir.root, ctx.cost_csv, ctx.cache)
    todo = p.to_run()
    n_done = sum(1 for s in p.states.values() if s == "done")
    n_ckpt = sum(1 for s in p.states.values() if s == "checkpoint")
    log.info("campaign %s: %d jobs, %d done, %d to run (%d from checkpoints), output %s",
             spec.name, len(p.jobs), n_done, len(todo), n_ckpt, campdir.root)
    foreign = campdir.foreign_job_files(j.job_id for j in p.jobs)
    if foreign:
        msg = (f"{spec.name}: {len(foreign)} job file(s) in {campdir.jobs} are not jobs of this spec "
               f"(e.g. {foreign[0].name}: run with other parameters, or with a default the spec does not "
               "pin; `susp show` that file lists them): left out of results.nc")
        log.warning(msg)
        console.print(msg, markup=False)
    if ctx.resummarize:
        _resummarize(p, campdir, log, console)
        ctx.cache = SummaryCache()  # the job files were rewritten: read them afresh
    signals = _Signals()
    interrupted_msg = None
    with signals:
        if todo and not ctx.run_jobs:
            console.print(f"{spec.name}: collecting {n_done} finished of {len(p.jobs)} jobs, running none; "
                          f"rebuilding {campdir.results}", markup=False)
            log.info("collect: %d of %d jobs done, none run", n_done, len(p.jobs))
        elif todo:
            executor, notes = (ctx.cluster, []) if ctx.cluster is not None else \
                make_executor(len(todo), workers=ctx.workers, threads=ctx.threads, scheduler=None,
                              job_fn=ctx.job_fn)
            interrupted_msg = _execute(ctx, p, todo, signals, executor, notes)
        else:
            console.print(f"{spec.name}: all {len(p.jobs)} jobs are done; rebuilding {campdir.results}",
                          markup=False)
        ds = ctx.combine(p.jobs)
    counts = {k: int(ds.attrs[f"n_{k}"]) for k in ("ok", "jammed", "failed", "missing")}
    log.info("wrote %s: %s", campdir.results, counts)
    console.print(f"results: {campdir.results}  (ok {counts['ok']}, jammed {counts['jammed']}, "
                  f"failed {counts['failed']}, missing {counts['missing']})", markup=False)
    if counts["failed"]:
        console.print(f"{counts['failed']} job(s) failed: tracebacks in {campdir.log} and "
                      f"{campdir.jobs}/<job id>.failed.json; rerun the same command to retry them", markup=False)
    if signals.code:
        console.print(interrupted_msg or "interrupted", markup=False)
        log.info("interrupted (exit code %d)", signals.code)
        return signals.code
    return EXIT_FAILED if counts["failed"] else EXIT_OK


def _resummarize(p: Plan, campdir: CampaignDir, log, console: Console) -> None:
    """Recompute the summary of every finished job file of the plan from its time series."""
    from susp_cli.jobrun import refresh_summary

    n_changed = n_failed = 0
    done = [j for j in p.jobs if p.states[j.job_id] == "done"]
    for job in done:
        try:
            changed = refresh_summary(campdir.paths(job.job_id).output)
        except (OSError, KeyError, ValueError) as exc:
            n_failed += 1
            log.warning("job %s: summary not recomputed (%s)", job.job_id, exc)
            continue
        if changed:
            n_changed += 1
            log.info("job %s: summary recomputed: %s", job.job_id,
                     ", ".join(f"{k} {a:.4g} -> {b:.4g}" for k, (a, b) in sorted(changed.items())))
    msg = (f"resummarize: {len(done)} finished job(s), {n_changed} rewritten "
           f"with changed values, {len(done) - n_changed - n_failed} unchanged"
           + (f", {n_failed} unreadable (see {campdir.log})" if n_failed else ""))
    console.print(msg, markup=False)
    log.info(msg)


def progress_state(p: Plan, todo: list[Job]) -> CampaignProgress:
    """The progress (counts, ETA) of a run of the jobs ``todo`` of plan ``p``: each job's
    estimate from the plan, and the folder's finished flowing jobs as the ETA
    calibration's prior (``CampaignProgress.prior_s``)."""
    return CampaignProgress(jobs={j.job_id: j for j in p.jobs}, cost={j.job_id: p.seconds(j) for j in todo},
                            total=len(p.jobs), already_done=len(p.jobs) - len(todo),
                            to_run=[j.job_id for j in todo], prior_s=float(sum(p.measured.values())))


def _execute(ctx: RunContext, p: Plan, todo: list[Job], signals: _Signals, executor: Executor,
             notes: list[str]) -> str | None:
    """Submit the jobs ``todo`` of plan ``p`` to ``executor`` and follow them; return a
    message if interrupted.  ``ctx.failed_now`` collects the jobs that failed in this run
    (job id -> error), so that they count as failed even where their failure record
    could not be written."""
    campdir, log, console, cache, failed_now = ctx.campdir, ctx.log, ctx.console, ctx.cache, ctx.failed_now
    jobs_by_id = {j.job_id: j for j in p.jobs}
    for n in notes:
        log.warning(n)
        console.print(f"note: {n}", markup=False)
    state = progress_state(p, todo)
    started: set[str] = set()
    lost: dict[str, int] = {}
    pending: dict = {}
    message = None
    desc = executor.describe()
    log.info("executor: %s", desc)
    console.print(f"{ctx.spec.name}: running {len(todo)} of {len(p.jobs)} jobs on {desc}; output {campdir.root}",
                  markup=False)

    def submit(job: Job) -> None:
        pending[executor.submit(_task(job, campdir))] = job

    def on_result(job: Job, res: dict) -> None:
        if res.get("ok"):
            state.finish(job.job_id, True, res.get("status"), res.get("eta_r"), res.get("eta_r_sem"))
            log.info("job %s done (%s): status %s, eta_r %s +- %s, %.1f s on %s", job.job_id, job.label(),
                     res.get("status"), res.get("eta_r"), res.get("eta_r_sem"), res.get("wall", 0.0),
                     res.get("host"))
            if display.live is None:
                display.line(f"done   {job.job_id} {job.label()}: {res.get('status')}, eta_r = "
                             f"{fmt_eta_r(res.get('eta_r'))} +- {fmt_eta_r(res.get('eta_r_sem'))} "
                             f"({fmt_duration(res.get('wall'))})")
        else:
            failed_now[job.job_id] = str(res.get("error"))
            state.finish(job.job_id, False, error=res.get("error"))
            log.error("job %s FAILED (%s) on %s: %s\n%s", job.job_id, job.label(), res.get("host"),
                      res.get("error"), res.get("traceback", ""))
            display.line(f"FAILED {job.job_id} {job.label()}: {res.get('error')}")

    def record_lost(job: Job, why: str) -> None:
        write_failure(campdir.paths(job.job_id).failure, f"WorkerLost: {why}", "", job_id=job.job_id,
                      point=job.point, params_json=job.params.model_dump_json())
        on_result(job, {"ok": False, "error": f"WorkerLost: {why}", "traceback": ""})

    def finished_meanwhile(job: Job) -> bool:
        """A lost job whose file was written before its worker was stopped is done."""
        path = campdir.paths(job.job_id).output
        if not path.exists():
            return False
        try:
            summary = cache.get(path, job.job_id)
        except Exception:  # noqa: BLE001 - unreadable: run it again
            return False
        on_result(job, {"ok": True, "status": summary.status, "eta_r": summary.values.get("eta_r"),
                        "eta_r_sem": summary.values.get("eta_r_sem"), "wall": summary.values.get("wall_time")})
        return True

    last_combine = time.time()
    finished_since_combine = 0
    # The local pool gets at most one job per worker at a time, so stopping is just not
    # submitting more (nothing queued inside the pool to cancel); a dask cluster gets them
    # all at once, so that an adaptive cluster sees the whole queue and scales to it.
    queue = deque(todo)
    capacity = executor.capacity()
    state.slots = capacity  # the ETA deals the queued jobs to this many workers (None: as many as run)
    with Display(state, console) as display:
        try:
            while pending or (queue and signals.level == 0):
                while queue and signals.level == 0 and (capacity is None or len(pending) < capacity):
                    submit(queue.popleft())
                for msg in executor.drain():
                    jid = msg.get("job")
                    if jid not in jobs_by_id:
                        continue
                    if msg.get("event") == "start":
                        started.add(jid)
                        state.start(jid, str(msg.get("host", "")), bool(msg.get("resumed")))
                        state.pid_of[jid] = msg.get("pid")
                        log.info("job %s started on %s pid %s%s", jid, msg.get("host"), msg.get("pid"),
                                 " (from its checkpoint)" if msg.get("resumed") else "")
                    elif msg.get("event") == "progress":
                        state.progress(jid, msg)
                broken = None
                for handle in [h for h in pending if executor.done(h)]:
                    job = pending.pop(handle)
                    if handle.cancelled():
                        continue
                    try:
                        res = executor.result(handle)
                    except WorkerLost as exc:
                        if executor.kind != "local":  # dask already retried it on other workers
                            record_lost(job, str(exc))
                            finished_since_combine += 1
                            continue
                        broken = exc
                        pending[handle] = job  # dealt with below, with the rest of the broken pool
                        break
                    except Exception as exc:  # noqa: BLE001 - e.g. the task could not be sent or unpickled
                        res = {"ok": False, "error": f"{type(exc).__name__}: {exc}",
                               "traceback": "".join(traceback.format_exception(exc))}
                        write_failure(campdir.paths(job.job_id).failure, res["error"], res["traceback"],
                                      job_id=job.job_id, point=job.point, params_json=job.params.model_dump_json())
                    on_result(job, res)
                    finished_since_combine += 1
                if broken is not None:
                    _recover(_InFlight(executor, pending, queue, started, lost, state, display), log, broken,
                             record_lost, finished_meanwhile)
                if signals.level >= 1 and state.stopping is None:
                    n = len(queue)
                    for handle, job in list(pending.items()):
                        if job.job_id not in started and executor.cancel(handle):
                            pending.pop(handle)
                            n += 1
                    state.stopping = (f"stopping: {n} queued job(s) will not start; waiting for the running ones "
                                      f"(Ctrl-C again to stop them now: they continue from their checkpoints next "
                                      f"time)")
                    log.info("SIGINT: %d queued jobs will not start, waiting for %d", n, len(pending))
                    if display.live is None:  # the live panel shows it in its header
                        display.line(state.stopping)
                    message = "interrupted: rerun the same command to continue"
                if signals.level >= 2:
                    log.info("stopping now: %d running job(s) stopped (they continue from checkpoints)",
                             len(pending))
                    display.line(f"stopping now: {len(pending)} job(s) stopped; rerun the same command to "
                                 f"continue")
                    executor.terminate()
                    pending.clear()
                    message = "stopped: rerun the same command to continue"
                    break
                if finished_since_combine and time.time() - last_combine >= ctx.combine_every_s:
                    ctx.combine(p.jobs)
                    last_combine, finished_since_combine = time.time(), 0
                display.refresh()
                if pending:
                    time.sleep(ctx.poll_s)
        finally:
            executor.close()
    return message


def _recover(flight: _InFlight, log: logging.Logger, exc: Exception, record_lost, finished_meanwhile) -> None:
    """A local worker died: the pool is then broken for every queued job; restart it and resubmit.

    The pool stops the other workers when one dies; the job whose worker died
    first (by its exit code) is charged, and recorded as failed once that
    happened ``MAX_LOST`` times; jobs that were merely stopped with it are
    resubmitted (they continue from their checkpoints).  When the culprit
    cannot be told, every job that was running is charged.
    """
    dead = flight.executor.dead_workers()
    culprits = {pid for pid, code in dead.items() if code is not None and code != -signal.SIGTERM}
    codes = ", ".join(f"pid {pid}: {_exit_text(code)}" for pid, code in dead.items() if pid in culprits)
    why = f"its worker process died ({codes or 'killed, out of memory or crashed'})"
    log.warning("%s; worker exit codes: %s", exc, dead)
    flight.display.line(f"warning: a worker process died ({codes or exc}); restarting the pool")
    jobs = list(flight.pending.values())
    flight.pending.clear()
    flight.executor.restart()
    again = []
    for job in jobs:
        if job.job_id in flight.started:
            flight.started.discard(job.job_id)
            flight.state.forget(job.job_id)
            if finished_meanwhile(job):
                continue
            if not culprits or flight.state.pid_of.get(job.job_id) in culprits:
                flight.lost[job.job_id] = flight.lost.get(job.job_id, 0) + 1
                if flight.lost[job.job_id] >= MAX_LOST:
                    record_lost(job, f"{why} {MAX_LOST} times")
                    continue
        again.append(job)
    flight.queue.extendleft(reversed(again))  # first in line, in their order


def _exit_text(code: int) -> str:
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"killed by {name}" + (" (out of memory?)" if -code == signal.SIGKILL else "")
    return f"exit code {code}"
