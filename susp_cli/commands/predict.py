"""``susp predict``: the bidisperse Wyart-Cates model x a packing model.

Three scenarios: ``fines`` (add small particles to a suspension of large
ones, the paper's Fig. 3b-d), ``coarse`` (add large particles to small ones,
Fig. 3e-g) and ``flow-curve`` (eta_r against stress).  Each validates every
option first, computes, and only then writes its outputs (atomically).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from susp_cli.commands.options import FLOAT, INTEGER, PATH, TEXT, Eta0Opt, Sigma0Opt, choices, table_console
from susp_cli.errors import InputError, check_range
from susp_cli.model.packing import DEFAULT_PHI_J0, DEFAULT_PHI_JMU, YS_CONSTANTS, YS_DEFAULT
from susp_cli.units import PhysicalUnits, add_physical_variables

STRESS_HELP_UNIT = "sigma/sigma0 with sigma0 = F0/(6 pi a_S^2)"

# --- option declarations shared by the three scenarios -----------------------------------------
DEFAULT_PHI_INIT = (0.50, 0.55, 0.57)  # the paper's Fig. 3
DeltaOpt = Annotated[float, typer.Option("--delta", metavar=FLOAT, help="size ratio a_L/a_S, >= 1")]
STRESS_HELP = (f"shear stress {STRESS_HELP_UNIT}, in [0, inf]; 'inf' (frictional limit) and 0 "
               "(frictionless limit) allowed; repeat for several")
StressOpt = Annotated[Optional[list[float]], typer.Option("--stress", metavar=FLOAT, help=STRESS_HELP)]
# the addition scenarios default to the frictional limit (the paper's Fig. 3)
AdditionStressOpt = Annotated[Optional[list[float]], typer.Option("--stress", metavar=FLOAT, help=STRESS_HELP,
                                                                  show_default="inf")]
# None: not given (--packing fitted takes no pure values), shown as the default it stands for
PhiJ0Opt = Annotated[Optional[float], typer.Option(
    "--phi-j0", metavar=FLOAT, show_default=f"{DEFAULT_PHI_J0:g}",
    help="frictionless jamming point of monodisperse spheres (as reported by "
         "Mari et al. 2014 and Singh et al. 2018); the pure-species value of the packing model")]
PhiJmuOpt = Annotated[Optional[float], typer.Option(
    "--phi-jmu", metavar=FLOAT, show_default=f"{DEFAULT_PHI_JMU:g}",
    help="frictional (mu = 1) jamming point of monodisperse spheres (as reported by "
         "Mari et al. 2014 and Singh et al. 2018); the pure-species value of the packing model")]
PackingOpt = Annotated[str, typer.Option(
    "--packing", metavar=TEXT,
    help="packing model for phi_J(delta, alpha): yu-standish, de-larrard, or fitted "
         "(jamming points from `susp fit`, needs --jamming); others can be registered")]
JammingOpt = Annotated[Optional[str], typer.Option(
    "--jamming", metavar=PATH, help="jamming.nc written by `susp fit` (with --packing fitted)")]
YSOpt = Annotated[Optional[str], typer.Option(
    "--ys-constants", metavar=choices(YS_CONSTANTS),
    help="Yu-Standish constant set (with --packing yu-standish)", show_default=YS_DEFAULT)]
OutputOpt = Annotated[Optional[str], typer.Option("--output", "-o", metavar=PATH,
                                                  help="write the prediction to this NetCDF file (.nc)")]
PlotOpt = Annotated[Optional[str], typer.Option("--plot", metavar=PATH,
                                                help="draw the figure to this file (.png, .pdf or .svg)")]
PhiInitOpt = Annotated[Optional[list[float]], typer.Option(
    "--phi-init", metavar=FLOAT, show_default=", ".join(f"{p:.2f}" for p in DEFAULT_PHI_INIT),
    help="solids fraction of the initial monodisperse suspension, in (0, 1); repeat for several")]
PathOpt = Annotated[str, typer.Option(
    "--path", metavar=TEXT,
    help="what is held fixed while particles are added: fixed-liquid (dry particles added "
         "to the same liquid, phi grows), replace-liquid (total volume fixed: the added particles "
         "displace an equal volume of liquid, phi grows faster), constant-phi (the added particles "
         "replace the initial species, phi stays phi_init)")]
# points of one prediction at most (each costs a few floats in every output
# variable; 1e7 is ~1 GB of arrays and minutes of plotting)
MAX_POINTS = 2_000_000

NAlphaOpt = Annotated[int, typer.Option("--n-alpha", metavar=INTEGER,
                                        help="number of alpha points in [0, 1], in [3, 100001]")]


def stress_grid(stresses: list[float], stress_range, n_stress: int) -> list[float]:
    """The stresses of a flow curve [sigma/sigma0]: the listed ones plus ``--n-stress``
    log-spaced in ``--stress-range``; with neither, 0, inf and 1e-2 to 1e3."""
    check_range("--n-stress", n_stress, 2, 10000)
    if stress_range is not None:
        lo, hi = stress_range
        check_range("--stress-range LO", lo, 0.0, math.inf, lo_open=True, hi_open=True)
        check_range("--stress-range HI", hi, lo, math.inf, lo_open=True, hi_open=True)
        return sorted(set(stresses) | set(np.logspace(math.log10(lo), math.log10(hi), int(n_stress)).tolist()))
    if not stresses:
        return sorted({0.0, math.inf} | set(np.logspace(-2, 3, int(n_stress)).tolist()))
    return list(stresses)


def _validate_common(delta, stress, phi_j0, phi_jmu, packing, jamming, ys_constants, output, plot,
                     sigma0_pa=None, eta0_pa_s=None, default_stress=(math.inf,)):
    """Check every common option; returns (sorted stresses, PhysicalUnits, phi_j0, phi_jmu), the
    monodisperse jamming points as given or their defaults."""
    from susp_cli.model.io import FIGURE_SUFFIXES, check_output_path
    from susp_cli.model.packing import get_packing

    if packing == "fitted":
        for option, value in (("--phi-j0", phi_j0), ("--phi-jmu", phi_jmu)):
            if value is not None:
                raise InputError(f"{option} = {value}: not used with --packing fitted, whose jamming points "
                                 "(the pure ends included) come from --jamming")
    phi_j0 = DEFAULT_PHI_J0 if phi_j0 is None else phi_j0
    phi_jmu = DEFAULT_PHI_JMU if phi_jmu is None else phi_jmu
    check_range("--delta", delta, 1.0, math.inf, hi_open=True)
    stresses = list(default_stress) if not stress else list(stress)
    for s in stresses:
        check_range("--stress", s, 0.0, None)
    check_range("--phi-j0", phi_j0, 0.0, 1.0, lo_open=True, hi_open=True)
    check_range("--phi-jmu", phi_jmu, 0.0, 1.0, lo_open=True, hi_open=True)
    if phi_jmu > phi_j0:
        # Friction only adds constraints, so spheres with mu > 0 jam at or below the frictionless
        # point; the other order turns the Wyart-Cates curve into shear thinning.
        raise InputError(f"--phi-jmu = {phi_jmu}: must be in (0, --phi-j0 = {phi_j0}]"
                         " (frictional spheres jam at or below the frictionless point)")
    get_packing(packing)
    if packing == "fitted" and jamming is None:
        raise InputError("--jamming: required with --packing fitted (a jamming.nc written by `susp fit`)")
    if packing != "fitted" and jamming is not None:
        raise InputError(f"--jamming = {jamming}: only used with --packing fitted (got --packing {packing})")
    if ys_constants is not None and packing != "yu-standish":
        raise InputError(f"--ys-constants = {ys_constants}: only used with --packing yu-standish")
    if output is not None:
        check_output_path(output, "--output", (".nc",), kind="susp predict")
    if plot is not None:
        check_output_path(plot, "--plot", FIGURE_SUFFIXES)
    if output is not None and plot is not None and Path(output).resolve() == Path(plot).resolve():
        raise InputError(f"--plot = {plot}: same file as --output")
    units = PhysicalUnits.from_options(sigma0_pa, eta0_pa_s)
    return sorted(set(float(s) for s in stresses)), units, phi_j0, phi_jmu


def build_model(packing: str, phi_j0: float, phi_jmu: float, jamming: str | None = None,
                ys_constants: str | None = None):
    """The Wyart-Cates model over the chosen packing model (one instance per branch)."""
    from susp_cli.model.packing import make_packing
    from susp_cli.model.wyart_cates import WyartCates

    options: dict = {}
    if packing == "yu-standish":
        options["constants"] = ys_constants or YS_DEFAULT
    if packing == "fitted":
        from susp_cli.model.io import open_jamming

        options["jamming"] = open_jamming(jamming)
        options["source"] = str(jamming)
    return WyartCates(make_packing(packing, "0", phi_j0, **options),
                      make_packing(packing, "mu", phi_jmu, **options))


def _attrs(packing, phi_j0, phi_jmu, jamming, ys_constants) -> dict:
    attrs = {"packing": packing}
    if packing == "fitted":
        attrs["jamming_file"] = str(jamming)
        attrs["packing_summary"] = f"fitted jamming points from {Path(str(jamming)).name} (PCHIP in alpha)"
    else:
        attrs.update(pure_phi_j0=float(phi_j0), pure_phi_jmu=float(phi_jmu))
        name = {"yu-standish": "Yu-Standish", "de-larrard": "de Larrard"}.get(packing, packing)
        if packing == "yu-standish":
            attrs["ys_constants"] = ys_constants or YS_DEFAULT
            name += f" ({attrs['ys_constants']} constants)"
        attrs["packing_summary"] = (f"{name} packing, monodisperse phi_J^0 = {phi_j0:g}, "
                                    f"phi_J^mu = {phi_jmu:g}")
    return attrs


def _console():
    return table_console(140)


def _fmt_eta(x: float) -> str:
    if math.isinf(x):
        return "jammed"
    if math.isnan(x):
        return "-"
    return f"{x:.4g}"


def _fmt_at(x: float, digits: int) -> str:
    """Where the lowest eta_r lies (alpha, x_add or phi there): '-' where nothing flows."""
    return "-" if math.isnan(x) else f"{x:.{digits}f}"


def _fmt_stress(s: float) -> str:
    return "inf" if math.isinf(s) else f"{s:.4g}"


def _fmt_si(x: float) -> str:
    """A value in SI units (Pa, Pa s, 1/s) for a table cell."""
    if math.isnan(x):
        return "-"
    return "inf" if math.isinf(x) else f"{x:.4g}"


def _write_outputs(ds, fig, output, plot, console):
    from susp_cli.model.io import write_outputs

    write_outputs(ds, output, fig, plot, console)


def _addition(scenario: str, delta, phi_init, stress, phi_j0, phi_jmu, packing, jamming, ys_constants, path,
              n_alpha, output, plot, sigma0_pa=None, eta0_pa_s=None) -> None:
    from rich.table import Table

    from susp_cli.model.packing import FittedPacking
    from susp_cli.model.scenarios import PATHS, path_summary, predict_addition

    stresses, units, phi_j0, phi_jmu = _validate_common(delta, stress, phi_j0, phi_jmu, packing, jamming, ys_constants, output,
                                       plot, sigma0_pa, eta0_pa_s)
    p0s = list(DEFAULT_PHI_INIT) if not phi_init else list(phi_init)
    for p in p0s:
        check_range("--phi-init", p, 0.0, 1.0, lo_open=True, hi_open=True)
    p0s = sorted(set(float(p) for p in p0s))
    if path not in PATHS:
        raise InputError(f"--path = {path}: must be one of {', '.join(PATHS)}")
    check_range("--n-alpha", n_alpha, 3, 100001)
    n_points = len(p0s) * len(stresses) * int(n_alpha)
    if n_points > MAX_POINTS:
        raise InputError(f"--n-alpha x --phi-init x --stress = {int(n_alpha)} x {len(p0s)} x {len(stresses)} = "
                         f"{n_points:.3g} points: at most {MAX_POINTS:.0e}; use fewer of them")
    model = build_model(packing, phi_j0, phi_jmu, jamming, ys_constants)
    if isinstance(model.frictionless, FittedPacking):
        for m in (model.frictionless, model.frictional):
            m.phi_j(delta, np.array([0.0, 1.0]))  # InputError unless the file covers alpha in [0, 1]
    ds = predict_addition(model, scenario, delta, p0s, stresses, n_alpha=int(n_alpha), path=path)
    ds.attrs.update(_attrs(packing, phi_j0, phi_jmu, jamming, ys_constants))
    ds = add_physical_variables(ds, units)
    fig = None
    if plot is not None:
        from susp_cli.plotting.model import addition_figure

        fig = addition_figure(ds, units=units)
    console = _console()

    what = "small particles added to large" if scenario == "fines" else "large particles added to small"
    summary = Table(title=f"susp predict {scenario}: {what}, delta = {delta:g}, path {path}",
                    caption=model.describe(), title_justify="left", caption_justify="left")
    columns = ["phi_init", "stress"] + (["stress [Pa]"] if units.sigma0_pa else []) + ["eta_r start", "lowest eta_r"]
    columns += (["eta start [Pa s]", "lowest eta [Pa s]"] if units.eta0_pa_s else [])
    for col in columns + ["at alpha", "phi there", "start/lowest", "flows for alpha in"]:
        summary.add_column(col, justify="right")
    for r in path_summary(ds):
        lo, hi = r["alpha_flow"]
        cells = [f"{r['phi_init']:.3g}", _fmt_stress(r["stress"])]
        if units.sigma0_pa:
            cells.append(_fmt_si(float(units.stress_pa(r["stress"]))))
        cells += [_fmt_eta(r["eta_start"]), _fmt_eta(r["eta_min"])]
        if units.eta0_pa_s:
            cells += [_fmt_si(float(units.eta_pa_s(r["eta_start"]))), _fmt_si(float(units.eta_pa_s(r["eta_min"])))]
        summary.add_row(*cells, _fmt_at(r["alpha_min"], 3), _fmt_at(r["phi_min"], 4),
                        "-" if math.isnan(r["reduction"]) else ("inf" if math.isinf(r["reduction"])
                                                                else f"{r['reduction']:.3g}x"),
                        "nowhere" if math.isnan(lo) else f"[{lo:.3f}, {hi:.3f}]")
    console.print(summary)
    alpha = ds["alpha"].values
    picks = sorted(set(int(np.argmin(np.abs(alpha - a))) for a in np.linspace(0, 1, 11)))
    if scenario == "coarse":
        picks = picks[::-1]
    for s in stresses:
        what = "eta_r (phi), eta [Pa s]" if units.eta0_pa_s else "eta_r (phi)"
        t = Table(title=f"{what} along the path, stress = {_fmt_stress(s)}{units.stress_text(s)}",
                  title_justify="left")
        t.add_column("alpha", justify="right")
        t.add_column("phi_m", justify="right")
        for p in p0s:
            t.add_column(f"phi_init {p:.3g}", justify="right")
        sub = ds.sel(stress=s)
        for i in picks:
            cells = [f"{alpha[i]:.2f}", f"{float(sub['phi_m'].values[0, i]):.4f}"]
            for k in range(len(p0s)):
                phi = float(sub["phi"].values[k, i])
                eta_r = float(sub["eta_r"].values[k, i])
                cell = f"{_fmt_eta(eta_r)} ({'-' if math.isnan(phi) else f'{phi:.3f}'})"
                if units.eta0_pa_s:
                    cell += f", {_fmt_si(float(units.eta_pa_s(eta_r)))}"
                cells.append(cell)
            t.add_row(*cells)
        console.print(t)
    _write_outputs(ds, fig, output, plot, console)


def fines(delta: DeltaOpt = 4.0, phi_init: PhiInitOpt = None, stress: AdditionStressOpt = None,
          phi_j0: PhiJ0Opt = None, phi_jmu: PhiJmuOpt = None,
          packing: PackingOpt = "yu-standish", jamming: JammingOpt = None, ys_constants: YSOpt = None,
          path: PathOpt = "fixed-liquid", n_alpha: NAlphaOpt = 201, output: OutputOpt = None,
          plot: PlotOpt = None, sigma0_pa: Sigma0Opt = None,
          eta0_pa_s: Eta0Opt = None) -> None:
    """Add small particles (fines) to a monodisperse suspension of large ones (paper Fig. 3b-d).

    alpha runs from 0 upward; with the default path the liquid volume is fixed, so
    phi = phi_init/(phi_init + (1-alpha)(1-phi_init)).
    """
    _addition("fines", delta, phi_init, stress, phi_j0, phi_jmu, packing, jamming, ys_constants, path,
              n_alpha, output, plot, sigma0_pa, eta0_pa_s)


def coarse(delta: DeltaOpt = 4.0, phi_init: PhiInitOpt = None, stress: AdditionStressOpt = None,
           phi_j0: PhiJ0Opt = None, phi_jmu: PhiJmuOpt = None,
           packing: PackingOpt = "yu-standish", jamming: JammingOpt = None, ys_constants: YSOpt = None,
           path: PathOpt = "fixed-liquid", n_alpha: NAlphaOpt = 201, output: OutputOpt = None,
           plot: PlotOpt = None, sigma0_pa: Sigma0Opt = None,
           eta0_pa_s: Eta0Opt = None) -> None:
    """Add large particles (coarse) to a monodisperse suspension of small ones (paper Fig. 3e-g).

    alpha runs from 1 downward; with the default path the liquid volume is fixed, so
    phi = phi_init/(phi_init + alpha(1-phi_init)).
    """
    _addition("coarse", delta, phi_init, stress, phi_j0, phi_jmu, packing, jamming, ys_constants, path,
              n_alpha, output, plot, sigma0_pa, eta0_pa_s)


def flow_curve(
    delta: DeltaOpt = 4.0,
    alpha: Annotated[Optional[list[float]], typer.Option(
        "--alpha", metavar=FLOAT,
        help="small-particle fraction of the solids, in [0, 1]; repeat for several (required)")] = None,
    phi: Annotated[Optional[list[float]], typer.Option(
        "--phi", metavar=FLOAT, help="solids volume fraction, in (0, 1); repeat for several (required)")] = None,
    stress: StressOpt = None,
    stress_range: Annotated[Optional[tuple[float, float]], typer.Option(
        "--stress-range", metavar="LO HI",
        help=f"log-spaced stresses from LO to HI ({STRESS_HELP_UNIT}), 0 < LO < HI < inf; "
             "with neither this nor --stress: 0.01 to 1000 plus the limits 0 and inf")] = None,
    n_stress: Annotated[int, typer.Option("--n-stress", metavar=INTEGER,
                                          help="number of stresses in --stress-range, in [2, 10000]")] = 50,
    phi_j0: PhiJ0Opt = None, phi_jmu: PhiJmuOpt = None,
    packing: PackingOpt = "yu-standish", jamming: JammingOpt = None, ys_constants: YSOpt = None,
    output: OutputOpt = None, plot: PlotOpt = None, sigma0_pa: Sigma0Opt = None, eta0_pa_s: Eta0Opt = None,
) -> None:
    """eta_r against stress at given (alpha, phi): the bidisperse flow curve.

    The onset of friction moves with composition: sigma0_eff/sigma0 = 1/(alpha + (1-alpha) delta)^2.
    """
    from rich.table import Table

    from susp_cli.model.scenarios import predict_flow_curve

    listed = list(stress) if stress else []
    stresses, units, phi_j0, phi_jmu = _validate_common(delta, listed, phi_j0, phi_jmu, packing, jamming, ys_constants, output,
                                       plot, sigma0_pa, eta0_pa_s, default_stress=())
    if not alpha:
        raise InputError("--alpha: required (small-particle fraction of the solids, in [0, 1]; repeatable)")
    if not phi:
        raise InputError("--phi: required (solids volume fraction, in (0, 1); repeatable)")
    for a in alpha:
        check_range("--alpha", a, 0.0, 1.0)
    for p in phi:
        check_range("--phi", p, 0.0, 1.0, lo_open=True, hi_open=True)
    stresses = stress_grid(stresses, stress_range, n_stress)
    alphas = sorted(set(float(a) for a in alpha))
    phis = sorted(set(float(p) for p in phi))
    model = build_model(packing, phi_j0, phi_jmu, jamming, ys_constants)
    model.jamming_points(delta, np.asarray(alphas))  # InputError if a fitted file does not cover them
    ds = predict_flow_curve(model, delta, alphas, phis, stresses)
    ds.attrs.update(_attrs(packing, phi_j0, phi_jmu, jamming, ys_constants))
    ds = add_physical_variables(ds, units)
    fig = None
    if plot is not None:
        from susp_cli.plotting.model import flow_curve_figure

        fig = flow_curve_figure(ds, units=units)
    console = _console()

    info = Table(title=f"susp predict flow-curve: delta = {delta:g}", caption=model.describe(),
                 title_justify="left", caption_justify="left")
    columns = ["alpha", "phi", "sigma0_eff"] + (["sigma0_eff [Pa]"] if units.sigma0_pa else [])
    columns += ["phi_J^0", "phi_J^mu", "eta_r(stress->0)", "eta_r(stress->inf)"]
    columns += ["eta(stress->0) [Pa s]", "eta(stress->inf) [Pa s]"] if units.eta0_pa_s else []
    for col in columns:
        info.add_column(col, justify="right")
    combos = [(a, p) for a in alphas for p in phis]
    for a, p in combos:
        st = model.evaluate(delta, a, p, np.array([0.0, math.inf]))
        cells = [f"{a:g}", f"{p:g}", f"{float(st.sigma0_eff[0]):.4g}"]
        if units.sigma0_pa:
            cells.append(_fmt_si(float(units.stress_pa(st.sigma0_eff[0]))))
        cells += [f"{float(st.phi_j0[0]):.4f}", f"{float(st.phi_jmu[0]):.4f}", _fmt_eta(float(st.eta_r[0])),
                  _fmt_eta(float(st.eta_r[1]))]
        if units.eta0_pa_s:
            cells += [_fmt_si(float(units.eta_pa_s(st.eta_r[0]))), _fmt_si(float(units.eta_pa_s(st.eta_r[1])))]
        info.add_row(*cells)
    console.print(info)
    s_all = ds["stress"].values
    if len(s_all) > 16:  # a readable sample: the limits, and about a dozen log-spaced stresses
        fin = np.nonzero(np.isfinite(s_all) & (s_all > 0))[0]
        keep = set(np.nonzero(~(np.isfinite(s_all) & (s_all > 0)))[0].tolist())
        keep |= set(fin[np.unique(np.linspace(0, len(fin) - 1, 12).round().astype(int))].tolist()) if fin.size else set()
        rows = sorted(keep)
    else:
        rows = list(range(len(s_all)))
    rate = units.sigma0_pa is not None and units.eta0_pa_s is not None
    what = "eta_r" + (", eta [Pa s]" if units.eta0_pa_s else "") + (", shear rate [1/s]" if rate else "")
    t = Table(title=f"{what} against stress", caption=f"stress = {STRESS_HELP_UNIT}", title_justify="left",
              caption_justify="left")
    t.add_column("stress", justify="right")
    if units.sigma0_pa:
        t.add_column("stress [Pa]", justify="right")
    for a, p in combos:
        t.add_column(f"alpha {a:g}, phi {p:g}", justify="right")

    def cell(a, p, i) -> str:
        point = ds.sel(alpha=a, phi=p).isel(stress=i)
        text = _fmt_eta(float(point["eta_r"]))
        if units.eta0_pa_s:
            text += f", {_fmt_si(float(point['eta_pa_s']))}"
        if rate:
            text += f", {_fmt_si(float(point['shear_rate_per_s']))}"
        return text

    for i in rows:
        first = [_fmt_stress(float(s_all[i]))] + ([_fmt_si(float(ds["stress_pa"].values[i]))] if units.sigma0_pa else [])
        t.add_row(*first, *[cell(a, p, i) for a, p in combos])
    console.print(t)
    _write_outputs(ds, fig, output, plot, console)


#: further ``susp predict`` sub-commands, added by the modules that define them (imported by cli.py
#: before the commands register), so that those modules import this one and not the other way round
EXTRA_COMMANDS: dict = {}


def register(app: typer.Typer) -> None:
    """Add ``susp predict fines|coarse|flow-curve|psd`` to the app."""
    predict_app = typer.Typer(
        help=("Predict eta_r with the bidisperse Wyart-Cates model: phi_m = f phi_J^mu + (1-f) phi_J^0, "
              "f = exp(-sigma0_eff/stress), phi_J from a packing model.  Stresses in " + STRESS_HELP_UNIT + "."),
        no_args_is_help=True, rich_markup_mode=None,
    )
    predict_app.command("fines")(fines)
    predict_app.command("coarse")(coarse)
    predict_app.command("flow-curve")(flow_curve)
    for name, command in EXTRA_COMMANDS.items():  # e.g. `psd` (commands/predict_psd.py adds itself)
        predict_app.command(name)(command)
    app.add_typer(predict_app, name="predict")
