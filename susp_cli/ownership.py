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
refused before any computation, naming the option.  So is a susp NetCDF of
another kind than the command writes (a prediction over a campaign's
results.nc, a job file over a jamming fit), and a job file in a campaign's
``jobs/`` folder, which belongs to ``susp run``: those a command did not write.
"""

from __future__ import annotations

from pathlib import Path

import susp_cli

#: the mark in a figure's metadata; a prefix, so that any version's figures count
FIGURE_MARK = "susp"

#: the ``format`` entry of a job's checkpoint (``jobs/<id>.ckpt``, an .npz): written by
#: :func:`susp_cli.jobrun.save_checkpoint`, read by the engine's resume and by ``susp show``
CHECKPOINT_FORMAT = "susp-checkpoint-1"


def figure_metadata(fmt: str) -> dict[str, str]:
    """The metadata matplotlib's ``savefig`` writes into a susp figure of format ``fmt``."""
    creator = f"{FIGURE_MARK} {susp_cli.__version__} (matplotlib)"
    fmt = fmt.lower().lstrip(".")
    if fmt == "png":
        return {"Software": creator}
    if fmt in ("pdf", "svg"):
        return {"Creator": creator}
    return {}


#: the kinds of susp NetCDF, by the start of their title (every writer sets one), and their names
NETCDF_KINDS = {
    "susp simulation job": "a simulation job file (susp simulate, susp run)",
    "susp results": "a campaign's results (susp run)",
    "susp jamming": "a jamming-point fit (susp fit)",
    "susp predict": "a model prediction (susp predict)",
}


def _netcdf_title(path: Path) -> str | None:
    """The global title of the NetCDF at ``path``, or None if it is not a readable NetCDF."""
    import netCDF4

    try:
        with netCDF4.Dataset(path) as ds:
            return str(getattr(ds, "title", ""))
    except (OSError, ValueError, RuntimeError):  # not NetCDF, or unreadable
        return None


def kind_of_title(title: str | None) -> str | None:
    """Which of NETCDF_KINDS a dataset with this global title is ("susp" for
    another susp dataset), or None if susp did not write it."""
    if title is None or not title.startswith("susp"):
        return None
    return next((k for k in NETCDF_KINDS if title.startswith(k)), "susp")


def netcdf_kind(path: str | Path) -> str | None:
    """Which of NETCDF_KINDS the file at ``path`` is (:func:`kind_of_title`)."""
    return kind_of_title(_netcdf_title(Path(path)))


def _netcdf_is_ours(path: Path) -> bool:
    return netcdf_kind(path) is not None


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


_RENAME = "it would be overwritten: remove or rename it, or name another file"


def refuse_foreign(path: str | Path, kind: str | None = None) -> str | None:
    """Why the existing file at ``path`` must not be replaced, or None if it may be.

    ``kind`` (a key of NETCDF_KINDS) is what the command writes there: an
    existing susp NetCDF of another kind is refused too, and so is a job file of
    a campaign (in ``jobs/`` beside the campaign's results.nc)."""
    path = Path(path)
    if not path.exists() or path.is_dir():
        return None
    if path.suffix.lower() == ".nc":
        have = netcdf_kind(path)
        if have is None:
            return "exists and was not written by susp; " + _RENAME
        campaign = path.parent.parent
        if have == "susp simulation job" and path.parent.name == "jobs" \
                and any((campaign / name).exists() for name in ("results.nc", "susp-run.lock")):
            return f"is a job file of the campaign in {campaign} (susp run writes it); " + _RENAME
        if kind is not None and have != kind:
            return (f"holds {NETCDF_KINDS.get(have, 'another susp dataset')}, not "
                    f"{NETCDF_KINDS[kind].split(' (')[0]}; " + _RENAME)
        return None
    if written_by_susp(path):
        return None
    return "exists and was not written by susp; " + _RENAME
