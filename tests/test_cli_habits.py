"""The habits of a click/typer tool, on every command of `susp`: help on a bare group,
``--version`` with the commit, ``-h``, shell completion, ``-o/--output`` for data and
``--plot`` for figures (old spellings as hidden aliases), one metavar per kind of value,
and each default shown once."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest
import typer.main

import susp_cli
from cli_helpers import run
from susp_cli.cli import app

REPO = Path(__file__).resolve().parent.parent


def command_paths(group=None, prefix=()) -> list[tuple[str, ...]]:
    """Every command and group of the app, as argv prefixes: (), ("predict",), ("predict", "fines"), ..."""
    group = typer.main.get_command(app) if group is None else group
    paths = [prefix]
    for name, cmd in getattr(group, "commands", {}).items():
        paths += command_paths(cmd, prefix + (name,))
    return paths


LEAVES = [p for p in command_paths() if p and p != ("predict",)]
#: commands that write data, and the ones that draw a figure
WRITE_DATA = [("simulate",), ("run",), ("fit",), ("predict", "fines"), ("predict", "coarse"),
              ("predict", "flow-curve")]
DRAW = [("simulate",), ("fit",), ("plot",), ("predict", "fines"), ("predict", "coarse"), ("predict", "flow-curve")]


def help_text(path, capsys) -> str:
    code, out, err = run([*path, "--help"], capsys)
    assert code == 0, err
    return out


ENTRY = re.compile(r"^  (?P<opts>-[\w-]*(?:, -[\w-]+)*)(?: (?P<meta>\S+(?: \S+)*?))?(?: {2,}(?P<help>.*))?$")


def option_entries(text: str) -> dict[str, tuple[str | None, str]]:
    """{option spellings: (metavar, help text)} from the Options section of a help page."""
    section = text.split("\nOptions:\n", 1)[1].split("\n\n", 1)[0]
    entries, current = {}, None
    for line in section.splitlines():
        m = ENTRY.match(line)
        if m:
            current = m["opts"]
            entries[current] = (m["meta"], m["help"] or "")
        elif current is not None:
            meta, hlp = entries[current]
            entries[current] = (meta, (hlp + " " + line.strip()).strip())
    return entries


# --- help, -h, version, completion ---------------------------------------------------------------

@pytest.mark.parametrize("argv, commands", [([], ("simulate", "run", "show", "fit", "plot", "predict")),
                                            (["predict"], ("fines", "coarse", "flow-curve"))])
def test_a_bare_group_prints_its_help(capsys, argv, commands):
    code, out, err = run(argv, capsys)
    text = out + err
    assert code in (0, 2)  # click >= 8.2 exits 2 (and writes to stderr), older click 0
    assert "Error" not in text
    usage = text.splitlines()[0]
    assert usage.startswith("Usage: susp") and usage.rstrip().endswith("COMMAND [ARGS]...")
    assert len(text.splitlines()) > 10  # the whole help, not squashed onto one line
    body = text.split("Commands:", 1)[1]
    for name in commands:
        assert re.search(rf"^  {name} ", body, re.M), name


@pytest.mark.parametrize("path", command_paths(), ids=lambda p: " ".join(p) or "susp")
def test_h_is_help(capsys, path):
    code, out, err = run([*path, "-h"], capsys)
    assert code == 0, err
    assert out == help_text(path, capsys)
    assert "-h, --help" in out


def test_version_names_the_package_and_the_commit(capsys):
    code, out, err = run(["--version"], capsys)
    assert code == 0, err
    assert out.startswith(f"susp {susp_cli.__version__}") and out.count("\n") == 1
    if (REPO / ".git").exists():
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                              text=True).stdout.strip()
        if head:
            commit = re.search(r"\+g([0-9a-f]{7,40})", out)
            assert commit and head.startswith(commit[1])


def test_version_from_an_installed_wheel_is_the_package_version(capsys, monkeypatch, tmp_path):
    # no git checkout around the package (site-packages): the package version alone
    monkeypatch.setattr(susp_cli, "__file__", str(tmp_path / "site-packages" / "susp_cli" / "__init__.py"))
    code, out, _ = run(["--version"], capsys)
    assert code == 0 and out == f"susp {susp_cli.__version__}\n"


def test_shell_completion(capsys, monkeypatch):
    top = option_entries(help_text((), capsys))
    assert "--install-completion" in top and "--show-completion" in top
    # what the shell asks for when the user types `susp pre<TAB>` / `susp predict fines --n-<TAB>`
    monkeypatch.setenv("_SUSP_COMPLETE", "complete_bash")
    for words, cword, want in (("susp pre", "1", "predict"), ("susp predict fines --n-", "3", "--n-alpha"),
                               ("susp plot x.nc --ys", "3", "--ys-constants")):
        monkeypatch.setenv("COMP_WORDS", words)
        monkeypatch.setenv("COMP_CWORD", cword)
        code, out, _ = run([], capsys)
        assert code == 0 and want in out.split(), (words, out)


# --- one spelling per concept --------------------------------------------------------------------

@pytest.mark.parametrize("path", WRITE_DATA, ids=" ".join)
def test_commands_that_write_data_take_o_output(capsys, path):
    entries = option_entries(help_text(path, capsys))
    assert entries.get("-o, --output", (None,))[0] == "PATH", entries.keys()


@pytest.mark.parametrize("path", DRAW, ids=" ".join)
def test_commands_that_draw_take_plot(capsys, path):
    entries = option_entries(help_text(path, capsys))
    assert entries.get("--plot", (None,))[0] == "PATH"
    if path == ("plot",):
        assert "-o, --output" not in entries  # the figure's old spelling is a hidden alias


def test_predict_writes_with_o(tmp_path, capsys):
    out = tmp_path / "fc.nc"
    code, _, err = run(["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1", "-o", str(out)],
                       capsys)
    assert code == 0, err
    assert out.stat().st_size > 0


def _results_file(tmp_path) -> Path:
    from test_plotting import make_results

    path = tmp_path / "results.nc"
    make_results().to_netcdf(path)
    return path


@pytest.mark.parametrize("spelling", ["--plot", "--output", "-o"])
def test_plot_draws_with_plot_and_its_old_spellings(tmp_path, capsys, spelling):
    res, png = _results_file(tmp_path), tmp_path / "fig.png"
    code, out, err = run(["plot", str(res), "--kind", "eta-alpha", "--stress", "100", spelling, str(png)], capsys)
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"wrote {png}" in out


@pytest.mark.parametrize("argv, message", [
    (["--plot", "a.png", "--output", "b.png"], "Error: --output = b.png: the old spelling of --plot; give one"),
    ([], "Error: --plot: required (the image to write, .png, .pdf or .svg)"),
    (["--output", "nodir/b.png"], "Error: --output = nodir/b.png: folder nodir does not exist"),
])
def test_plot_figure_option_errors(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    res = _results_file(tmp_path)
    code, out, err = run(["plot", str(res), "--kind", "eta-alpha", "--stress", "100", *argv], capsys)
    assert code == 2 and err.startswith(message) and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.nc"]


@pytest.mark.parametrize("option", ["--plot", "--snapshot-png"])
def test_simulate_figure_option_named_as_typed(tmp_path, capsys, option):
    # refused before any simulation starts, naming the spelling the user typed
    bad = tmp_path / "nodir" / "x.png"
    code, _, err = run(["simulate", "--n-particles", "60", "--delta", "1.4", option, str(bad),
                        "-o", str(tmp_path / "job.nc")], capsys)
    assert code == 2 and err.startswith(f"Error: {option} = {bad}: folder") and err.count("\n") == 1
    assert not (tmp_path / "job.nc").exists()


# --- metavars and defaults -----------------------------------------------------------------------

CHOICE = re.compile(r"^\[[\w.-]+(\|[\w.-]+)+\]$")
METAVARS = {"PATH", "FLOAT", "INTEGER", "TEXT", "LO HI", "tcp://HOST:PORT"}
PATH_OPTIONS = {"--output", "--plot", "--jamming", "--results", "--checkpoint", "--snapshots"}


@pytest.mark.parametrize("path", LEAVES, ids=" ".join)
def test_one_metavar_per_kind_of_value(capsys, path):
    entries = option_entries(help_text(path, capsys))
    assert entries
    for opts, (meta, _) in entries.items():
        if meta is None:  # a flag
            continue
        assert meta in METAVARS or CHOICE.match(meta), (opts, meta)
        if PATH_OPTIONS & set(opts.split(", ")):
            assert meta == "PATH", (opts, meta)


@pytest.mark.parametrize("path", LEAVES, ids=" ".join)
def test_each_default_is_shown_once(capsys, path):
    entries = option_entries(help_text(path, capsys))
    for opts, (_, hlp) in entries.items():
        shown = re.findall(r"\[default: [^]]*\]", hlp)
        assert len(shown) <= 1, (opts, hlp)
        if shown:  # typer shows it: the help text must not write it too
            assert not re.search(r"\bdefault", hlp.replace(shown[0], ""), re.I), (opts, hlp)
