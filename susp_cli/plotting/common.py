"""Saving figures (the house style and the axis labels are in :mod:`susp_cli.plotting.style`)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

from susp_cli.atomic import atomic_path  # noqa: E402
from susp_cli.errors import InputError  # noqa: E402
from susp_cli.ownership import figure_metadata  # noqa: E402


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
        try:
            fig.savefig(tmp, format=ext, bbox_inches="tight", pad_inches=0.04, metadata=figure_metadata(ext))
        except OSError as exc:  # name the figure, not its temporary file
            raise OSError(exc.errno, exc.strerror or str(exc), path) from exc
