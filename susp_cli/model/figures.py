"""Figures of the model's outputs (matplotlib, Agg backend; nothing is shown).

Each function takes a dataset made by :mod:`susp_cli.model.scenarios` or
:mod:`susp_cli.model.fit` and returns a ``matplotlib.figure.Figure``; the
caller saves it.  Jammed states (eta_r = inf) cannot sit on a log axis, so
they are drawn as bars in a "jammed" strip above each viscosity panel.
"""

from __future__ import annotations

import math

import numpy as np

from susp_cli.units import NONE, PhysicalUnits

ALPHA_LABEL = r"$\alpha$ (small-particle fraction of the solids)"
PHI_LABEL = r"$\phi$ (solids volume fraction)"
ETA_LABEL = r"$\eta_r = \eta/\eta_0$"
STRESS_LABEL = r"$\sigma/\sigma_0$  [$\sigma_0 = F_0/(6\pi a_S^2)$]"


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _stress_text(s: float) -> str:
    if math.isinf(s):
        return r"$\sigma/\sigma_0 = \infty$"
    if s == 0:
        return r"$\sigma/\sigma_0 = 0$"
    return rf"$\sigma/\sigma_0 = {s:g}$"


def _colors(n: int):
    plt = _plt()
    # blue (lowest phi_init) to dark, as in the paper's Fig. 3
    return plt.cm.viridis(np.linspace(0.85, 0.0, n)) if n > 1 else [plt.cm.viridis(0.3)]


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
    ax.set_ylabel("jammed", rotation=0, ha="right", va="center", fontsize=8, color="0.3")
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


def addition_figure(ds, units: PhysicalUnits = NONE):
    """Fig. 3-style panels per stress: (a) phi and phi_m vs alpha, (b) eta_r vs alpha, (c) eta_r vs phi.

    With ``units`` (sigma0 [Pa], eta0 [Pa s]) the viscosity axes are eta [Pa s] and the
    panel titles give each stress in Pa too."""
    plt = _plt()
    stresses = ds["stress"].values
    p0s = ds["phi_init"].values
    alpha = ds["alpha"].values
    scenario = ds.attrs.get("scenario", "fines")
    colors = _colors(len(p0s))
    nrow = len(stresses)
    fig = plt.figure(figsize=(13.5, 4.3 * nrow), layout="constrained")
    outer = fig.add_gridspec(nrow, 3)
    arrow = (r"adding small particles $\rightarrow$" if scenario == "fines"
             else r"$\leftarrow$ adding large particles")
    letters = iter("abcdefghijklmnopqrstuvwxyz" * 4)
    for row, s in enumerate(stresses):
        sub = ds.sel(stress=s)
        phi = sub["phi"].values            # (phi_init, alpha)
        eta_r = sub["eta_r"].values
        eta = eta_r * units.viscosity_scale  # what the viscosity axes show: eta_r, or eta in Pa s
        jam = sub["jammed"].values.astype(bool)
        pm = sub["phi_m"].isel(phi_init=0).values
        j0 = sub["phi_j0"].isel(phi_init=0).values
        jmu = sub["phi_jmu"].isel(phi_init=0).values

        # (a) phi and phi_m against alpha
        ax = fig.add_subplot(outer[row, 0])
        for k, c in enumerate(colors):
            flow = np.where(jam[k], np.nan, phi[k])
            ax.plot(alpha, flow, color=c, lw=2, label=rf"$\phi$ from $\phi_{{init}} = {p0s[k]:.3g}$")
            ax.plot(alpha, phi[k], color=c, lw=1, ls=":")
        ax.plot(alpha, pm, color="k", lw=2, label=r"$\phi_m$")
        if not (math.isinf(s) or s == 0):
            ax.plot(alpha, j0, color="0.55", lw=1.2, ls="--", label=r"$\phi_J^0$")
            ax.plot(alpha, jmu, color="0.55", lw=1.2, ls="-.", label=r"$\phi_J^\mu$")
        finite_phi = phi[np.isfinite(phi)]
        ax.set_ylim(max(0.0, finite_phi.min() - 0.03), min(1.0, max(np.nanmax(pm), np.nanmax(j0)) + 0.08))
        ax.set_xlim(0, 1)
        ax.set_xlabel(ALPHA_LABEL)
        ax.set_ylabel(r"$\phi$, $\phi_m$")
        ax.set_title(f"({next(letters)}) {_stress_text(s)}{units.stress_text(s)}: " + r"$\phi$ and $\phi_m$",
                     fontsize=10, loc="left")
        from matplotlib.lines import Line2D

        handles, labels = ax.get_legend_handles_labels()
        handles.append(Line2D([], [], color="0.4", ls=":", lw=1))
        labels.append(r"$\phi$ where jammed ($\phi \geq \phi_m$)")
        ax.legend(handles, labels, fontsize=7.5, frameon=False, loc="best")

        ylim = tuple(v * units.viscosity_scale for v in _eta_ylim(eta_r))
        # (b) eta_r against alpha and (c) eta_r against phi, each with its jammed strip
        for col, (xs, xlabel, what) in enumerate(((np.broadcast_to(alpha, phi.shape), ALPHA_LABEL, r"$\alpha$"),
                                                  (phi, PHI_LABEL, r"$\phi$")), start=1):
            cell = outer[row, col].subgridspec(2, 1, height_ratios=[0.04 + 0.035 * len(p0s), 1],
                                               hspace=0.03)
            strip = fig.add_subplot(cell[0])
            ax = fig.add_subplot(cell[1], sharex=strip)
            for k, c in enumerate(colors):
                x = xs[k]
                ax.plot(x, np.where(jam[k], np.nan, eta[k]), color=c, lw=2,
                        label=rf"$\phi_{{init}} = {p0s[k]:.3g}$")
                start = 0 if scenario == "fines" else len(alpha) - 1
                if np.isfinite(eta[k, start]):
                    ax.plot(x[start], eta[k, start], "o", color=c, ms=5)
            ax.set_yscale("log")
            ax.set_ylim(*ylim)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(units.viscosity_label(ETA_LABEL))
            ax.grid(True, which="major", color="0.9", lw=0.6)
            if col == 1:
                ax.set_xlim(0, 1)
                strip_x = alpha
                rows = [jam[k] for k in range(len(p0s))]
                _jam_strip(strip, strip_x, rows, colors)
                ax.text(0.5, 0.03, arrow, transform=ax.transAxes, ha="center", va="bottom", fontsize=8.5,
                        color="0.25")
                ax.legend(fontsize=7.5, loc="best", frameon=False, title="o: initial suspension",
                          title_fontsize=7.5)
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
            strip.set_title(f"({next(letters)}) {_stress_text(s)}{units.stress_text(s)}: "
                            + (r"$\eta$" if units.eta0_pa_s else r"$\eta_r$") + " against " + what,
                            fontsize=10, loc="left")
    title = ("Adding small particles to a suspension of large ones" if scenario == "fines"
             else "Adding large particles to a suspension of small ones")
    path = {"fixed-liquid": "liquid volume fixed", "replace-liquid": "total volume fixed (added particles replace liquid)",
            "constant-phi": r"$\phi$ fixed (added particles replace the initial species)"}.get(ds.attrs.get("path"), "")
    fig.suptitle(f"{title}: $\\Delta = {ds.attrs.get('delta', float('nan')):g}$, {path}\n"
                 f"{_short_packing(ds.attrs.get('packing_summary', ds.attrs.get('packing_model', '')))}", fontsize=11)
    return fig


def _short_packing(desc: str) -> str:
    desc = desc.replace("; phi_J^mu", ";\nphi_J^mu") if len(desc) > 90 else desc
    return desc.replace("phi_J^0", r"$\phi_J^0$").replace("phi_J^mu", r"$\phi_J^\mu$").replace(
        "phi_L", r"$\phi_L$").replace("phi_S", r"$\phi_S$").replace("phi_j0", r"$\phi_J^0$").replace(
        "phi_jmu", r"$\phi_J^\mu$")


def flow_curve_figure(ds, units: PhysicalUnits = NONE):
    """eta_r against stress, log-log, one curve per (alpha, phi); the 0 and inf limits as lines.

    With ``units`` the stress axis is sigma [Pa] (given sigma0) and the viscosity axis
    eta [Pa s] (given eta0)."""
    plt = _plt()
    from matplotlib.lines import Line2D
    from matplotlib.transforms import blended_transform_factory

    stress = ds["stress"].values
    finite = np.isfinite(stress) & (stress > 0)
    x_stress = stress * units.stress_scale  # what the stress axis shows: sigma/sigma0, or sigma in Pa
    alphas, phis = ds["alpha"].values, ds["phi"].values
    combos = [(a, p) for a in alphas for p in phis]
    colors = _colors(len(combos))
    any_jam = bool(ds["jammed"].values[..., finite].any()) if finite.any() else False
    fig = plt.figure(figsize=(7.0, 5.4), layout="constrained")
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
        label = rf"$\alpha = {a:g}$, $\phi = {p:g}$"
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
    ax.grid(True, which="major", color="0.9", lw=0.6)
    handles, labels = ax.get_legend_handles_labels()
    extra = []
    if (stress == 0).any():
        extra.append((Line2D([], [], color="0.4", ls=":", lw=1), r"$\sigma/\sigma_0 = 0$ (frictionless limit)"))
    if np.isposinf(stress).any():
        extra.append((Line2D([], [], color="0.4", ls="--", lw=1), r"$\sigma/\sigma_0 = \infty$ (frictional limit)"))
    extra.append((Line2D([], [], color="0.4", ls="none", marker="^", ms=7), r"onset $\sigma_0^{eff}(\alpha)$"))
    ax.legend(handles + [h for h, _ in extra], labels + [t for _, t in extra], fontsize=8, frameon=False,
              loc="upper left")
    title = (f"Flow curves, $\\Delta = {ds.attrs.get('delta', float('nan')):g}$\n"
             f"{_short_packing(ds.attrs.get('packing_summary', ds.attrs.get('packing_model', '')))}")
    if strip is not None:
        _jam_strip(strip, xs, jam_rows, colors)
        strip.set_xscale("log")
        strip.set_title(title, fontsize=8.5, loc="left")
    else:
        ax.set_title(title, fontsize=8.5, loc="left")
    return fig


def jamming_figure(jam, ys_curves: dict | None = None):
    """phi_J^0 and phi_J^mu against alpha per delta, with error bars (the paper's Fig. 2a-b).

    ``ys_curves``: optional ``{(branch, delta): (alpha, phi_j)}`` model
    predictions drawn dashed in the colour of that delta.
    """
    plt = _plt()
    deltas = jam["delta"].values
    alpha = jam["alpha"].values
    colors = plt.cm.plasma(np.linspace(0.0, 0.8, len(deltas))) if len(deltas) > 1 else [plt.cm.plasma(0.2)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    for ax, (branch, var, title) in zip(axes, (("0", "phi_j0", r"(a) frictionless $\phi_J^0$ (low-stress branch)"),
                                                ("mu", "phi_jmu", r"(b) frictional $\phi_J^\mu$ (high-stress branch)"))):
        any_flagged = False
        for d, c in zip(deltas, colors):
            y = jam[var].sel(delta=d).values
            e = jam[var + "_err"].sel(delta=d).values
            ok = np.isfinite(y)
            ax.errorbar(alpha[ok], y[ok], yerr=np.where(np.isfinite(e[ok]), e[ok], 0), color=c, marker="o",
                        ms=5, lw=1.6, capsize=3, label=rf"$\Delta = {d:g}$ (fit)")
            if var + "_note" in jam:
                flagged = ok & (jam[var + "_note"].sel(delta=d).values.astype(str) != "ok")
                if flagged.any():  # clipped to the jammed bound, or otherwise doubtful
                    ax.plot(alpha[flagged], y[flagged], "o", ms=8, mfc="white", mec=c, mew=1.5, zorder=5)
                    any_flagged = True
            if ys_curves and (branch, float(d)) in ys_curves:
                a_m, p_m = ys_curves[(branch, float(d))]
                ax.plot(a_m, p_m, color=c, ls="--", lw=1.2)
        from matplotlib.lines import Line2D

        handles, labels = ax.get_legend_handles_labels()
        if ys_curves:
            handles.append(Line2D([], [], color="0.4", ls="--", lw=1.2))
            labels.append("Yu-Standish")
        if any_flagged:
            handles.append(Line2D([], [], color="0.4", ls="none", marker="o", ms=8, mfc="white", mew=1.5))
            labels.append("flagged (e.g. clipped to a jammed point)")
        ax.legend(handles, labels, fontsize=8, frameon=False)
        stress = jam[var + "_stress"].values
        s = stress[np.isfinite(stress)]
        sub = f" ($\\sigma/\\sigma_0 = {s.flat[0]:g}$)" if s.size else ""
        ax.set_title(title + sub, fontsize=10, loc="left")
        ax.set_xlabel(ALPHA_LABEL)
        ax.set_ylabel(r"$\phi_J^0$" if branch == "0" else r"$\phi_J^\mu$")
        ax.set_xlim(-0.03, 1.03)
        ax.grid(True, color="0.92", lw=0.6)
    return fig
