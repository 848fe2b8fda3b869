"""The ETA of ``susp run`` (sweep/display.CampaignProgress) against campaigns
played on a fake clock: jobs whose real cost is a multiple of the estimate,
a tail where one job runs alone, jammed jobs that stall and stop early, and
resumed jobs.  The truth is the time the last job really ends."""

from __future__ import annotations

import io

import pytest
import yaml
from rich.console import Console

from susp_cli.spec import parse_spec
from susp_cli.sweep.display import CampaignProgress
from susp_cli.sweep.grid import expand
from sweep_fakes import FakeClock

STRAIN = 6.0


def some_jobs(n: int):
    data = {"name": "eta", "system": {"n_particles": 20},
            "grid": {"delta": [2.0], "alpha": [0.0], "phi": [0.3], "stress": [float(s + 1) for s in range(n)],
                     "realizations": 1},
            "run": {"strain": STRAIN, "transient_strain": 0.1}}
    return expand(parse_spec(yaml.safe_load(yaml.safe_dump(data))))


class Played:
    """One job of a played campaign: ``estimate`` [s] what the cost model says,
    ``wall`` [s] how long it really runs; ``startup`` [s] before its first step;
    a jamming job advances as if it would take ``flow_wall`` [s] in all, up to
    the fraction ``stall_at``, then stalls until it stops at ``wall``."""

    def __init__(self, estimate, wall, startup=1.0, stall_at=None, flow_wall=None, frac0=0.0):
        self.estimate, self.wall, self.startup = estimate, wall, startup
        self.stall_at, self.flow_wall, self.frac0 = stall_at, flow_wall, frac0

    def fraction(self, t_run: float) -> float:
        if t_run < self.startup:
            return self.frac0
        if self.stall_at is None:
            return self.frac0 + (1 - self.frac0) * min(1.0, (t_run - self.startup) / (self.wall - self.startup))
        return min(self.stall_at, (t_run - self.startup) / (self.flow_wall - self.startup))


def play(played: list[Played], slots: int, dt: float = 0.5):
    """Run the campaign on a fake clock as the runner feeds the progress state
    (start, a progress report per second, finish); returns the state and
    samples (t, eta, proven, truth, done) where proven is the largest remaining
    time of a running job at its own rate between its first and latest
    reports, truth the end of the last job minus t, done the jobs finished."""
    clock = FakeClock(0.0)
    jobs = some_jobs(len(played))
    ids = [j.job_id for j in jobs]
    spec = dict(zip(ids, played))
    state = CampaignProgress(jobs={j.job_id: j for j in jobs}, cost={i: spec[i].estimate for i in ids},
                             total=len(ids), already_done=0, to_run=list(ids), slots=slots, clock=clock)
    queue, started, first, last, samples = list(ids), {}, {}, {}, []
    while queue or started:
        for i in list(started):
            if clock.t - started[i] >= spec[i].wall - 1e-9:
                jammed = spec[i].stall_at is not None
                state.finish(i, True, "jammed" if jammed else "ok")
                del started[i]
        while queue and len(started) < slots:
            i = queue.pop(0)
            started[i] = clock.t
            state.start(i, resumed=spec[i].frac0 > 0)
        for i, t_start in started.items():
            t_run = clock.t - t_start
            if t_run >= spec[i].startup and (t_run - spec[i].startup) % 1.0 < dt / 2:
                f = spec[i].fraction(t_run)
                state.progress(i, {"strain": f * STRAIN, "strain_target": STRAIN})
                first.setdefault(i, (clock.t, f))
                last[i] = (clock.t, f)
        proven = 0.0
        for i in started:
            if i in first:
                (t1, f1), (t, f) = first[i], last[i]
                if f > f1:
                    proven = max(proven, (t - t1) * (1 - f) / (f - f1))
        samples.append((clock.t, state.eta_s(), proven, state.done))
        clock.advance(dt)
    end = clock.t - dt
    return state, [(t, eta, proven, end - t, done) for t, eta, proven, done in samples]


def test_eta_tracks_jobs_that_cost_three_times_the_estimate_down_to_the_last_one():
    """Every job really takes 3x its estimate: once one has finished, the ETA
    is within 15 % of the truth throughout, including the tail where the last
    job runs alone on one of the two workers (an ETA from the throughput of
    the whole session reads half the truth there)."""
    played = [Played(e, 3 * e) for e in (40, 30, 30, 20, 20, 10, 10)]
    state, samples = play(played, slots=2)
    checked = [(t, eta, truth) for t, eta, _, truth, done in samples if done and truth > 0]
    assert len(checked) > 100
    for t, eta, truth in checked:
        assert eta == pytest.approx(truth, rel=0.15, abs=1.0), (t, eta, truth)
    assert state.calibration() == pytest.approx(3.0)


def test_eta_never_reads_less_than_the_running_jobs_have_proven_they_need():
    """The issue's case: the last job jams: it reaches 10 % of its strain in
    4 s (its estimate is 4 s) and then stalls for 80 s before it stops as
    jammed.  The ETA keeps growing while it stalls and never drops below what
    the job's own rate says is left."""
    played = [Played(4, 4), Played(4, 4), Played(4, 4),
              Played(4, 84, stall_at=0.1, flow_wall=31.0)]
    _, samples = play(played, slots=2)
    for t, eta, proven, _, _ in samples:
        assert eta >= proven - 1e-9, (t, eta, proven)
    stall = [(t, eta) for t, eta, *_ in samples if 12.0 <= t <= 86.0]
    assert stall and all(b[1] >= a[1] for a, b in zip(stall, stall[1:]))  # grows all through the stall
    assert stall[-1][1] > stall[0][1] + 74.0
    for t, eta in stall:
        assert eta > t - 12.0  # never less than it has stalled for so far (the issue: "ETA 4s" for 80 s)


def test_finished_jammed_jobs_calibrate_at_the_time_they_really_took():
    """One worker: a job estimated at 10 s jams after 40 s; the next job,
    estimated at 10 s too, is then expected to take 40 s."""
    clock = FakeClock()
    jobs = some_jobs(2)
    a, b = (j.job_id for j in jobs)
    state = CampaignProgress(jobs={j.job_id: j for j in jobs}, cost={a: 10.0, b: 10.0}, total=2,
                             already_done=0, to_run=[a, b], slots=1, clock=clock)
    assert state.eta_s() == pytest.approx(20.0)  # the estimate alone before anything ran
    state.start(a)
    clock.advance(40.0)
    state.finish(a, True, "jammed")
    assert state.calibration() == pytest.approx(4.0)
    assert state.eta_s() == pytest.approx(40.0)
    state.start(b)
    assert state.eta_s() == pytest.approx(40.0)
    clock.advance(40.0)
    state.finish(b, True, "ok")
    assert state.eta_s() == 0.0


def test_calibration_sums_the_finished_jobs_and_counts_a_resumed_job_for_its_part():
    """k = sum of measured / sum of estimated wall times; a job resumed at half
    its strain was estimated at half its cost; failed jobs do not count."""
    clock = FakeClock()
    jobs = some_jobs(5)
    ids = [j.job_id for j in jobs]
    cost = dict(zip(ids, (10.0, 30.0, 20.0, 50.0, 5.0)))
    state = CampaignProgress(jobs={j.job_id: j for j in jobs}, cost=cost, total=5, already_done=0,
                             to_run=ids, slots=4, clock=clock)
    for i in ids[:4]:
        state.start(i, resumed=i == ids[2])
    state.progress(ids[2], {"strain": 0.5 * STRAIN, "strain_target": STRAIN})  # resumed at half
    clock.advance(20.0)
    state.finish(ids[0], True, "ok")       # 20 s for an estimate of 10
    state.finish(ids[2], True, "ok")       # 20 s for the half of 20 left
    state.finish(ids[3], False, error="x")  # failed: no measure of a job's cost
    clock.advance(40.0)
    state.finish(ids[1], True, "ok")       # 60 s for 30
    assert state.calibration() == pytest.approx((20 + 20 + 60) / (10 + 10 + 30))
    # the last job, alone now: its estimate times k
    assert state.eta_s() == pytest.approx(2.0 * 5.0)


def test_eta_deals_queued_jobs_to_the_workers_and_counts_elapsed_time_of_running_ones():
    """Two workers: one finished a 10 s job in 10 s, the other is half way
    through a job estimated at 20 s after 10 s (k = 1, 10 s left); two queued
    jobs of 10 s each: the free worker takes one, the busy one the other
    after its job: 20 s.  Without a pool size (a dask cluster) the jobs seen
    running at once count as the workers."""
    jobs = some_jobs(4)
    ids = [j.job_id for j in jobs]
    for slots in (2, None):
        clock = FakeClock()
        state = CampaignProgress(jobs={j.job_id: j for j in jobs}, cost=dict(zip(ids, (20.0, 10.0, 10.0, 10.0))),
                                 total=4, already_done=0, to_run=ids, slots=slots, clock=clock)
        state.start(ids[0])
        state.start(ids[1])
        state.progress(ids[0], {"strain": 0.0, "strain_target": STRAIN})
        clock.advance(10.0)
        state.finish(ids[1], True, "ok")
        state.progress(ids[0], {"strain": 0.5 * STRAIN, "strain_target": STRAIN})
        assert state.calibration() == pytest.approx(1.0)
        assert state.remaining_s(ids[0]) == pytest.approx(10.0)
        assert state.eta_s() == pytest.approx(20.0)


def test_the_calibration_counts_the_long_jobs_still_running():
    """The finished jobs are the short ones: one estimated at 10 s took 10 s,
    while another, also estimated at 10 s, has taken 30 s since its first
    report for half its strain.  k = (10 + 30) / (10 + 5), not 1 (its 2 s of
    start-up before the first report do not count)."""
    clock = FakeClock()
    jobs = some_jobs(3)
    a, b, c = (j.job_id for j in jobs)
    state = CampaignProgress(jobs={j.job_id: j for j in jobs}, cost=dict.fromkeys((a, b, c), 10.0), total=3,
                             already_done=0, to_run=[a, b, c], slots=1, clock=clock)
    state.start(a)
    clock.advance(10.0)
    state.finish(a, True, "ok")
    state.start(b)
    clock.advance(2.0)  # its start-up: no strain yet
    state.progress(b, {"strain": 0.0, "strain_target": STRAIN})
    assert state.calibration() == pytest.approx(1.0)
    clock.advance(30.0)
    state.progress(b, {"strain": 0.5 * STRAIN, "strain_target": STRAIN})
    assert state.calibration() == pytest.approx(40.0 / 15.0)


def test_a_job_that_slows_down_is_expected_at_its_later_rate():
    """A job (shown alone) covers half its strain in 10 s, then slows to half
    that rate, as its contact network builds up: after 20 s, at 75 %, 10 s
    are left, not the 6.7 s its average rate since the start says.  Its
    reports are thinned past MAX_REPORTS, the latest kept."""
    clock = FakeClock()
    (job,) = some_jobs(1)
    state = CampaignProgress(jobs={job.job_id: job}, cost={job.job_id: 10.0}, total=1, already_done=0,
                             to_run=[job.job_id], slots=1, clock=clock)
    state.start(job.job_id)
    n = 2000  # reports, 100 per second
    for k in range(n + 1):
        t = 20.0 * k / n
        f = 0.05 * t if t <= 10 else 0.5 + 0.025 * (t - 10)
        clock.t = 1000.0 + t
        state.progress(job.job_id, {"strain": f * STRAIN, "strain_target": STRAIN})
    assert len(state.running[job.job_id].reports) <= CampaignProgress.MAX_REPORTS
    assert state.running[job.job_id].reports[-1] == (clock.t, pytest.approx(0.75))
    assert state.remaining_s(job.job_id) == pytest.approx(10.0, rel=0.02)
    assert state.eta_s() == pytest.approx(10.0, rel=0.02)


def test_a_creeping_job_is_expected_to_end_at_the_pace_check_its_engine_names():
    """The engine reports that at its recent pace a pace check ends a job (it
    creeps: the check will end it as jammed or stalled), and in how many
    steps.  Its time left is then those steps at its own seconds per step
    (0.1 s: 100 steps per 10 s; 2000 steps to go: 200 s), not what its strain pace says
    (1 % of the strain in 100 s: hours), and it does not calibrate the queued
    job, which keeps its estimate.  When the engine no longer says so (the
    pace picked up), the ordinary estimate is back."""
    clock = FakeClock()
    a, b = (j.job_id for j in some_jobs(2))
    jobs = {j.job_id: j for j in some_jobs(2)}
    state = CampaignProgress(jobs=jobs, cost={a: 100.0, b: 50.0}, total=2, already_done=0, to_run=[a, b],
                             slots=1, clock=clock)
    state.start(a)
    for k in range(11):
        creeping = k >= 1
        state.progress(a, {"strain": 0.001 * k * STRAIN, "strain_target": STRAIN, "steps": 1000 + 100 * k,
                           "ends_at_pace_check": creeping, "steps_to_pace_check": 300 - 100 * k % 300,
                           "steps_to_pace_end": 3000 - 100 * k if creeping else None})
        clock.advance(10.0)
    clock.advance(-10.0)
    assert state.remaining_s(a) == pytest.approx(2000 * 0.1)
    assert state.calibration() == 1.0
    assert state.eta_s() == pytest.approx(200.0 + 50.0)
    shown = io.StringIO()
    Console(file=shown, width=250).print(state.render())
    assert "(creeping: a pace check ends it in 2,000 steps)" in shown.getvalue()
    state.progress(a, {"strain": 0.01 * STRAIN, "strain_target": STRAIN, "steps": 2100,
                       "ends_at_pace_check": False, "steps_to_pace_check": 1900, "steps_to_pace_end": None})
    assert state.remaining_s(a) > 10 * 200.0  # its strain pace again: 1 % in 100 s


def test_the_folders_finished_jobs_weigh_in_the_calibration_as_its_prior():
    """With 100 s of finished jobs in the folder (prior_s, which the estimates fit: k = 1 on
    them), a first job estimated at 10 s that takes 50 s gives k = (50 + 100) / (10 + 100),
    not 5: one slow job moves the ETA by its share of all that is measured.  Without a prior
    it is 5, as before."""
    jobs = some_jobs(3)
    ids = [j.job_id for j in jobs]
    for prior, k in ((100.0, 150.0 / 110.0), (0.0, 5.0)):
        clock = FakeClock()
        state = CampaignProgress(jobs={j.job_id: j for j in jobs}, cost=dict.fromkeys(ids, 10.0), total=3,
                                 already_done=0, to_run=ids, slots=1, clock=clock, prior_s=prior)
        assert state.calibration() == pytest.approx(1.0)
        state.start(ids[0])
        clock.advance(50.0)
        state.finish(ids[0], True, "ok")
        assert state.calibration() == pytest.approx(k)
        assert state.eta_s() == pytest.approx(2 * 10.0 * k)  # the two queued jobs, one worker
