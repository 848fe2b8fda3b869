"""The one look of every figure: rcParams, axis labels, symbols, colours, log axes.

Every figure function of :mod:`susp_cli.plotting` draws under :data:`STYLE`
(decorate it with :func:`styled`) and takes its axis labels from
:data:`LABELS` and its symbols from :data:`SYMBOLS`, so that the same
quantity reads the same in ``susp plot``, ``susp fit --plot`` and
``susp predict --plot``.
"""

from __future__ import annotations

import functools

import matplotlib
import matplotlib.ticker
import numpy as np

#: rcParams of every figure: small print sizes for a journal column, ticks in.
STYLE = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 9,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.2,
    "lines.markersize": 4,
    "mathtext.fontset": "dejavusans",
    "savefig.dpi": 200,
}

#: TeX symbol of each quantity, in the paper's notation (titles, legends: "$\alpha = 0.25$").
SYMBOLS = {
    "delta": r"\Delta",
    "alpha": r"\alpha",
    "phi": r"\phi",
    "stress": r"\sigma/\sigma_0",
    "eta_r": r"\eta_r",
    "phi_j0": r"\phi_J^0",
    "phi_jmu": r"\phi_J^\mu",
    "phi_m": r"\phi_m",
    "phi_init": r"\phi_{\rm init}",
    "sigma0_eff": r"\sigma_0^{\rm eff}",
}

#: Axis label of each quantity: its symbol with its unit or meaning.  The one
#: table; figure functions look labels up here instead of writing their own.
LABELS = {
    "stress": r"$\sigma/\sigma_0$,  $\sigma_0 = F_0/6\pi a_S^2$",
    "eta_r": r"relative viscosity $\eta_r = \eta/\eta_0$",
    "alpha": r"$\alpha$ (small-particle fraction of the solids volume)",
    "phi": r"$\phi$ (solids volume fraction)",
    "phi_and_phi_m": r"$\phi$ and the jamming point $\phi_m$",
    "phi_j0": r"jamming point $\phi_J^0$",
    "phi_jmu": r"jamming point $\phi_J^\mu$",
    "contact_share": r"contact share $\eta_r^{XX}/\eta_r$",
}


def styled(func):
    """Run a figure function under :data:`STYLE` (rcParams are read when
    artists are created, so the whole drawing happens inside the context)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return func(*args, **kwargs)

    return wrapper


def fmt(v: float) -> str:
    """A coordinate value as text (``%g``)."""
    return f"{float(v):g}"


def value_label(dim: str, v: float) -> str:
    """``$\\alpha = 0.25$``; the stress limits as ``$\\sigma/\\sigma_0 \\to 0$`` and ``\\to \\infty``."""
    if dim == "stress" and (v == 0 or np.isinf(v)):
        end = "0" if v == 0 else r"\infty"
        return f"${SYMBOLS[dim]} \\to {end}$"
    return f"${SYMBOLS[dim]} = {fmt(v)}$"


def series_colors(n: int, cmap: str = "viridis", reverse: bool = False) -> list:
    """``n`` colours along ``cmap``, stopping before those too pale on white;
    ``reverse``: from the light end to the dark one."""
    cm = matplotlib.colormaps[cmap]
    top = 0.78 if cmap == "plasma" else 0.85
    x = np.linspace(0.0, top, n) if n > 1 else np.array([0.35])
    return [cm(v) for v in (x[::-1] if reverse else x)]


class LogLabels(matplotlib.ticker.LogFormatterSciNotation):
    """Log-axis labels: plain numbers (20, 40, 100) on an axis spanning less
    than two decades, where '4 x 10^1' is hard to read; powers of ten otherwise."""

    def __call__(self, x, pos=None):
        label = super().__call__(x, pos)
        if not label or self.axis is None:
            return label
        lo, hi = sorted(abs(v) for v in self.axis.get_view_interval())
        if lo > 0 and np.log10(hi / lo) < 2 and 1e-3 <= abs(x) < 1e5:
            return f"{x:g}"
        return label


def log_axes(ax, which: str = "xy") -> None:
    """Log scale with :class:`LogLabels` on the axes named in ``which``."""
    for name in which:
        axis = ax.xaxis if name == "x" else ax.yaxis
        (ax.set_xscale if name == "x" else ax.set_yscale)("log")
        axis.set_major_formatter(LogLabels())
        axis.set_minor_formatter(LogLabels(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
