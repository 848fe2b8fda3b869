"""``susp show results.nc``: a readable summary of a campaign's results (or of one job's file).

The grid, the status counts, and a table of eta_r (or another summary
variable) averaged over realizations with its standard error, one row per
(delta, alpha, phi) (per (psd, phi) for a campaign over size distributions,
with a table of each PSD's equivalent bidisperse mixture and moments) and one
column per stress.  The statistic is
:func:`susp_cli.analysis.realization_stats`, the one ``susp plot`` draws and
``susp fit`` fits.
"""

from __future__ import annotations

import itertools
import json
import math
from typing import Annotated

import numpy as np
import typer

from susp_cli.commands.options import TEXT, table_console
from susp_cli.errors import InputError
from susp_cli.ownership import CHECKPOINT_FORMAT, NETCDF_KINDS, kind_of_title


def _cell(mean: float, sem: float, n: int, n_jammed: int, n_failed: int, n_total: int,
          jammed_values: tuple[float, ...] = ()) -> str:
    """One table cell from :func:`susp_cli.analysis.realization_stats` of a state point;
    ``jammed_values``: the variable in its jammed runs, shown where finite (eta_r_creep, N)."""
    if n_jammed:
        # any jammed realization makes the point jammed (as plot and fit count it)
        text = "jammed" if n_jammed == n_total else f"jammed ({n_jammed} of {n_total} runs)"
        shown = [f"{v:.3g}" for v in jammed_values if math.isfinite(v)]
        return text + (": " + ", ".join(shown) if shown else "")
    if n_total == 0:
        return ""  # not a job: outside the spec's grids
    if n == 0:
        return "failed" if n_failed else "-"
    text = f"{mean:.4g}"
    if math.isfinite(sem):
        text += f" ± {sem:.2g}"
    return text + (f" ({n} of {n_total} runs)" if n < n_total else "")


def show(
    results: Annotated[str, typer.Argument(help="results.nc of a campaign (written by `susp run`), one "
                                                "job's file (`susp simulate`, a campaign's jobs/), a "
                                                "jamming.nc (`susp fit`), or a running job's checkpoint "
                                                "(jobs/<id>.ckpt)",
                                           show_default=False, metavar="RESULTS")],
    var: Annotated[str, typer.Option("--var", metavar=TEXT, help="summary variable to tabulate, e.g. "
                                                                 "shear_rate, eta_r_contact_LS, "
                                                                 "frictional_fraction")] = "eta_r",
) -> None:
    """Summarise a campaign's results.nc: grid, status counts, and --var (eta_r) with its standard error
    over realizations, per (delta, alpha, phi) or (psd, phi) and stress.  Given one job's file: its
    state point, status and every steady-state variable with its error, --var first.  Given a jamming.nc:
    the table `susp fit` printed when it wrote it.  Given a checkpoint (.ckpt): how far its run has got
    (strain, steps, job time) and its last samples (strain, --var, eta_r, contacts), read while it runs."""
    from rich.table import Table

    from susp_cli.analysis import job_status, realization_stats
    from susp_cli.model.io import open_dataset
    from susp_cli.schema import (NOT_IN_GRID, PSD_VARS, STATUS_VALUES, SUMMARY_VARS, check_results,
                                 composition_dims, display_units, results_dims)

    if str(results).endswith(".ckpt"):  # a running (or stopped) job's checkpoint: how far it has got
        return _show_checkpoint(results, var)
    ds = open_dataset(results, "RESULTS", "a results.nc written by `susp run`")
    kind = kind_of_title(ds.attrs.get("title"))  # the file is open: its title, not a second read
    if kind == "susp jamming":  # susp fit's output: its table again
        from susp_cli.commands.fit import print_jamming

        return print_jamming(ds, table_console(140), str(results))
    if kind == "susp predict":
        raise InputError(f"RESULTS = {results}: {NETCDF_KINDS[kind]}, not a campaign's results or a job file; "
                         f"`susp plot {results}` draws it")
    if "params_json" in ds.attrs and not set(results_dims(ds)) <= set(ds.dims):
        return _show_job(ds, results, var)  # one job's file (susp simulate, a campaign's jobs/)
    check_results(ds, f"RESULTS = {results}", required=("eta_r", "status"))
    dims = results_dims(ds)
    if var not in ds.data_vars or var in ("status", "job_id", "code_version") or set(ds[var].dims) != set(dims):
        allowed = [v for v in SUMMARY_VARS if v in ds.data_vars]
        raise InputError(f"--var = {var}: not a summary variable of {results}; allowed: {', '.join(allowed)}")

    console = table_console()
    attrs = ds.attrs
    console.print(f"[bold]{results}[/bold]: campaign {attrs.get('spec_name', '?')}, written "
                  f"{attrs.get('created', '?')} by susp {attrs.get('code_version', '?')}", soft_wrap=True)
    grid = Table(title="grid", title_justify="left", show_header=True)
    grid.add_column("dimension")
    grid.add_column("n", justify="right")
    grid.add_column("values")
    grid.add_column("units")
    for d in dims:
        vals = ds[d].values
        text = ", ".join(str(v) if d == "psd" else f"{v:g}" if d != "realization" else str(int(v)) for v in vals)
        grid.add_row(d, str(len(vals)), text, display_units(ds[d].attrs))
    console.print(grid)
    comp = composition_dims(ds)
    if comp == ("psd",):
        psds = Table(title="size distributions (lengths in a_S, the small radius of each one's equivalent "
                           "bidisperse mixture)", title_justify="left")
        names = [v for v in PSD_VARS if v in ds]
        psds.add_column("psd")
        for v in names:
            unit = ds[v].attrs.get("units", "") if v == "psd_a_s" else ""
            psds.add_column(f"{v} [{unit}]" if unit else v, justify="right")
        for k, name in enumerate(ds["psd"].values):
            psds.add_row(str(name), *[f"{float(ds[v].values[k]):.4g}" for v in names])
        console.print(psds, markup=False)

    status = ds["status"].astype(str).values.ravel()
    counts = Table(title="jobs", title_justify="left")
    for s in STATUS_VALUES + ("total",):
        counts.add_column(s, justify="right")
    is_job = status != NOT_IN_GRID  # a spec with a list of grids: its union's other points are no jobs
    counts.add_row(*[str(int(np.sum(status == s))) for s in STATUS_VALUES], str(int(is_job.sum())))
    console.print(counts)

    failed = json.loads(attrs.get("failed_jobs", "{}") or "{}")
    if failed:
        console.print(f"failed jobs ({len(failed)}; tracebacks in run.log):", style="red")
        for jid, err in list(failed.items())[:10]:
            console.print(f"  {jid}: {err}", markup=False, highlight=False)
        if len(failed) > 10:
            console.print(f"  ... and {len(failed) - 10} more", markup=False)

    st = realization_stats(ds, var)
    from rich.markup import escape

    units = escape(f"[{display_units(ds[var].attrs)}]")  # not a markup tag
    table = Table(title=f"{var} {units}: mean ± standard error over realizations; columns: stress sigma/sigma0",
                  title_justify="left")
    for col in comp + ("phi",):
        table.add_column(col, justify="right" if col != "psd" else "left")
    stresses = ds["stress"].values
    for s in stresses:
        # the exact limits say what they are
        name = {0.0: "0 (frictionless)", float("inf"): "inf (frictional)"}.get(float(s), f"{s:g}")
        table.add_column(name, justify="right")
    for where in itertools.product(*(ds[c].values for c in comp + ("phi",))):
        pt = st.sel(dict(zip(comp + ("phi",), where)))
        if int(pt["n_total"].sum()) == 0:
            continue  # no grid of the spec runs this (composition, phi)
        at = ds.sel(dict(zip(comp + ("phi",), where)))
        jam = job_status(at) == "jammed"
        cells = [_cell(float(pt["mean"].sel(stress=s)), float(pt["sem"].sel(stress=s)),
                       int(pt["n"].sel(stress=s)), int(pt["n_jammed"].sel(stress=s)),
                       int(pt["n_failed"].sel(stress=s)), int(pt["n_total"].sel(stress=s)),
                       tuple(float(v) for v in at[var].sel(stress=s).values[jam.sel(stress=s).values]))
                 for s in stresses]
        table.add_row(*(str(v) if isinstance(v, str) else f"{v:g}" for v in where), *cells)
    console.print(table)
    console.print("±: the larger of the spread over realizations and the jobs' own (blocking) errors pooled; one "
                  "realization: its own error.  A point where any realization jammed is jammed (as `susp plot` "
                  "draws it and `susp fit` counts it); failed and missing runs are left out.", markup=False)
    note = stationarity_note(ds)
    if note:
        console.print(note, markup=False)


#: a flowing job whose eta_r over the second half of its steady state is below this
#: share of the first half's is counted as drifting; one whose large spheres' layer
#: order along y exceeds LAYERED, or LAYERED_PER_SPHERE / n for n large spheres, as
#: layered (n random centres give ~ln(M)/n over M harmonics, ~3/n here: 0.05 for
#: 45 large spheres, 0.003 for 1000 spheres of one size)
DRIFTING, LAYERED, LAYERED_PER_SPHERE = 0.9, 0.3, 30.0


def stationarity_note(ds) -> str:
    """One line on the campaign's flowing jobs: how eta_r moved between the halves of
    their steady state (``eta_r_late_over_early``) and how many ended with their large
    spheres in layers along the gradient (``layer_order_y_large``); empty where the
    results predate these variables."""
    if "eta_r_late_over_early" not in ds:
        return ""
    ratio = np.asarray(ds["eta_r_late_over_early"].values, dtype=float).ravel()
    ratio = ratio[np.isfinite(ratio)]
    if ratio.size == 0:
        return ""
    text = (f"stationarity (eta_r_late_over_early: eta_r over the second half of each steady state over the "
            f"first): median {np.median(ratio):.2f} over {ratio.size} flowing jobs, {int((ratio < DRIFTING).sum())} "
            f"below {DRIFTING:g} (still drifting: run longer, or see docs/validation.md)")
    if "layer_order_y_large" in ds:
        layer = np.asarray(ds["layer_order_y_large"].values, dtype=float).ravel()
        n = (np.asarray(ds["n_large"].values, dtype=float).ravel() if "n_large" in ds
             else np.full(layer.shape, np.nan))
        limit = np.where(n > 0, np.minimum(LAYERED, LAYERED_PER_SPHERE / np.where(n > 0, n, 1.0)), LAYERED)
        layered = np.isfinite(layer) & (layer > limit)
        text += (f"; {int(layered.sum())} with their large spheres layered along the gradient "
                 f"(layer_order_y_large above {LAYERED:g}, or {LAYERED_PER_SPHERE:g}/n for n large spheres)")
    return text


def _state_point(params) -> str:
    """A job's state point and run length in one phrase (the header of a job file's or a checkpoint's show)."""
    where = (f"PSD {params.psd.name} (equivalent delta {params.delta:.4g}, alpha {params.alpha:.4g})"
             if params.psd is not None else f"delta {params.delta:g}, alpha {params.alpha:g}")
    return (f"{where}, phi {params.phi:g}, stress {params.stress:g} (sigma/sigma0), N = {params.n_particles}, "
            f"seed {params.seed}, strain {params.strain:g} ({params.transient_strain:g} discarded)")


def _show_job(ds, path: str, var: str) -> None:
    """One job's file (``susp simulate`` writes one; a campaign keeps one per job in
    ``jobs/``): its state point, status and every steady-state summary variable
    with its standard error (blocking, over the averaging window) and units."""
    from rich.table import Table

    from susp_cli.schema import SUMMARY_VARS, display_units
    from susp_cli.sim.params import SimParams

    try:
        params = SimParams.model_validate_json(ds.attrs["params_json"])
    except ValueError:
        raise InputError(f"RESULTS = {path}: a job file whose parameters this susp cannot read "
                         f"(written by susp {ds.attrs.get('code_version', '?')})") from None
    present = [v for v in SUMMARY_VARS if v in ds.data_vars and ds[v].ndim == 0]
    if var not in present:
        raise InputError(f"--var = {var}: not a summary variable of {path}; allowed: {', '.join(present)}")
    console = table_console()
    console.print(f"{path}: one job, {_state_point(params)}; susp {ds.attrs.get('code_version', '?')}",
                  markup=False, soft_wrap=True)  # one line whatever the path's length, for grep
    status = str(ds.attrs.get("status", ds["status"].values if "status" in ds else "?"))
    reason = ds.attrs.get("jam_reason", "")
    console.print(f"status: {status}" + (f" ({reason})" if reason else ""), markup=False, soft_wrap=True)
    table = Table(title="steady state: value ± standard error", title_justify="left")
    for col, just in (("variable", "left"), ("value", "right"), ("units", "left"), ("meaning", "left")):
        table.add_column(col, justify=just)
    shown = [var] + [v for v in present if v != var and not (v.endswith("_sem") and v[:-4] in present)]
    value = {v: float(ds[v].values) for v in shown}
    undefined = [v for v in shown[1:] if math.isnan(value[v])]
    for v in shown:
        if v in undefined:
            continue
        sem_name = f"{v}_sem"
        text = f"{value[v]:.4g}"
        if sem_name in ds and math.isfinite(float(ds[sem_name].values)):
            text += f" ± {float(ds[sem_name].values):.2g}"
        table.add_row(v, text, display_units(ds[v].attrs), str(ds[v].attrs.get("long_name", "")))
    console.print(table, markup=False)
    if undefined:
        console.print(f"not defined for this run (NaN), left out: {', '.join(undefined)}", markup=False,
                      soft_wrap=True)


CHECKPOINT_SAMPLES_SHOWN = 10  # the last samples of a checkpoint that `susp show` lists


def _show_checkpoint(path: str, var: str) -> None:
    """A job's checkpoint (a campaign's ``jobs/<id>.ckpt``, or ``susp simulate
    --checkpoint``): the run it belongs to, how far it has got (strain, steps,
    job time) and its last samples, so that a long run can be watched while
    it runs (is it creeping towards a jam, or flowing?) without stopping it.
    Reads the checkpoint only; the engine is not loaded."""
    from pathlib import Path

    from rich.table import Table

    from susp_cli.sim.params import params_from_json
    from susp_cli.sweep.display import fmt_duration

    p = Path(path)
    if not p.is_file():
        raise InputError(f"RESULTS = {path}: file not found (needs a job's checkpoint, jobs/<id>.ckpt)")
    try:
        with np.load(p, allow_pickle=False) as z:
            if str(z["format"]) != CHECKPOINT_FORMAT:
                raise KeyError("format")
            params = params_from_json(str(z["params_json"]))
            strain, step, wall = float(z["strain"]), int(z["step"]), float(z["wall_time"])
            samples = np.asarray(z["samples"], dtype=float)
            fields = tuple(str(f) for f in z["sample_fields"]) if "sample_fields" in z.files else None
    except (OSError, KeyError, ValueError, EOFError):
        raise InputError(f"RESULTS = {path}: not a susp checkpoint (written by `susp run` or "
                         "`susp simulate --checkpoint`)") from None
    console = table_console()
    console.print(f"{path}: checkpoint of one job, {_state_point(params)}", markup=False, soft_wrap=True)
    per_step = f" ({1000 * wall / step:.3g} ms per step)" if step > 0 and math.isfinite(wall) else ""
    console.print(f"reached: strain {strain:.4g} of {params.strain:g} in {step:,} steps and "
                  f"{fmt_duration(wall)} of job time{per_step}; the run resumes from here", markup=False,
                  soft_wrap=True)
    if fields is None or samples.ndim != 2 or samples.shape[0] == 0 or samples.shape[1] != len(fields):
        console.print("no samples yet" if samples.size == 0 else "samples in a layout this susp does not "
                      "list (an older checkpoint)", markup=False)
        return
    if var not in fields:
        raise InputError(f"--var = {var}: not a sample column of {path}; allowed: "
                         f"{', '.join(f for f in fields if f not in ('strain', 'n_steps'))}")
    cols = [c for c in ("strain", var, "eta_r", "contacts_per_particle", "frictional_fraction", "n_steps")
            if c in fields]
    cols = list(dict.fromkeys(cols))  # var may be one of the defaults
    last = samples[-CHECKPOINT_SAMPLES_SHOWN:]
    table = Table(title=f"last {len(last)} of {samples.shape[0]} samples (means over {params.output_interval:g} "
                        "strain each; n_steps: steps taken)", title_justify="left")
    for c in cols:
        table.add_column(c, justify="right")
    for row in last:
        table.add_row(*[f"{int(row[fields.index(c)]):,}" if c == "n_steps" else f"{row[fields.index(c)]:.4g}"
                        for c in cols])
    console.print(table, markup=False)


def register(app: typer.Typer) -> None:
    """Add ``susp show`` to the app."""
    app.command("show")(show)
