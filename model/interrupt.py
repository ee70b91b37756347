"""Ctrl-C during long NumPy work ends the process at once.

Python raises ``KeyboardInterrupt`` only between bytecodes, so a NumPy call
that holds the interpreter for seconds (sorting millions of normals, say)
delays it as long. Inside :func:`at_once`, SIGINT takes its default action
instead and ends the process immediately, as it ends any other program. That
is safe for work that only computes: outputs are written atomically after it,
and no child process runs during it.
"""

from __future__ import annotations

import functools
import threading

__all__ = ["at_once"]


def at_once(function):
    """Decorate ``function`` so that a Ctrl-C while it runs ends the process at once."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        # Only where Python's own handler is in place: an embedding program (a test
        # runner, a notebook) that installed its own keeps it, and with it control.
        if threading.current_thread() is not threading.main_thread():
            return function(*args, **kwargs)
        import signal   # here: a render whose assets are cached never calls what is decorated

        if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
            return function(*args, **kwargs)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        try:
            return function(*args, **kwargs)
        finally:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    return wrapper
