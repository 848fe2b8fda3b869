"""``susp run SPEC.yaml``: run a campaign over the (delta, alpha, phi, stress, realization) grid.

The spec is validated completely before anything starts (``susp_cli.spec``);
then the runner (``susp_cli.sweep.runner``) takes the output folder's lock,
skips finished jobs, continues checkpointed ones, runs the rest on a local
process pool or a dask cluster, and rebuilds ``results.nc``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from susp_cli.commands.options import INTEGER, PATH, table_console
from susp_cli.errors import InputError

HELP = """Run a campaign: every (delta, alpha, phi, stress, realization) of the spec's grid is one job.

\b
A spec is a YAML file (every key, its unit and default: configs/example.yaml;
a laptop-sized one: configs/quick.yaml):
\b
    name: delta4-quick                  # output folder runs/<name>/
    system: {n_particles: 1000, mu: 1.0} # suspension and contact model
    grid:
      delta: [4]                        # size ratio a_L/a_S
      alpha: [0.0, 0.25, 0.5]           # small-particle fraction of the solids
      phi: [0.55]                       # solids volume fraction
      stress: [0.1, 1, 10, 100]         # sigma/sigma0, sigma0 = F0/(6 pi a_S^2)
      realizations: 2                   # initial configurations per point
    run: {strain: 6, transient_strain: 2, seed: 1}
    execution: {workers: 2}             # or {scheduler: "tcp://HOST:8786"}
\b
Polydisperse: system.psd lists size distributions in place of grid.delta and
grid.alpha (jobs over psd, phi, stress, realization; configs/psd_check.yaml):
\b
    system: {n_particles: 1000, psd: [{name: ln03, lognormal: [10, 0.3]}]}
    grid: {phi: [0.55], stress: [0, .inf]}
\b
Near jamming each branch needs its own phi: grid may be a list of grids, and
the union of their combinations runs, each job once (points no grid names
have status not_in_grid in results.nc):
\b
    grid:
      - {delta: [4], alpha: [0.25], phi: [0.66, 0.70], stress: [0]}
      - {delta: [4], alpha: [0.25], phi: [0.58, 0.61], stress: [.inf]}
\b
Unknown keys are errors; every error names the YAML path and what is allowed.
\b
The output folder (-o PATH, default runs/<name>/) holds jobs/ (one NetCDF
per job, written atomically; checkpoints; failure records), results.nc (the
grid, rebuilt from jobs/, read by `susp fit` and `susp show`), run.log and
the lock file.  Job files from other folders or machines can be copied into
its jobs/; --collect then rebuilds results.nc from them without running
anything.  --reuse-from FOLDER does that copy itself for another campaign
whose grid shares points with this one: each job is its parameters and seed,
so the same job id is the same simulation.
\b
Rerunning the same command skips finished jobs and continues checkpointed
ones; jobs that failed are retried.  One runner per output folder: a second
one refuses (a lock left by a dead runner is taken over).  Ctrl-C once: no
new jobs start, running ones finish; twice: they stop now and resume next time.
Exit codes: 0 all done, 1 some jobs failed, 2 bad input, 130 interrupted.
"""


def run(
    spec: Annotated[str, typer.Argument(help="the run spec, a YAML file (see configs/example.yaml)",
                                        show_default=False, metavar="SPEC")],
    output: Annotated[Optional[str], typer.Option(
        "--output", "-o", metavar=PATH, help="output folder (default runs/<spec name>/)")] = None,
    workers: Annotated[Optional[int], typer.Option(
        "--workers", metavar=INTEGER, help="local pool: number of worker processes, >= 1 (default execution.workers of the spec, "
                          "else one per core); numba threads per worker are set so workers x threads <= cores")] = None,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", metavar="tcp://HOST:PORT", help="run on a dask.distributed cluster at this address, e.g. tcp://HOST:8786 (default "
                            "execution.scheduler of the spec, else the local pool); see docs/cluster.md")] = None,
    dry_run: Annotated[bool, typer.Option(
        "--dry-run", help="list the jobs, which are done, and a cost estimate; run nothing, write nothing")] = False,
    collect: Annotated[bool, typer.Option(
        "--collect", help="run nothing: rebuild results.nc of the output folder for this spec from the job "
                          "files in its jobs/ "
                          "(e.g. gathered from other folders or machines); unfinished points are 'missing'")] = False,
    resummarize: Annotated[bool, typer.Option(
        "--resummarize", help="run nothing: recompute every finished job's steady-state summary from its stored "
                              "time series with this version of susp (e.g. after a change of the error "
                              "estimate), rewrite the job files atomically, then rebuild results.nc")] = False,
    reuse_from: Annotated[Optional[list[str]], typer.Option(
        "--reuse-from", metavar=PATH, help="another campaign's output folder (repeat for several): a job of this "
                                           "spec that finished there (same parameters and seed, so the same job "
                                           "id) and has no file here is copied into this folder's jobs/ instead "
                                           "of run; with --dry-run, listed as such")] = None,
) -> None:
    from susp_cli.spec import SCHEDULER_RE, load_spec
    from susp_cli.sweep import runner

    sweep, text = load_spec(spec)
    if workers is not None and workers < 1:
        raise InputError(f"--workers = {workers}: must be an integer >= 1")
    if scheduler is not None and not SCHEDULER_RE.match(scheduler):
        raise InputError(f"--scheduler = {scheduler}: must be a dask scheduler address such as tcp://HOST:PORT")
    if workers is not None and scheduler is not None:
        raise InputError("--workers: applies to the local pool only; with --scheduler the cluster's workers "
                         "run the jobs")
    out = Path(output) if output is not None else runner.default_output(sweep)
    if out.exists() and not out.is_dir():
        raise InputError(f"--output = {out}: exists and is not a folder")
    for flag, on in (("--collect", collect), ("--resummarize", resummarize)):
        if on and dry_run:
            raise InputError(f"{flag}: cannot be combined with --dry-run (--dry-run writes nothing)")
        if on and (workers is not None or scheduler is not None):
            raise InputError(f"{flag}: runs no jobs, so --workers and --scheduler do not apply")
        # they read a campaign's job files; a folder that holds none is a mistyped path, not one to make
        if on and not (out / "jobs").is_dir():
            raise InputError(f"--output = {out}: no campaign there (no jobs/ folder), nothing for {flag} to "
                             "read; give the folder that `susp run` wrote for this spec")
    sources = tuple(Path(d) for d in reuse_from or ())
    for d in sources:
        if d.resolve() == out.resolve():
            raise InputError(f"--reuse-from = {d}: is the output folder itself; give another campaign's folder")
        if not (d / "jobs").is_dir():
            raise InputError(f"--reuse-from = {d}: no campaign there (no jobs/ folder); give a folder that "
                             "`susp run` wrote")
    made = not dry_run and not out.exists()
    if made:
        # the runner's first act; done here so a folder that cannot be made is bad input (exit 2)
        try:
            out.mkdir(parents=True)
        except OSError as exc:
            raise InputError(f"--output = {out}: cannot create the folder: {exc.strerror or exc}") from None
    console = table_console()
    try:
        if dry_run:
            code = runner.dry_run(sweep, out, workers=workers, scheduler=scheduler, console=console,
                                  reuse_from=sources)
        else:
            code = runner.run_campaign(sweep, text, out, workers=workers, scheduler=scheduler, console=console,
                                       run_jobs=not (collect or resummarize), resummarize=resummarize,
                                       reuse_from=sources)
    except InputError:
        # refused before any job ran (e.g. no dask for --scheduler): leave no folder of ours behind
        if made:
            _remove_if_only_ours(out)
        raise
    # SystemExit carries the code through the CLI (0 done, 1 some failed, 130 interrupted).
    raise SystemExit(code)


def _remove_if_only_ours(folder: Path) -> None:
    """Remove a run folder this command created, if it holds nothing but the runner's log and lock."""
    from susp_cli.sweep.lock import LOCK_NAME

    ours = {"run.log", LOCK_NAME}
    try:
        entries = list(folder.iterdir())
    except OSError:
        return
    if all(p.is_file() and p.name in ours for p in entries):
        for p in entries:
            p.unlink(missing_ok=True)
        folder.rmdir()


def register(app: typer.Typer) -> None:
    """Add ``susp run`` to the app."""
    app.command("run", help=HELP)(run)
