"""The campaign runner with stand-in jobs (tests/sweep_fakes.py): what runs, what is recorded,
what a rerun does, failures, crashes, Ctrl-C, the lock, and the executor planning."""

from __future__ import annotations

import io
import json
import math
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from rich.console import Console

import susp_cli
from sweep_fakes import CRASH_STRESS, FAIL_STRESS, JAM_PHI, STEPS, fake_eta_r
from susp_cli.errors import InputError
from susp_cli.schema import check_results
from susp_cli.spec import parse_spec
from susp_cli.sweep.cost import load_cost_model, placeholder_model
from susp_cli.sweep.executors import JobTask, execute_job, plan_local
from susp_cli.sweep.grid import expand
from susp_cli.sweep.lock import LOCK_NAME, RunLock
from susp_cli.sweep.runner import MAX_LOST, run_campaign

FAKE = "sweep_fakes:fake_job"


def make_spec(alpha=(0.0, 0.5), phi=(0.3,), stress=(1.0, 10.0), realizations=1, name="fake"):
    data = {"name": name, "system": {"n_particles": 60},
            "grid": {"delta": [2.0], "alpha": list(alpha), "phi": list(phi), "stress": list(stress),
                     "realizations": realizations},
            "run": {"strain": 0.5, "transient_strain": 0.1}}
    text = yaml.safe_dump(data)
    return parse_spec(yaml.safe_load(text)), text


def quiet() -> Console:
    return Console(file=io.StringIO(), width=200)


def calls(out: Path) -> list[tuple[str, int]]:
    f = out / "calls.log"
    if not f.exists():
        return []
    return [(a, int(b)) for a, b in (line.split() for line in f.read_text().splitlines())]


def results(out: Path) -> xr.Dataset:
    with xr.open_dataset(out / "results.nc") as ds:
        return ds.load()


def test_campaign_runs_every_job_and_combines_them(tmp_path):
    spec, text = make_spec(phi=(0.3, JAM_PHI + 0.01), realizations=2)
    out = tmp_path / "out"
    assert run_campaign(spec, text, out, workers=2, job_fn=FAKE, console=quiet()) == 0
    ds = results(out)
    check_results(ds, required=("eta_r", "status", "job_id"))
    jobs = expand(spec)
    assert len(jobs) == 1 * 2 * 2 * 2 * 2
    assert sorted(i for i, _ in calls(out)) == sorted(j.job_id for j in jobs)  # each ran exactly once
    for j in jobs:
        pt = ds.sel(**j.point)
        jammed = j.phi >= JAM_PHI
        assert str(pt["status"].values) == ("jammed" if jammed else "ok")
        assert str(pt["job_id"].values) == j.job_id
        if jammed:
            assert math.isinf(float(pt["eta_r"]))
        else:
            assert float(pt["eta_r"]) == pytest.approx(fake_eta_r(j.params), rel=1e-12)
    # provenance
    assert ds.attrs["spec_yaml"] == text
    assert set(ds.attrs["job_ids"].split()) == {j.job_id for j in jobs}
    assert ds.attrs["code_version"].startswith(susp_cli.__version__)
    assert "numpy" in json.loads(ds.attrs["library_versions"])
    assert ds.attrs["job_code_versions"] == "fake-1"
    assert (ds.attrs["n_ok"], ds.attrs["n_jammed"], ds.attrs["n_failed"], ds.attrs["n_missing"]) == (8, 8, 0, 0)
    for name in ds.data_vars:
        # every number has its unit (CF: units "1" + unit_definition for the code's units); strings have none
        want = {"long_name"} if ds[name].dtype.kind in "OSU" else {"units", "long_name"}
        assert want <= set(ds[name].attrs), name
    assert not (out / LOCK_NAME).exists()  # released
    assert "campaign fake: 16 jobs, 0 done, 16 to run" in (out / "run.log").read_text()


def test_rerun_skips_finished_jobs_retries_failed_ones_and_continues_checkpointed_ones(tmp_path):
    spec, text = make_spec(stress=(1.0, 10.0, FAIL_STRESS))
    out = tmp_path / "out"
    assert run_campaign(spec, text, out, workers=2, job_fn=FAKE, console=quiet()) == 1
    jobs = expand(spec)
    failing = {j.job_id for j in jobs if j.stress == FAIL_STRESS}
    good = [j for j in jobs if j.job_id not in failing]
    mtimes = {j.job_id: (out / "jobs" / f"{j.job_id}.nc").stat().st_mtime_ns for j in good}
    first = results(out)
    # Make one job unfinished but checkpointed at step 3, as a killed run would leave it.
    victim = good[1]
    (out / "jobs" / f"{victim.job_id}.nc").unlink()
    (out / "jobs" / f"{victim.job_id}.ckpt").write_text(json.dumps({"k": 3}))
    n = len(calls(out))
    assert run_campaign(spec, text, out, workers=2, job_fn=FAKE, console=quiet()) == 1
    # the victim ran from its checkpoint, the failed ones were retried (from the checkpoint they
    # left, after their last step), nothing else ran
    assert sorted(calls(out)[n:]) == sorted([(victim.job_id, 3)] + [(i, STEPS) for i in failing])
    assert not (out / "jobs" / f"{victim.job_id}.ckpt").exists()
    for j in good:
        if j.job_id != victim.job_id:
            assert (out / "jobs" / f"{j.job_id}.nc").stat().st_mtime_ns == mtimes[j.job_id]
    np.testing.assert_array_equal(first["eta_r"].values, results(out)["eta_r"].values)
    assert f"job {victim.job_id} started" in (out / "run.log").read_text()
    assert "(from its checkpoint)" in (out / "run.log").read_text()


def test_a_submit_to_a_pool_broken_by_a_dead_worker_fails_like_its_jobs_and_does_not_raise(tmp_path):
    """When a worker dies between the runner's looks, the next submit meets a broken pool:
    it must hand back a handle that fails as WorkerLost (the runner then restarts the pool
    and requeues the job), not raise out of the runner; after restart() jobs run again."""
    from susp_cli.sweep.executors import LocalPoolExecutor, WorkerLost
    from susp_cli.sweep.runner import _task
    from susp_cli.sweep.storage import CampaignDir

    spec, _ = make_spec(alpha=(0.0,), stress=(1.0, CRASH_STRESS))
    campdir = CampaignDir(tmp_path / "out")
    campdir.create()
    ok, crash = sorted(expand(spec), key=lambda j: j.stress)
    ex = LocalPoolExecutor(1, 1, job_fn=FAKE)
    try:
        dead = ex.submit(_task(crash, campdir))
        with pytest.raises(WorkerLost):
            ex.result(dead)
        handle = ex.submit(_task(ok, campdir))  # the pool is broken now
        assert ex.done(handle)
        with pytest.raises(WorkerLost):
            ex.result(handle)
        ex.restart()
        assert ex.result(ex.submit(_task(ok, campdir)))["ok"]
    finally:
        ex.close()


def test_failed_and_crashed_jobs_are_recorded_the_others_finish_exit_code_1(tmp_path):
    # One job raises, one kills its worker process; the third must still finish.
    spec, text = make_spec(alpha=(0.0,), stress=(1.0, FAIL_STRESS, CRASH_STRESS))
    out = tmp_path / "out"
    assert run_campaign(spec, text, out, workers=2, job_fn=FAKE, console=quiet()) == 1
    ds = results(out)
    log = (out / "run.log").read_text()
    for j in expand(spec):
        status = str(ds.sel(**j.point)["status"].values)
        rec_path = out / "jobs" / f"{j.job_id}.failed.json"
        if j.stress == 1.0:
            assert status == "ok" and not rec_path.exists()
            continue
        assert status == "failed" and j.job_id in json.loads(ds.attrs["failed_jobs"])
        assert f"job {j.job_id} FAILED" in log
        rec = json.loads(rec_path.read_text())
        assert rec["job_id"] == j.job_id and rec["params"]["stress"] == j.stress
        if j.stress == FAIL_STRESS:
            assert "ValueError: fake failure" in rec["error"]
            assert "Traceback" in rec["traceback"] and "sweep_fakes.py" in rec["traceback"]
            assert "raise ValueError" in log  # the traceback is in the log too
        else:
            # its worker died: retried once, then recorded
            assert "worker process died" in rec["error"] and "exit code 3" in rec["error"]
            assert sum(1 for i, _ in calls(out) if i == j.job_id) == MAX_LOST


def _when(predicate, action, timeout=60.0):
    """Run ``action`` in a thread as soon as ``predicate()`` holds."""
    def loop():
        t0 = time.time()
        while time.time() - t0 < timeout:
            if predicate():
                action()
                return
            time.sleep(0.02)
    th = threading.Thread(target=loop, daemon=True)
    th.start()
    return th


def test_ctrl_c_stops_submitting_then_combines_and_exits_130(tmp_path, monkeypatch):
    monkeypatch.setenv("SUSP_FAKE_STEP_S", "0.15")
    spec, text = make_spec(alpha=(0.0, 0.25, 0.5, 0.75), stress=(1.0, 10.0))
    out = tmp_path / "out"
    th = _when(lambda: len(list((out / "jobs").glob("*.nc"))) >= 1, lambda: os.kill(os.getpid(), signal.SIGINT))
    assert run_campaign(spec, text, out, workers=2, job_fn=FAKE, console=quiet()) == 130
    th.join()
    ds = results(out)
    status = list(ds["status"].values.ravel())
    assert status.count("ok") >= 1 and status.count("missing") >= 1 and status.count("failed") == 0
    ran = {i for i, _ in calls(out)}
    assert len(ran) == status.count("ok")  # running jobs finished; queued ones never started
    assert "interrupted" in (out / "run.log").read_text()
    assert not (out / LOCK_NAME).exists()


def test_second_ctrl_c_stops_running_jobs_which_resume_from_checkpoints(tmp_path, monkeypatch):
    monkeypatch.setenv("SUSP_FAKE_STEP_S", "0.3")
    spec, text = make_spec()
    out = tmp_path / "out"

    def twice():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.3)
        os.kill(os.getpid(), signal.SIGINT)

    th = _when(lambda: len(list((out / "jobs").glob("*.ckpt"))) >= 1, twice)
    assert run_campaign(spec, text, out, workers=2, job_fn=FAKE, console=quiet()) == 130
    th.join()
    assert not list((out / "jobs").glob("*.nc"))  # stopped before any finished
    ckpts = {p.stem for p in (out / "jobs").glob("*.ckpt")}
    assert ckpts
    monkeypatch.setenv("SUSP_FAKE_STEP_S", "0.01")
    n = len(calls(out))
    assert run_campaign(spec, text, out, workers=2, job_fn=FAKE, console=quiet()) == 0
    resumed = {i for i, k in calls(out)[n:] if k > 0}
    assert resumed == ckpts


def test_order_realization_runs_a_whole_first_pass_before_any_repeat(tmp_path):
    # two lines, two realizations each: realization 0 of every point (in the spec's order),
    # then realization 1; a checkpointed realization-1 job still starts first
    data = {"name": "order", "system": {"n_particles": 60},
            "grid": [{"delta": [2.0], "alpha": [0.5], "phi": [0.3, 0.35], "stress": [1.0], "realizations": 2},
                     {"delta": [2.0], "alpha": [0.25], "phi": [0.3], "stress": [1.0, 10.0], "realizations": 2}],
            "run": {"strain": 0.5, "transient_strain": 0.1}, "execution": {"order": "realization"}}
    text = yaml.safe_dump(data)
    spec = parse_spec(yaml.safe_load(text))
    jobs = expand(spec)
    assert [j.realization for j in jobs] == [0, 1] * 4  # the grid order repeats each point
    part_way = jobs[3]                                    # realization 1 of the second point
    out = tmp_path / "out"
    (out / "jobs").mkdir(parents=True)
    (out / "jobs" / f"{part_way.job_id}.ckpt").write_text(json.dumps({"k": 2}))
    # --dry-run lists them in the order they will start, numbered
    from susp_cli.sweep.runner import dry_run

    buf = io.StringIO()
    assert dry_run(spec, out, workers=1, console=Console(file=buf, width=250)) == 0
    rows = [[c.strip() for c in ln.strip("│").split("│")] for ln in buf.getvalue().splitlines()
            if ln.startswith("│")]
    listed = [(r[0], r[1]) for r in rows]
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=quiet()) == 0
    started = [i for i, _ in calls(out)]
    rest = [j for j in jobs if j is not part_way]
    expected = [part_way] + [j for j in rest if j.realization == 0] + [j for j in rest if j.realization == 1]
    assert started == [j.job_id for j in expected]
    assert listed == [(str(k), i) for k, i in enumerate(started, 1)]


def test_dry_run_says_where_a_checkpointed_job_resumes_and_counts_only_the_strain_left(tmp_path, monkeypatch):
    """A job checkpointed a quarter of the way (strain 0.125 of 0.5, ten minutes in) is
    listed as resuming there, and only the three quarters left count in its estimate
    and in the campaign's, as the live ETA counts a resumed job."""
    from susp_cli.sweep.runner import Plan, dry_run

    spec, _ = make_spec(alpha=(0.5,), stress=(1.0, 10.0))
    part_way, fresh = expand(spec)
    out = tmp_path / "out"
    (out / "jobs").mkdir(parents=True)
    np.savez(out / "jobs" / f"{part_way.job_id}.ckpt.npz", strain=np.float64(0.125), wall_time=np.float64(600.0))
    (out / "jobs" / f"{part_way.job_id}.ckpt.npz").rename(out / "jobs" / f"{part_way.job_id}.ckpt")
    monkeypatch.setattr(Plan, "seconds", lambda self, job: 1000.0)  # every whole job: 16m40s
    buf = io.StringIO()
    assert dry_run(spec, out, workers=1, console=Console(file=buf, width=250)) == 0
    text = buf.getvalue()
    rows = {r[1]: r for r in ([c.strip() for c in ln.strip("│").split("│")] for ln in text.splitlines()
                              if ln.startswith("│"))}
    assert rows[part_way.job_id][-2:] == ["resume at strain 0.125, 10m00s in", "12m30s"]
    assert rows[fresh.job_id][-2:] == ["to run", "16m40s"]
    assert "estimate: 29m10s of job time" in text
    # a checkpoint that cannot be read is resumed (or started again) by the run: estimated whole
    (out / "jobs" / f"{part_way.job_id}.ckpt").write_text("not a checkpoint")
    buf = io.StringIO()
    assert dry_run(spec, out, workers=1, console=Console(file=buf, width=250)) == 0
    assert "resume (checkpoint)" in buf.getvalue() and "estimate: 33m20s of job time" in buf.getvalue()


@pytest.mark.parametrize("order", ["cost", "grid"])
def test_jobs_start_in_the_order_the_spec_asks_checkpointed_ones_first(tmp_path, order):
    # the third job of the spec is the costliest (min_large_spheres raises its N ~30-fold);
    # the last one is part-way (a checkpoint), so it starts first either way
    data = {"name": "order", "system": {"n_particles": 60, "min_large_spheres": 3, "max_particles": 4000},
            "grid": [{"delta": [2.0], "alpha": [0.5], "phi": [0.3, 0.35], "stress": [1.0]},
                     {"delta": [4.0], "alpha": [0.9], "phi": [0.3], "stress": [1.0]},
                     {"delta": [2.0], "alpha": [0.25, 0.75], "phi": [0.3], "stress": [1.0]}],
            "run": {"strain": 0.5, "transient_strain": 0.1}, "execution": {"order": order}}
    text = yaml.safe_dump(data)
    spec = parse_spec(yaml.safe_load(text))
    jobs = expand(spec)
    n = [j.params.n_particles for j in jobs]
    assert n[2] > 10 * max(n[:2] + n[3:])
    out = tmp_path / "out"
    (out / "jobs").mkdir(parents=True)
    (out / "jobs" / f"{jobs[-1].job_id}.ckpt").write_text(json.dumps({"k": 2}))
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=quiet()) == 0
    started = [i for i, _ in calls(out)]
    assert started[0] == jobs[-1].job_id
    if order == "grid":
        assert started[1:] == [j.job_id for j in jobs[:-1]]
    else:
        assert started[1] == jobs[2].job_id
        ns = [next(j for j in jobs if j.job_id == i).params.n_particles for i in started[1:]]
        assert ns == sorted(ns, reverse=True)


def test_second_runner_on_the_same_folder_refuses(tmp_path):
    spec, text = make_spec()
    out = tmp_path / "out"
    with RunLock(out, "other"):
        with pytest.raises(InputError, match=rf"pid {os.getpid()} on host .* is running on .*only one runner"):
            run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=quiet())
    assert not (out / "jobs").exists() and not calls(out)  # nothing started


def test_execute_job_records_failures_and_clears_them_on_success(tmp_path):
    spec, _ = make_spec(stress=(FAIL_STRESS,), alpha=(0.0,))
    job = expand(spec)[0]
    jobs = tmp_path / "jobs"
    jobs.mkdir()
    task = JobTask(job.job_id, job.params.model_dump_json(), job.point, str(jobs / "a.nc"), str(jobs / "a.ckpt"),
                   None, str(jobs / "a.failed.json"))
    msgs = []
    res = execute_job(task, FAKE, reporter=msgs.append)
    assert not res["ok"] and "fake failure" in res["error"] and "Traceback" in res["traceback"]
    assert json.loads(Path(task.failure).read_text())["job_id"] == job.job_id
    assert msgs[0]["event"] == "start" and msgs[0]["job"] == job.job_id
    assert all(type(v) in (int, float, str, bool) for m in msgs[1:] for v in m.values())  # plain numbers
    ok_spec, _ = make_spec(alpha=(0.0,), stress=(1.0,))
    ok = expand(ok_spec)[0]
    task_ok = JobTask(ok.job_id, ok.params.model_dump_json(), ok.point, task.output, task.checkpoint, None,
                      task.failure)
    res = execute_job(task_ok, FAKE)
    assert res["ok"] and res["status"] == "ok" and res["eta_r"] == pytest.approx(fake_eta_r(ok.params))
    assert not Path(task.failure).exists()


@settings(max_examples=200, deadline=None)
@given(n_jobs=st.integers(1, 500), workers=st.one_of(st.none(), st.integers(1, 64)),
       threads=st.one_of(st.none(), st.integers(1, 64)), cores=st.integers(1, 128))
def test_local_plan_never_oversubscribes_the_cores(n_jobs, workers, threads, cores):
    w, t, notes = plan_local(n_jobs, workers, threads, cores)
    assert 1 <= w <= max(1, min(cores, n_jobs)) and t >= 1
    assert w * t <= cores
    if workers is None and threads is None:
        assert w == min(cores, n_jobs) and t == cores // w  # every core used by default
    if workers is not None and workers <= min(cores, n_jobs) and (threads or 1) * workers <= cores:
        assert w == workers and not notes


def test_cost_model_reads_the_benchmark_and_follows_its_power_law(tmp_path):
    csv = tmp_path / "engine.csv"
    rows = ["n_particles,s_per_strain,s_per_step,steps_per_strain,solver"]
    for n in (250, 500, 1000):
        rows.append(f"{n},{3e-3 * n ** 1.5},0,0,cholespy")
        rows.append(f"{n},{1e-2 * n ** 1.5},0,0,slow")  # the fastest solver at each N counts
    csv.write_text("\n".join(rows) + "\n")
    m = load_cost_model(csv)
    assert m.exponent == pytest.approx(1.5, rel=1e-9)
    for n in (100, 250, 353, 700, 1000, 6000):  # exact: a power law is a line in log-log
        assert m.seconds_per_strain(n) == pytest.approx(3e-3 * n ** 1.5, rel=1e-9)
    assert m.job_seconds(500, 4.0) == pytest.approx(4 * 3e-3 * 500 ** 1.5)
    assert str(csv) in m.source
    p = load_cost_model(tmp_path / "absent.csv")
    assert p == placeholder_model() and p.seconds_per_strain(500) == pytest.approx(0.1 * 500)
    assert p.seconds_per_strain(1000) > 2 * p.seconds_per_strain(500)  # grows faster than N


def _ran_with_walls(tmp_path, spec, text, key: str, walls: dict):
    """Run ``spec`` with the fake job into ``tmp_path / "c"`` and set the wall time of
    the job whose ``key`` attribute (alpha, phi, ...) is each key of ``walls``."""
    from susp_cli.sweep.storage import CampaignDir, atomic_to_netcdf

    out = tmp_path / "c"
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=quiet()) == 0
    campdir = CampaignDir(out)
    jobs = {getattr(j, key): j for j in expand(spec)}
    for value, wall in walls.items():
        path = campdir.paths(jobs[value].job_id).output
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        ds["wall_time"] = ds["wall_time"].copy(data=wall)
        atomic_to_netcdf(ds, path)
    return out, jobs


def test_cost_estimate_is_calibrated_by_the_finished_jobs(tmp_path):
    """A point that ran in another realization costs what that run took; a new point costs
    the benchmark model scaled by the median measured/modelled ratio of the finished jobs."""
    from susp_cli.sweep.runner import plan, progress_state

    spec, text = make_spec(alpha=(0.0, 0.5), stress=(1.0,), realizations=1)
    out, jobs = _ran_with_walls(tmp_path, spec, text, "alpha", {0.0: 10.0, 0.5: 30.0})
    bigger, _ = make_spec(alpha=(0.0, 0.5, 1.0), stress=(1.0,), realizations=2)
    p = plan(bigger, out)

    def model(j):  # the cost model at the job's state point
        return p.cost.job_seconds(60, 0.5, j.params.disp_max, (j.delta, j.alpha, j.phi, j.stress))

    first = {j.alpha: j for j in p.jobs if j.realization == 0}
    assert p.scale == pytest.approx(float(np.median([10.0 / model(first[0.0]), 30.0 / model(first[0.5])])))
    est = {(j.alpha, j.realization): p.seconds(j) for j in p.jobs}
    assert est[(0.0, 1)] == pytest.approx(10.0) and est[(0.5, 1)] == pytest.approx(30.0)
    assert est[(1.0, 0)] == pytest.approx(p.scale * model(first[1.0])) == est[(1.0, 1)]
    assert "calibrated by the 2 finished job(s)" in p.describe_cost()
    # the ETA of a run of the rest weighs the folder's finished jobs: its calibration's prior
    state = progress_state(p, p.to_run())
    assert state.prior_s == pytest.approx(10.0 + 30.0) and set(state.to_run) == {j.job_id for j in p.to_run()}
    # an empty folder: the cost model alone
    fresh = plan(bigger, tmp_path / "fresh")
    assert fresh.scale == 1.0 and fresh.seconds(first[1.0]) == pytest.approx(model(first[1.0]))
    # steps per strain scale as 1/disp_max: a job at half the step costs twice as much
    assert p.cost.job_seconds(60, 0.5, 0.5 * p.cost.disp_max) == pytest.approx(2 * p.cost.job_seconds(60, 0.5))


def test_a_point_that_jammed_costs_its_other_realizations_what_the_jam_took(tmp_path):
    """A jammed run stops early: the other realizations of its point cost what it
    took, not a flowing run's time; the scale (measured over modelled) comes from
    the flowing runs alone."""
    from susp_cli.sweep.runner import plan

    spec, text = make_spec(alpha=(0.5,), phi=(0.3, 0.65), stress=(1.0,), realizations=1)
    out, jobs = _ran_with_walls(tmp_path, spec, text, "phi", {0.3: 40.0, 0.65: 7.0})
    status = results(out)["status"].squeeze()
    assert [str(status.sel(phi=phi).values) for phi in (0.3, 0.65)] == ["ok", "jammed"]
    bigger, _ = make_spec(alpha=(0.5,), phi=(0.3, 0.65), stress=(1.0,), realizations=2)
    p = plan(bigger, out)
    again = {j.phi: j for j in p.jobs if j.realization == 1}
    assert p.seconds(again[0.65]) == pytest.approx(7.0) and p.seconds(again[0.3]) == pytest.approx(40.0)
    flowing = jobs[0.3]
    model = p.cost.job_seconds(60, 0.5, flowing.params.disp_max,
                               (flowing.delta, flowing.alpha, flowing.phi, flowing.stress))
    assert p.scale == pytest.approx(40.0 / model)  # the jammed run is not in it


def test_corrupt_job_files_found_on_a_rerun_are_recomputed_in_that_run(tmp_path):
    """A finished campaign whose job file got corrupted: the rerun does not say
    'all done', it recomputes that job in the same run and ends with every
    point ok (the corrupt file is kept aside)."""
    spec, text = make_spec()
    out = tmp_path / "c"
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=quiet()) == 0
    from susp_cli.sweep.storage import CampaignDir

    campdir = CampaignDir(out)
    victim = expand(spec)[1]
    campdir.paths(victim.job_id).output.write_bytes(b"\x89HDF\r\n truncated")
    from susp_cli.sweep.runner import plan

    assert plan(spec, out).states[victim.job_id] == "todo"
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=quiet()) == 0
    with xr.open_dataset(out / "results.nc") as ds:
        assert set(np.asarray(ds["status"].values).ravel()) == {"ok"}
    assert campdir.paths(victim.job_id).output.exists()


def test_a_job_failing_on_permissions_counts_as_failed_even_without_its_record(tmp_path):
    """A job that fails with PermissionError, whose failure record cannot be
    written either, is 'failed' in results.nc (not missing) and susp run exits 1."""
    from sweep_fakes import PERMISSION_STRESS

    spec, text = make_spec(stress=(1.0, PERMISSION_STRESS))
    out = tmp_path / "c"
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=quiet()) == 1
    with xr.open_dataset(out / "results.nc") as ds:
        st = ds["status"].sel(stress=PERMISSION_STRESS).values.ravel()
        assert set(st) == {"failed"}
        assert "PermissionError" in ds.attrs["failed_jobs"]
        assert set(ds["status"].sel(stress=1.0).values.ravel()) == {"ok"}


def test_reuse_from_copies_the_shared_finished_jobs_and_runs_only_the_rest(tmp_path):
    """Two campaigns whose grids share points (same parameters and seeds, so the same job
    ids): --reuse-from copies the other's finished files of the shared jobs (byte for byte,
    not run again), never replaces a file of its own, skips a file that is another job's
    under the shared name, and --dry-run lists the copies without writing anything."""
    from susp_cli.sweep.runner import dry_run

    first, first_text = make_spec(stress=(1.0, 10.0), name="first")
    second, second_text = make_spec(stress=(10.0, 100.0), name="second")
    a, b = tmp_path / "a", tmp_path / "b"
    assert run_campaign(first, first_text, a, workers=1, job_fn=FAKE, console=quiet()) == 0
    shared = {j.job_id for j in expand(first)} & {j.job_id for j in expand(second)}
    assert len(shared) == 2  # stress 10 at alpha 0 and 0.5
    # a file under a shared name in the source that is not that job (its params hash elsewhere)
    other = next(j for j in expand(first) if j.job_id not in shared)
    bad_id = sorted(shared)[0]
    good_id = sorted(shared)[1]
    (a / "jobs" / f"{bad_id}.nc").unlink()
    import shutil
    shutil.copyfile(a / "jobs" / f"{other.job_id}.nc", a / "jobs" / f"{bad_id}.nc")

    con = quiet()
    assert dry_run(second, b, console=con, reuse_from=(a,)) == 0
    text = con.file.getvalue()
    assert "to copy from --reuse-from: 1," in text and "to run: 3" in text
    assert "not reused:" in text and bad_id in text
    assert not b.exists()  # the dry run wrote nothing

    assert run_campaign(second, second_text, b, workers=1, job_fn=FAKE, reuse_from=(a,), console=quiet()) == 0
    ran = {i for i, _ in calls(b)}
    assert ran == {j.job_id for j in expand(second)} - {good_id}  # the copied job did not run
    assert (b / "jobs" / f"{good_id}.nc").read_bytes() == (a / "jobs" / f"{good_id}.nc").read_bytes()
    ds = results(b)
    job = next(j for j in expand(second) if j.job_id == good_id)
    assert float(ds.sel(**job.point)["eta_r"]) == pytest.approx(fake_eta_r(job.params), rel=1e-12)
    assert "copied in (not run)" in (b / "run.log").read_text()
    # a rerun with the source changed replaces nothing of its own
    mtime = (b / "jobs" / f"{good_id}.nc").stat().st_mtime_ns
    (a / "jobs" / f"{good_id}.nc").write_bytes(b"not a job file")
    n = len(calls(b))
    assert run_campaign(second, second_text, b, workers=1, job_fn=FAKE, reuse_from=(a,), console=quiet()) == 0
    assert len(calls(b)) == n and (b / "jobs" / f"{good_id}.nc").stat().st_mtime_ns == mtime
