"""Which existing NetCDF a command may replace: its own kind of output, never another kind or a campaign's job."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from cli_helpers import run
from susp_cli.ownership import NETCDF_KINDS, netcdf_kind, refuse_foreign

REPO = Path(__file__).resolve().parent.parent
VALIDATION = REPO / "docs" / "data" / "validation"
PREDICT = ["predict", "flow-curve", "--alpha", "0.3", "--phi", "0.5", "--stress", "1"]


@pytest.fixture
def files(tmp_path):
    """One file of every kind susp writes, each in its own folder (no campaign around it)."""
    out = {}
    for kind, src in {"susp results": VALIDATION / "results.nc", "susp jamming": VALIDATION / "jamming.nc",
                      "susp simulation job": sorted((VALIDATION / "jobs").glob("*.nc"))[0]}.items():
        d = tmp_path / kind.replace(" ", "_")
        d.mkdir()
        out[kind] = shutil.copy(src, d / "x.nc")
    return out


def test_every_kind_is_recognised_and_only_its_own_writer_may_replace_it(files, tmp_path, capsys):
    code, _, err = run(PREDICT + ["--output", str(tmp_path / "p.nc")], capsys)
    assert code == 0, err
    files["susp predict"] = tmp_path / "p.nc"
    assert set(files) == set(NETCDF_KINDS)
    for have, path in files.items():
        assert netcdf_kind(path) == have
        for writer in NETCDF_KINDS:
            why = refuse_foreign(path, writer)
            if writer == have:
                assert why is None, (have, writer)
            else:
                assert why is not None and NETCDF_KINDS[have] in why, (have, writer, why)


def test_a_command_replaces_its_own_earlier_output(tmp_path, capsys):
    """Running the same command twice into one file is the user's rerun, not a loss."""
    target = tmp_path / "p.nc"
    assert run(PREDICT + ["--output", str(target)], capsys)[0] == 0
    code, _, err = run(["predict", "flow-curve", "--alpha", "0.4", "--phi", "0.5", "--stress", "1",
                        "--output", str(target)], capsys)
    assert code == 0, err
    import xarray as xr

    with xr.open_dataset(target) as ds:
        assert float(ds["alpha"].values.ravel()[0]) == pytest.approx(0.4)


def test_a_campaigns_job_file_belongs_to_the_campaign(tmp_path):
    camp = tmp_path / "camp"
    (camp / "jobs").mkdir(parents=True)
    job = shutil.copy(sorted((VALIDATION / "jobs").glob("*.nc"))[0], camp / "jobs" / "j.nc")
    assert refuse_foreign(job, "susp simulation job") is None  # no campaign: a user's own folder named jobs
    for mark in ("susp-run.lock", "results.nc"):  # a campaign running (its lock), or one that has run
        (camp / mark).write_bytes(b"") if mark.endswith(".lock") else shutil.copy(VALIDATION / mark, camp / mark)
        why = refuse_foreign(job, "susp simulation job")
        assert why is not None and "job file of the campaign" in why
        (camp / mark).unlink()
