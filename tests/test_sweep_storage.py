"""Per-job storage, results.nc, atomic writes and the lock of an output folder."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from sweep_fakes import fake_job
from susp_cli.schema import STATUS_VALUES, check_results
from susp_cli.spec import parse_spec
from susp_cli.sweep import lock as lock_mod
from susp_cli.sweep.grid import expand
from susp_cli.sweep.lock import LockedError, RunLock
from susp_cli.sweep.storage import (CampaignDir, JobFileError, combine, read_job_summary, remove_stale_temporaries,
                                    write_failure)

REPO = Path(__file__).resolve().parent.parent


def spec_and_text():
    text = textwrap.dedent("""\
        name: store
        system: {n_particles: 60}
        grid: {delta: [2], alpha: [0.0, 0.5], phi: [0.3, 0.62], stress: [1, 10], realizations: 1}
        run: {strain: 0.5, transient_strain: 0.1}
        """)
    import yaml

    return parse_spec(yaml.safe_load(text)), text


def test_combine_fills_the_grid_with_every_status_and_the_provenance(tmp_path):
    spec, text = spec_and_text()
    jobs = expand(spec)
    camp = CampaignDir(tmp_path / "run")
    camp.create()
    by_status = {"ok": [], "jammed": [], "failed": [], "missing": []}
    for k, j in enumerate(jobs):
        p = camp.paths(j.job_id)
        if k % 4 == 3:
            write_failure(p.failure, "RuntimeError: boom", "Traceback ...", job_id=j.job_id, point=j.point,
                          params_json=j.params.model_dump_json())
            by_status["failed"].append(j)
        elif k % 4 == 2:
            by_status["missing"].append(j)
        else:
            fake_job(j.params, p.output)
            by_status["jammed" if j.phi >= 0.6 else "ok"].append(j)
    ds = combine(spec, text, jobs, camp)
    back = xr.open_dataset(camp.results).load()
    for d in (ds, back):
        check_results(d, required=("eta_r", "status", "job_id"))
        for status, js in by_status.items():
            for j in js:
                pt = d.sel(**j.point)
                assert str(pt["status"].values) == status
                assert str(pt["job_id"].values) == j.job_id
                value = float(pt["eta_r"])
                if status == "ok":
                    assert math.isfinite(value)
                elif status == "jammed":
                    assert math.isinf(value)
                else:
                    assert math.isnan(value)
        assert set(np.unique(d["status"].values.astype(str))) <= set(STATUS_VALUES)
        assert d.attrs["n_jobs"] == len(jobs)
        assert sum(d.attrs[f"n_{s}"] for s in STATUS_VALUES) == len(jobs)
        assert json.loads(d.attrs["failed_jobs"]) == {j.job_id: "RuntimeError: boom" for j in by_status["failed"]}
        assert d.attrs["spec_yaml"] == text and json.loads(d.attrs["spec_json"])["name"] == "store"
        for lib in ("numpy", "xarray", "netCDF4", "pydantic", "python"):
            assert lib in json.loads(d.attrs["library_versions"])
    assert not list(camp.root.glob(".tmp-*"))


def test_an_unreadable_or_foreign_job_file_is_set_aside_and_rerun(tmp_path):
    spec, text = spec_and_text()
    jobs = expand(spec)
    camp = CampaignDir(tmp_path / "run")
    camp.create()
    good, garbage, foreign = jobs[0], jobs[1], jobs[4]
    fake_job(good.params, camp.paths(good.job_id).output)
    camp.paths(garbage.job_id).output.write_bytes(b"\x89HDF\r\n not really")
    fake_job(jobs[5].params, camp.paths(foreign.job_id).output)  # another job's file under this id
    with pytest.raises(JobFileError, match="does not hash to job id"):
        read_job_summary(camp.paths(foreign.job_id).output, foreign.job_id)
    ds = combine(spec, text, jobs, camp)
    assert str(ds.sel(**good.point)["status"].values) == "ok"
    for bad in (garbage, foreign):
        assert str(ds.sel(**bad.point)["status"].values) == "missing"
        assert not camp.paths(bad.job_id).output.exists()  # so the next run does it again
        assert camp.paths(bad.job_id).output.with_suffix(".nc.corrupt").exists()
        assert camp.state(bad) == "todo"


WRITER = textwrap.dedent("""\
    import sys, numpy as np, xarray as xr
    from susp_cli.sweep.storage import atomic_to_netcdf
    path = sys.argv[1]
    i = 0
    while True:
        i += 1
        # big enough that a write takes a while; every value of version i equals i
        ds = xr.Dataset({"v": (("a", "b"), np.full((400, 500), float(i)))}, attrs={"version": i})
        atomic_to_netcdf(ds, path)
        print(i, flush=True)
    """)


def test_a_writer_killed_at_any_moment_leaves_a_complete_file_or_none(tmp_path):
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    target = tmp_path / "results.nc"
    rng = np.random.default_rng(0)
    versions = []
    for _ in range(4):
        proc = subprocess.Popen([sys.executable, str(script), str(target)], stdout=subprocess.PIPE, text=True,
                                env={**os.environ, "PYTHONPATH": str(REPO)})
        proc.stdout.readline()  # one complete version written: the next ones are in flight
        time.sleep(float(rng.uniform(0.0, 0.4)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        with xr.open_dataset(target) as ds:  # opens: never half-written
            v = ds["v"].values
            version = int(ds.attrs["version"])
        assert v.shape == (400, 500) and np.all(v == version)
        versions.append(version)
        assert remove_stale_temporaries(tmp_path) in (0, 1)  # at most the one in flight is left over
        assert not list(tmp_path.glob(".tmp-*"))
    assert max(versions) >= 1


def test_lock_refuses_a_second_runner_and_names_the_first(tmp_path):
    with RunLock(tmp_path, "a") as first:
        record = json.loads(first.path.read_text())
        assert record["pid"] == os.getpid() and record["spec"] == "a"
        with pytest.raises(LockedError, match=rf"pid {os.getpid()} on host {record['host']}.*delete .*susp-run.lock"):
            RunLock(tmp_path, "b").acquire()
    # released: the next one gets it, and nothing is reported as taken over
    with RunLock(tmp_path, "c") as again:
        assert again.took_over is None


def test_the_lock_of_a_killed_runner_is_taken_over(tmp_path):
    code = (f"import time, sys; sys.path.insert(0, {str(REPO)!r}); from susp_cli.sweep.lock import RunLock; "
            f"l = RunLock({str(tmp_path)!r}, 'victim').acquire(); print('locked', flush=True); time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    with pytest.raises(LockedError, match=f"pid {proc.pid} "):
        RunLock(tmp_path).acquire()
    proc.kill()  # SIGKILL: no chance to clean up
    proc.wait()
    with RunLock(tmp_path, "next") as lk:
        assert lk.took_over["pid"] == proc.pid and lk.took_over["spec"] == "victim"


def test_without_flock_the_pid_record_decides(tmp_path, monkeypatch):
    monkeypatch.setattr(lock_mod, "fcntl", None)  # as on a file system without flock
    path = tmp_path / lock_mod.LOCK_NAME
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    host = lock_mod.socket.gethostname()
    path.write_text(json.dumps({"pid": int(dead), "host": host, "started": "then", "spec": "old"}))
    with RunLock(tmp_path) as lk:  # a dead pid on this host: stale, taken over
        assert lk.took_over["pid"] == int(dead)
    path.write_text(json.dumps({"pid": os.getpid(), "host": host, "started": "now", "spec": "live"}))
    with pytest.raises(LockedError):  # a live pid on this host
        RunLock(tmp_path).acquire()
    path.write_text(json.dumps({"pid": int(dead), "host": "elsewhere", "started": "?", "spec": "remote"}))
    with pytest.raises(LockedError, match="on host elsewhere"):  # another host: cannot tell, respected
        RunLock(tmp_path).acquire()


def test_old_variable_names_are_read_under_their_new_names():
    """A file written before eta_r_contact_lfdem was renamed (it is not LF_DEM's
    contact viscosity) reads with the new name, its time series too."""
    import xarray as xr

    from susp_cli.schema import RENAMED_VARS, upgrade_dataset

    ds = xr.Dataset({"eta_r_contact_lfdem": ((), 3.0), "ts_eta_r_contact_lfdem": (("sample",), [1.0, 2.0]),
                     "eta_r": ((), 5.0)})
    up = upgrade_dataset(ds)
    assert RENAMED_VARS["eta_r_contact_lfdem"] == "eta_r_contact_driven"
    assert float(up["eta_r_contact_driven"]) == 3.0 and list(up["ts_eta_r_contact_driven"].values) == [1.0, 2.0]
    assert "eta_r_contact_lfdem" not in up and float(up["eta_r"]) == 5.0


def test_a_jammed_run_of_before_reads_with_shear_rate_zero(tmp_path):
    """Job files of before 2026-12-23 gave a jammed run's shear_rate as the mean of its
    last samples; read (collected, shown), it is 0, as today's engine writes it and as
    eta_r = inf says.  Flowing runs keep theirs, in a job file and in a results grid."""
    import numpy as np
    import xarray as xr

    from susp_cli.schema import upgrade_dataset
    from susp_cli.sweep.storage import read_job_summary

    attrs = {"units": "F0/(6 pi eta0 a_S^2)", "long_name": "steady-state mean shear rate"}
    for status, want in (("jammed", 0.0), ("ok", 0.0917)):
        job = xr.Dataset({"shear_rate": ((), 0.0917, attrs), "eta_r": ((), np.inf if status == "jammed" else 1090.5),
                          "status": ((), status)}, attrs={"status": status})
        up = upgrade_dataset(job)
        assert float(up["shear_rate"]) == want and up["shear_rate"].attrs == attrs
        job.to_netcdf(tmp_path / f"{status}.nc")
        assert read_job_summary(tmp_path / f"{status}.nc").values["shear_rate"] == want
    grid = xr.Dataset({"shear_rate": (("phi",), [0.5, 0.0917], attrs), "status": (("phi",), ["ok", "jammed"])})
    up = upgrade_dataset(grid)
    assert list(up["shear_rate"].values) == [0.5, 0.0] and up["shear_rate"].attrs == attrs


def test_a_jammed_point_of_a_results_grid_reads_nan_rate_at_the_limits():
    """results.nc holds shear_rate (an F0 unit) as NaN at stress 0 and inf, jammed or not;
    read back, a jammed point stays NaN there and is 0 only at a finite stress (it was
    read as 0 at the limits too, a number in a unit that does not exist there)."""
    import numpy as np
    import xarray as xr

    from susp_cli.schema import upgrade_dataset

    attrs = {"units": "1", "unit_definition": "F0/(6 pi eta0 a_S^2)", "long_name": "steady-state mean shear rate"}
    stress = [0.0, 10.0, np.inf]
    grid = xr.Dataset({"shear_rate": (("phi", "stress"), [[np.nan, 0.0, np.nan], [np.nan, 0.2, np.nan]], attrs),
                       "status": (("phi", "stress"), [["jammed"] * 3, ["ok"] * 3])},
                      coords={"phi": [0.6, 0.5], "stress": stress})
    up = upgrade_dataset(grid)
    assert up["shear_rate"].dims == ("phi", "stress") and up["shear_rate"].attrs == attrs
    np.testing.assert_array_equal(up["shear_rate"].values, [[np.nan, 0.0, np.nan], [np.nan, 0.2, np.nan]])
    # an old grid whose jammed finite-stress point held the creep's rate still reads 0 there
    old = grid.copy(deep=True)
    old["shear_rate"][0, 1] = 0.0917
    assert float(upgrade_dataset(old)["shear_rate"][0, 1]) == 0.0


def test_results_carry_n_and_the_large_spheres_also_for_job_files_from_before(tmp_path):
    """results.nc gives each point's N and number of large spheres; a job file
    written before they were summary variables gets them from its parameters
    (they follow exactly: the packing draws species_counts)."""
    from susp_cli.sim.composition import species_counts

    import yaml

    text = ("name: comp\nsystem: {n_particles: 200, min_large_spheres: 12}\n"
            "grid: {delta: [2, 3], alpha: [0.0, 0.5, 0.9, 1.0], phi: [0.3], stress: [10]}\n"
            "run: {strain: 0.5, transient_strain: 0.1}\n")
    spec = parse_spec(yaml.safe_load(text))
    jobs = expand(spec)
    camp = CampaignDir(tmp_path / "run")
    camp.create()
    for j in jobs:
        out = camp.paths(j.job_id).output
        fake_job(j.params, out)
        with xr.open_dataset(out) as ds:
            old = ds.load().drop_vars(["n_particles", "n_large"])  # as a job file of before
        old.to_netcdf(out)
    ds = combine(spec, text, jobs, camp)
    for j in jobs:
        pt = {"delta": j.delta, "alpha": j.alpha, "phi": j.phi, "stress": j.stress, "realization": j.realization}
        n = float(ds["n_particles"].sel(pt))
        n_large = float(ds["n_large"].sel(pt))
        assert n == j.params.n_particles
        assert n_large == species_counts(j.params.n_particles, j.alpha, j.delta)[1]
        assert n_large >= 12 or j.alpha == 1.0
    assert ds["n_large"].attrs["units"] == "1"
