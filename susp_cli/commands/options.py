"""Spellings every command shares, so that one concept reads the same everywhere.

* ``-o/--output PATH`` writes data (a NetCDF file, or a campaign's folder for ``susp run``);
  ``--plot PATH`` writes a figure (.png, .pdf or .svg).
* One metavar per kind of value: ``PATH`` for files and folders, ``FLOAT``, ``INTEGER``,
  ``TEXT``, and ``[a|b|c]`` where the values are a fixed set.
* An option that was renamed keeps its old spelling as a hidden alias (:func:`alias`), so
  commands users wrote before keep working.
* Defaults are shown once, by typer (``[default: ...]``): help texts do not repeat them.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Annotated, Optional

import typer

from susp_cli.errors import InputError
from susp_cli.units import ETA0_HELP, ETA0_OPTION, SIGMA0_HELP, SIGMA0_OPTION

PATH = "PATH"
FLOAT = "FLOAT"
INTEGER = "INTEGER"
TEXT = "TEXT"

# physical units of the dimensionless results (susp_cli.units), on predict and plot
Sigma0Opt = Annotated[Optional[float], typer.Option(SIGMA0_OPTION, metavar=FLOAT, help=SIGMA0_HELP)]
Eta0Opt = Annotated[Optional[float], typer.Option(ETA0_OPTION, metavar=FLOAT, help=ETA0_HELP)]


def choices(values: Iterable[str]) -> str:
    """The metavar of an option whose values are a fixed set: ``[a|b|c]``."""
    return "[" + "|".join(str(v) for v in values) + "]"


def alias(value, option: str, old_value, old_option: str):
    """The value of a renamed option given under its name or under its old, hidden one.

    Returns ``(value, spelling)``, the spelling being the one the user typed, so that
    messages about the value name the option as typed; ``(None, option)`` if neither was
    given.  Both given is an :class:`InputError`.
    """
    if old_value is None:
        return value, option
    if value is not None:
        raise InputError(f"{old_option} = {old_value}: the old spelling of {option}; give one of them, not both")
    return old_value, old_option


# --- a particle size distribution (susp predict psd, susp simulate) ---------------------------------
PsdOpt = Annotated[Optional[str], typer.Option(
    "--psd", metavar=PATH,
    help="CSV of size classes: a column diameter_UNIT or radius_UNIT (e.g. diameter_um) and one of "
         "volume_fraction, volume_percent, cumulative_percent (passing), cumulative_retained_percent; "
         "instrument headers such as 'Size (µm)', 'Volume (%)', 'Undersize (%)', 'Sieve size (mm)', '% passing' "
         "read too; fields separated by "
         "commas, or by ';' or tabs (then a decimal comma is allowed); '#' starts a comment")]
LognormalOpt = Annotated[Optional[tuple[float, float]], typer.Option(
    "--lognormal", metavar=FLOAT,
    help="D50 SIGMA_LN: log-normal volume distribution of the diameter, median D50 (in --size-unit) and sigma_ln in (0, 3]")]
NormalOpt = Annotated[Optional[tuple[float, float]], typer.Option(
    "--normal", metavar=FLOAT,
    help="MEAN SD: normal volume distribution of the diameter (in --size-unit), truncated at 0 and MEAN +- 4 SD")]
SizeUnitOpt = Annotated[Optional[str], typer.Option(
    "--size-unit", metavar=TEXT,
    help="length unit of the sizes: nm, um, mm, cm or m (for a CSV whose size column states none, "
         "and for --lognormal/--normal, default um)")]
# None: not given (a PSD file has its own classes), shown as its default
N_CLASSES_DEFAULT = 100
NClassesOpt = Annotated[Optional[int], typer.Option("--n-classes", metavar=INTEGER, show_default=str(N_CLASSES_DEFAULT),
                                                    help="size classes of --lognormal/--normal, in [2, 200]")]


def table_console(width: int = 160):
    """The rich console every command prints its tables to: the terminal's width in a terminal,
    ``width`` columns where the output goes to a pipe or a file (rich's 80 would wrap the tables)."""
    from rich.console import Console

    console = Console(highlight=False)
    return console if console.is_terminal else Console(highlight=False, width=width)
