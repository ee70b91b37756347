"""The model's thread pool: calls run on its threads, side by side, their values and errors
handed back in order; a job no thread has taken can be dropped; shutting down ends the threads."""

import gc
import os
import signal
import subprocess
import sys
import threading
import time
import weakref

import pytest

from gbump.model.pipeline import workers
from gbump.model.pipeline.workers import Cancelled, Pool


def test_values_come_back_in_order_and_the_calls_run_side_by_side():
    pool = Pool(2)
    both = threading.Barrier(2, timeout=10)   # passes only when two calls run at once
    try:
        assert pool.map(lambda a, b: (both.wait() >= 0, a + b), [1, 2], [10, 20]) == [(True, 11), (True, 22)]
        jobs = [pool.submit(pow, k, 2) for k in range(50)]
        assert [job.result() for job in jobs] == [k * k for k in range(50)]
        assert pool.submit(dict, a=1).result() == {"a": 1}
    finally:
        pool.shutdown()


def test_an_error_is_raised_by_result_and_a_job_not_yet_taken_can_be_dropped():
    pool = Pool(1)
    gate, ran = threading.Event(), []
    try:
        with pytest.raises(ValueError, match="'no 3'"):
            pool.submit(int, "no 3").result()
        first = pool.submit(gate.wait, 10)   # holds the one thread
        later = [pool.submit(ran.append, k) for k in range(3)]
        assert later[1].cancel() and not later[1].cancel()
        gate.set()
        assert first.result() is True and not first.cancel()   # done: too late to drop
        assert later[0].result() is None and later[2].result() is None and ran == [0, 2]
        with pytest.raises(Cancelled):
            later[1].result()
    finally:
        gate.set()
        pool.shutdown()


def test_map_raises_the_first_error_and_drops_the_calls_not_started():
    pool = Pool(1)
    gate, ran = threading.Event(), []

    def call(k):
        if k == 0:
            raise KeyError(k)
        gate.wait(10)
        ran.append(k)

    try:
        with pytest.raises(KeyError):
            pool.map(call, range(4))
    finally:
        gate.set()
        pool.shutdown()
    assert ran in ([], [1])   # the second call may have started before the error came back; no later one ran


def test_shutdown_finishes_the_work_given_then_ends_the_threads():
    pool = Pool(2, name="test-pool")
    names = {t.name for t in threading.enumerate()}
    assert {"test-pool_0", "test-pool_1"} <= names
    gate = threading.Event()
    jobs = [pool.submit(gate.wait, 10) for _ in range(4)]
    threading.Timer(0.2, gate.set).start()
    pool.shutdown(wait=True)
    assert all(job._done.wait(10) for job in jobs)   # a job lost by the shutdown fails here, rather than hangs
    assert all(job.result() is True for job in jobs)
    assert not {"test-pool_0", "test-pool_1"} & {t.name for t in threading.enumerate()}
    with pytest.raises(RuntimeError, match="shut down"):
        pool.submit(print)


def test_the_model_pool_is_as_wide_as_asked_and_made_anew_when_the_width_changes():
    try:
        workers.set_jobs(3)
        first = workers.pool()
        assert workers.jobs() == 3 and len(first._threads) == 3 and workers.pool() is first
        workers.set_jobs(1)
        assert workers.pool() is not first and not any(t.is_alive() for t in first._threads)
        with pytest.raises(ValueError, match="positive integer"):
            workers.set_jobs(0)
    finally:
        workers.set_jobs(None)


def test_a_job_dropped_is_never_run_though_a_thread_reaches_it_as_it_is_dropped(monkeypatch):
    entered, gate, ran, outcome = threading.Event(), threading.Event(), [], []

    class SlowEvent(threading.Event):
        def set(self):   # holds the drop between taking the job's call and marking it done
            entered.set()
            time.sleep(0.3)
            super().set()

    pool = Pool(1)
    try:
        pool.submit(gate.wait, 10)   # holds the one thread
        with monkeypatch.context() as patched:
            patched.setattr(workers.threading, "Event", SlowEvent)
            later = pool.submit(ran.append, 1)
        dropping = threading.Thread(target=lambda: outcome.append(later.cancel()))
        dropping.start()
        assert entered.wait(10)
        gate.set()                   # the thread now looks for its next job while it is being dropped
        dropping.join()
        with pytest.raises(Cancelled):
            later.result()
    finally:
        gate.set()
        pool.shutdown()
    assert outcome == [True] and ran == []


def test_a_failed_job_keeps_nothing_of_its_call_alive():
    class Big:
        pass

    def fail(value):
        raise ValueError(value)

    pool = Pool(1)
    try:
        gc.disable()   # as the command's start-up runs: only reference counts free what is let go
        value = Big()
        alive = weakref.ref(value)
        job = pool.submit(fail, value)
        del value
        with pytest.raises(ValueError):
            job.result()
        del job
        assert alive() is None
    finally:
        gc.enable()
        pool.shutdown()


def test_a_forked_child_makes_its_own_pool():
    first = workers.pool()
    assert first.submit(sum, [1, 2]).result() == 3
    child = os.fork()
    if child == 0:   # the child: none of the parent's pool threads run here
        signal.alarm(20)   # a child that hangs on the parent's pool ends, and the test fails
        try:
            ok = workers.pool() is not first and workers.pool().submit(sum, [3, 4]).result() == 7
        finally:
            os._exit(0 if locals().get("ok") else 1)
    _, status = os.waitpid(child, 0)
    assert os.waitstatus_to_exitcode(status) == 0


def test_a_process_that_leaves_the_pool_open_still_ends_once_its_work_is_done():
    child = ("import time; from gbump.model.pipeline import workers; print(workers.pool().submit(sum, [1, 2]).result());"
             " workers.pool().submit(lambda: (time.sleep(0.3), print('finished', flush=True)))")
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stdout, done.stderr) == (0, "3\nfinished\n", "")
