"""The paper's rheology figures, drawn from a results dataset (``results.nc``,
dims ``delta, alpha, phi, stress, realization``, or ``psd, phi, stress,
realization`` for a campaign over size distributions; :mod:`susp_cli.schema`)
or a jamming dataset (``jamming.nc``, dims ``delta, alpha``).

* :func:`flow_curves`: eta_r against stress, one line per alpha or per phi (Fig. 1b-c),
  or per psd;
* :func:`eta_phi`: eta_r against phi, one line per alpha or per psd;
* :func:`eta_alpha`: eta_r against alpha, one line per phi or per stress (Fig. 1d-e);
* :func:`jamming_points`: phi_J^0 and phi_J^mu against alpha per delta, with
  the Yu-Standish curves (Fig. 2a-b);
* :func:`contact_contributions`: eta_r^LL, eta_r^LS, eta_r^SS over eta_r
  against alpha (Fig. 4a).

Statistics over realizations: :func:`susp_cli.analysis.realization_stats`,
the same that ``susp show`` prints and ``susp fit`` fits.  The point is the
mean over the realizations that flowed and the error bar its standard error
(the larger of the spread's and the jobs' own block-averaging errors pooled;
one realization: its own error).  A point is *jammed* when any of its
finished realizations jammed (its mean eta_r is then infinite): it is drawn as
an upward triangle at the top edge of the axes, in the colour of its line,
never hidden.  Missing and failed jobs are left out; a point with none
finished is a gap.

Units: stress sigma/sigma0 with sigma0 = F0/(6 pi a_S^2); eta_r = eta/eta0.
"""

from __future__ import annotations

import math

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from susp_cli.analysis import realization_stats  # noqa: E402
from susp_cli.errors import InputError, either  # noqa: E402
from susp_cli.model.fit import YS, yu_standish_from_endpoints  # noqa: E402,F401 (one home: the model)
from susp_cli.plotting.common import save  # noqa: E402
from susp_cli.plotting.style import LABELS, SYMBOLS, fmt, log_axes, series_colors, styled, value_label  # noqa: E402
from susp_cli.units import NONE, PhysicalUnits  # noqa: E402

__all__ = ["flow_curves", "eta_phi", "eta_alpha", "jamming_points", "contact_contributions", "curve_stats",
           "yu_standish_from_endpoints", "save", "JAMMED_GID", "STRESS_LABEL"]

STRESS_LABEL, ETA_LABEL, ALPHA_LABEL = LABELS["stress"], LABELS["eta_r"], LABELS["alpha"]
#: gid of the Line2D that carries the jammed markers of one series.
JAMMED_GID = "jammed"
#: gid of the open circles over the jamming points that `susp fit` flagged.
FLAGGED_GID = "flagged"
POOLED_GID = "pooled-pure-ends"  # the one pooled fit of the pure ends at an exact limit
JAMMED_Y = 0.965  # axes fraction of the jammed markers: just under the top edge
JAMMED_STEP = 0.045  # axes fraction between jammed markers of several series at one x
PAIRS = (("LL", "#0072B2", "s"), ("LS", "#009E73", "o"), ("SS", "#E69F00", "D"))

# ---------------------------------------------------------------------------
# selection and statistics
# ---------------------------------------------------------------------------


def pick(ds: xr.Dataset, dim: str, value: float | None, why: str = "") -> float:
    """The coordinate value of ``dim`` matching ``value``.

    ``None`` picks the only value when there is one.  Otherwise InputError
    naming the option ``--dim`` and listing the available values.
    """
    coord = np.asarray(ds[dim].values, dtype=float)
    avail = ", ".join(fmt(v) for v in coord)
    if value is None:
        if len(coord) == 1:
            return float(coord[0])
        raise InputError(f"--{dim}: required{why}, the dataset has several values (available: {avail})")
    hit = np.nonzero(np.isclose(coord, float(value), rtol=1e-6, atol=1e-12))[0]
    if len(hit) == 0:
        raise InputError(f"--{dim} = {fmt(value)}: not in the dataset (available: {avail})")
    return float(coord[hit[0]])


def pick_psd(ds: xr.Dataset, value: str | None, why: str = "") -> str:
    """The PSD name of ``--psd`` (the only one when ``None`` and there is one), else InputError."""
    names = [str(v) for v in ds["psd"].values]
    if value is None:
        if len(names) == 1:
            return names[0]
        raise InputError(f"--psd: required{why}, the dataset has several (available: {', '.join(names)})")
    if value not in names:
        raise InputError(f"--psd = {value}: not in the dataset (available: {', '.join(names)})")
    return value


def _series_label(dim: str, v) -> str:
    # a PSD is named, not a number with a symbol
    return f"PSD {v}" if dim == "psd" else value_label(dim, v)


def _fixed_text(fixed: dict) -> str:
    return ", ".join(f"{k} = {v if isinstance(v, str) else fmt(v)}" for k, v in fixed.items())


def curve_stats(ds: xr.Dataset, var: str = "eta_r", over: str | None = None) -> dict[str, np.ndarray]:
    """:func:`susp_cli.analysis.realization_stats` of one curve, as numpy arrays.

    ``ds`` is a selection whose only dimensions besides ``realization`` are
    the ones of the curve.  Keys ``mean``, ``sem``, ``jammed`` (bool),
    ``n`` (flowing realizations) and ``is_job`` (bool: a point some grid of
    the spec runs; a spec with a list of grids leaves the union's other points
    without jobs, and a curve joins its jobs across them).
    """
    st = realization_stats(ds, var, over=over)
    return {"mean": np.asarray(st["mean"].values, dtype=float), "sem": np.asarray(st["sem"].values, dtype=float),
            "jammed": np.asarray(st["jammed"].values, dtype=bool), "n": np.asarray(st["n"].values, dtype=int),
            "is_job": np.asarray((st["n_total"] > 0).values, dtype=bool)}


# ---------------------------------------------------------------------------
# drawing helpers
# ---------------------------------------------------------------------------


def _new_figure(ncols: int = 1, width: float | None = None) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(width or 4.8 * ncols, 3.0), dpi=200, layout="constrained")
    axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
    return fig, axes


def _plot_series(ax: Axes, x, stats, color, label, marker="o", jammed=True, ls="-") -> bool:
    """One curve with error bars, and its jammed points as triangles at the top
    edge.  Returns whether anything was drawn."""
    x = np.asarray(x, dtype=float)
    if "is_job" in stats and not np.all(stats["is_job"]):
        # points no grid runs are not gaps: the line joins the jobs on either side
        keep = np.asarray(stats["is_job"], dtype=bool)
        x = x[keep]
        stats = {k: (np.asarray(v)[keep] if np.ndim(v) and np.shape(v) == keep.shape else v) for k, v in stats.items()}
    mean, err = stats["mean"], stats["sem"]
    has_data = bool(np.isfinite(mean).any())
    ax.__dict__.setdefault("_susp_series", []).append(label)  # the legend keeps the order of the series
    if has_data:
        # error bars where known; points without one are still drawn
        yerr = np.where(np.isfinite(err), err, 0.0)
        ax.errorbar(x, mean, yerr=yerr, color=color, marker=marker, ls=ls, capsize=2, elinewidth=0.8,
                    label=label, zorder=3)
    jam = stats["jammed"]
    if jammed and jam.any():
        _mark_jammed(ax, x, jam, color)
        if not has_data:
            # a series that only jammed still gets its legend entry
            ax.plot([], [], color=color, marker=marker, label=label)
    return has_data or bool(jam.any())


def _mark_jammed(ax: Axes, x, jam, color) -> None:
    """Upward triangles at the top edge of ``ax`` at the jammed x (one Line2D
    with gid :data:`JAMMED_GID`); series jammed at the same x stack downward
    so that each one stays visible."""
    x = np.asarray(x, dtype=float)[jam]
    stack = ax.__dict__.setdefault("_susp_jammed_stack", {})
    y = []
    for xv in x:
        k = stack.get(round(float(xv), 12), 0)
        stack[round(float(xv), 12)] = k + 1
        y.append(JAMMED_Y - JAMMED_STEP * k)
    line = ax.plot(x, y, ls="", marker="^", ms=6, mfc=color, mec="black", mew=0.5,
                   transform=ax.get_xaxis_transform(), clip_on=False, zorder=4)[0]
    line.set_gid(JAMMED_GID)


def _runs_used(stats: list[dict]) -> tuple[int, int] | None:
    """(fewest, most) flowing realizations behind the drawn points."""
    n = np.concatenate([np.ravel(st["n"]) for st in stats]) if stats else np.array([], int)
    n = n[n > 0]
    return (int(n.min()), int(n.max())) if n.size else None


def _finish(ax: Axes, any_jammed: bool = False, n_real: tuple[int, int] | None = None) -> None:
    """Legend outside on the right: the series, what the error bars are (from
    ``n_real``, the fewest and most realizations behind a drawn point), and
    the jammed marker when there is one."""
    stack = ax.__dict__.get("_susp_jammed_stack")
    if stack:
        # headroom above the data for the band of jammed markers
        ax.autoscale_view()
        lo, hi = ax.get_ylim()
        frac = (1 - JAMMED_Y) + JAMMED_STEP * max(stack.values()) + 0.02
        if ax.get_yscale() == "log":
            if not 0 < lo < hi < math.inf:
                # nothing but jammed markers on the axis (every point jammed): no data range to
                # keep, and the linear default (-0.055, 0.055) has no logarithm; eta_r >= 1
                lo, hi = 1.0, 10.0
            ax.set_ylim(lo, hi * (hi / lo) ** (frac / (1 - frac)))
        else:
            ax.set_ylim(lo, hi + (hi - lo) * frac / (1 - frac))
    handles, labels = ax.get_legend_handles_labels()
    # matplotlib lists plain lines (a series that only jammed) before error-bar containers:
    # put the series back in the order they were drawn
    order = ax.__dict__.get("_susp_series", [])
    rank = {lab: k for k, lab in enumerate(order)}
    pairs = sorted(zip(handles, labels), key=lambda hl: rank.get(hl[1], len(order)))
    handles, labels = [h for h, _ in pairs], [lab for _, lab in pairs]
    handles.append(Line2D([], [], color="0.4", marker="|", ms=7, ls="", mew=0.8))
    if n_real is None:
        labels.append("error bar: s.e.m. over\nrealizations")
    elif n_real[1] <= 1:
        # one realization: the error bar is the job's own (block-averaged) standard error
        labels.append("error bar: standard error\n(blocking, 1 run)")
    elif n_real[0] == n_real[1]:
        labels.append(f"error bar: s.e.m. over\n{n_real[1]} realizations")
    else:
        labels.append(f"error bar: s.e.m. over {n_real[0]}-{n_real[1]}\nrealizations (1 run: its\nblock-averaged error)")
    if any_jammed:
        handles.append(Line2D([], [], ls="", marker="^", ms=6, mfc="0.6", mec="black", mew=0.5))
        labels.append("jammed")
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              frameon=False, handlelength=1.8)


# where the two rate-independent limits sit on a log stress axis: this many
# decades beyond the finite stresses, drawn as short plateaus of this half-width
LIMIT_GAP_DECADES = 0.9
LIMIT_HALF_DECADES = 0.3


def _limit_positions(stress: np.ndarray) -> dict[float, float]:
    """x positions of the stress 0 and inf plateaus on a log axis: beyond the
    finite stresses (or around 1 when there are none)."""
    finite = stress[(stress > 0) & np.isfinite(stress)]
    lo, hi = (finite.min(), finite.max()) if finite.size else (1.0, 1.0)
    return {0.0: lo / 10 ** LIMIT_GAP_DECADES, math.inf: hi * 10 ** LIMIT_GAP_DECADES}


def _plot_limits(ax: Axes, stress: np.ndarray, stats: dict, color) -> None:
    """The stress 0 and inf points of one flow curve as horizontal plateaus
    (eta_r does not depend on the stress there) with their error bars."""
    pos = _limit_positions(stress)
    for k, s in enumerate(stress):
        if s not in pos:
            continue
        x = pos[s]
        m, e = stats["mean"][k], stats["sem"][k]
        if np.isfinite(m):
            xs = [x / 10 ** LIMIT_HALF_DECADES, x * 10 ** LIMIT_HALF_DECADES]
            ax.plot(xs, [m, m], color=color, lw=2.2, solid_capstyle="butt", zorder=3)
            if np.isfinite(e):
                ax.errorbar([x], [m], yerr=[e], color=color, ls="", capsize=2, elinewidth=0.8, zorder=3)
        elif stats["jammed"][k]:
            _mark_jammed(ax, [x], np.array([True]), color)


def _label_limits(ax: Axes, stress: np.ndarray) -> None:
    """Dotted separators, ticks labelled 0 and inf under the plateaus, and the
    words 'frictionless limit' / 'frictional limit' above them; the log ticks
    of the finite stresses stay between the separators."""
    pos = _limit_positions(stress)
    finite = stress[(stress > 0) & np.isfinite(stress)]
    edges = {0.0: pos[0.0] * 10 ** (LIMIT_HALF_DECADES + 0.15), math.inf: pos[math.inf] / 10 ** (LIMIT_HALF_DECADES + 0.15)}
    lo = pos[0.0] / 10 ** (LIMIT_HALF_DECADES + 0.1) if 0.0 in stress else None
    hi = pos[math.inf] * 10 ** (LIMIT_HALF_DECADES + 0.1) if math.inf in stress else None
    cur = ax.get_xlim()
    ax.set_xlim(lo if lo is not None else cur[0], hi if hi is not None else cur[1])
    left = edges[0.0] if 0.0 in stress else -math.inf
    right = edges[math.inf] if math.inf in stress else math.inf
    ticks, labels, minor = [], [], []
    if finite.size:
        fmt = ax.xaxis.get_major_formatter()
        span = (finite.min() / 10, finite.max() * 10)
        ticks = [t for t in matplotlib.ticker.LogLocator().tick_values(*span) if left < t < right]
        fmt.set_locs(ticks)
        labels = [fmt(t) for t in ticks]
        minor = [t for t in matplotlib.ticker.LogLocator(subs=np.arange(2, 10)).tick_values(*span)
                 if left < t < right]
    for s, x in pos.items():
        if s not in stress:
            continue
        if finite.size:
            ax.axvline(edges[s], color="0.6", ls=":", lw=0.8, zorder=1)
        ticks.append(x)
        labels.append("$0$" if s == 0 else r"$\infty$")
        ax.annotate("frictionless\nlimit" if s == 0 else "frictional\nlimit", xy=(x, 0.97),
                    xycoords=("data", "axes fraction"), ha="center", va="top", fontsize="x-small", color="0.3")
    ax.set_xticks(ticks, labels)
    ax.set_xticks(minor, minor=True)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def _title(**fixed: float) -> str:
    return ",  ".join(_series_label(k, v) for k, v in fixed.items())


def _check_results(ds: xr.Dataset, needs: tuple[str, ...] = ("eta_r",)) -> None:
    from susp_cli.schema import check_results

    check_results(ds, source="results dataset", required=needs)


def _need_values(stats_list: list[dict], what: str) -> None:
    if not any(np.isfinite(s["mean"]).any() or s["jammed"].any() for s in stats_list):
        raise InputError(f"no finished state points {what} (all missing or failed)")


# ---------------------------------------------------------------------------
# Fig. 1b-c: flow curves
# ---------------------------------------------------------------------------


def _in_units(stats: dict, scale: float) -> dict:
    """Realization statistics of eta_r in the viscosity unit of the axis (eta_r, or eta [Pa s])."""
    return {**stats, "mean": stats["mean"] * scale, "sem": stats["sem"] * scale}


@styled
def flow_curves(ds: xr.Dataset, *, delta: float | None = None, phi: float | None = None,
                alpha: float | None = None, per: str | None = None, psd: str | None = None,
                units: PhysicalUnits = NONE) -> Figure:
    """eta_r against stress (log-log), one line per alpha at fixed (delta, phi)
    (Fig. 1c), per phi at fixed (delta, alpha) (Fig. 1b) or per delta at fixed
    (alpha, phi) (Fig. 2c, the onset moving with the size ratio); for a campaign over
    PSDs one line per psd at fixed phi or per phi at fixed ``psd`` (a name).
    ``per`` defaults to alpha (psd).  With ``units`` the stress axis is sigma [Pa]
    (given sigma0) and the viscosity axis eta [Pa s] (given eta0)."""
    _check_results(ds)
    is_psd = "psd" in ds.dims
    per = per or ("psd" if is_psd else "alpha")
    allowed = ("psd", "phi") if is_psd else ("alpha", "phi", "delta")
    if per not in allowed:
        raise InputError(f"--per = {per}: must be {either(allowed)} for a flow curve"
                         + (" of a campaign over PSDs" if is_psd else ""))
    why = f" for a flow curve per {per}"
    if is_psd:
        fixed = {"phi": pick(ds, "phi", phi, why)} if per == "psd" else {"psd": pick_psd(ds, psd, why)}
    elif per == "delta":
        fixed = {"alpha": pick(ds, "alpha", alpha, why), "phi": pick(ds, "phi", phi, why)}
    else:
        fixed_dim = "phi" if per == "alpha" else "alpha"
        fixed = {"delta": pick(ds, "delta", delta),
                 fixed_dim: pick(ds, fixed_dim, phi if fixed_dim == "phi" else alpha, why)}
    sub = ds.sel(fixed)
    stress = np.asarray(ds["stress"].values, dtype=float)
    fig, (ax,) = _new_figure()
    values = [str(v) for v in ds["psd"].values] if per == "psd" else np.asarray(ds[per].values, dtype=float)
    stats = [curve_stats(sub.sel({per: v}).transpose("stress", "realization")) for v in values]
    _need_values(stats, f"at {_fixed_text(fixed)}")
    stats = [_in_units(st, units.viscosity_scale) for st in stats]
    stress = stress * units.stress_scale  # sigma/sigma0, or sigma [Pa]: 0 and inf stay the limits
    any_jam = False
    # the finite stresses as curves; the exact limits 0 and inf as plateaus at the axis ends
    finite = (stress > 0) & np.isfinite(stress)
    for v, st, c in zip(values, stats, series_colors(len(values))):
        _plot_series(ax, stress[finite], {k: a[finite] for k, a in st.items()}, c, _series_label(per, v))
        if not finite.all():
            if not finite.any():
                ax.plot([], [], color=c, lw=2.2, label=_series_label(per, v))
            _plot_limits(ax, stress, st, c)
        any_jam |= bool(st["jammed"].any())
    log_axes(ax, "xy")
    if not finite.all():
        _label_limits(ax, stress)
    ax.set_xlabel(units.stress_label(STRESS_LABEL))
    ax.set_ylabel(units.viscosity_label(ETA_LABEL))
    ax.set_title(_title(**fixed))
    _finish(ax, any_jammed=any_jam, n_real=_runs_used(stats))
    return fig


# ---------------------------------------------------------------------------
# eta_r(phi): per alpha, or per PSD
# ---------------------------------------------------------------------------


@styled
def eta_phi(ds: xr.Dataset, *, delta: float | None = None, stress: float | None = None,
            units: PhysicalUnits = NONE) -> Figure:
    """eta_r against phi (log y) at fixed stress, one line per alpha at fixed delta,
    or one line per psd for a campaign over PSDs.  With ``units`` the viscosity
    axis is eta [Pa s] (given eta0) and the stress is also given in Pa."""
    _check_results(ds)
    per = "psd" if "psd" in ds.dims else "alpha"
    fixed = {} if per == "psd" else {"delta": pick(ds, "delta", delta)}
    fixed["stress"] = pick(ds, "stress", stress, " for eta_r against phi")
    sub = ds.sel(fixed)
    phi = np.asarray(ds["phi"].values, dtype=float)
    values = [str(v) for v in ds["psd"].values] if per == "psd" else np.asarray(ds[per].values, dtype=float)
    stats = [curve_stats(sub.sel({per: v}).transpose("phi", "realization")) for v in values]
    _need_values(stats, f"at {_fixed_text(fixed)}")
    stats = [_in_units(st, units.viscosity_scale) for st in stats]
    fig, (ax,) = _new_figure()
    any_jam = False
    for v, st, c in zip(values, stats, series_colors(len(values))):
        _plot_series(ax, phi, st, c, _series_label(per, v))
        any_jam |= bool(st["jammed"].any())
    log_axes(ax, "y")
    ax.set_xlabel(LABELS["phi"])
    ax.set_ylabel(units.viscosity_label(ETA_LABEL))
    ax.set_title(_title(**fixed) + units.stress_text(fixed["stress"]))
    _finish(ax, any_jammed=any_jam, n_real=_runs_used(stats))
    return fig


# ---------------------------------------------------------------------------
# Fig. 1d-e: eta_r(alpha)
# ---------------------------------------------------------------------------


@styled
def eta_alpha(ds: xr.Dataset, *, delta: float | None = None, phi: float | None = None,
              stress: float | None = None, per: str = "phi", units: PhysicalUnits = NONE) -> Figure:
    """eta_r against alpha (log y), one line per phi at fixed (delta, stress)
    (Fig. 1d) or per stress at fixed (delta, phi) (Fig. 1e).  With ``units`` the
    viscosity axis is eta [Pa s] (given eta0) and each stress is also given in Pa."""
    _check_results(ds)
    if per not in ("phi", "stress"):
        raise InputError(f"--per = {per}: must be phi or stress for eta_r against alpha")
    fixed_dim = "stress" if per == "phi" else "phi"
    d = pick(ds, "delta", delta)
    f = pick(ds, fixed_dim, stress if fixed_dim == "stress" else phi, f" for eta_r against alpha per {per}")
    sub = ds.sel(delta=d, **{fixed_dim: f})
    alpha = np.asarray(ds["alpha"].values, dtype=float)
    values = np.asarray(ds[per].values, dtype=float)
    stats = [curve_stats(sub.sel({per: v}).transpose("alpha", "realization")) for v in values]
    _need_values(stats, f"at delta = {fmt(d)}, {fixed_dim} = {fmt(f)}")
    stats = [_in_units(st, units.viscosity_scale) for st in stats]
    fig, (ax,) = _new_figure()
    any_jam = False
    colors = series_colors(len(values), "plasma" if per == "stress" else "viridis")
    for v, st, c in zip(values, stats, colors):
        _plot_series(ax, alpha, st, c, value_label(per, v) + (units.stress_text(v) if per == "stress" else ""))
        any_jam |= bool(st["jammed"].any())
    log_axes(ax, "y")
    ax.set_xlim(-0.04, 1.04)
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel(units.viscosity_label(ETA_LABEL))
    ax.set_title(_title(delta=d, **{fixed_dim: f}) + (units.stress_text(f) if fixed_dim == "stress" else ""))
    _finish(ax, any_jammed=any_jam, n_real=_runs_used(stats))
    return fig


# ---------------------------------------------------------------------------
# Fig. 4a: contact contributions
# ---------------------------------------------------------------------------


@styled
def contact_contributions(ds: xr.Dataset, *, delta: float | None = None, phi: float | None = None,
                          stress: float | None = None) -> Figure:
    """eta_r^XX / eta_r for contact pairs XX = LL, LS, SS against alpha at
    fixed (delta, phi, stress) (Fig. 4a), with the share of all contacts
    (``eta_r_contact``) in grey; the rest of eta_r is solvent + lubrication."""
    names = tuple(f"eta_r_contact_{p}" for p, _, _ in PAIRS)
    _check_results(ds, ("eta_r",) + names)
    d = pick(ds, "delta", delta)
    p = pick(ds, "phi", phi, " for the contact contributions")
    s = pick(ds, "stress", stress, " for the contact contributions")
    sub = ds.sel(delta=d, phi=p, stress=s).transpose("alpha", "realization")
    alpha = np.asarray(ds["alpha"].values, dtype=float)
    stats = [curve_stats(sub, name, over="eta_r") for name in names]
    _need_values(stats, f"at delta = {fmt(d)}, phi = {fmt(p)}, stress = {fmt(s)}")
    fig, (ax,) = _new_figure()
    if "eta_r_contact" in sub:
        _plot_series(ax, alpha, curve_stats(sub, "eta_r_contact", over="eta_r"), "0.55",
                     "all contacts", marker="", jammed=False, ls="--")
    for (pair, color, marker), st in zip(PAIRS, stats):
        _plot_series(ax, alpha, st, color, rf"$\eta_r^{{\rm {pair}}}/\eta_r$", marker=marker, jammed=False)
    # the jammed flag is eta_r's, shared by every pair: one grey mark per point
    any_jam = bool(stats[0]["jammed"].any())
    if any_jam:
        _mark_jammed(ax, alpha, stats[0]["jammed"], "0.6")
    ax.set_xlim(-0.04, 1.04)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel(LABELS["contact_share"])
    ax.set_title(_title(delta=d, phi=p, stress=s))
    _finish(ax, any_jammed=any_jam, n_real=_runs_used(stats))
    return fig


# ---------------------------------------------------------------------------
# Fig. 2a-b: jamming points with Yu-Standish
# ---------------------------------------------------------------------------

def _overlay_sampled(ax: Axes, results: xr.Dataset, delta: float, stress: float, color, shift: float) -> None:
    """The (alpha, phi) state points of ``results`` at one stress: hollow
    circles where they flowed, crosses where they jammed (shifted by
    ``shift`` in alpha so that several deltas stay apart)."""
    st = realization_stats(results.sel(delta=delta, stress=stress)).transpose("alpha", "phi")
    jam = st["jammed"].values
    flow = (st["n"] > 0).values & ~jam
    aa, pp = np.meshgrid(np.asarray(results["alpha"].values, dtype=float) + shift, results["phi"].values,
                         indexing="ij")
    if flow.any():
        ax.plot(aa[flow], pp[flow], ls="", marker="o", ms=3, mfc="none", mec=color, mew=0.6,
                gid="sampled-flowing", zorder=1)
    if jam.any():
        ax.plot(aa[jam], pp[jam], ls="", marker="x", ms=3.5, color=color, mew=0.8, gid="sampled-jammed", zorder=1)


@styled
def jamming_points(jam: xr.Dataset, *, ys: YS | None = None, results: xr.Dataset | None = None,
                   delta: float | None = None, ys_label: str = "Yu-Standish") -> Figure:
    """phi_J^0 (a) and phi_J^mu (b) against alpha, one colour per delta:
    fitted points with their error bars (``phi_j0_err``, ``phi_jmu_err``)
    joined by solid lines, the packing model dashed (Fig. 2a-b).

    ``ys(delta, alpha_array) -> (phi_j0_array, phi_jmu_array)`` gives the
    model curves (default: :func:`yu_standish_from_endpoints`); ``results``
    adds the sampled (alpha, phi) state points of the lowest stress to (a) and
    of the highest to (b), hollow where they flowed and crossed where they
    jammed.  ``delta`` restricts the plot to one size ratio.  Fits that
    ``susp fit`` flagged (``phi_j*_note`` other than "ok") get an open
    circle; each panel's title names the stress branch of the fit
    (``phi_j*_stress``).  Pure ends that ``susp fit`` pooled over every delta
    (attribute ``phi_j*_monodisperse``) are drawn once, as dark squares; a
    solid line joins a delta's fits only where a mixture was fitted.  ``susp
    fit --plot`` and ``susp plot --kind jamming`` both draw this figure.
    """
    for need in ("delta", "alpha"):
        if need not in jam.dims:
            raise InputError(f"jamming dataset: lacks dimension {need} "
                             "(needs phi_j0, phi_jmu over (delta, alpha))")
    for var in ("phi_j0", "phi_jmu"):
        if var not in jam:
            raise InputError(f"jamming dataset: lacks variable {var}")
    deltas = np.asarray(jam["delta"].values, dtype=float)
    if delta is not None:
        deltas = np.array([pick(jam, "delta", delta)])
    if ys is None:
        ys = yu_standish_from_endpoints(jam)
    if results is not None:
        _check_results(results)
    alpha = np.asarray(jam["alpha"].values, dtype=float)
    fine = np.linspace(0.0, 1.0, 201)
    fig, axes = _new_figure(2, width=7.2)
    colors = series_colors(len(deltas), "plasma")
    drawn = flagged_any = False
    for j, (d, c) in enumerate(zip(deltas, colors)):
        model = ys(float(d), fine)
        if j == 0:
            model_end = [float(np.asarray(m, dtype=float)[0]) for m in model]  # at alpha = fine[0] = 0
        for k, (ax, var) in enumerate(zip(axes, ("phi_j0", "phi_jmu"))):
            y = np.asarray(jam[var].sel(delta=d).values, dtype=float)
            e_name = f"{var}_err"
            e = (np.asarray(jam[e_name].sel(delta=d).values, dtype=float) if e_name in jam
                 else np.full_like(y, np.nan))
            ok = np.isfinite(y)
            mixture = ok & (alpha > 0) & (alpha < 1)
            # pure ends pooled over every delta (`susp fit` at an exact limit) are one fit,
            # drawn once below; a delta with no mixture fitted has nothing of its own here
            if f"{var}_monodisperse" in jam.attrs and not mixture.any():
                ok = np.zeros_like(ok)
            if ok.any():
                drawn = True
                # the solid line runs through alpha only where a mixture was fitted: two pure
                # ends joined straight would read as a measured phi_J(alpha)
                ax.errorbar(alpha[ok], y[ok], yerr=np.where(np.isfinite(e[ok]), e[ok], 0.0), color=c,
                            marker="o", capsize=2, elinewidth=0.8, label=value_label("delta", d), zorder=3,
                            ls="-" if mixture.any() else "")
                if f"{var}_note" in jam:
                    # fits that `susp fit` flagged (clipped to a jammed point, partly frictional branch...)
                    flagged = ok & (np.asarray(jam[f"{var}_note"].sel(delta=d).values).astype(str) != "ok")
                    if flagged.any():
                        ax.plot(alpha[flagged], y[flagged], ls="", marker="o", ms=6.5, mfc="white", mec=c,
                                mew=1.2, gid=FLAGGED_GID, zorder=4)
                        flagged_any = True
            m = np.asarray(model[k], dtype=float)
            if np.isfinite(m).any():
                ax.plot(fine, m, color=c, ls="--", lw=1.0, gid="model", zorder=2)
            if results is not None:
                hit = np.nonzero(np.isclose(results["delta"].values, d))[0]
                if len(hit):
                    stresses = np.asarray(results["stress"].values, dtype=float)
                    _overlay_sampled(ax, results, float(results["delta"].values[hit[0]]),
                                     float(stresses.min() if k == 0 else stresses.max()), c,
                                     shift=0.012 * (j - 0.5 * (len(deltas) - 1)))
    unfitted_ends = []  # legend notes: panels whose model took its pure values from elsewhere
    for k, (var, tag) in enumerate(zip(("phi_j0", "phi_jmu"), ("a", "b"))):
        ends = np.isclose(alpha, 0.0) | np.isclose(alpha, 1.0)
        fitted_ends = np.isfinite(np.asarray(jam[var].sel(delta=deltas).values, dtype=float)[..., ends])
        if not fitted_ends.any() and np.isfinite(model_end[k]):
            # then not this campaign's value (e.g. `susp fit`'s monodisperse default)
            unfitted_ends.append(f"({tag}) model's pure ends: ${SYMBOLS[var]}$ = {model_end[k]:.2f}, not fitted")
    pooled_any = False
    for ax, var in zip(axes, ("phi_j0", "phi_jmu")):
        if f"{var}_monodisperse" not in jam.attrs:
            continue
        ends = [a for a in (0.0, 1.0) if np.isclose(alpha, a).any()]
        at = [int(np.argmin(np.abs(alpha - a))) for a in ends]
        y = np.asarray(jam[var].sel(delta=deltas[0]).values, dtype=float)[at]
        e = (np.asarray(jam[f"{var}_err"].sel(delta=deltas[0]).values, dtype=float)[at] if f"{var}_err" in jam
             else np.full(len(at), np.nan))
        ok = np.isfinite(y)
        if ok.any():
            drawn = pooled_any = True
            ax.errorbar(np.asarray(ends)[ok], y[ok], yerr=np.where(np.isfinite(e[ok]), e[ok], 0.0), color="0.15",
                        ls="", marker="s", ms=4, capsize=2, elinewidth=0.8, gid=POOLED_GID, zorder=5)
    if not drawn:
        raise InputError("jamming dataset: no finite phi_j0 or phi_jmu to plot")
    for ax, var, tag in zip(axes, ("phi_j0", "phi_jmu"), ("(a) frictionless", "(b) frictional")):
        ax.set_xlim(-0.04, 1.04)
        ax.set_xlabel(ALPHA_LABEL)
        ax.set_ylabel(LABELS[var])
        title = f"{tag}: ${SYMBOLS[var]}$"
        branch = np.asarray(jam[f"{var}_stress"].values, dtype=float) if f"{var}_stress" in jam else np.array([])
        branch = np.unique(branch[~np.isnan(branch)])
        if branch.size == 1:  # the stress branch the fit used (`susp fit --low-stress/--high-stress`)
            title += f", {value_label('stress', branch[0])}"
        ax.set_title(title, loc="left")
    # one legend for both panels, below them
    drawn_as = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            drawn_as.setdefault(lab, h)
    # every delta in order, also one drawn only as its model curve (no mixture fitted yet)
    labels = [value_label("delta", d) for d in deltas]
    handles = [drawn_as.get(lab, Line2D([], [], color=c, marker="o", ms=3.5)) for lab, c in zip(labels, colors)]
    handles += [Line2D([], [], color="0.3", marker="o", ms=3.5), Line2D([], [], color="0.3", ls="--", lw=1.0)]
    labels += ["simulation (fit, ± s.e.)", f"{ys_label} model"]
    if pooled_any:
        handles.append(Line2D([], [], ls="", marker="s", ms=4, color="0.15"))
        labels.append("pure ends: one fit, runs pooled over delta")
    for note in unfitted_ends:
        handles.append(Line2D([], [], ls="", marker=""))
        labels.append(note)
    if flagged_any:
        handles.append(Line2D([], [], ls="", marker="o", ms=6.5, mfc="white", mec="0.3", mew=1.2))
        labels.append("flagged fit (see phi_j*_note)")
    if results is not None:
        handles += [Line2D([], [], ls="", marker="o", ms=3, mfc="none", mec="0.3"),
                    Line2D([], [], ls="", marker="x", ms=3.5, color="0.3")]
        labels += ["state point flowed (a: lowest, b: highest $\\sigma$)", "state point jammed"]
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 3), frameon=False,
               handlelength=1.8)
    return fig
