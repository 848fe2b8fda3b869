"""Figures of the constitutive model's predictions (``susp predict ... --plot``).

Each function takes a dataset made by :mod:`susp_cli.model.scenarios` and
returns a ``matplotlib.figure.Figure`` (Agg, nothing is shown); the caller
saves it.  They draw in the house style with the axis labels of
:mod:`susp_cli.plotting.style`, as the figures of simulation results do.
Jammed states (eta_r = inf) cannot sit on a log axis, so they are drawn as
bars in a "jammed" strip above each viscosity panel.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.transforms import blended_transform_factory  # noqa: E402

from susp_cli.plotting.style import LABELS, SYMBOLS, series_colors, styled, value_label  # noqa: E402
from susp_cli.units import NONE, PhysicalUnits  # noqa: E402

ALPHA_LABEL, PHI_LABEL, ETA_LABEL, STRESS_LABEL = (LABELS[k] for k in ("alpha", "phi", "eta_r", "stress"))


def _colors(n: int):
    # light (lowest phi_init) to dark, as in the paper's Fig. 3
    return series_colors(n, reverse=True)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i, j] (inclusive) where ``mask`` is True."""
    runs, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if not m and start is not None:
            runs.append((start, i - 1))
            start = None
    if start is not None:
        runs.append((start, len(mask) - 1))
    return runs


def _jam_strip(ax, x, jammed_rows, colors, edge_pad=0.0):
    """Bars over the x ranges where each curve is jammed, one row per curve."""
    n = len(jammed_rows)
    ax.set_ylim(-0.5, n - 0.5)
    ax.set_yticks([])
    ax.set_facecolor("0.93")
    for k, (jam, c) in enumerate(zip(jammed_rows, colors)):
        for i, j in _runs(np.asarray(jam, dtype=bool)):
            lo = x[i] - edge_pad if i == 0 else 0.5 * (x[i - 1] + x[i])
            hi = x[j] + edge_pad if j == len(x) - 1 else 0.5 * (x[j] + x[j + 1])
            ax.plot([lo, hi], [n - 1 - k, n - 1 - k], color=c, lw=4, solid_capstyle="butt")
    _strip_style(ax)


def _strip_style(ax):
    ax.set_ylabel("jammed", rotation=0, ha="right", va="center", color="0.3")
    ax.tick_params(axis="x", labelbottom=False)
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)


def _eta_ylim(eta: np.ndarray) -> tuple[float, float]:
    finite = eta[np.isfinite(eta)]
    if finite.size == 0:
        return 1.0, 10.0
    # show the flowing curves well, without letting the divergence at jamming squash them
    top = np.percentile(finite, 90)
    top = 10 ** math.ceil(math.log10(max(top, 10.0)) + 0.5)
    return 1.0, min(top, 1e6)


def _first_phi_init(var) -> np.ndarray:
    """A variable of the path at the first phi_init, or as it is where it has no such dimension."""
    return (var.isel(phi_init=0) if "phi_init" in var.dims else var).values


@styled
def addition_figure(ds, units: PhysicalUnits = NONE) -> Figure:
    """Fig. 3-style panels per stress: (a) phi and phi_m vs alpha, (b) eta_r vs alpha, (c) eta_r vs phi.

    With ``units`` (sigma0 [Pa], eta0 [Pa s]) the viscosity axes are eta [Pa s] and the
    panel titles give each stress in Pa too."""
    stresses = ds["stress"].values
    p0s = ds["phi_init"].values
    alpha = ds["alpha"].values
    scenario = ds.attrs.get("scenario", "fines")
    colors = _colors(len(p0s))
    nrow = len(stresses)
    fig = Figure(figsize=(11.0, 3.6 * nrow), layout="constrained")
    outer = fig.add_gridspec(nrow, 3)
    arrow = {"fines": r"adding small particles $\rightarrow$", "coarse": r"$\leftarrow$ adding large particles",
             "psd": r"adding the second powder $\rightarrow$"}.get(scenario, "")
    # the path's coordinate: alpha for two species; for two powders (susp predict psd --add) the
    # fraction of the solids that is the added powder
    x_label, x_sym = ((r"$x_\mathrm{add}$ (fraction of the solids that is the added powder)", r"$x_\mathrm{add}$")
                      if scenario == "psd" else (ALPHA_LABEL, r"$\alpha$"))
    letters = iter("abcdefghijklmnopqrstuvwxyz" * 4)
    for row, s in enumerate(stresses):
        sub = ds.sel(stress=s)
        phi = sub["phi"].values            # (phi_init, alpha)
        eta_r = sub["eta_r"].values
        eta = eta_r * units.viscosity_scale  # what the viscosity axes show: eta_r, or eta in Pa s
        jam = sub["jammed"].values.astype(bool)
        # the packing of the mixture along the path: the same for every phi_init (a PSD
        # addition stores it once, without that dimension)
        pm, j0, jmu = (_first_phi_init(sub[v]) for v in ("phi_m", "phi_j0", "phi_jmu"))

        # (a) phi and phi_m against alpha
        ax = fig.add_subplot(outer[row, 0])
        for k, c in enumerate(colors):
            flow = np.where(jam[k], np.nan, phi[k])
            ax.plot(alpha, flow, color=c, lw=2, label=rf"$\phi$ from ${SYMBOLS['phi_init']} = {p0s[k]:.3g}$")
            ax.plot(alpha, phi[k], color=c, lw=1, ls=":")
        ax.plot(alpha, pm, color="k", lw=2, label=f"${SYMBOLS['phi_m']}$")
        if not (math.isinf(s) or s == 0):
            ax.plot(alpha, j0, color="0.55", lw=1.2, ls="--", label=f"${SYMBOLS['phi_j0']}$")
            ax.plot(alpha, jmu, color="0.55", lw=1.2, ls="-.", label=f"${SYMBOLS['phi_jmu']}$")
        finite_phi = phi[np.isfinite(phi)]
        ax.set_ylim(max(0.0, finite_phi.min() - 0.03), min(1.0, max(np.nanmax(pm), np.nanmax(j0)) + 0.08))
        ax.set_xlim(0, 1)
        ax.set_xlabel(x_label)
        ax.set_ylabel(LABELS["phi_and_phi_m"])
        ax.set_title(f"({next(letters)}) {value_label('stress', s)}{units.stress_text(s)}: " + r"$\phi$ and $\phi_m$",
                     loc="left")
        handles, labels = ax.get_legend_handles_labels()
        handles.append(Line2D([], [], color="0.4", ls=":", lw=1))
        labels.append(r"$\phi$ where jammed ($\phi \geq \phi_m$)")
        ax.legend(handles, labels, frameon=False, loc="best")

        ylim = tuple(v * units.viscosity_scale for v in _eta_ylim(eta_r))
        # (b) eta_r against alpha and (c) eta_r against phi, each with its jammed strip
        for col, (xs, xlabel, what) in enumerate(((np.broadcast_to(alpha, phi.shape), x_label, x_sym),
                                                  (phi, PHI_LABEL, r"$\phi$")), start=1):
            cell = outer[row, col].subgridspec(2, 1, height_ratios=[0.04 + 0.035 * len(p0s), 1],
                                               hspace=0.03)
            strip = fig.add_subplot(cell[0])
            ax = fig.add_subplot(cell[1], sharex=strip)
            for k, c in enumerate(colors):
                x = xs[k]
                ax.plot(x, np.where(jam[k], np.nan, eta[k]), color=c, lw=2,
                        label=rf"${SYMBOLS['phi_init']} = {p0s[k]:.3g}$")
                start = 0 if scenario == "fines" else len(alpha) - 1
                if np.isfinite(eta[k, start]):
                    ax.plot(x[start], eta[k, start], "o", color=c, ms=5)
            ax.set_yscale("log")
            ax.set_ylim(*ylim)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(units.viscosity_label(ETA_LABEL))
            if col == 1:
                ax.set_xlim(0, 1)
                strip_x = alpha
                rows = [jam[k] for k in range(len(p0s))]
                _jam_strip(strip, strip_x, rows, colors)
                ax.text(0.5, 0.03, arrow, transform=ax.transAxes, ha="center", va="bottom", color="0.25")
                ax.legend(loc="best", frameon=False, title="o: initial suspension",
                          title_fontsize="small")
            else:
                flow_phi = phi[~jam & np.isfinite(phi)]
                lo = p0s.min() - 0.02
                hi = min(1.0, (flow_phi.max() if flow_phi.size else p0s.max()) + 0.04)
                ax.set_xlim(lo, hi)
                # each curve's jammed phi range along its own path
                n = len(p0s)
                strip.set_ylim(-0.5, n - 0.5)
                strip.set_yticks([])
                strip.set_facecolor("0.93")
                for k, c in enumerate(colors):
                    pj = phi[k][jam[k] & np.isfinite(phi[k])]
                    if pj.size:
                        strip.plot([pj.min(), max(pj.max(), hi)], [n - 1 - k] * 2, color=c, lw=4,
                                   solid_capstyle="butt")
                _strip_style(strip)
            strip.set_title(f"({next(letters)}) {value_label('stress', s)}{units.stress_text(s)}: "
                            + (r"$\eta$" if units.eta0_pa_s else r"$\eta_r$") + " against " + what, loc="left")
    title = {"fines": "Adding small particles to a suspension of large ones",
             "coarse": "Adding large particles to a suspension of small ones",
             "psd": f"Adding {ds.attrs.get('added_powder', 'a second powder')} to "
                    f"{ds.attrs.get('initial_powder', 'a powder')}"}[scenario]
    what_mix = "" if scenario == "psd" else f"{value_label('delta', ds.attrs.get('delta', float('nan')))}, "
    path = {"fixed-liquid": "liquid volume fixed", "replace-liquid": "total volume fixed (added particles replace liquid)",
            "constant-phi": r"$\phi$ fixed (added particles replace the initial species)"}.get(ds.attrs.get("path"), "")
    fig.suptitle(f"{title}: {what_mix}{path}\n"
                 f"{_short_packing(ds.attrs.get('packing_summary', ds.attrs.get('packing_model', '')))}")
    return fig


def _short_packing(desc: str) -> str:
    desc = desc.replace("; phi_J^mu", ";\nphi_J^mu") if len(desc) > 90 else desc
    return desc.replace("phi_J^0", r"$\phi_J^0$").replace("phi_J^mu", r"$\phi_J^\mu$").replace(
        "phi_L", r"$\phi_L$").replace("phi_S", r"$\phi_S$").replace("phi_j0", r"$\phi_J^0$").replace(
        "phi_jmu", r"$\phi_J^\mu$")


@styled
def flow_curve_figure(ds, units: PhysicalUnits = NONE) -> Figure:
    """eta_r against stress, log-log, one curve per (alpha, phi); the 0 and inf limits as lines.

    With ``units`` the stress axis is sigma [Pa] (given sigma0) and the viscosity axis
    eta [Pa s] (given eta0)."""
    stress = ds["stress"].values
    finite = np.isfinite(stress) & (stress > 0)
    x_stress = stress * units.stress_scale  # what the stress axis shows: sigma/sigma0, or sigma in Pa
    alphas, phis = ds["alpha"].values, ds["phi"].values
    combos = [(a, p) for a in alphas for p in phis]
    colors = _colors(len(combos))
    any_jam = bool(ds["jammed"].values[..., finite].any()) if finite.any() else False
    fig = Figure(figsize=(5.6, 4.2), layout="constrained")
    if any_jam:
        gs = fig.add_gridspec(2, 1, height_ratios=[0.04 + 0.035 * len(combos), 1], hspace=0.03)
        strip = fig.add_subplot(gs[0])
        ax = fig.add_subplot(gs[1], sharex=strip)
    else:
        strip, ax = None, fig.add_subplot()
    xs = x_stress[finite] if finite.any() else np.array([1e-2, 1e3]) * units.stress_scale
    x_lo, x_hi = xs.min() / 1.5, xs.max() * 1.5
    on_bottom = blended_transform_factory(ax.transData, ax.transAxes)
    jam_rows = []
    for (a, p), c in zip(combos, colors):
        sub = ds.sel(alpha=a, phi=p)
        eta = sub["eta_r"].values * units.viscosity_scale
        jam = sub["jammed"].values.astype(bool)
        label = f"{value_label('alpha', a)}, {value_label('phi', p)}"
        if finite.any():
            ax.plot(x_stress[finite], np.where(jam[finite], np.nan, eta[finite]), "-", color=c, lw=2,
                    marker="o" if finite.sum() <= 12 else None, ms=4, label=label)
            label = None
        for lim, ls in ((0.0, ":"), (np.inf, "--")):
            idx = np.nonzero(stress == lim)[0]
            if idx.size and np.isfinite(eta[idx[0]]):
                ax.axhline(eta[idx[0]], color=c, ls=ls, lw=1, label=label)
                label = None
        s0 = float(sub["sigma0_eff"].values.flat[0]) * units.stress_scale
        if x_lo < s0 < x_hi:
            ax.plot([s0], [0.0], marker="^", ms=8, color=c, transform=on_bottom, clip_on=False)
        jam_rows.append(jam[finite] if finite.any() else np.zeros(2, bool))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(*(v * units.viscosity_scale for v in _eta_ylim(ds["eta_r"].values)))
    ax.set_xlabel(units.stress_label(STRESS_LABEL))
    ax.set_ylabel(units.viscosity_label(ETA_LABEL))
    handles, labels = ax.get_legend_handles_labels()
    extra = []
    if (stress == 0).any():
        extra.append((Line2D([], [], color="0.4", ls=":", lw=1), f"{value_label('stress', 0.0)} (frictionless limit)"))
    if np.isposinf(stress).any():
        extra.append((Line2D([], [], color="0.4", ls="--", lw=1),
                      f"{value_label('stress', math.inf)} (frictional limit)"))
    extra.append((Line2D([], [], color="0.4", ls="none", marker="^", ms=7),
                  f"onset ${SYMBOLS['sigma0_eff']}(\\alpha)$"))
    ax.legend(handles + [h for h, _ in extra], labels + [t for _, t in extra], frameon=False, loc="upper left")
    title = (f"Flow curves, {value_label('delta', ds.attrs.get('delta', float('nan')))}\n"
             f"{_short_packing(ds.attrs.get('packing_summary', ds.attrs.get('packing_model', '')))}")
    if strip is not None:
        _jam_strip(strip, xs, jam_rows, colors)
        strip.set_xscale("log")
        strip.set_title(title, loc="left")
    else:
        ax.set_title(title, loc="left")
    return fig
