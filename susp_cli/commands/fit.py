"""``susp fit RESULTS.nc``: jamming points phi_J^0 and phi_J^mu per (delta, alpha), or per psd.

Reads a results dataset (``susp_cli.schema``), fits eta_r = (1 - phi/phi_J)^-2
on its low- and high-stress branches (``susp_cli.model.fit``), prints a
table, and writes the jamming dataset that ``susp predict --packing fitted``
reads.  Outputs are written only after everything succeeded, atomically.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from susp_cli.commands.options import FLOAT, INTEGER, PATH, table_console
from susp_cli.errors import InputError
from susp_cli.model.packing import DEFAULT_PHI_J0, DEFAULT_PHI_JMU


def fit(
    results: Annotated[str, typer.Argument(help="results.nc of a campaign (dims delta, alpha, phi, stress, "
                                                "realization, or psd, phi, stress, realization; variable eta_r)", show_default=False,
                                           metavar="RESULTS")],
    output: Annotated[Optional[str], typer.Option("--output", "-o", metavar=PATH,
                                                  help="write the jamming points to this NetCDF file "
                                                       "(jamming.nc)")] = None,
    plot: Annotated[Optional[str], typer.Option("--plot", metavar=PATH,
                                                help="draw phi_J^0 and phi_J^mu against alpha per delta with the "
                                                     "Yu-Standish prediction (.png, .pdf, .svg)")] = None,
    low_stress: Annotated[Optional[float], typer.Option(
        "--low-stress", metavar=FLOAT,
        help="stress of the frictionless branch (sigma/sigma0, one of the file's stresses; "
             "default the lowest: 0, the exact frictionless limit, when the file has it)")] = None,
    high_stress: Annotated[Optional[float], typer.Option(
        "--high-stress", metavar=FLOAT,
        help="stress of the frictional branch (sigma/sigma0, one of the file's stresses; "
             "default the highest: inf, the exact frictional limit, when the file has it)")] = None,
    densest: Annotated[Optional[int], typer.Option(
        "--densest", metavar=INTEGER,
        help="fit each branch through only its K densest flowing phi (K >= 2; default all): the law "
             "holds near jamming, so this shows how much phi_J depends on the points far from it")] = None,
) -> None:
    """Fit the jamming points phi_J^0 (low stress) and phi_J^mu (high stress) per (delta, alpha)
    (per psd for a campaign over size distributions).

    On each branch eta_r is averaged over realizations and eta_r^-1/2 = a + b phi is fitted by
    weighted least squares; phi_J = -a/b, with its standard error and the number of flowing
    points used.  Jammed points bound phi_J from above.
    """
    from susp_cli.model.fit import add_yu_standish, fit_jamming, yu_standish_from_endpoints
    from susp_cli.schema import composition_dims
    from susp_cli.model.io import FIGURE_SUFFIXES, check_output_path, open_dataset, write_outputs

    if output is not None:
        check_output_path(output, "--output", (".nc",), kind="susp jamming")
    if plot is not None:
        check_output_path(plot, "--plot", FIGURE_SUFFIXES)
    if densest is not None and densest < 2:
        raise InputError(f"--densest = {densest}: must be an integer >= 2 (a line needs two points)")
    for name, v in (("--low-stress", low_stress), ("--high-stress", high_stress)):
        if v is not None and (math.isnan(v) or v < 0):
            raise InputError(f"{name} = {v}: must be in [0, inf] and one of the results file's stresses")
    if results is not None and output is not None and Path(results).resolve() == Path(output).resolve():
        raise InputError(f"--output = {output}: same file as RESULTS")
    ds = open_dataset(results, "RESULTS", "a results.nc of a campaign (see `susp run`)")
    comp = composition_dims(ds)
    if plot is not None and comp == ("psd",):
        raise InputError(f"--plot: not for {results}, a campaign over PSDs (the figure is phi_J against alpha per "
                         "delta); the table and --output give phi_J per psd, `susp plot --kind eta-phi` the data")
    jam, fits = fit_jamming(ds, low_stress=low_stress, high_stress=high_stress, source=str(results),
                            densest=densest)
    # the reference of the paper's Fig. 2: Yu-Standish from the fitted pure ends (the
    # monodisperse defaults where neither end is fitted), in the table and in jamming.nc
    jam = add_yu_standish(jam, "1991", fallback=(DEFAULT_PHI_J0, DEFAULT_PHI_JMU))
    fig = None
    if plot is not None:
        from susp_cli.plotting.results import jamming_points

        # the figure of `susp plot --kind jamming`
        ys = yu_standish_from_endpoints(jam, "1991", fallback=(DEFAULT_PHI_J0, DEFAULT_PHI_JMU))
        fig = jamming_points(jam, ys=ys, ys_label="Yu-Standish (1991)")

    console = table_console(140)
    print_jamming(jam, console, f"susp fit {results}")
    write_outputs(jam, output, fig, plot, console)


def print_jamming(jam, console, title: str) -> None:
    """The table of a jamming dataset (``susp fit``'s output): phi_J^0, phi_J^mu with their
    errors, the flowing points used, Yu-Standish where present and the fits' notes.  One
    home for it: `susp fit` prints it, and `susp show jamming.nc` reprints it."""
    from rich.table import Table

    from susp_cli.model.fit import branch_kind, yu_standish_deviation
    from susp_cli.schema import composition_dims

    comp = composition_dims(jam)
    # a file of an older susp has the branch stresses but not their names
    low = jam.attrs.get("low_branch") or branch_kind(float(jam.attrs.get("low_stress", "nan")), "frictionless")
    high = jam.attrs.get("high_branch") or branch_kind(float(jam.attrs.get("high_stress", "nan")), "frictional")
    def source_of(symbol: str, kind: str) -> str:
        # a branch `susp fit` could not fit says why ("not fitted: ..."), a fitted one where from
        return f"{symbol} {kind}" if kind.startswith("not fitted") else f"{symbol} from the {kind}"

    t = Table(title=f"{title}: eta_r = (1 - phi/phi_J)^-2 per ({', '.join(comp)})",
              caption=(f"{source_of('phi_J^0', low)}, {source_of('phi_J^mu', high)} "
                       "(stress sigma/sigma0); n = flowing phi values used"),
              title_justify="left", caption_justify="left")
    # a PSD: its name, then its equivalent bidisperse mixture's delta and alpha (for reference)
    heads = ("psd", "delta_eq", "alpha_eq") if comp == ("psd",) else ("delta", "alpha")
    has_ys = "phi_j0_yu_standish" in jam
    cols = (*heads, "phi_J^0", "n", *(("YS",) if has_ys else ()), "phi_J^mu", "n", *(("YS",) if has_ys else ()), "notes")
    for col in cols:
        t.add_column(col, justify="left" if col in ("notes", "psd") else "right")

    def cell(v, e):
        if not math.isfinite(v):
            return "-"
        return f"{v:.4f} ± {e:.2g}" if math.isfinite(e) else f"{v:.4f}"

    for where in itertools.product(*(jam[c].values for c in comp)):
        p = jam.sel(dict(zip(comp, where)))
        notes = [f"{lab}: {str(p[v + '_note'].values)}" for lab, v in (("0", "phi_j0"), ("mu", "phi_jmu"))
                 if str(p[v + "_note"].values) != "ok"]
        first = ((str(where[0]), f"{float(p['delta']):.4g}", f"{float(p['alpha']):.4g}") if comp == ("psd",)
                 else tuple(f"{v:g}" for v in where))
        ys = {v: (cell(float(p[f"{v}_yu_standish"]), math.nan),) if has_ys else () for v in ("phi_j0", "phi_jmu")}
        t.add_row(*first, cell(float(p["phi_j0"]), float(p["phi_j0_err"])), f"{int(p['phi_j0_npoints'])}",
                  *ys["phi_j0"], cell(float(p["phi_jmu"]), float(p["phi_jmu_err"])),
                  f"{int(p['phi_jmu_npoints'])}", *ys["phi_jmu"], "; ".join(notes))
    console.print(t)
    for (d, branch), (dev, n) in yu_standish_deviation(jam).items():
        if n:
            console.print(f"delta {d:g}, phi_J^{branch}: mean |fit - Yu-Standish| over {n} mixtures = {dev:.3f}")


def register(app: typer.Typer) -> None:
    """Add ``susp fit`` to the app."""
    app.command("fit")(fit)
