"""Executors: where jobs run, behind one small interface.

* :class:`LocalPoolExecutor`: a ``ProcessPoolExecutor`` of ``workers``
  processes started with the *spawn* method (no forked numba/threading state);
  each worker sets its numba (and BLAS) thread count in its initializer,
  before numba is imported, so that workers x threads <= cores, and imports
  the engine once, so kernels are compiled (or loaded from numba's cache) once
  per worker, not per job.
* :class:`DaskExecutor`: a ``dask.distributed.Client`` connected to a
  scheduler (a LocalCluster, or dask-jobqueue workers under Slurm/PBS).

Both run :func:`execute_job` on a :class:`JobTask` and report progress
messages (``{"job", "event": "start"|"progress", ...}``) that the runner
drains: through a multiprocessing Manager queue for the pool (a killed worker
cannot corrupt it), through dask's worker events for a cluster.  The job
writes its own files (a shared file system is assumed on a cluster).
"""

from __future__ import annotations

import abc
import contextlib
import importlib
import numbers
import os
import queue as queue_mod
import signal
import socket
import time
import traceback
import uuid
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import Any, Callable

DEFAULT_JOB_FN = "susp_cli.jobrun:run_job"
PROGRESS_MIN_INTERVAL_S = 1.0  # at most one progress message per job per second
THREAD_ENV_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

JobFn = Callable[..., Any] | str


class WorkerLost(Exception):
    """The process or worker running a job died (killed, out of memory, crashed)."""


@dataclass(frozen=True)
class JobTask:
    """Everything a worker needs to run one job (plain, picklable data)."""

    job_id: str
    params_json: str
    point: dict
    output: str
    checkpoint: str
    snapshots: str | None
    failure: str


def available_cores() -> int:
    """Cores this process may use (affinity-aware)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover
        return max(1, os.cpu_count() or 1)


def plan_local(n_jobs: int, workers: int | None, threads: int | None,
               cores: int | None = None) -> tuple[int, int, list[str]]:
    """Workers and numba threads per worker for the local pool, with warnings.

    Defaults: one worker per core, at most one per job; threads = cores // workers.
    Requests that would oversubscribe (workers x threads > cores) are lowered.
    """
    cores = cores or available_cores()
    notes = []
    w = workers if workers is not None else min(cores, max(1, n_jobs))
    if w > cores:
        notes.append(f"{w} workers requested but only {cores} cores: using {cores}")
        w = cores
    w = max(1, min(w, max(1, n_jobs)))
    t = threads if threads is not None else max(1, cores // w)
    if w * t > cores:
        t_new = max(1, cores // w)
        notes.append(f"{w} workers x {t} threads > {cores} cores: using {t_new} thread(s) per worker")
        t = t_new
    return w, t, notes


def resolve_job_fn(fn: JobFn) -> Callable[..., Any]:
    """A job callable from itself or from 'module:attribute'."""
    if callable(fn):
        return fn
    module, _, attr = str(fn).partition(":")
    return getattr(importlib.import_module(module), attr)


# ----------------------------------------------------------------------------- in the worker

_WORKER: dict[str, Any] = {"queue": None, "threads": None}


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group; only the runner decides what to stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _die_with_parent() -> None:
    """Linux: get SIGKILL when the runner dies (even by SIGKILL), so no orphan keeps writing
    files that the next runner also writes.  Elsewhere a no-op: orphans finish their job and exit."""
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() == 1:  # the parent died before prctl took effect
            os._exit(1)


def _init_manager() -> None:
    _ignore_sigint()
    _die_with_parent()


def _init_local_worker(threads: int, progress_queue, job_fn: JobFn) -> None:
    _ignore_sigint()
    _die_with_parent()
    for var in THREAD_ENV_VARS:
        os.environ[var] = str(threads)
    _WORKER["queue"] = progress_queue
    _WORKER["threads"] = threads
    # Import the engine now: its numba kernels are compiled or loaded once per worker.
    # An import error is reported by the first job (with its traceback), not here.
    with contextlib.suppress(Exception):
        resolve_job_fn(job_fn)


class _QueueReporter:
    def __init__(self, q):
        self.q = q

    def __call__(self, msg: dict) -> None:
        with contextlib.suppress(Exception):  # progress is best effort; never fail a job for it
            self.q.put(msg)


class DaskReporter:
    """Sends progress messages as dask worker events on ``topic``."""

    def __init__(self, topic: str):
        self.topic = topic

    def __call__(self, msg: dict) -> None:
        with contextlib.suppress(Exception):
            from distributed import get_worker

            get_worker().log_event(self.topic, msg)


def _set_numba_threads(threads: int | None) -> None:
    if not threads:
        return
    with contextlib.suppress(Exception):
        import numba

        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))


def _plain(info: dict) -> dict:
    """Numbers as Python floats/ints, so any transport (pickle, msgpack) carries them."""
    out = {}
    for k, v in info.items():
        if isinstance(v, (bool, str)) or v is None:
            out[k] = v
        else:
            with contextlib.suppress(TypeError, ValueError):
                out[k] = int(v) if isinstance(v, numbers.Integral) else float(v)
    return out


def execute_job(task: JobTask, job_fn: JobFn = DEFAULT_JOB_FN, threads: int | None = None,
                reporter: Callable[[dict], None] | None = None) -> dict:
    """Run one job in a worker; never raises for a failing job.

    Returns ``{"job_id", "ok", "status", "eta_r", "eta_r_sem", "wall", "host", "pid"}`` and, when
    the job raised, ``"error"`` and ``"traceback"`` (also written to ``task.failure``).
    """
    from susp_cli.sim.params import SimParams
    from susp_cli.sweep.storage import write_failure

    report = reporter or (_QueueReporter(_WORKER["queue"]) if _WORKER["queue"] is not None else None)
    host, pid = socket.gethostname(), os.getpid()
    t0 = time.time()
    base = {"job_id": task.job_id, "host": host, "pid": pid}
    resumed = Path(task.checkpoint).exists()
    if report:
        report({"job": task.job_id, "event": "start", "host": host, "pid": pid, "resumed": resumed,
                "time": t0})
    last = [0.0]

    def progress(info: dict) -> None:
        now = time.time()
        if report and now - last[0] >= PROGRESS_MIN_INTERVAL_S:
            last[0] = now
            report({"job": task.job_id, "event": "progress", **_plain(info)})

    try:
        _set_numba_threads(threads or _WORKER["threads"])
        fn = resolve_job_fn(job_fn)
        params = SimParams.model_validate_json(task.params_json)
        ds = fn(params, task.output, checkpoint=task.checkpoint, snapshots=task.snapshots, progress=progress)
        if not Path(task.output).exists():
            raise RuntimeError(f"the job function returned without writing {task.output}")
    except BaseException as exc:  # noqa: BLE001 - a job's failure of any kind is recorded, the campaign goes on
        tb = traceback.format_exc()
        error = f"{type(exc).__name__}: {exc}"
        with contextlib.suppress(Exception):
            write_failure(task.failure, error, tb, job_id=task.job_id, point=task.point,
                          params_json=task.params_json)
        return {**base, "ok": False, "error": error, "traceback": tb, "wall": time.time() - t0}
    with contextlib.suppress(OSError):
        os.unlink(task.failure)  # an earlier failure of this job is history now
    out = {**base, "ok": True, "wall": time.time() - t0, "status": None, "eta_r": None, "eta_r_sem": None}
    with contextlib.suppress(Exception):
        out["status"] = str(ds.attrs.get("status") or ds["status"].values.item())
    for name in ("eta_r", "eta_r_sem"):
        with contextlib.suppress(Exception):
            out[name] = float(ds[name].values)
    return out


# ----------------------------------------------------------------------------- executors


class Executor(abc.ABC):
    """The interface the runner uses; handles are opaque future objects."""

    kind = "executor"

    @abc.abstractmethod
    def submit(self, task: JobTask):
        """Queue ``task``; return a handle (a future)."""

    def capacity(self) -> int | None:
        """How many jobs to keep submitted at once; None: all of them."""
        return None

    def done(self, handle) -> bool:
        return handle.done()

    @abc.abstractmethod
    def result(self, handle) -> dict:
        """The dict of :func:`execute_job`; raises WorkerLost if the worker died."""

    def cancel(self, handle) -> bool:
        """Cancel a job that has not started; True if it will not run."""
        return handle.cancel()

    def drain(self) -> list[dict]:
        """Progress messages received since the last call."""
        return []

    def restart(self) -> None:
        """Replace dead workers (after WorkerLost) so the remaining jobs can be resubmitted."""

    def dead_workers(self) -> dict[int, int | None]:
        """pid -> exit code of the workers lost with a broken pool (empty where unknown)."""
        return {}

    def terminate(self) -> None:
        """Stop running jobs now (they resume from their checkpoints next time)."""

    def close(self) -> None:
        """Release the workers."""

    def describe(self) -> str:
        return self.kind


class LocalPoolExecutor(Executor):
    """A spawn-context process pool on this machine."""

    kind = "local"

    def __init__(self, workers: int, threads: int, job_fn: JobFn = DEFAULT_JOB_FN):
        self.workers, self.threads, self.job_fn = workers, threads, job_fn
        self._ctx = get_context("spawn")
        self._manager = SyncManager(ctx=self._ctx)
        self._manager.start(_init_manager)
        self._queue = self._manager.Queue()
        self._pool = self._new_pool()
        # the pool's worker processes as seen at each submit: a broken pool may drop them from its own
        # table before dead_workers looks (under load), and their exit codes name the one that died
        self._seen: dict = {}

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx, initializer=_init_local_worker,
                                   initargs=(self.threads, self._queue, self.job_fn))

    def capacity(self) -> int:
        return self.workers

    def submit(self, task: JobTask):
        try:
            handle = self._pool.submit(execute_job, task, self.job_fn, None, None)
        except BrokenProcessPool as exc:
            # a worker died since the last look: hand back a handle that fails the same
            # way as the running jobs' will, so the runner restarts the pool and
            # requeues this job (never started, so not charged) instead of crashing
            handle = Future()
            handle.set_exception(exc)
            return handle
        self._seen.update(getattr(self._pool, "_processes", None) or {})
        return handle

    def result(self, handle) -> dict:
        try:
            return handle.result()
        except BrokenProcessPool as exc:
            raise WorkerLost(f"a worker process died (killed, out of memory or crashed): {exc}") from exc

    def drain(self) -> list[dict]:
        out = []
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue_mod.Empty:
                return out
            except (OSError, EOFError, BrokenPipeError):  # the manager is gone: no more progress
                return out

    def dead_workers(self) -> dict[int, int | None]:
        """pid -> exit code of the workers of a broken pool (waits briefly for them to be reaped).

        The pool kills the survivors with SIGTERM once one worker dies: the
        one whose exit code is something else is the one that died first.
        An empty dict if the pool does not expose its workers.
        """
        out = {}
        procs = {**self._seen, **(getattr(self._pool, "_processes", None) or {})}
        for proc in list(procs.values()):
            with contextlib.suppress(Exception):
                proc.join(10)
                out[proc.pid] = proc.exitcode
        return out

    def restart(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._new_pool()
        self._seen = {}

    def terminate(self) -> None:
        pool = self._pool
        if hasattr(pool, "terminate_workers"):  # Python >= 3.14
            with contextlib.suppress(Exception):
                pool.terminate_workers()
                return
        # Before 3.14 the pool has no public way to stop running tasks; its worker table is stable.
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for p in procs:
            with contextlib.suppress(Exception):
                p.terminate()
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(5)
        pool.shutdown(wait=False, cancel_futures=True)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._pool.shutdown(wait=True, cancel_futures=True)
        with contextlib.suppress(Exception):
            self._manager.shutdown()

    def describe(self) -> str:
        return f"local process pool: {self.workers} worker(s) x {self.threads} numba thread(s)"


class DaskExecutor(Executor):
    """Jobs on a dask.distributed cluster, through a Client connected to ``address``."""

    kind = "dask"

    def __init__(self, address: str, job_fn: JobFn = DEFAULT_JOB_FN, threads: int | None = None,
                 timeout_s: float = 20.0, option: str = "--scheduler"):
        try:
            from distributed import Client
        except ImportError as exc:  # an optional extra: say which
            from susp_cli.errors import InputError

            raise InputError(f"{option} = {address}: running on a dask cluster needs dask.distributed, which "
                             f"is not installed ({exc}): install the cluster extra (pip install '.[cluster]' in "
                             f"the susp folder) or pip install 'dask[distributed]'") from None

        self.address, self.job_fn, self.threads = address, job_fn, threads
        try:
            self.client = Client(address, timeout=f"{timeout_s}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            from susp_cli.errors import InputError

            raise InputError(f"{option} = {address}: cannot reach a dask scheduler there ({exc})") from None
        self.topic = f"susp-progress-{uuid.uuid4().hex[:12]}"
        self._events: queue_mod.Queue = queue_mod.Queue()
        with contextlib.suppress(Exception):
            self.client.subscribe_topic(self.topic, self._on_event)
        self._futures: list = []

    def _on_event(self, event) -> None:
        # dask delivers (timestamp, message)
        msg = event[1] if isinstance(event, tuple) and len(event) == 2 else event
        if isinstance(msg, dict):
            self._events.put(msg)

    def submit(self, task: JobTask):
        fut = self.client.submit(execute_job, task, self.job_fn, self.threads, DaskReporter(self.topic),
                                 key=f"susp-job-{task.job_id}-{uuid.uuid4().hex[:8]}", pure=False)
        self._futures.append(fut)
        return fut

    def result(self, handle) -> dict:
        from distributed import KilledWorker

        try:
            return handle.result()
        except KilledWorker as exc:
            raise WorkerLost(f"the dask worker running the job died: {exc}") from exc

    def cancel(self, handle) -> bool:
        with contextlib.suppress(Exception):
            self.client.cancel([handle])
            return True
        return False

    def drain(self) -> list[dict]:
        out = []
        while True:
            try:
                out.append(self._events.get_nowait())
            except queue_mod.Empty:
                return out

    def terminate(self) -> None:
        # Running tasks cannot be interrupted from here; they finish on their
        # workers and write their files, or resume from checkpoints next time.
        with contextlib.suppress(Exception):
            self.client.cancel([f for f in self._futures if not f.done()])

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.client.unsubscribe_topic(self.topic)
        with contextlib.suppress(Exception):
            self.client.close()

    def describe(self) -> str:
        try:
            nthreads = self.client.nthreads()  # every worker (scheduler_info() lists only a few)
            return f"dask scheduler {self.address}: {len(nthreads)} worker(s), {sum(nthreads.values())} thread(s)"
        except Exception:  # noqa: BLE001 - a description only
            return f"dask scheduler {self.address}"
