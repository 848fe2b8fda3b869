"""Reading the model's input files and writing its outputs atomically.

Outputs are written with the project's atomic writer
(:func:`susp_cli.atomic.atomic_paths`: temporary files in the target folders,
flushed to disk, then moved into place), so a failed command never leaves a
partial file behind and touches no output unless all of them were written.  :func:`check_output_path` lets a command refuse a bad
output path before it computes anything.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from susp_cli.atomic import atomic_paths
from susp_cli.errors import InputError
from susp_cli.ownership import figure_metadata, refuse_foreign

if TYPE_CHECKING:
    import xarray as xr  # imported where a file is opened: options are checked without it

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def open_dataset(path, option: str, what: str) -> xr.Dataset:
    """Open a NetCDF file fully into memory; InputError naming ``option`` if it is missing or unreadable."""
    p = Path(path)
    if p.is_dir():
        # a campaign's output folder: say which file in it is meant
        inside = [f for f in ("results.nc", "jamming.nc") if (p / f).is_file()]
        hint = f"; in it: {', '.join(str(p / f) for f in inside)}" if inside else ""
        raise InputError(f"{option} = {path}: a folder, not a file (needs {what}){hint}")
    if not p.is_file():
        raise InputError(f"{option} = {path}: file not found (needs {what})")
    import xarray as xr

    try:
        with xr.open_dataset(p) as ds:
            from susp_cli.schema import upgrade_dataset

            return upgrade_dataset(ds.load())
    except Exception as exc:  # netCDF4/h5 raise many types; the user only needs to know it is unreadable
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{option} = {path}: not a readable NetCDF file ({msg})") from None


def open_jamming(path) -> xr.Dataset:
    """The jamming dataset written by ``susp fit`` (``--jamming FILE``), over (delta, alpha)."""
    ds = open_dataset(path, "--jamming", "a jamming.nc written by `susp fit`")
    if "psd" in ds.dims:
        raise InputError(f"--jamming = {path}: holds jamming points per psd (a campaign over size distributions); "
                         "--packing fitted needs them per (delta, alpha) of a bidisperse campaign")
    return ds


def check_output_path(path, option: str, suffixes: tuple[str, ...] | None = None, kind: str | None = None) -> Path:
    """Validate an output path before any work: its folder exists and is writable, its suffix
    is allowed, and an existing file there is one susp wrote, of the ``kind`` this command
    writes (a key of susp_cli.ownership.NETCDF_KINDS) when given."""
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InputError(f"{option} = {path}: the file name must end in {' or '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{option} = {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(f"{option} = {path}: folder {parent} is not writable")
    if p.is_dir():
        raise InputError(f"{option} = {path}: is a folder; name a file")
    why = refuse_foreign(p, kind)
    if why:
        raise InputError(f"{option} = {path}: {why}")
    return p


def write_all_atomic(writers: dict[Path, Callable[[Path], None]]) -> None:
    """Write every output to a temporary file first, then move them all into place.

    ``writers`` maps a target path to a function that writes that output to
    the path it is given.  If any writer fails, no target is touched.
    """
    targets = [Path(t) for t in writers]
    with atomic_paths(targets) as temps:
        for write, tmp in zip(writers.values(), temps):
            write(tmp)


def netcdf_writer(ds: xr.Dataset, target=None) -> Callable[[Path], None]:
    """A writer for :func:`write_all_atomic` that stores ``ds`` as CF-1.8 NetCDF-4 (:mod:`susp_cli.io.netcdf`)."""
    from susp_cli.io.netcdf import to_netcdf_file

    def write(tmp: Path) -> None:
        to_netcdf_file(ds, tmp, target=target)

    return write


def figure_writer(fig, target, dpi: int = 200) -> Callable[[Path], None]:
    """A writer for :func:`write_all_atomic` that saves a matplotlib figure in the format of ``target``'s suffix."""
    fmt = Path(target).suffix.lower().lstrip(".") or "png"

    def write(tmp: Path) -> None:
        fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches="tight", metadata=figure_metadata(fmt))

    return write


def write_outputs(ds, output, fig, plot, console) -> None:
    """Write the optional NetCDF (``output``) and figure (``plot``) of a command, all or nothing."""
    writers = {}
    if output is not None:
        from susp_cli.provenance import command_line
        from susp_cli.schema import add_history

        ds = ds.copy()
        add_history(ds.attrs, command_line())
        writers[Path(output)] = netcdf_writer(ds, target=output)
    if plot is not None:
        writers[Path(plot)] = figure_writer(fig, plot)
    if writers:
        write_all_atomic(writers)
    for p in writers:
        console.print(f"wrote {p}")
