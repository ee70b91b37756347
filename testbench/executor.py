"""Where independent evaluations run: a local process pool, or a Dask distributed cluster.

:class:`Executor` is the one interface the gate sweep, the benchmark's gate
counts and the design-space exploration submit through: ``jobs`` local
processes by default, or with ``scheduler="tcp://HOST:PORT"`` the workers of
a running Dask scheduler (``docs/explore.md`` says how to start one). The
two differ only in how a call is submitted and how finished calls are
collected; :meth:`Executor.map` is the same code for both.
"""

from __future__ import annotations

import concurrent.futures

from gbump.model.errors import GbumpError

__all__ = ["Executor"]


class Executor:
    """``jobs`` local worker processes, or the cluster behind ``scheduler``.

    Use as a context manager; :meth:`map` may be called any number of times
    inside it.
    """

    def __init__(self, jobs: int = 2, scheduler: str | None = None):
        self.jobs, self.scheduler = max(1, int(jobs)), scheduler
        self._pool = self._client = None

    def __enter__(self):
        if self.scheduler is None:
            self._pool = concurrent.futures.ProcessPoolExecutor(max_workers=self.jobs)
        else:
            self._client = _connect(self.scheduler)
        return self

    def __exit__(self, *exc):
        if self._pool is not None:
            self._pool.shutdown(wait=exc[0] is None, cancel_futures=True)
        if self._client is not None:
            self._client.close()
        self._pool = self._client = None

    @property
    def where(self) -> str:
        """Where the work runs, in words (for progress lines and reports)."""
        return f"Dask scheduler {self.scheduler}" if self.scheduler else f"{self.jobs} local processes"

    def map(self, fn, items, progress=None) -> list:
        """``[fn(item) for item in items]``, run in parallel, in the order of ``items``.

        ``fn`` must be a module-level function (it is pickled to the workers).
        ``progress``, if given, is called with each item's index and result as it finishes.
        The first failure cancels the calls not yet started and is raised.
        """
        items = list(items)
        if not items:
            return []
        futures = {self._submit(fn, item): i for i, item in enumerate(items)}
        results = [None] * len(items)
        try:
            for future in self._as_completed(futures):
                i = futures[future]
                results[i] = future.result()
                if progress is not None:
                    progress(i, results[i])
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        return results

    def _submit(self, fn, item):
        if self._pool is not None:
            return self._pool.submit(fn, item)
        if self._client is not None:
            # pure=False: identical calls (a configuration twice) still run, as in the local pool.
            return self._client.submit(fn, item, pure=False)
        raise RuntimeError("Executor.map called outside its `with` block")

    def _as_completed(self, futures):
        if self._pool is not None:
            return concurrent.futures.as_completed(futures)
        import distributed
        return distributed.as_completed(list(futures), loop=self._client.loop)


def _connect(address: str):
    if not address.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise GbumpError(f"--scheduler must be a Dask scheduler address like tcp://HOST:8786, not {address!r}")
    try:
        import distributed
    except ImportError:
        raise GbumpError("--scheduler needs the Dask distributed package: pip install 'gbump[cluster]'") from None
    try:
        return distributed.Client(address, timeout="20s", set_as_default=False)
    except (OSError, TimeoutError) as e:
        raise GbumpError(f"cannot reach the Dask scheduler at {address}: {e}") from None
