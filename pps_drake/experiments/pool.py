"""Independent jobs on several cores: each worker process makes its own runner once and runs whole jobs.

The pool knows nothing of what a job is. It takes a runner factory, `make_runner()`, which must be
picklable (it is sent to spawned workers) and returns a callable `runner(job) -> result`. A job whose
result depends only on the job (a trial: its placement, policy and aperture, each from its own rng key)
gives the same result wherever it runs, so results are the same with 1 worker or many. The caller gets
each result as it finishes (in any order). With one worker the jobs run in this process, through the
same runner.
"""
from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait


def available_cores() -> int:
    """The cores this process may run on (CPU affinity, as a Slurm job or container sets it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def worker_count(requested: int) -> int:
    """0 means one per available core."""
    return requested if requested > 0 else available_cores()


_runner: Callable | None = None  # one per worker process
PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(parent: int, poll_seconds: float = 1.0) -> None:
    """Make this worker process end when its parent (pid `parent`) does, however the parent ends (SIGKILL
    too): the kernel's parent-death signal on Linux, and everywhere a daemon thread that polls the
    parent's pid, so that no worker is ever left orphaned."""
    import signal
    import threading
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: the thread below does it
        pass

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_seconds)
        os._exit(1)
    if os.getppid() != parent:  # the parent died before we could ask
        os._exit(1)
    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _init_worker(make_runner: Callable[[], Callable], parent: int) -> None:
    global _runner
    from pps_drake.logs import quiet_drake
    die_with_parent(parent)
    quiet_drake()
    _runner = make_runner()


def _run_in_worker(job):
    return _runner(job)


class TrialPool:
    """Runs batches of jobs on `workers` processes (spawned: each builds its own Drake systems)."""

    def __init__(self, make_runner: Callable[[], Callable], workers: int = 1):
        self.workers = worker_count(workers)
        self.make_runner = make_runner
        self._local: Callable | None = None
        self._pool: ProcessPoolExecutor | None = None

    @property
    def local(self) -> Callable:
        """The runner in this process (made on first use)."""
        if self._local is None:
            self._local = self.make_runner()
        return self._local

    def _executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_init_worker, initargs=(self.make_runner, os.getpid()))
        return self._pool

    def submit(self, job) -> Future:
        if self.workers == 1:
            future = Future()
            future.set_result(self.local(job))
            return future
        return self._executor().submit(_run_in_worker, job)

    def run(self, jobs: Iterable, on_done: Callable[[object, object], None]) -> None:
        """Every job, `on_done(job, result)` in this process as each finishes."""
        jobs = list(jobs)
        if self.workers == 1:
            for job in jobs:
                on_done(job, self.local(job))
            return
        pending = {self._executor().submit(_run_in_worker, job): job for job in jobs}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    on_done(pending.pop(future), future.result())
        except BaseException:
            for future in pending:
                future.cancel()
            raise

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> TrialPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
