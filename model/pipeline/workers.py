"""The model's thread pool: made on first use, as wide as ``--jobs`` or the machine.

NumPy releases the GIL inside its array loops, so parts of a frame shaded on
threads overlap on several cores. Nothing is started at import: a process
that renders nothing large never creates a thread.

The pool is a few lines of :mod:`threading` rather than
``concurrent.futures.ThreadPoolExecutor``, which loads :mod:`logging` with it:
a tenth of the rest of a one-frame process's start-up, for the handful of
calls a frame makes (``submit``, a job's ``result`` and ``cancel``, ``map``).
"""

from __future__ import annotations

import atexit
import os
import threading
from collections import deque

__all__ = ["set_jobs", "jobs", "pool", "close", "Pool", "Job", "Cancelled"]

_state = {"jobs": None, "pool": None}


class Cancelled(Exception):
    """The result of a job cancelled before a thread took it."""


class Job:
    """One call handed to the pool: :meth:`result` waits for its value, or raises what it raised."""

    __slots__ = ("_call", "_done", "_value", "_error", "_started")

    def __init__(self, call):
        self._call = call
        self._done = threading.Event()
        self._value = self._error = None
        self._started = False

    def result(self):
        self._done.wait()
        if self._error is not None:
            try:
                raise self._error
            finally:
                self = None   # the error's traceback holds this frame: no cycle back to the job
        return self._value

    def cancel(self) -> bool:
        """Drop the job if no thread has taken it yet (its result then raises :class:`Cancelled`)."""
        with _lock:   # done is set under the lock, so that no thread takes the job once it is dropped
            if self._started or self._done.is_set():
                return False
            self._call, self._error = None, Cancelled()
            self._done.set()
        return True

    def _run(self):
        try:
            value = self._call()
        except BaseException as e:   # handed to the caller of result(), as the pool's thread has no one to tell
            self._call, self._error = None, e
            self._done.set()
            # The error's traceback holds this frame, which holds the job: without this the job, the
            # error and the failed call's arrays would stay until the cyclic collector came.
            self = None
            return
        self._call, self._value = None, value
        self._done.set()


# Taking a job from the queue and cancelling it exclude each other; one lock serves every pool.
_lock = threading.Lock()


class Pool:
    """``count`` threads that run the jobs given to :meth:`submit` in order of submission."""

    def __init__(self, count: int, name: str = "gbump"):
        self._queue: deque[Job] = deque()
        self._ready = threading.Condition(_lock)
        self._closing = False
        self._threads = [threading.Thread(target=self._work, name=f"{name}_{k}", daemon=True) for k in range(count)]
        for thread in self._threads:
            thread.start()

    def submit(self, fn, *args, **kwargs) -> Job:
        job = Job(lambda: fn(*args, **kwargs))
        with self._ready:
            if self._closing:
                raise RuntimeError("the pool is shut down")
            self._queue.append(job)
            self._ready.notify()
        return job

    def map(self, fn, *iterables) -> list:
        """``[fn(*args) for args in zip(*iterables)]``, the calls run on the pool; on the first
        error the calls not yet started are dropped and the error is raised."""
        jobs = [self.submit(fn, *args) for args in zip(*iterables)]
        try:
            return [job.result() for job in jobs]
        finally:
            for job in jobs:
                job.cancel()

    def shutdown(self, wait: bool = True) -> None:
        """Let the threads end once the jobs submitted are done (``wait``: until they have)."""
        with self._ready:
            self._closing = True
            self._ready.notify_all()
        if wait:
            for thread in self._threads:
                if thread is not threading.current_thread():
                    thread.join()

    def _work(self):
        while True:
            with self._ready:
                while not self._queue and not self._closing:
                    self._ready.wait()
                if not self._queue:
                    return
                job = self._queue.popleft()
                if job._done.is_set():   # cancelled
                    continue
                job._started = True
            job._run()
            del job   # the finished job's value goes with its caller, not with an idle thread


def set_jobs(count: int | None) -> None:
    """Use ``count`` threads from now on (None: one per CPU); an existing pool of another width is shut down."""
    if count is not None and count < 1:
        raise ValueError(f"jobs must be a positive integer, not {count}")
    if count != _state["jobs"]:
        close()
    _state["jobs"] = count


def close() -> None:
    """Shut the pool down once its work is done (its threads end); the next use makes a new one."""
    if _state["pool"] is not None:
        _state["pool"].shutdown(wait=True)
        _state["pool"] = None


def jobs() -> int:
    """The number of threads the pool has (or will have)."""
    return _state["jobs"] or os.cpu_count() or 1


def pool() -> Pool:
    """The pool, created on the first call."""
    if _state["pool"] is None:
        _state["pool"] = Pool(jobs())
    return _state["pool"]


def _forget_after_fork():
    # A forked child has none of the pool's threads, and one of them may have held the lock
    # at the fork: the child starts without a pool, as a new process does.
    global _lock
    _lock = threading.Lock()
    _state["pool"] = None


# The threads are daemons, so that a process whose last line leaves the pool idle still ends;
# the interpreter's exit first lets them finish what they were given.
atexit.register(close)
os.register_at_fork(after_in_child=_forget_after_fork)
