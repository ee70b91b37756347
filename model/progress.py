"""Progress of long work, reported where the work is and shown by whoever runs it.

Palette builds, Verilator builds, sweeps and galleries report their steps
with :func:`task`; nothing is shown unless the program that runs them has
installed a display with :func:`showing` (the command line does, on a
terminal, without ``--quiet`` or ``--json``). So the model and the
testbench stay silent in tests and scripts, and need no display library.
"""

from __future__ import annotations

import contextlib
import functools

__all__ = ["task", "shown", "showing"]

_display = None


class _Silent:
    def advance(self, amount: float = 1) -> None:
        pass

    def update(self, done: float, total: float | None = None) -> None:
        pass

    def describe(self, text: str) -> None:
        pass


@contextlib.contextmanager
def task(label: str, total: float | None = None):
    """A unit of work of ``total`` steps (``None``: unknown).

    Yields a handle with ``advance(amount)``, ``update(done, total)`` and
    ``describe(text)`` (what the work is doing now).
    """
    if _display is None:
        yield _Silent()
        return
    with _display(label, total) as handle:
        yield handle


def shown(label: str):
    """Decorate a function so that each call is one :func:`task` of unknown length."""
    def decorate(function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            with task(label):
                return function(*args, **kwargs)
        return wrapper
    return decorate


@contextlib.contextmanager
def showing(display):
    """Show every :func:`task` inside this block through ``display(label, total)``, a context manager factory."""
    global _display
    previous, _display = _display, display
    try:
        yield
    finally:
        _display = previous
