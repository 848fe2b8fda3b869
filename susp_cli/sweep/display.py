"""The progress display of a campaign: counts, ETA, and the latest eta_r of every running job.

On a terminal it is a live ``rich`` panel; otherwise (a log file, CI, a pipe)
it prints one plain line per finished or failed job and a status line now and
then, so the output stays readable.
"""

from __future__ import annotations

import heapq
import math
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

from rich.console import Console, Group
from rich.live import Live
from rich.table import Table
from rich.text import Text

from susp_cli.sweep.grid import Job


def fmt_duration(seconds: float | None) -> str:
    """'3 d', '1h02m', '3m05s', '12s' or '?'."""
    if seconds is None or not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    if s >= 2 * 86400:
        return f"{s / 86400:.0f} d"
    if s >= 3600:
        return f"{s // 3600}h{(s % 3600) // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


def fmt_eta_r(value: float | None) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "inf (jammed)"
    return f"{value:.4g}"


@dataclass
class _Running:
    job: Job
    started: float
    host: str = ""
    resumed: bool = False
    strain: float = 0.0
    strain_target: float = 0.0
    frac0: float | None = None   # fraction done when first seen (a resumed job starts above 0)
    eta_r: float | None = None
    eta_r_mean: float | None = None
    t_first: float | None = None  # clock and fraction done at the first progress report: the job's
    f_first: float | None = None  # own rate is measured from there (start-up, packing excluded)
    t_last: float | None = None   # clock at the latest progress report
    reports: list = field(default_factory=list)  # (clock, fraction done) of the reports, thinned
    steps_first: int | None = None  # engine steps at the first report, and the latest (seconds per step)
    steps: int | None = None
    # the engine: at its recent pace the pace check this many steps on ends it (None: none of the next two)
    steps_to_pace_end: int | None = None


@dataclass
class CampaignProgress:
    """Counts and ETA of the jobs of this session; fed by the runner.

    The ETA is the time until the last job of this session ends when the jobs
    left are dealt to ``slots`` workers in their submission order (the pool's
    own rule), each job costing:

    * queued: its estimate (``cost``, from the cost model and the folder's
      finished jobs) times the calibration ``k`` = measured / estimated wall
      time summed over the jobs of this session: the finished ones (jammed
      ones at the time they really took) and the running ones for the time
      since their first progress report against the share of their strain
      done since;
    * running: what is left of it at its own measured rate since its first
      progress report, or over the later half of that time where that is
      slower, never less (a job that stalls pushes the ETA out as long as it
      runs); when that is below the calibrated estimate of what is left, a
      blend of the two, weighted by the share of the job already seen.  A
      job whose engine reports that at its recent pace a pace check ends it
      (it creeps, as one does while it jams: the check then ends it as
      jammed or stalled; ``engine.pace_outlook``) has at most the steps to
      that check left, at its own seconds per step, and is left out of the
      calibration (its strain pace says nothing of what a flowing job costs).

    ``prior_s`` [s]: the wall time of the output folder's finished flowing jobs, which
    the estimates already fit (``runner.Plan``).  They count in ``k`` as measured =
    estimated, so that this session's first jobs move ``k`` by their share of all that
    is measured, not alone: two slow pure ends on top of 20 finished jobs made a
    session's ETA read 58-82 days where the folder's jobs, as ``--dry-run``, gave 5.

    Times are from ``clock`` [s] (``time.time``; tests pass a fake one).
    """

    jobs: dict[str, Job]
    cost: dict[str, float]            # estimated wall time of each job to run [s]
    total: int
    already_done: int
    to_run: list[str]
    t0: float | None = None           # session start [s of clock]; None: now
    done: int = 0
    failed: int = 0
    running: dict[str, _Running] = field(default_factory=dict)
    finished: deque = field(default_factory=lambda: deque(maxlen=8))
    finished_ids: set = field(default_factory=set)
    pid_of: dict = field(default_factory=dict)  # job id -> pid of the worker that started it
    stopping: str | None = None
    slots: int | None = None          # jobs run at once (the pool's workers); None: as many as seen running
    clock: Callable[[], float] = time.time
    prior_s: float = 0.0              # finished flowing jobs of the folder [s]: k's prior weight at k = 1
    _measured_s: float = 0.0          # wall time of the jobs finished in this session [s]
    _estimated_s: float = 0.0         # what the estimate said those jobs (or their parts run here) cost [s]
    _max_running: int = 0

    MAX_REPORTS = 256  # progress reports kept per running job (thinned beyond)

    def __post_init__(self) -> None:
        if self.t0 is None:
            self.t0 = self.clock()

    def start(self, job_id: str, host: str = "", resumed: bool = False) -> None:
        self.running[job_id] = _Running(self.jobs[job_id], self.clock(), host, resumed)
        self._max_running = max(self._max_running, len(self.running))

    def progress(self, job_id: str, info: dict) -> None:
        r = self.running.get(job_id)
        if r is None:
            self.start(job_id)
            r = self.running[job_id]
        r.strain = float(info.get("strain", r.strain) or 0.0)
        r.strain_target = float(info.get("strain_target", r.strain_target) or 0.0)
        if r.frac0 is None:
            r.frac0 = self._frac(r) if r.resumed else 0.0
        if r.strain_target > 0:
            r.t_last = self.clock()
            if r.t_first is None:
                r.t_first, r.f_first = r.t_last, self._frac(r)
            r.reports.append((r.t_last, self._frac(r)))
            if len(r.reports) > self.MAX_REPORTS:
                r.reports = r.reports[::-2][::-1]  # every second one, the latest kept: spans the whole run
        r.eta_r = info.get("eta_r", r.eta_r)
        r.eta_r_mean = info.get("eta_r_mean", r.eta_r_mean)
        if info.get("steps") is not None:
            r.steps = int(info["steps"])
            if r.steps_first is None and r.t_first is not None:
                r.steps_first = r.steps
        r.steps_to_pace_end = info.get("steps_to_pace_end")

    @staticmethod
    def _frac(r: _Running) -> float:
        return min(1.0, r.strain / r.strain_target) if r.strain_target > 0 else 0.0

    def finish(self, job_id: str, ok: bool, status: str | None = None, eta_r: float | None = None,
               eta_r_sem: float | None = None, error: str | None = None) -> None:
        r = self.running.pop(job_id, None)
        self.finished_ids.add(job_id)
        if ok:
            self.done += 1
            if r is not None and job_id in self.cost:
                # ok or jammed, at the time it really took; a resumed job only for its part run here
                frac0 = r.frac0 if r.frac0 is not None else 0.0
                self._measured_s += max(0.0, self.clock() - r.started)
                self._estimated_s += self.cost[job_id] * (1.0 - frac0)
        else:
            self.failed += 1
        self.finished.appendleft((self.jobs[job_id], ok, status, eta_r, eta_r_sem, error))

    def forget(self, job_id: str) -> None:
        """A job that will be resubmitted (its worker was lost)."""
        self.running.pop(job_id, None)

    def calibration(self) -> float:
        """k = measured / estimated wall time of this session's jobs: the finished
        ones whole, the running ones for the time and the share of their
        strain since their first progress report (1 before anything is
        measured), each sum with ``prior_s`` added.  Counting the running ones matters: at any moment the
        finished jobs are the short ones, the long ones are still running."""
        measured, estimated = self._measured_s + self.prior_s, self._estimated_s + self.prior_s
        for j, r in self.running.items():
            if r.t_first is None or r.t_last is None or r.f_first is None or r.steps_to_pace_end is not None:
                continue
            # from its first report on: its start-up (packing, compiling) against
            # next to no strain would make one fresh job look endlessly slow
            measured += r.t_last - r.t_first
            estimated += self.cost.get(j, 0.0) * max(0.0, self._frac(r) - r.f_first)
        if estimated <= 0 or measured <= 0:
            return 1.0
        return measured / estimated

    def remaining_s(self, job_id: str, k: float | None = None) -> float:
        """Seconds left of running job ``job_id`` (see the class docstring);
        ``k``: the calibration, if the caller has it already."""
        r = self.running[job_id]
        left = self._remaining_at_pace(r, k)
        bound = self._to_pace_check_s(r)
        return left if bound is None else min(left, bound)

    @staticmethod
    def _to_pace_check_s(r: _Running) -> float | None:
        """Seconds to the pace check where the job's engine says it ends (None: it
        does not say so, or its seconds per step are not measured yet)."""
        if r.steps_to_pace_end is None:
            return None
        if r.steps is None or r.steps_first is None or r.steps <= r.steps_first or r.t_last is None:
            return None
        per_step = (r.t_last - r.t_first) / (r.steps - r.steps_first)
        return float(r.steps_to_pace_end) * per_step

    def _remaining_at_pace(self, r: _Running, k: float | None) -> float:
        f = self._frac(r)
        k = self.calibration() if k is None else k
        estimate = k * self.cost.get(r.job.job_id, 0.0) * (1.0 - f)
        if r.t_first is None or r.f_first is None or r.t_last is None or f <= r.f_first:
            return estimate
        # seconds per unit fraction done between the first and the latest
        # report, and over the later half of that time: a job slows down as
        # its contact network builds up (more steps per strain), so the later
        # rate, when slower, is the better guess for the rest
        per_frac = (r.t_last - r.t_first) / (f - r.f_first)
        t_mid = 0.5 * (r.t_first + r.t_last)
        t_m, f_m = next(((t, fr) for t, fr in r.reports if t >= t_mid), (r.t_last, f))
        if f > f_m:
            per_frac = max(per_frac, (r.t_last - t_m) / (f - f_m))
        own = per_frac * (1.0 - f)
        if own >= estimate:
            return own
        seen = (f - r.f_first) / (1.0 - r.f_first)  # share of the job's work measured
        return seen * own + (1.0 - seen) * estimate

    def eta_s(self) -> float | None:
        """Seconds until the jobs of this session are done (see the class docstring)."""
        k = self.calibration()
        busy = [self.remaining_s(j, k) for j in self.running]
        slots = max(self.slots or 0, self._max_running, len(busy), 1)
        free = sorted(busy + [0.0] * (slots - len(busy)))
        for j in self.to_run:
            if j in self.finished_ids or j in self.running:
                continue
            first = heapq.heappop(free)  # the worker free first takes the next job
            heapq.heappush(free, first + k * self.cost.get(j, 0.0))
        return max(free)

    # ------------------------------------------------------------------ rendering
    def header(self) -> str:
        left = len(self.to_run) - self.done - self.failed - len(self.running)
        text = (f"jobs: {self.total} | done before: {self.already_done} | done now: {self.done} | "
                f"running: {len(self.running)} | failed: {self.failed} | waiting: {max(0, left)} | "
                f"elapsed {fmt_duration(self.clock() - self.t0)} | ETA {fmt_duration(self.eta_s())}")
        if self.stopping:
            text += f"\n{self.stopping}"
        return text

    def render(self) -> Group:
        running = Table(title="running", title_justify="left", expand=False)
        for col in ("job", "state point", "host", "strain", "eta_r (now)", "eta_r (mean)", "time"):
            running.add_column(col)
        now = self.clock()
        for j, r in sorted(self.running.items(), key=lambda kv: kv[1].started):
            strain = f"{r.strain:.2f}/{r.strain_target:g}" if r.strain_target else "starting"
            if r.resumed:
                strain += " (resumed)"
            if r.steps_to_pace_end is not None:
                strain += f" (creeping: a pace check ends it in {r.steps_to_pace_end:,} steps)"
            running.add_row(j[:10], r.job.label(), r.host, strain, fmt_eta_r(r.eta_r),
                            fmt_eta_r(r.eta_r_mean), fmt_duration(now - r.started))
        finished = Table(title="latest finished", title_justify="left", expand=False)
        for col in ("job", "state point", "status", "eta_r", "sem"):
            finished.add_column(col)
        for job, ok, status, eta_r, sem, error in self.finished:
            if ok:
                finished.add_row(job.job_id[:10], job.label(), status or "ok", fmt_eta_r(eta_r), fmt_eta_r(sem))
            else:
                finished.add_row(job.job_id[:10], job.label(), Text("failed", style="red"),
                                 Text((error or "")[:60], style="red"), "")
        return Group(Text(self.header(), style="bold"), running, finished)


class Display:
    """Live panel on a terminal, plain lines elsewhere."""

    STATUS_EVERY_S = 60.0

    def __init__(self, state: CampaignProgress, console: Console | None = None):
        self.state = state
        self.console = console or Console(stderr=False, highlight=False)
        self.live: Live | None = None
        self._last_status = time.time()

    def __enter__(self) -> "Display":
        if self.console.is_terminal:
            self.live = Live(self.state.render(), console=self.console, refresh_per_second=2,
                             transient=False, redirect_stdout=False, redirect_stderr=False)
            self.live.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self.live is not None:
            self.live.update(self.state.render())
            self.live.__exit__(*exc)
            self.live = None

    def line(self, text: str) -> None:
        """A message above the live panel (or a plain line)."""
        self.console.print(text, markup=False, highlight=False)

    def refresh(self) -> None:
        if self.live is not None:
            self.live.update(self.state.render())
        elif time.time() - self._last_status >= self.STATUS_EVERY_S:
            self._last_status = time.time()
            self.line(self.state.header().replace("\n", " | "))
