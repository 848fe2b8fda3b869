"""Running the CLI in-process as a user would: exit code, stdout, stderr."""

import pytest

from susp_cli.cli import main


def run(argv, capsys):
    """``susp ARGV`` in this process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
        raise SystemExit(0)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err
