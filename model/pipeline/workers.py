"""The model's thread pool: made on first use, as wide as ``--jobs`` or the machine.

NumPy releases the GIL inside its array loops, so parts of a frame shaded on
threads overlap on several cores. Nothing is started at import: a process
that renders nothing large never creates a thread.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:   # the pool's type only: the module itself is imported when the pool is made
    from concurrent.futures import ThreadPoolExecutor

__all__ = ["set_jobs", "jobs", "pool", "close"]

_state = {"jobs": None, "pool": None}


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


def pool() -> ThreadPoolExecutor:
    """The pool, created on the first call."""
    if _state["pool"] is None:
        # Imported here: concurrent.futures (and the logging it loads) would cost every start-up.
        from concurrent.futures import ThreadPoolExecutor
        _state["pool"] = ThreadPoolExecutor(max_workers=jobs(), thread_name_prefix="gbump")
    return _state["pool"]
