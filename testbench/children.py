"""Child processes (Yosys, Verilator and its make and compilers, SymbiYosys) that end with their parent.

Each child starts in a process group of its own, so that a Ctrl-C meant for
``gbump`` does not reach it half-way through a step; when ``gbump`` stops for
any reason while a child runs (an interrupt above all), the whole group is
ended: the child and everything it started (make, cc1plus, …).
"""

from __future__ import annotations

import os
import signal
import subprocess

__all__ = ["run"]

_GRACE = 0.5  # seconds a group has to end on SIGTERM before it is killed


def run(command, *, timeout=None, **options) -> subprocess.CompletedProcess:
    """``subprocess.run(command, capture_output=True, text=True, ...)`` in a process group of its own."""
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          start_new_session=True, **options) as child:
        try:
            out, err = child.communicate(timeout=timeout)
        except BaseException:
            _end_group(child)
            raise
    return subprocess.CompletedProcess(command, child.returncode, out, err)


def _end_group(child: subprocess.Popen) -> None:
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(child.pid, sig)
        except ProcessLookupError:
            return
        try:
            child.wait(_GRACE)
            # The leader is gone; what it started may linger in the group.
            os.killpg(child.pid, signal.SIGKILL)
            return
        except subprocess.TimeoutExpired:
            continue
        except ProcessLookupError:
            return
