"""Faults of the file system while a command writes: a full disk (a file-size
limit, ``ulimit -f``, in a subprocess) and a read-only folder.

Each must give one line on stderr naming the file, a non-zero status, no
traceback, no half-written or temporary file, and an earlier output of the
same command left byte for byte as it was.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from cli_helpers import run
from test_cli_faults import folder_hash

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "docs" / "data" / "validation" / "results.nc"
SIM = ["simulate", "--delta", "1", "--alpha", "0.5", "--phi", "0.4", "--stress", "10", "--n-particles", "60",
       "--strain", "0.05", "--transient-strain", "0"]

# In the child: run the command once into a scratch folder (imports, numba's
# cache), then cap the size of any file written at LIMIT bytes and run it for real.
CHILD = textwrap.dedent("""\
    import contextlib, io, os, resource, shutil, sys, tempfile
    from susp_cli.cli import main
    argv = sys.argv[2:]
    warm = tempfile.mkdtemp()
    cwd = os.getcwd()
    os.chdir(warm)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            main(argv)
    except SystemExit:
        pass
    os.chdir(cwd)
    shutil.rmtree(warm, ignore_errors=True)
    limit = int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    main(argv)
""")


def run_with_file_limit(argv, cwd: Path, limit: int = 8000):
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-c", CHILD, str(limit), *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def one_error_line(err: str, needle: str) -> None:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("Error: cannot write") and needle in lines[0], lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize("argv, output", [
    (SIM + ["-o", "out.nc"], "out.nc"),
    (["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress-range", "1", "100", "--n-stress", "200",
      "-o", "out.nc", "--plot", "out.png"], "out.nc"),
    (["fit", str(RESULTS), "-o", "out.nc"], "out.nc"),
    (["plot", str(RESULTS), "--kind", "flow-curve", "--phi", "0.55", "--plot", "out.png"], "out.png"),
], ids=["simulate", "predict", "fit", "plot"])
def test_a_full_disk_leaves_the_old_output_and_no_partial_file(argv, output, tmp_path):
    # an earlier output of the same command, written without the limit
    code, = [subprocess.run([sys.executable, "-m", "susp_cli.cli", *argv], cwd=tmp_path,
                            env={**os.environ, "NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(REPO)},
                            capture_output=True, text=True, timeout=600).returncode]
    assert code == 0
    (tmp_path / "keep.txt").write_text("a user's file\n")
    before = folder_hash(tmp_path)
    res = run_with_file_limit(argv, tmp_path)
    assert res.returncode == 1, res.stderr[-2000:]
    one_error_line(res.stderr, output)
    assert folder_hash(tmp_path) == before  # old output intact, no temporary file left


def test_a_full_disk_during_a_campaign_records_the_job_failed_and_writes_nothing_half(tmp_path):
    (tmp_path / "s.yaml").write_text("name: f\nsystem: {n_particles: 60}\n"
                                     "grid: {delta: [1], alpha: [0.5], phi: [0.4], stress: [10]}\n"
                                     "run: {strain: 0.05, transient_strain: 0}\n")
    res = run_with_file_limit(["run", "s.yaml", "-o", "c", "--workers", "1"], tmp_path, limit=6000)
    assert res.returncode == 1, res.stderr[-2000:]
    one_error_line(res.stderr, "results.nc")
    jobs = sorted(p.name for p in (tmp_path / "c" / "jobs").iterdir())
    # the job is recorded as failed (its small record fits), no job file or temporary exists
    assert len(jobs) == 1 and jobs[0].endswith(".failed.json"), jobs
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["jobs", "run.log"]


def _refuse_writes(monkeypatch):
    """Every atomic write fails as in a folder that turned read-only."""
    from susp_cli import atomic

    def refuse(path):
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(atomic, "_temp_beside", refuse)


@pytest.mark.parametrize("argv, output", [
    (SIM + ["-o", "out.nc"], "out.nc"),
    (["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1", "-o", "out.nc"], "out.nc"),
    (["fit", str(RESULTS), "-o", "out.nc"], "out.nc"),
    (["plot", str(RESULTS), "--kind", "flow-curve", "--phi", "0.55", "--plot", "out.png"], "out.png"),
], ids=["simulate", "predict", "fit", "plot"])
def test_a_folder_that_turns_read_only_gives_one_line_and_exit_1(argv, output, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("a user's file\n")
    before = folder_hash(tmp_path)
    _refuse_writes(monkeypatch)
    code, out, err = run(argv, capsys)
    assert code == 1, (out[-500:], err)
    one_error_line(err, output)
    assert "Permission denied" in err
    assert folder_hash(tmp_path) == before


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes into read-only folders; the monkeypatched test covers the fault")
@pytest.mark.parametrize("argv, option", [
    (SIM + ["-o", "ro/out.nc"], "--output"),
    (["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1", "-o", "ro/out.nc"], "--output"),
    (["fit", str(RESULTS), "-o", "ro/out.nc"], "--output"),
    (["plot", str(RESULTS), "--kind", "flow-curve", "--phi", "0.55", "--plot", "ro/out.png"], "--plot"),
])
def test_a_read_only_folder_is_refused_before_any_work(argv, option, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ro").mkdir()
    os.chmod(tmp_path / "ro", 0o555)
    try:
        code, _, err = run(argv, capsys)
    finally:
        os.chmod(tmp_path / "ro", 0o755)
    assert code == 2 and err.startswith(f"Error: {option} = ro/out") and "not writable" in err, err


def test_a_checkpoint_in_a_read_only_folder_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    """The first checkpoint save comes --checkpoint-interval strain into the run (hours at
    the default 0.5): a folder it cannot write is refused at the start, as --output is.
    (The folder is read-only through os.access, since root writes anywhere.)"""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ro").mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, *a, **k: False if Path(p).name == "ro" and mode & os.W_OK
                        else real(p, mode, *a, **k))
    before = folder_hash(tmp_path)
    code, _, err = run(SIM + ["-o", "out.nc", "--checkpoint", "ro/x.ckpt"], capsys)
    assert code == 2 and err.strip() == "Error: --checkpoint = ro/x.ckpt: folder ro is not writable", err
    assert folder_hash(tmp_path) == before
