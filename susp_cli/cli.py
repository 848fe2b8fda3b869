"""The ``susp`` command line: a thin typer app over the layers below.

Each sub-command lives in ``susp_cli/commands/<name>.py`` and exposes
``register(app)``.  ``main`` turns input errors into one line on stderr and
exit code 2 (no traceback).
"""

from __future__ import annotations

import sys
from typing import Annotated

import click
import typer

from susp_cli.errors import InputError, RunFailed

#: -h is --help everywhere (sub-commands inherit the context settings of the group)
CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"]}

app = typer.Typer(
    name="susp",
    help=(
        "Rheology of dense bidisperse non-Brownian suspensions: particle simulations "
        "(lubrication + critical-load friction), jamming-point fits and the "
        "Wyart-Cates x packing model.  Stresses are sigma/sigma0 with "
        "sigma0 = F0/(6 pi a_S^2)."
    ),
    no_args_is_help=True,
    add_completion=True,  # --install-completion / --show-completion for bash, zsh, fish, PowerShell
    context_settings=CONTEXT_SETTINGS,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _print_version(value: bool) -> None:
    if value:
        # the same string the job files record as code_version: version + git commit from a
        # checkout, the package version alone from an installed wheel
        from susp_cli.sweep.storage import code_version

        typer.echo(f"susp {code_version()}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_print_version, is_eager=True,
                                          help="print the version of susp (with its git commit when run "
                                               "from a checkout) and exit")] = False,
) -> None:
    pass


# Sub-commands register themselves; the order here is the order in --help.
from susp_cli.commands import fit as _fit, plot as _plot, predict as _predict, run as _run, show as _show, simulate as _simulate  # noqa: E402,E501
from susp_cli.commands import predict_psd as _predict_psd  # noqa: E402,F401 (adds `susp predict psd`)

for _mod in (_simulate, _run, _show, _predict, _fit, _plot):
    _mod.register(app)


# typer >= 0.2x vendors click: its exceptions are typer's own classes, not the installed click's
_USAGE_ERRORS = (click.ClickException, getattr(typer, "TyperException", click.ClickException))
_ABORT = (click.exceptions.Abort, typer.Abort)
_EXIT = (click.exceptions.Exit, typer.Exit)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    try:
        rc = app(args=argv, prog_name="susp", standalone_mode=False)
    except InputError as exc:
        print(f"Error: {exc}", file=sys.stderr)
        sys.exit(2)
    except RunFailed as exc:
        print(f"Error: {exc}", file=sys.stderr)
        sys.exit(1)
    except _ABORT:
        print("Aborted.", file=sys.stderr)
        sys.exit(130)
    except _EXIT as exc:
        sys.exit(exc.exit_code)
    except _USAGE_ERRORS as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":
            # a bare group (`susp`, `susp predict`): its help as click prints it (stderr, exit 2)
            exc.show()
            sys.exit(2)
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
