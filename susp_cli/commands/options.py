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

from susp_cli.errors import InputError

PATH = "PATH"
FLOAT = "FLOAT"
INTEGER = "INTEGER"
TEXT = "TEXT"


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
