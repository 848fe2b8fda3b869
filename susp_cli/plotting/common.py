"""Helpers shared by the figure modules: saving, and the house style."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

from susp_cli.atomic import atomic_path  # noqa: E402
from susp_cli.errors import InputError  # noqa: E402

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


def save(fig: Figure, path) -> None:
    """Save a figure atomically (:func:`susp_cli.atomic.atomic_path`): a
    failure leaves no partial output and the old file, if any, intact."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise InputError(f"--output {path}: directory {directory} does not exist")
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    supported = fig.canvas.get_supported_filetypes()
    if ext not in supported:
        raise InputError(f"--output {path}: unknown image format {ext!r} "
                         f"(use one of {', '.join(sorted(supported))})")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=ext, bbox_inches="tight", pad_inches=0.04)
