"""User-facing input errors.

Every bad input raises :class:`InputError` with a message that names the
option (or spec path / file) and the allowed range.  The CLI turns it into a
one-line message on stderr and exit code 2, with no traceback.
"""


class InputError(ValueError):
    """Bad user input: the message names the field and what is allowed."""


class RunFailed(RuntimeError):
    """A fault during a computation (stall, solver failure, disk): the CLI
    prints the one-line message and exits with code 1; no output is written."""


def either(values) -> str:
    """The allowed values of a message, as read: ``a``, ``a or b``, ``a, b or c``."""
    values = [str(v) for v in values]
    return values[0] if len(values) == 1 else ", ".join(values[:-1]) + " or " + values[-1]


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None,
                lo_open: bool = False, hi_open: bool = False) -> float:
    """Return ``value`` if it lies in the interval, else raise :class:`InputError`.

    The message reads e.g. ``--phi = 1.2: must be in (0, 1)``.
    """
    import math

    v = float(value)
    bad = math.isnan(v)
    if lo is not None:
        bad |= v <= lo if lo_open else v < lo
    if hi is not None:
        bad |= v >= hi if hi_open else v > hi
    if bad:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise InputError(f"{name} = {value}: must be in {left}{lo_s}, {hi_s}{right}")
    return v
