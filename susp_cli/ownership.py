"""Which existing files a command may replace: only the ones susp wrote.

The promise (README, "Nothing lost"): no command deletes or overwrites a file
that it did not write itself.  An output path that already holds a file is
therefore replaced only if that file carries susp's mark:

* NetCDF (job files, results.nc, jamming.nc, predictions): a global ``title``
  that starts with "susp" (every writer of the package sets one);
* figures: the ``Software`` (PNG) or ``Creator`` (PDF, SVG) metadata that
  :func:`figure_metadata` puts in every figure the package saves;
* extended-XYZ snapshots: the ``le_offset=`` key of susp's frame header.

Anything else (a file of the user's, or one this module cannot read) is
refused before any computation, naming the option.
"""

from __future__ import annotations

from pathlib import Path

import susp_cli

#: the mark in a figure's metadata; a prefix, so that any version's figures count
FIGURE_MARK = "susp"


def figure_metadata(fmt: str) -> dict[str, str]:
    """The metadata matplotlib's ``savefig`` writes into a susp figure of format ``fmt``."""
    creator = f"{FIGURE_MARK} {susp_cli.__version__} (matplotlib)"
    fmt = fmt.lower().lstrip(".")
    if fmt == "png":
        return {"Software": creator}
    if fmt in ("pdf", "svg"):
        return {"Creator": creator}
    return {}


def _netcdf_is_ours(path: Path) -> bool:
    import netCDF4

    try:
        with netCDF4.Dataset(path) as ds:
            return str(getattr(ds, "title", "")).startswith("susp")
    except (OSError, ValueError, RuntimeError):  # not NetCDF, or unreadable
        return False


def _figure_is_ours(path: Path) -> bool:
    suffix = path.suffix.lower()
    if suffix == ".png":
        from PIL import Image  # a dependency of matplotlib

        try:
            with Image.open(path) as im:
                return str(im.info.get("Software", "")).startswith(FIGURE_MARK + " ")
        except OSError:
            return False
    # PDF keeps /Creator (...) in its uncompressed Info dictionary, SVG in its
    # metadata block near the top; both are small files
    mark = {".pdf": b"/Creator (" + FIGURE_MARK.encode() + b" ",
            ".svg": b"<dc:title>" + FIGURE_MARK.encode() + b" "}.get(suffix)
    if mark is None:
        return False
    try:
        return mark in path.read_bytes()
    except OSError:
        return False


def _xyz_is_ours(path: Path) -> bool:
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            fh.readline()
            return "le_offset=" in fh.readline()
    except OSError:
        return False


def written_by_susp(path: str | Path) -> bool:
    """True if the file at ``path`` carries susp's mark (see the module docstring)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".nc":
        return _netcdf_is_ours(path)
    if suffix == ".xyz":
        return _xyz_is_ours(path)
    return _figure_is_ours(path)


def refuse_foreign(path: str | Path) -> str | None:
    """Why the existing file at ``path`` must not be replaced, or None if it may be."""
    path = Path(path)
    if not path.exists() or path.is_dir() or written_by_susp(path):
        return None
    return ("exists and was not written by susp; it would be overwritten: "
            "remove or rename it, or name another file")
