"""`susp run` and `susp show` as a user runs them, on a tiny campaign of the real engine.

* killing the runner (SIGKILL) mid-campaign and rerunning gives exactly the
  results of an uninterrupted run (the engine is deterministic given the seed,
  and continues bit for bit from its checkpoints);
* a dask LocalCluster on 127.0.0.1 (one worker process) gives exactly the results of the local pool;
* --dry-run, show, the help, bad options, the lock and the exit codes.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from susp_cli.cli import main
from susp_cli.schema import SUMMARY_VARS
from susp_cli.spec import load_spec
from susp_cli.sweep.grid import expand
from susp_cli.sweep.executors import THREAD_ENV_VARS
from susp_cli.sweep.lock import RunLock

REPO = Path(__file__).resolve().parent.parent

# Four jobs of 48 particles at low phi, one strain unit, fixed stiffness: seconds each
# (delta 1.5 keeps the box wider than twice the largest pair range with so few particles).
TINY = """\
name: tiny
system: {n_particles: 48, kn: 1000}
grid: {delta: [1.5], alpha: [0.5], phi: [0.3, 0.35], stress: [1, 100], realizations: 1}
run: {strain: 1.0, transient_strain: 0.2, checkpoint_interval: 0.2, seed: 3}
execution: {threads_per_worker: 1}
"""
COMPARED = [v for v in SUMMARY_VARS if v != "wall_time"]


def susp(*args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "susp_cli.cli", *args], capture_output=True, text=True,
                          cwd=kw.pop("cwd", REPO), env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=300, **kw)


def load(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load()


def assert_same_results(a: xr.Dataset, b: xr.Dataset) -> None:
    assert list(a["status"].values.ravel()) == list(b["status"].values.ravel())
    assert list(a["job_id"].values.ravel()) == list(b["job_id"].values.ravel())
    for v in COMPARED:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "tiny.yaml"
    p.write_text(TINY)
    return p


@pytest.fixture(scope="module")
def reference(spec_file, tmp_path_factory) -> Path:
    """An uninterrupted run on the local pool."""
    out = tmp_path_factory.mktemp("ref") / "tiny"
    r = susp("run", str(spec_file), "--output", str(out), "--workers", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    ds = load(out / "results.nc")
    assert list(ds["status"].values.ravel()) == ["ok"] * 4
    assert np.all(np.isfinite(ds["eta_r"].values)) and np.all(ds["eta_r"].values > 1)
    return out


def test_killed_campaign_resumes_to_the_results_of_an_uninterrupted_one(spec_file, reference, tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "susp_cli.cli", "run", str(spec_file), "--output", str(out),
                             "--workers", "2"], cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while not list((out / "jobs").glob("*.nc")) and proc.poll() is None and time.time() - t0 < 240:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)  # the runner only: its workers must die with it
    proc.wait()

    def files():
        jobs = out / "jobs"
        return (sorted(p.stem for p in jobs.glob("*.nc")),
                sorted(p.stem for p in jobs.glob("*.ckpt") if not (jobs / f"{p.stem}.nc").exists()))

    # a worker may take a moment to notice that its runner is gone (on a loaded
    # machine it has finished a job in that moment): read the folder once it is still
    done, checkpointed = files()
    for _ in range(40):
        time.sleep(0.25)
        now = files()
        if now == (done, checkpointed):
            break
        done, checkpointed = now
    assert 1 <= len(done) < 4, "the kill should land mid-campaign"
    for p in (out / "jobs").glob("*.nc"):  # every job file there is complete
        with xr.open_dataset(p) as ds:
            assert str(ds["status"].values) == "ok" and np.isfinite(float(ds["eta_r"]))
    assert not (out / "results.nc").exists() or load(out / "results.nc") is not None
    r = susp("run", str(spec_file), "--output", str(out), "--workers", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "took over the lock of a runner that is gone" in r.stdout
    log = (out / "run.log").read_text().split("took over the lock")[1]
    for jid in done:
        assert f"job {jid} started" not in log  # finished jobs are not rerun
    for jid in checkpointed:
        assert f"job {jid} started" in log and "(from its checkpoint)" in log
    assert_same_results(load(out / "results.nc"), load(reference / "results.nc"))


def test_local_cluster_gives_the_results_of_the_local_pool(spec_file, reference, tmp_path, capsys):
    pytest.importorskip("distributed", reason="dask.distributed is the cluster extra: pip install '.[cluster]'")
    from distributed import LocalCluster

    # One worker process with one thread and single-threaded BLAS/OpenMP, as the pool's workers
    # (docs/cluster.md): the same arithmetic, so the same bits.
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                           scheduler_port=0, dashboard_address=None,
                           env={v: "1" for v in THREAD_ENV_VARS} | {"PYTHONPATH": str(REPO)})
    try:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        out = tmp_path / "dask"
        with pytest.raises(SystemExit) as exc:
            main(["run", str(spec_file), "--output", str(out), "--scheduler", cluster.scheduler_address])
        assert exc.value.code == 0, capsys.readouterr()
    finally:
        cluster.close()
    assert f"dask scheduler {cluster.scheduler_address}" in (out / "run.log").read_text()
    assert_same_results(load(out / "results.nc"), load(reference / "results.nc"))


def test_dry_run_lists_jobs_their_state_and_a_cost_without_writing(spec_file, reference, tmp_path):
    spec, _ = load_spec(spec_file)
    ids = [j.job_id for j in expand(spec)]
    before = sorted((p.name, p.stat().st_mtime_ns) for p in reference.rglob("*"))
    r = susp("run", str(spec_file), "--output", str(reference), "--dry-run")
    assert r.returncode == 0, r.stderr
    for jid in ids:
        assert jid in r.stdout
    assert "done: 4, to resume from a checkpoint: 0, to retry (failed): 0, to run: 0" in r.stdout
    assert sorted((p.name, p.stat().st_mtime_ns) for p in reference.rglob("*")) == before
    fresh = tmp_path / "fresh"
    r = susp("run", str(spec_file), "--output", str(fresh), "--dry-run")
    assert r.returncode == 0 and "to run: 4" in r.stdout and "estimate:" in r.stdout and "cost model:" in r.stdout
    assert not fresh.exists()
    # the default output folder is runs/<name>/ in the current directory
    r = susp("run", str(spec_file), "--dry-run", cwd=tmp_path)
    assert "-> runs/tiny" in r.stdout and not (tmp_path / "runs").exists()


def exit_code(args: list[str]) -> int:
    """What `susp ARGS` exits with, run in this process."""
    try:
        main(args)
    except SystemExit as exc:
        return exc.code or 0
    return 0


def test_show_summarises_grid_status_and_eta_r(reference, capsys):
    assert exit_code(["show", str(reference / "results.nc")]) == 0
    out = capsys.readouterr().out
    ds = load(reference / "results.nc")
    assert "campaign tiny" in out and "ok" in out and "missing" in out
    for p in ds["phi"].values:
        for s in ds["stress"].values:
            v = float(ds["eta_r"].sel(delta=1.5, alpha=0.5, phi=p, stress=s, realization=0))
            assert f"{v:.4g}" in out  # one realization: its own value, with the job's standard error
    assert exit_code(["show", str(reference / "results.nc"), "--var", "frictional_fraction"]) == 0
    assert "frictional_fraction [1]" in capsys.readouterr().out


def test_show_says_how_stationary_the_flowing_jobs_are_and_how_many_layered(reference, tmp_path, capsys):
    """The campaign view ends with one line from results.nc's eta_r_late_over_early (the
    median over flowing jobs, and how many fell below 0.9) and layer_order_y_large."""
    assert exit_code(["show", str(reference / "results.nc")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    ds = load(reference / "results.nc")
    ratio = ds["eta_r_late_over_early"].values.ravel()
    ratio = ratio[np.isfinite(ratio)]
    assert ratio.size > 0
    assert f"median {np.median(ratio):.2f} over {ratio.size} flowing jobs, {int((ratio < 0.9).sum())} below 0.9" in out
    # a campaign whose runs all drift and layer says so in the counts
    drifted = ds.copy(deep=True)
    drifted["eta_r_late_over_early"].values[np.isfinite(drifted["eta_r_late_over_early"].values)] = 0.5
    drifted["layer_order_y_large"].values[np.isfinite(drifted["layer_order_y_large"].values)] = 0.8
    drifted.to_netcdf(tmp_path / "drifted.nc")
    assert exit_code(["show", str(tmp_path / "drifted.nc")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    n_jobs = int(np.isfinite(ds["layer_order_y_large"].values).sum())
    assert f"{ratio.size} below 0.9" in out and f"; {n_jobs} with their large spheres layered" in out
    # the limit scales with the number of large spheres: 0.1 is layered for 1000 of them
    # (random: ~0.003), not for 45 (random: ~0.05)
    for n_large, want in ((1000, n_jobs), (45, 0)):
        drifted["layer_order_y_large"].values[np.isfinite(drifted["layer_order_y_large"].values)] = 0.1
        drifted["n_large"].values[:] = n_large
        drifted.to_netcdf(tmp_path / f"layered{n_large}.nc")
        assert exit_code(["show", str(tmp_path / f"layered{n_large}.nc")]) == 0
        assert f"; {want} with their large spheres layered" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("args,message", [
    (["show", "nope.nc"], "RESULTS = nope.nc: file not found"),
    (["run", "SPEC", "--workers", "0"], "--workers = 0: must be an integer >= 1"),
    (["run", "SPEC", "--scheduler", "localhost"], "--scheduler = localhost: must be a dask scheduler address"),
    (["run", "SPEC", "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "--workers: applies to the local"),
])
def test_bad_options_exit_2_with_one_line(spec_file, tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    args = [str(spec_file) if a == "SPEC" else a for a in args]
    with pytest.raises(SystemExit) as exc:
        main(args)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "runs").exists()


def test_show_rejects_an_unknown_variable(reference, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["show", str(reference / "results.nc"), "--var", "viscosity"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "--var = viscosity: not a summary variable" in err and "eta_r_sem" in err


def test_a_second_runner_is_refused_with_exit_2(spec_file, tmp_path, capsys):
    out = tmp_path / "locked"
    with RunLock(out, "first"):
        with pytest.raises(SystemExit) as exc:
            main(["run", str(spec_file), "--output", str(out)])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "another `susp run`" in err and f"pid {os.getpid()}" in err
    assert not (out / "jobs").exists()


def test_exit_code_1_when_a_job_failed(tmp_path, monkeypatch, capsys):
    from sweep_fakes import FAIL_STRESS

    import susp_cli.sweep.executors as ex

    monkeypatch.setattr(ex, "DEFAULT_JOB_FN", "sweep_fakes:fake_job")  # a stand-in engine that fails on cue
    spec = tmp_path / "f.yaml"
    spec.write_text(TINY.replace("stress: [1, 100]", f"stress: [1, {FAIL_STRESS}]").replace("phi: [0.3, 0.35]",
                                                                                             "phi: [0.3]"))
    with pytest.raises(SystemExit) as exc:
        main(["run", str(spec), "--output", str(tmp_path / "o"), "--workers", "2"])
    out = capsys.readouterr().out
    assert exc.value.code == 1 and "1 job(s) failed" in out and "FAILED" in out


def test_run_help_explains_the_spec():
    r = susp("run", "--help")
    assert r.returncode == 0
    for words in ("configs/example.yaml", "configs/quick.yaml", "grid:", "realizations", "sigma0",
                  "runs/<name>/", "Exit codes", "lock"):
        assert words in r.stdout, words


def test_show_statistics_over_realizations():
    """show's cells: the shared statistic (susp_cli.analysis.realization_stats), a point with a
    jammed realization is jammed, and how many runs stand behind a cell."""
    from susp_cli.analysis import realization_stats
    from susp_cli.commands.show import _cell
    from susp_cli.schema import empty_results

    ds = empty_results([4], [0.0, 0.5, 1.0], [0.55], [1.0], 4)
    rng = np.random.default_rng(1)
    vals = rng.uniform(5, 50, size=ds["eta_r"].shape)
    ds["eta_r"].values[...] = vals
    ds["status"].values[...] = "ok"
    # alpha = 0.5: one realization jammed, one missing: the point is jammed
    ds["eta_r"].values[0, 1, 0, 0, 0] = np.inf
    ds["status"].values[0, 1, 0, 0, 0] = "jammed"
    ds["eta_r"].values[0, 1, 0, 0, 1] = np.nan
    ds["status"].values[0, 1, 0, 0, 1] = "missing"
    # alpha = 1: one failed, the three others flowed
    ds["eta_r"].values[0, 2, 0, 0, 3] = np.nan
    ds["status"].values[0, 2, 0, 0, 3] = "failed"
    st = realization_stats(ds)

    def cell(alpha):
        pt = st.sel(delta=4, alpha=alpha, phi=0.55, stress=1.0)
        return _cell(float(pt["mean"]), float(pt["sem"]), int(pt["n"]), int(pt["n_jammed"]),
                     int(pt["n_failed"]), int(pt["n_total"]))

    full = vals[0, 0, 0, 0, :]
    assert cell(0.0) == f"{full.mean():.4g} ± {full.std(ddof=1) / 2.0:.2g}"
    assert cell(0.5) == "jammed (1 of 4 runs)"
    part = vals[0, 2, 0, 0, :3]
    assert cell(1.0) == f"{part.mean():.4g} ± {part.std(ddof=1) / np.sqrt(3):.2g} (3 of 4 runs)"
    assert _cell(np.nan, np.nan, 0, 3, 0, 3) == "jammed" and _cell(np.nan, np.nan, 0, 0, 2, 2) == "failed"
    assert _cell(np.nan, np.nan, 0, 0, 0, 2) == "-"


def test_collect_builds_results_from_gathered_job_files_and_runs_nothing(spec_file, reference, tmp_path):
    """Job files finished elsewhere (another folder or machine) are combined without running anything."""
    import shutil

    out = tmp_path / "gathered"
    (out / "jobs").mkdir(parents=True)
    finished = sorted((reference / "jobs").glob("*.nc"))[:2]
    for p in finished:
        shutil.copy(p, out / "jobs" / p.name)
    r = susp("run", str(spec_file), "--output", str(out), "--collect")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "collecting 2 finished of 4 jobs" in r.stdout
    assert sorted(p.name for p in (out / "jobs").iterdir()) == sorted(p.name for p in finished)
    assert " started" not in (out / "run.log").read_text()
    got, ref = load(out / "results.nc"), load(reference / "results.nc")
    status = got["status"].values.ravel()
    assert sorted(status) == ["missing", "missing", "ok", "ok"]
    ok = status == "ok"
    assert set(got["job_id"].values.ravel()[ok]) == {p.stem for p in finished}
    for v in COMPARED:
        np.testing.assert_array_equal(got[v].values.ravel()[ok], ref[v].values.ravel()[ok], err_msg=v)
        assert np.all(np.isnan(got[v].values.ravel()[~ok])), v
    r = susp("run", str(spec_file), "--output", str(out), "--collect", "--dry-run")
    assert r.returncode == 2 and "--collect" in r.stderr and "Traceback" not in r.stderr


def test_collect_names_job_files_that_are_not_jobs_of_the_spec(spec_file, reference, tmp_path):
    """A job file whose id the spec does not expand to (another spec's, or one run under a
    default the spec no longer holds) is left out of results.nc, and the runner says so
    instead of dropping it silently; the file itself stays untouched."""
    import shutil

    out = tmp_path / "mixed"
    (out / "jobs").mkdir(parents=True)
    mine, other = sorted((reference / "jobs").glob("*.nc"))[:2]
    shutil.copy(mine, out / "jobs" / mine.name)
    stranger = out / "jobs" / "0123456789abcdef.nc"
    shutil.copy(other, stranger)
    before = stranger.read_bytes()
    r = susp("run", str(spec_file), "--output", str(out), "--collect")
    assert r.returncode == 0, r.stdout + r.stderr
    line = next(x for x in r.stdout.splitlines() if "not jobs of this spec" in x)
    assert "1 job file(s)" in line and stranger.name in line, line
    assert "not jobs of this spec" in (out / "run.log").read_text()
    got = load(out / "results.nc")
    assert set(got["job_id"].values.ravel()[got["status"].values.ravel() == "ok"]) == {mine.stem}
    assert stranger.read_bytes() == before
    r = susp("run", str(spec_file), "--output", str(out / "clean"), "--collect")
    assert "not jobs of this spec" not in r.stdout


def test_resummarize_recomputes_job_summaries_from_their_time_series(spec_file, reference, tmp_path):
    """A job file whose summary is stale (here: an error bar set to 0 and a variable dropped, as
    in a file from an older version) gets it back from its own time series; nothing runs and
    every other value stays bit for bit."""
    import shutil

    out = tmp_path / "old"
    shutil.copytree(reference / "jobs", out / "jobs", ignore=shutil.ignore_patterns("*.xyz", "*.png"))
    victim = sorted((out / "jobs").glob("*.nc"))[0]
    with xr.open_dataset(victim) as ds:
        ds = ds.load()
    good_sem = float(ds["eta_r_sem"])
    ds["eta_r_sem"] = ds["eta_r_sem"].copy(data=0.0)
    ds = ds.drop_vars("pressure_sem")
    ds.to_netcdf(victim)
    r = susp("run", str(spec_file), "--output", str(out), "--resummarize")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "4 finished job(s), 1 rewritten with changed values, 3 unchanged" in r.stdout
    assert " started" not in (out / "run.log").read_text()
    with xr.open_dataset(victim) as back:
        assert float(back["eta_r_sem"]) == good_sem and "pressure_sem" in back
    assert_same_results(load(out / "results.nc"), load(reference / "results.nc"))


@pytest.mark.parametrize("owner", ["other-campaign", "not-susp"])
def test_a_folder_with_another_campaigns_results_is_refused(spec_file, reference, tmp_path, capsys, owner):
    """`susp run SPEC --output DIR` where DIR holds another campaign's
    results.nc (or a results.nc susp did not write): exit 2, one line, the
    file untouched and nothing run; the same campaign's folder is reused."""
    import shutil

    out = tmp_path / "theirs"
    out.mkdir()
    if owner == "other-campaign":
        ds = xr.open_dataset(reference / "results.nc").load()
        ds.attrs["spec_name"] = "someone-else"
        ds.to_netcdf(out / "results.nc")
    else:
        (out / "results.nc").write_bytes(b"not a netcdf file, but precious")
    before = (out / "results.nc").read_bytes()
    with pytest.raises(SystemExit) as exc:
        main(["run", str(spec_file), "--output", str(out)])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "refusing to replace it" in err
    assert (out / "results.nc").read_bytes() == before and not (out / "jobs").exists()
    # the campaign's own folder: accepted (a dry run reads it and writes nothing)
    mine = tmp_path / "mine"
    shutil.copytree(reference, mine)
    assert exit_code(["run", str(spec_file), "--output", str(mine), "--dry-run"]) == 0


def test_dry_run_of_a_large_grid_lists_the_first_jobs_and_counts_all(tmp_path, monkeypatch):
    """A dry run over thousands of jobs lists DRY_RUN_ROWS of them and says so;
    the counts and the estimate still cover every job."""
    from susp_cli.sweep import runner

    spec = tmp_path / "wide.yaml"
    spec.write_text("name: wide\ngrid: {delta: [2], alpha: [0.25, 0.5, 0.75], phi: [0.4, 0.45, 0.5], "
                    "stress: [1, 10, 100], realizations: 10}\n")
    r = susp("run", str(spec), "--output", str(tmp_path / "w"), "--dry-run", "--workers", "1")
    assert r.returncode == 0, r.stderr
    assert "to run: 270" in r.stdout
    assert runner.DRY_RUN_ROWS < 270
    assert " ".join(r.stdout.split()).count(f"the first {runner.DRY_RUN_ROWS} of 270 jobs") == 1


def test_show_gives_a_jammed_runs_own_values_where_they_have_them(capsys):
    """A jammed point has no mean, but a variable its jammed runs do have (the strain they
    reached, N, the creep viscosity) is shown beside the word; eta_r (inf) is not."""
    import math

    path = Path(__file__).resolve().parent.parent / "docs" / "data" / "claim5" / "results.nc"
    with xr.open_dataset(path) as ds:
        pt = dict(delta=4.0, alpha=0.0, phi=0.58, stress=100.0)
        want = [float(v) for v, st in zip(ds["strain_reached"].sel(**pt).values, ds["status"].sel(**pt).values)
                if str(st) == "jammed" and math.isfinite(v)]
    assert len(want) == 2
    assert exit_code(["show", str(path), "--var", "strain_reached"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if "│     0 │ 0.58 │" in line)
    assert f"jammed: {want[0]:.3g}, {want[1]:.3g}" in row, row
    assert exit_code(["show", str(path)]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if "│     0 │ 0.58 │" in line)
    assert "jammed:" not in row and "jammed" in row, row
