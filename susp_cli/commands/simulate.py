"""``susp simulate``: one state point from the command line.

Defaults come from :class:`susp_cli.sim.params.SimParams` (the one source of
truth); the sweep runner calls the same :func:`susp_cli.jobrun.run_job`.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Annotated, Literal, Optional, get_args, get_origin

import typer
from pydantic import ValidationError

from susp_cli.commands.options import (FLOAT, INTEGER, PATH, TEXT, LognormalOpt, NClassesOpt, NormalOpt, PsdOpt,
                                      SizeUnitOpt, alias, choices)
from susp_cli.errors import InputError
from susp_cli.sim.params import SimParams

F = SimParams.model_fields


def _help(name: str) -> str:
    # typer prints the default once ([default: ...]); the description gives meaning, unit, range
    return F[name].description


def _metavar(name: str) -> str:
    kind = F[name].annotation
    if get_origin(kind) is Literal:
        return choices(get_args(kind))
    return {float: FLOAT, int: INTEGER}.get(kind, TEXT)


def _opt(name: str):
    """The option of SimParams field ``name``: its description and a metavar from its type."""
    return typer.Option(f"--{name.replace('_', '-')}", help=_help(name), metavar=_metavar(name))


def params_from_options(**kw) -> SimParams:
    """SimParams from CLI options; pydantic errors become one-line InputErrors naming the option."""
    try:
        return SimParams(**{k: v for k, v in kw.items() if v is not None})
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = err["loc"][0] if err["loc"] else ""
        msg = err["msg"].replace("Value error, ", "")
        if not loc:
            # a check across fields: its message names them; name the options instead
            names = "|".join(sorted(F, key=len, reverse=True))
            msg = re.sub(rf"(?<![\w-])({names})(?![\w-])", lambda m: "--" + m.group(1).replace("_", "-"), msg)
            raise InputError(msg) from None
        opt = f"--{str(loc).replace('_', '-')}"
        value = kw.get(loc, err.get("input"))
        raise InputError(f"{opt} = {value}: {msg} [{F[loc].description if loc in F else ''}]") from None


def _opt_default(name: str):
    """As :func:`_opt` for an option that may be left out (None), showing SimParams's default."""
    return typer.Option(f"--{name.replace('_', '-')}", help=_help(name), metavar=_metavar(name),
                        show_default=f"{F[name].default:g}")


def simulate(
    delta: Annotated[Optional[float], _opt_default("delta")] = None,
    alpha: Annotated[Optional[float], _opt_default("alpha")] = None,
    psd: PsdOpt = None,
    lognormal: LognormalOpt = None,
    normal: NormalOpt = None,
    size_unit: SizeUnitOpt = None,
    n_classes: NClassesOpt = None,
    phi: Annotated[float, _opt("phi")] = F["phi"].default,
    stress: Annotated[float, _opt("stress")] = F["stress"].default,
    n_particles: Annotated[int, _opt("n_particles")] = F["n_particles"].default,
    strain: Annotated[float, _opt("strain")] = F["strain"].default,
    transient_strain: Annotated[Optional[float], _opt_default("transient_strain")] = None,
    seed: Annotated[int, _opt("seed")] = F["seed"].default,
    mu: Annotated[float, _opt("mu")] = F["mu"].default,
    kn: Annotated[Optional[float], typer.Option(
        metavar=FLOAT, help="fixed normal stiffness k_n [F0/a_S^2]; default: automatic from --target-overlap")] = None,
    target_overlap: Annotated[float, _opt("target_overlap")] = F["target_overlap"].default,
    output_interval: Annotated[float, _opt("output_interval")] = F["output_interval"].default,
    disp_max: Annotated[float, _opt("disp_max")] = F["disp_max"].default,
    integrator: Annotated[str, _opt("integrator")] = F["integrator"].default,
    kt_ratio: Annotated[float, _opt("kt_ratio")] = F["kt_ratio"].default,
    contact_lever: Annotated[str, _opt("contact_lever")] = F["contact_lever"].default,
    contact_strain_forcing: Annotated[str, _opt("contact_strain_forcing")] = F["contact_strain_forcing"].default,
    lub_max_gap: Annotated[float, _opt("lub_max_gap")] = F["lub_max_gap"].default,
    lub_regularization: Annotated[float, _opt("lub_regularization")] = F["lub_regularization"].default,
    neighbor_skin: Annotated[float, _opt("neighbor_skin")] = F["neighbor_skin"].default,
    max_steps: Annotated[int, _opt("max_steps")] = F["max_steps"].default,
    jam_eta_r: Annotated[float, _opt("jam_eta_r")] = F["jam_eta_r"].default,
    jam_strain_window: Annotated[float, _opt("jam_strain_window")] = F["jam_strain_window"].default,
    snapshot_interval: Annotated[Optional[float], typer.Option(
        metavar=FLOAT, help="strain between extended-XYZ snapshots [1] (default: none)")] = None,
    snapshots: Annotated[Optional[Path], typer.Option(
        metavar=PATH, help="extended-XYZ file for snapshots (default: OUTPUT with .xyz when --snapshot-interval "
                           "is set)")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar=PATH, help="picture of the final configuration, particles coloured by species "
                                     "(.png, .pdf or .svg)")] = None,
    snapshot_png: Annotated[Optional[Path], typer.Option("--snapshot-png", hidden=True)] = None,  # old --plot
    checkpoint: Annotated[Optional[Path], typer.Option(
        metavar=PATH, help="checkpoint file: saved every --checkpoint-interval strain (and --checkpoint-steps steps); "
                           "an existing one is continued")] = None,
    checkpoint_interval: Annotated[float, _opt("checkpoint_interval")] = F["checkpoint_interval"].default,
    checkpoint_steps: Annotated[int, _opt("checkpoint_steps")] = F["checkpoint_steps"].default,
    solver: Annotated[str, typer.Option(metavar=TEXT, help="sparse solver backend: auto, pardiso, cholespy, "
                                                           "superlu, ...")] = "auto",
    output: Annotated[Path, typer.Option("--output", "-o", metavar=PATH,
                                         help="per-job NetCDF dataset to write")] = Path("job.nc"),
) -> None:
    """Simulate one state point (delta, alpha, phi, stress) and one realization (seed).

    Or a polydisperse suspension: --psd FILE (or --lognormal, --normal) draws
    the N radii from that size distribution (lengths in a_S, the small radius
    of its equivalent bidisperse mixture, so that the stress unit is the
    bidisperse twin's).

    Stress-controlled lubrication + critical-load-model contacts in a
    Lees-Edwards box.  Stress in sigma0 = F0/(6 pi a_S^2).  Prints a progress
    bar and a one-line summary; writes OUTPUT (NetCDF, atomically).
    """
    if psd is None and lognormal is None and normal is None and n_classes is not None:
        raise InputError(f"--n-classes = {n_classes}: only with --lognormal or --normal (the classes of a "
                         "size distribution)")
    if psd is not None or lognormal is not None or normal is not None:
        # a polydisperse suspension: delta and alpha are its equivalent bidisperse mixture's
        from susp_cli.commands.predict_psd import _given, _load
        from susp_cli.sim.polydisperse import psd_state_point

        given = "--delta" if delta is not None else "--alpha" if alpha is not None else None
        if given:
            raise InputError(f"{given}: not with a size distribution (--psd, --lognormal, --normal), which "
                             "sets the sizes")
        point = psd_state_point(_load(psd, lognormal, normal, size_unit, n_classes))
        delta, alpha, psd_params = point["delta"], point["alpha"], point.get("psd")
        from susp_cli.spec import psd_point_refusal

        # the equivalent mixture must be one the engine takes: say so as the option was typed
        if why := psd_point_refusal(point):
            raise InputError(f"{_given(psd, lognormal, normal)[0]}: {why}")
        if psd_params is not None:
            from susp_cli.sim.composition import psd_box_too_small

            why = psd_box_too_small(n_particles, psd_params.radius, psd_params.volume_fraction, phi, seed)
            if why:
                raise InputError(f"--n-particles = {n_particles}: {why}")
    else:
        psd_params = None
        if size_unit is not None:
            raise InputError("--size-unit: only with --psd, --lognormal or --normal")
    if transient_strain is None and math.isfinite(strain) and 0 < strain <= F["transient_strain"].default:
        # the user asked for a short run without choosing what to discard: name what they typed
        raise InputError(f"--strain = {strain:g}: must exceed --transient-strain, the strain discarded before "
                         f"averaging ({F['transient_strain'].default:g} by default); give --transient-strain "
                         f"in [0, {strain:g})")
    params = params_from_options(psd=psd_params, delta=delta, alpha=alpha, phi=phi, stress=stress, n_particles=n_particles,
                                 strain=strain, transient_strain=transient_strain, seed=seed, mu=mu, kn=kn,
                                 target_overlap=target_overlap, output_interval=output_interval,
                                 disp_max=disp_max, integrator=integrator, kt_ratio=kt_ratio,
                                 contact_lever=contact_lever, contact_strain_forcing=contact_strain_forcing,
                                 lub_max_gap=lub_max_gap,
                                 lub_regularization=lub_regularization, neighbor_skin=neighbor_skin,
                                 max_steps=max_steps, jam_eta_r=jam_eta_r, jam_strain_window=jam_strain_window,
                                 snapshot_interval=snapshot_interval, checkpoint_interval=checkpoint_interval,
                                 checkpoint_steps=checkpoint_steps)
    if psd_params is None:
        from susp_cli.sim.composition import box_too_small

        # the engine refuses such a box; say so before the packing is built
        why = box_too_small(params.n_particles, params.alpha, params.delta, params.phi)
        if why:
            raise InputError(f"--n-particles = {params.n_particles}: {why}")
    from susp_cli.sim.solver import BACKENDS, unavailable_reason

    if solver != "auto" and solver not in BACKENDS:
        raise InputError(f"--solver = {solver}: must be auto or one of {', '.join(BACKENDS)}")
    if solver != "auto" and (why := unavailable_reason(solver)) is not None:
        raise InputError(f"--solver = {solver}: {why}")
    from susp_cli.model.io import FIGURE_SUFFIXES, check_output_path

    check_output_path(output, "--output", (".nc",), kind="susp simulation job")
    if checkpoint is not None:
        from susp_cli.jobrun import CheckpointRefused, check_job_paths

        if not checkpoint.parent.exists():
            raise InputError(f"--checkpoint = {checkpoint}: folder {checkpoint.parent} does not exist")
        if not os.access(checkpoint.parent, os.W_OK):  # found only at the first save otherwise, maybe hours in
            raise InputError(f"--checkpoint = {checkpoint}: folder {checkpoint.parent} is not writable")
        try:
            check_job_paths(params, output, checkpoint)
        except CheckpointRefused as exc:
            raise InputError(f"--checkpoint = {exc}") from None
    plot, plot_option = alias(plot, "--plot", snapshot_png, "--snapshot-png")
    if plot is not None:
        check_output_path(plot, plot_option, FIGURE_SUFFIXES)
    if snapshots is not None and snapshot_interval is None:
        raise InputError(f"--snapshots = {snapshots}: needs --snapshot-interval (the strain between snapshots)")
    if snapshot_interval is not None:
        # the run starts this file anew (or trims it to a resumed checkpoint): it must be susp's
        given = snapshots is not None
        snapshots = snapshots if given else output.with_suffix(".xyz")
        check_output_path(snapshots, "--snapshots" if given else "--snapshots (default OUTPUT with .xyz)",
                          (".xyz",))

    # the engine (numba, xarray) only now: a bad option is refused without waiting for it
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from susp_cli.jobrun import run_job

    with Progress(TextColumn("[bold]strain {task.completed:.3f}/{task.total:.2f}"), BarColumn(),
                  TextColumn("eta_r {task.fields[eta]}"), TextColumn("steps {task.fields[steps]}"),
                  TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), transient=False) as bar:
        task = bar.add_task("sim", total=params.strain, eta="-", steps=0)

        def progress(info: dict) -> None:
            eta = info["eta_r"]
            mean = info["eta_r_mean"]
            txt = f"{eta:.3g}" if math.isfinite(eta) else "inf"
            if math.isfinite(mean):
                txt += f" (mean {mean:.3g})"
            bar.update(task, completed=min(info["strain"], params.strain), eta=txt, steps=info["steps"])

        try:
            ds = run_job(params, output, checkpoint=checkpoint, snapshots=snapshots, progress=progress,
                         solver=solver)
        except ValueError as exc:
            # set-up refusals (box too small for the size ratio, packing above jamming): one line, exit 2
            raise InputError(str(exc)) from None
        except OSError as exc:
            # the disk: full, a file-size limit, read-only; the atomic writers left nothing half-written
            from susp_cli.errors import RunFailed

            where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
            raise RunFailed(f"cannot write{where}: {exc.strerror or exc}; nothing was written") from None
        except RuntimeError as exc:
            # a fault during the run (stall, solver failure, disk): one line, exit 1, nothing written
            from susp_cli.errors import RunFailed

            raise RunFailed(f"the run failed: {type(exc).__name__}: {exc}") from None

    if plot is not None:
        from susp_cli.plotting.snapshot import plot_snapshot

        pos = ds["final_pos"].values
        radius = ds["radius"].values
        species = ds["species"].values
        L = float(ds.attrs["box_length"])
        off = float(ds.attrs["final_le_offset"])
        size_class = ds["size_class"].values if "size_class" in ds else None
        plot_snapshot(pos, radius, L, plot, le_offset=off, species=None if size_class is not None else species,
                      size_class=size_class,
                      title=(f"PSD {params.psd.name}" if params.psd is not None else
                             f"delta {params.delta:g}, alpha {params.alpha:g}") +
                            f", phi {params.phi:g}, stress {params.stress:g}")
    eta = float(ds["eta_r"])
    sem = float(ds["eta_r_sem"])
    status = str(ds["status"].values)
    err = (f"+- {sem:.2g} (standard error)" if math.isfinite(sem) else
           "(no error bar: too few samples past the transient; lower --output-interval or run longer)")
    print(f"eta_r = {eta:.4g} {err}, status {status}, strain {float(ds['strain_reached']):.3g}, "
          f"kn {float(ds['kn']):.3g}, max overlap {100 * float(ds['max_overlap']):.1f} % "
          f"(mean {100 * float(ds['mean_max_overlap']):.1f} %), contacts {100 * float(ds['eta_r_contact']) / eta:.0f} % "
          f"of eta_r, frictional {100 * float(ds['frictional_fraction']):.1f} %, wall {float(ds['wall_time']):.1f} s"
          if math.isfinite(eta) else
          f"eta_r = inf, status {status} at strain {float(ds['strain_reached']):.3g}, wall {float(ds['wall_time']):.1f} s")


def register(app: typer.Typer) -> None:
    app.command("simulate")(simulate)
