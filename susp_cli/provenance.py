"""Which code made a file, and when: the provenance every dataset records.

* :func:`code_version`: susp's version plus the git commit it runs from
  (``0.1.0+g1a2b3c4d5e``, ``-dirty`` when the checkout has uncommitted
  changes), so that a result can be traced to the exact code;
* :func:`history_line`: one line of a CF ``history`` attribute (a UTC time
  stamp, what was done, by which code);
* :func:`library_versions`: Python and the libraries a result depends on.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

import susp_cli

LIBRARIES = ("numpy", "scipy", "numba", "xarray", "netCDF4", "pydantic", "dask", "distributed", "cholespy")

#: Environment variable naming the institution recorded in every dataset (CF ``institution``).
INSTITUTION_ENV = "SUSP_INSTITUTION"


def code_version() -> str:
    """susp's version, with the git commit (and '-dirty') when run from a checkout."""
    version = susp_cli.__version__
    repo = Path(susp_cli.__file__).resolve().parent.parent
    if (repo / ".git").exists():
        try:
            commit = subprocess.run(["git", "-C", str(repo), "describe", "--always", "--dirty", "--abbrev=10"],
                                    capture_output=True, text=True, timeout=5).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            commit = ""
        if commit:
            version += f"+g{commit}"
    return version


def library_versions() -> dict[str, str]:
    """Versions of Python and of the libraries a result depends on."""
    out = {"python": platform.python_version()}
    for lib in LIBRARIES:
        try:
            out[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            out[lib] = "not installed"
    return out


def utc_now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def command_line() -> str:
    """The susp command being run (``susp fit ...``), or the Python program's arguments."""
    argv = list(sys.argv)
    if argv and Path(argv[0]).name in ("susp", "cli.py", "__main__.py"):
        argv[0] = "susp"
    return " ".join(argv)


def history_line(action: str, version: str | None = None) -> str:
    """One line of a CF ``history`` attribute: ``<UTC time> <action> (susp <code version>)``."""
    return f"{utc_now()} {action} (susp {version or code_version()})"


def institution() -> str:
    """Where the data are produced: ``$SUSP_INSTITUTION``, else a note saying it was not recorded."""
    return os.environ.get(INSTITUTION_ENV, "").strip() or f"not recorded (set {INSTITUTION_ENV})"
