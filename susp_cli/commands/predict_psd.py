"""``susp predict psd``: the Wyart-Cates model for a particle size distribution.

Flow curves and jamming points of a PSD (a CSV file, ``--lognormal`` or
``--normal``), or, with ``--add FILE2``, what happens as a second powder is
mixed in (the table of ``susp predict fines``).  Every option is checked
before anything is computed; outputs are written atomically at the end.
"""

from __future__ import annotations

import math
from typing import Annotated, Optional

import numpy as np
import typer

from susp_cli.commands.options import (FLOAT, INTEGER, PATH, Eta0Opt, LognormalOpt, NClassesOpt, NormalOpt, PsdOpt, Sigma0Opt,
                                      N_CLASSES_DEFAULT, SizeUnitOpt)
from susp_cli.commands.predict import (DEFAULT_PHI_INIT, EXTRA_COMMANDS, MAX_POINTS, JammingOpt, OutputOpt,
                                       PackingOpt, PathOpt, PhiInitOpt, PhiJ0Opt, PhiJmuOpt, PlotOpt, StressOpt,
                                       YSOpt, _attrs, _console, _fmt_at, _fmt_eta, _fmt_stress, _validate_common,
                                       _write_outputs, build_model, stress_grid)
from susp_cli.errors import InputError, check_range
from susp_cli.model.psd import mass_fraction_of_phi, phi_of_mass_fraction
from susp_cli.units import add_physical_variables

def _given(psd, lognormal, normal) -> list[str]:
    """The size-distribution options given, as typed (--psd, --lognormal, --normal)."""
    return [name for name, v in (("--psd", psd), ("--lognormal", lognormal), ("--normal", normal)) if v is not None]


def _load(psd, lognormal, normal, size_unit, n_classes, option="--psd"):
    from susp_cli.model.psd import lognormal_psd, normal_psd, read_psd_csv

    given = _given(psd, lognormal, normal)
    if len(given) != 1:
        raise InputError(("--psd: required, or --lognormal D50 SIGMA_LN or --normal MEAN SD" if not given else
                          f"{given[1]}: give one of --psd, --lognormal, --normal, not several"))
    if psd is not None:
        if n_classes is not None:  # a file has its own classes
            raise InputError(f"--n-classes = {n_classes}: only with --lognormal or --normal; {option} = {psd} has "
                             "its own size classes")
        return read_psd_csv(psd, size_unit, option)
    n_classes = N_CLASSES_DEFAULT if n_classes is None else n_classes
    if lognormal is not None:
        return lognormal_psd(*lognormal, n_classes=n_classes, size_unit=size_unit)
    return normal_psd(*normal, n_classes=n_classes, size_unit=size_unit)


def psd(psd: PsdOpt = None, lognormal: LognormalOpt = None, normal: NormalOpt = None,
        size_unit: SizeUnitOpt = None, n_classes: NClassesOpt = None,
        phi: Annotated[Optional[list[float]], typer.Option(
            "--phi", metavar=FLOAT, help="solids volume fraction, in (0, 1); repeat for several "
                                         "(required without --add)")] = None,
        mass_fraction: Annotated[Optional[list[float]], typer.Option(
            "--mass-fraction", metavar=FLOAT,
            help="solids mass fraction (wt% / 100), in (0, 1), in place of --phi; needs --densities; "
                 "repeat for several")] = None,
        densities: Annotated[Optional[tuple[float, float]], typer.Option(
            "--densities", metavar=FLOAT,
            help="RHO_SOLID RHO_LIQUID: densities of the solids and of the liquid, in one unit (e.g. g/cm3; only their ratio "
                 "enters), for --mass-fraction: phi = (w/rho_s)/(w/rho_s + (1-w)/rho_l)")] = None,
        stress: StressOpt = None,
        stress_range: Annotated[Optional[tuple[float, float]], typer.Option(
            "--stress-range", metavar="LO HI",
            help="log-spaced stresses from LO to HI, 0 < LO < HI < inf; with neither this nor --stress: "
                 "0.01 to 1000 plus the limits 0 and inf (with --add: inf)")] = None,
        n_stress: Annotated[int, typer.Option("--n-stress", metavar=INTEGER,
                                              help="number of stresses in --stress-range, in [2, 10000]")] = 50,
        phi_j0: PhiJ0Opt = None, phi_jmu: PhiJmuOpt = None,
        packing: PackingOpt = "yu-standish", jamming: JammingOpt = None, ys_constants: YSOpt = None,
        add: Annotated[Optional[str], typer.Option(
            "--add", metavar=PATH, help="CSV of a second powder (fine or coarse) mixed into the first; "
                                        "same columns as --psd")] = None,
        phi_init: PhiInitOpt = None, path: PathOpt = "fixed-liquid",
        n_add: Annotated[int, typer.Option("--n-add", metavar=INTEGER,
                                           help="points of the added fraction x_add in [0, 1], "
                                                "in [3, 10001] (with --add)")] = 101,
        output: OutputOpt = None, plot: PlotOpt = None, sigma0_pa: Sigma0Opt = None,
        eta0_pa_s: Eta0Opt = None) -> None:
    """Flow curves and jamming points of a particle size distribution (PSD).

    Jamming points from the n-component packing model (or, with --packing fitted, from the
    equivalent bidisperse mixture matching the number moments M_0..M_3); onset
    sigma0_eff = F0/<a>_V^2 with the volume-weighted mean radius; stresses in
    sigma0 = F0/(6 pi a_S^2), a_S the small radius of the equivalent bidisperse mixture.
    """
    from susp_cli.model.scenarios import PATHS

    listed = list(stress) if stress else []
    default = (math.inf,) if add is not None and stress_range is None else ()
    stresses, units, phi_j0, phi_jmu = _validate_common(1.0, listed, phi_j0, phi_jmu, packing, jamming, ys_constants, output,
                                       plot, sigma0_pa, eta0_pa_s, default_stress=default)
    stresses = stress_grid(stresses, stress_range, n_stress)
    if add is None:
        for name, value in (("--phi-init", phi_init), ("--path", None if path == "fixed-liquid" else path)):
            if value:
                raise InputError(f"{name}: only used with --add (without it, give --phi)")
        phi = _phi_from_options(phi, mass_fraction, densities)
    else:
        for name, value in (("--mass-fraction", mass_fraction), ("--densities", densities)):
            if value:
                raise InputError(f"{name}: not used with --add (give --phi-init, the initial suspension)")
        if phi:
            raise InputError("--phi: not used with --add (give --phi-init, the initial suspension)")
        for p in (phi_init or []):
            check_range("--phi-init", p, 0.0, 1.0, lo_open=True, hi_open=True)
        if path not in PATHS:
            raise InputError(f"--path = {path}: must be one of {', '.join(PATHS)}")
        check_range("--n-add", n_add, 3, 10001)
    first = _load(psd, lognormal, normal, size_unit, n_classes)
    model = build_model(packing, phi_j0, phi_jmu, jamming, ys_constants)
    if add is None:
        attrs = _attrs(packing, phi_j0, phi_jmu, jamming, ys_constants)
        _flow(model, first, sorted(set(phi)), stresses, units, output, plot, attrs, densities)
    else:
        from susp_cli.model.psd import read_psd_csv

        second = read_psd_csv(add, None, "--add")
        p0s = sorted(set(float(p) for p in (phi_init or DEFAULT_PHI_INIT)))
        if len(p0s) * len(stresses) * int(n_add) > MAX_POINTS:
            raise InputError(f"--n-add x --phi-init x --stress = {int(n_add)} x {len(p0s)} x {len(stresses)}: "
                             f"at most {MAX_POINTS:.0e} points")
        _addition(model, first, second, p0s, stresses, int(n_add), path, units, output, plot,
                  _attrs(packing, phi_j0, phi_jmu, jamming, ys_constants))


def _psd_caption(ds, prefix="") -> str:
    u = ds.attrs["length_unit"]
    return (f"equivalent bidisperse mixture (number moments M_0..M_3 matched): delta = "
            f"{float(ds[prefix + 'delta_eq']):.4g}, alpha = {float(ds[prefix + 'alpha_eq']):.4g}, "
            f"a_S = {float(ds[prefix + 'a_s_eq']):.4g} {u}, a_L = {float(ds[prefix + 'a_l_eq']):.4g} {u}; "
            f"<a>_V = {float(ds[prefix + 'volume_mean_radius']):.4g} {u}\n"
            f"sizes as read: Dv10 / Dv50 / Dv90 = {float(ds[prefix + 'd10']):.4g} / {float(ds[prefix + 'd50']):.4g}"
            f" / {float(ds[prefix + 'd90']):.4g} {u}, D[3,2] = {float(ds[prefix + 'd32']):.4g} {u}, "
            f"D[4,3] = {float(ds[prefix + 'd43']):.4g} {u}")


def _phi_from_options(phi, mass_fraction, densities) -> list[float]:
    """The solids volume fractions asked for, by --phi or by --mass-fraction with --densities."""
    if phi and mass_fraction:
        raise InputError("--mass-fraction: give --phi or --mass-fraction, not both")
    if mass_fraction and densities is None:
        raise InputError("--densities: required with --mass-fraction (RHO_SOLID RHO_LIQUID, in one unit)")
    if densities is not None:
        if not mass_fraction:
            raise InputError("--densities: only used with --mass-fraction (give the mass fractions)")
        check_range("--densities RHO_SOLID", densities[0], 0.0, math.inf, lo_open=True, hi_open=True)
        check_range("--densities RHO_LIQUID", densities[1], 0.0, math.inf, lo_open=True, hi_open=True)
    if mass_fraction:
        out = []
        for w in mass_fraction:
            check_range("--mass-fraction", w, 0.0, 1.0, lo_open=True, hi_open=True)
            p = phi_of_mass_fraction(float(w), *densities)
            if not 0.0 < p < 1.0:  # a density ratio so extreme that phi rounds to 0 or 1
                raise InputError(f"--mass-fraction = {w}: gives phi = {p:g} with --densities "
                                 f"{densities[0]:g} {densities[1]:g}; must be in (0, 1)")
            out.append(p)
        return out
    if not phi:
        raise InputError("--phi: required (solids volume fraction, in (0, 1); repeatable), "
                         "or --mass-fraction with --densities")
    for p in phi:
        check_range("--phi", p, 0.0, 1.0, lo_open=True, hi_open=True)
    return [float(p) for p in phi]


def _outside_line(ds) -> str:
    return ("; delta_eq outside the jamming file's deltas: the nearest delta's jamming points are used"
            if ds.attrs.get("delta_outside_jamming_file") else "")


def _flow(model, first, phis, stresses, units, output, plot, attrs, densities=None) -> None:
    from rich.table import Table

    from susp_cli.model.psd_scenarios import predict_psd

    ds = predict_psd(model, first, phis, stresses)
    ds.attrs.update(attrs)
    if densities is not None:
        rho_s, rho_l = (float(v) for v in densities)
        ds["mass_fraction"] = ("phi", [mass_fraction_of_phi(p, rho_s, rho_l) for p in ds["phi"].values],
                               {"units": "1", "long_name": "solids mass fraction (from --mass-fraction)"})
        ds.attrs.update(solid_to_liquid_density_ratio=rho_s / rho_l,
                        phi_from=f"--mass-fraction with --densities {rho_s:g} {rho_l:g}: "
                                 "phi = (w/rho_s)/(w/rho_s + (1-w)/rho_l)")
    ds = add_physical_variables(ds, units)
    fig = None
    if plot is not None:
        from susp_cli.plotting.model import flow_curve_figure

        view = ds[["eta_r", "jammed", "phi_m", "f", "sigma0_eff", "phi_j0", "phi_jmu"]].expand_dims(
            alpha=[float(ds["alpha_eq"])])
        view["sigma0_eff"] = view["sigma0_eff"].broadcast_like(view["eta_r"])
        fig = flow_curve_figure(view, units=units)
    console = _console()
    info = Table(title=f"susp predict psd: {first.describe()}",
                 caption=_psd_caption(ds) + _outside_line(ds) + "\n" + model.describe() + "\nstress unit: "
                 + ds.attrs["stress_unit"], title_justify="left", caption_justify="left")
    with_mass = "mass_fraction" in ds
    for col in (("mass fraction",) if with_mass else ()) + (
            "phi", "sigma0_eff", "phi_J^0", "phi_J^mu", "eta_r(stress->0)", "eta_r(stress->inf)"):
        info.add_column(col, justify="right")
    from susp_cli.model.psd_scenarios import _evaluate

    for i, p in enumerate(ds["phi"].values):
        ends = _evaluate(float(ds["phi_j0"]), float(ds["phi_jmu"]), float(ds["sigma0_eff"]), p,
                         np.array([0.0, math.inf]))
        mass = [f"{float(ds['mass_fraction'].values[i]):.4g}"] if with_mass else []
        info.add_row(*mass, f"{p:.4g}", f"{float(ds['sigma0_eff']):.4g}", f"{float(ds['phi_j0']):.4f}",
                     f"{float(ds['phi_jmu']):.4f}", _fmt_eta(float(ends.eta_r[0])), _fmt_eta(float(ends.eta_r[1])))
    console.print(info)
    s_all = ds["stress"].values
    rows = list(range(len(s_all)))
    if len(rows) > 16:
        fin = np.nonzero(np.isfinite(s_all) & (s_all > 0))[0]
        keep = set(np.nonzero(~(np.isfinite(s_all) & (s_all > 0)))[0].tolist())
        keep |= set(fin[np.unique(np.linspace(0, len(fin) - 1, 12).round().astype(int))].tolist())
        rows = sorted(keep)
    t = Table(title="eta_r against stress", title_justify="left")
    t.add_column("stress", justify="right")
    for i, p in enumerate(ds["phi"].values):
        t.add_column(f"w {float(ds['mass_fraction'].values[i]):.4g}, phi {p:.4g}" if with_mass else f"phi {p:g}",
                     justify="right")
    for i in rows:
        t.add_row(_fmt_stress(float(s_all[i])), *[_fmt_eta(float(v)) for v in ds["eta_r"].values[:, i]])
    console.print(t)
    _write_outputs(ds, fig, output, plot, console)


def _addition(model, first, second, p0s, stresses, n_add, path, units, output, plot, attrs) -> None:
    from rich.table import Table

    from susp_cli.model.psd_scenarios import addition_summary, predict_psd_addition

    ds = predict_psd_addition(model, first, second, p0s, stresses, n_add=n_add, path=path)
    ds.attrs.update(attrs)
    ds = add_physical_variables(ds, units)
    fig = None
    if plot is not None:
        from susp_cli.plotting.model import addition_figure

        view = ds[["phi", "phi_m", "eta_r", "jammed", "phi_j0", "phi_jmu"]].rename(x_add="alpha")
        view.attrs.update(ds.attrs, scenario="psd", initial_powder=first.source, added_powder=second.source)
        fig = addition_figure(view, units=units)
    console = _console()
    summary = Table(title=f"susp predict psd --add: {second.describe()} added to {first.describe()}, path {path}",
                    caption=("x_add: volume fraction of the solids that is the added powder" + _outside_line(ds)
                             + "\n" + model.describe() + "\nstress unit: " + ds.attrs["stress_unit"]),
                    title_justify="left", caption_justify="left")
    for col in ("phi_init", "stress", "eta_r start", "lowest eta_r", "at x_add", "phi there", "start/lowest",
                "flows for x_add in"):
        summary.add_column(col, justify="right")
    for r in addition_summary(ds):
        lo, hi = r["x_add_flow"]
        red = r["reduction"]
        summary.add_row(f"{r['phi_init']:.3g}", _fmt_stress(r["stress"]), _fmt_eta(r["eta_start"]),
                        _fmt_eta(r["eta_min"]), _fmt_at(r["x_add_min"], 3), _fmt_at(r["phi_min"], 4),
                        "-" if math.isnan(red) else ("inf" if math.isinf(red) else f"{red:.3g}x"),
                        "nowhere" if math.isnan(lo) else f"[{lo:.3f}, {hi:.3f}]")
    console.print(summary)
    x = ds["x_add"].values
    picks = sorted(set(int(np.argmin(np.abs(x - a))) for a in np.linspace(0, 1, 11)))
    for s in stresses:
        t = Table(title=f"eta_r (phi) along the path, stress = {_fmt_stress(s)}", title_justify="left")
        for col in ("x_add", "delta_eq", "alpha_eq", "phi_m", *[f"phi_init {p:.3g}" for p in p0s]):
            t.add_column(col, justify="right")
        sub = ds.sel(stress=s)
        for i in picks:
            cells = [f"{x[i]:.2f}", f"{float(ds['delta_eq'].values[i]):.3g}", f"{float(ds['alpha_eq'].values[i]):.3f}",
                     f"{float(sub['phi_m'].values[0, i]):.4f}"]
            for k in range(len(p0s)):
                ph = float(sub["phi"].values[k, i])
                cells.append(f"{_fmt_eta(float(sub['eta_r'].values[k, i]))} ({'-' if math.isnan(ph) else f'{ph:.3f}'})")
            t.add_row(*cells)
        console.print(t)
    _write_outputs(ds, fig, output, plot, console)


EXTRA_COMMANDS["psd"] = psd
