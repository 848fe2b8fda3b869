"""The ``susp`` command line: a thin typer app over the layers below.

Each sub-command lives in ``susp_cli/commands/<name>.py`` and exposes
``register(app)``.  ``main`` turns input errors into one line on stderr and
exit code 2 (no traceback).
"""

from __future__ import annotations

import sys

import click
import typer

from susp_cli.errors import InputError, RunFailed

app = typer.Typer(
    name="susp",
    help=(
        "Rheology of dense bidisperse non-Brownian suspensions: particle simulations "
        "(lubrication + critical-load friction), jamming-point fits and the "
        "Wyart-Cates x packing model.  Stresses are sigma/sigma0 with "
        "sigma0 = F0/(6 pi a_S^2)."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

# Sub-commands register themselves; the order here is the order in --help.
from susp_cli.commands import fit as _fit, plot as _plot, predict as _predict, run as _run, show as _show, simulate as _simulate  # noqa: E402,E501

for _mod in (_simulate, _run, _show, _predict, _fit, _plot):
    _mod.register(app)


# typer >= 0.2x vendors click: its usage errors derive from typer.TyperException, not click's.
_USAGE_ERRORS = (click.ClickException, getattr(typer, "TyperException", click.ClickException))


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    try:
        rc = app(args=argv, standalone_mode=False)
    except InputError as exc:
        print(f"Error: {exc}", file=sys.stderr)
        sys.exit(2)
    except RunFailed as exc:
        print(f"Error: {exc}", file=sys.stderr)
        sys.exit(1)
    except click.exceptions.Abort:
        print("Aborted.", file=sys.stderr)
        sys.exit(130)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except _USAGE_ERRORS as exc:
        # Usage errors (unknown option, bad type): one line, exit code 2.
        msg = getattr(exc, "format_message", lambda: str(exc))().replace("\n", " ")
        print(f"Error: {msg}", file=sys.stderr)
        sys.exit(getattr(exc, "exit_code", 2) or 2)
    except OSError as exc:
        # a fault of the file system while writing (full disk, read-only folder,
        # permissions): one line, exit 1; every write is atomic, so nothing
        # finished is lost and no file is left half-written
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"Error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        sys.exit(1)
    # with standalone_mode=False a typer.Exit(code) comes back as the return value
    if isinstance(rc, int) and rc != 0:
        sys.exit(rc)


if __name__ == "__main__":  # pragma: no cover
    main()
