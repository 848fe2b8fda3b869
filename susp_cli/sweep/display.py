"""The progress display of a campaign: counts, ETA, and the latest eta_r of every running job.

On a terminal it is a live ``rich`` panel; otherwise (a log file, CI, a pipe)
it prints one plain line per finished or failed job and a status line now and
then, so the output stays readable.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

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


@dataclass
class CampaignProgress:
    """Counts and ETA of the jobs of this session; fed by the runner."""

    jobs: dict[str, Job]
    cost: dict[str, float]            # relative cost of each job to run (seconds estimate)
    total: int
    already_done: int
    to_run: list[str]
    t0: float = field(default_factory=time.time)
    done: int = 0
    failed: int = 0
    running: dict[str, _Running] = field(default_factory=dict)
    finished: deque = field(default_factory=lambda: deque(maxlen=8))
    finished_ids: set = field(default_factory=set)
    pid_of: dict = field(default_factory=dict)  # job id -> pid of the worker that started it
    stopping: str | None = None
    _work_done: float = 0.0

    def start(self, job_id: str, host: str = "", resumed: bool = False) -> None:
        self.running[job_id] = _Running(self.jobs[job_id], time.time(), host, resumed)

    def progress(self, job_id: str, info: dict) -> None:
        r = self.running.get(job_id)
        if r is None:
            self.start(job_id)
            r = self.running[job_id]
        r.strain = float(info.get("strain", r.strain) or 0.0)
        r.strain_target = float(info.get("strain_target", r.strain_target) or 0.0)
        if r.frac0 is None:
            r.frac0 = self._frac(r) if r.resumed else 0.0
        r.eta_r = info.get("eta_r", r.eta_r)
        r.eta_r_mean = info.get("eta_r_mean", r.eta_r_mean)

    @staticmethod
    def _frac(r: _Running) -> float:
        return min(1.0, r.strain / r.strain_target) if r.strain_target > 0 else 0.0

    def finish(self, job_id: str, ok: bool, status: str | None = None, eta_r: float | None = None,
               eta_r_sem: float | None = None, error: str | None = None) -> None:
        r = self.running.pop(job_id, None)
        self.finished_ids.add(job_id)
        frac0 = r.frac0 if r is not None and r.frac0 is not None else 0.0
        if ok:
            self.done += 1
            self._work_done += self.cost.get(job_id, 0.0) * (1.0 - frac0)
        else:
            self.failed += 1
        self.finished.appendleft((self.jobs[job_id], ok, status, eta_r, eta_r_sem, error))

    def forget(self, job_id: str) -> None:
        """A job that will be resubmitted (its worker was lost)."""
        self.running.pop(job_id, None)

    def eta_s(self) -> float | None:
        """Seconds until the jobs of this session are done, from the work done so far."""
        elapsed = time.time() - self.t0
        partial = sum(self.cost.get(j, 0.0) * max(0.0, self._frac(r) - (r.frac0 or 0.0))
                      for j, r in self.running.items())
        work = self._work_done + partial
        if work <= 0 or elapsed <= 0:
            return None
        remaining = 0.0
        for j in self.to_run:
            if j in self.finished_ids:
                continue
            r = self.running.get(j)
            remaining += self.cost.get(j, 0.0) * (1.0 - (self._frac(r) if r else 0.0))
        return remaining * elapsed / work

    # ------------------------------------------------------------------ rendering
    def header(self) -> str:
        left = len(self.to_run) - self.done - self.failed - len(self.running)
        text = (f"jobs: {self.total} | done before: {self.already_done} | done now: {self.done} | "
                f"running: {len(self.running)} | failed: {self.failed} | waiting: {max(0, left)} | "
                f"elapsed {fmt_duration(time.time() - self.t0)} | ETA {fmt_duration(self.eta_s())}")
        if self.stopping:
            text += f"\n{self.stopping}"
        return text

    def render(self) -> Group:
        running = Table(title="running", title_justify="left", expand=False)
        for col in ("job", "state point", "host", "strain", "eta_r (now)", "eta_r (mean)", "time"):
            running.add_column(col)
        now = time.time()
        for j, r in sorted(self.running.items(), key=lambda kv: kv[1].started):
            strain = f"{r.strain:.2f}/{r.strain_target:g}" if r.strain_target else "starting"
            if r.resumed:
                strain += " (resumed)"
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
