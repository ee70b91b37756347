"""Progress of long work, reported where the work is and shown by whoever runs it.

Palette builds, Verilator builds, sweeps and galleries report their steps
with :func:`task`; nothing is shown unless the program that runs them has
installed a display with :func:`showing` (the command line does, on a
terminal, without ``--quiet`` or ``--json``). So the model and the
testbench stay silent in tests and scripts, and need no display library.
"""

from __future__ import annotations

import contextlib

__all__ = ["task", "showing"]

_display = None


class _Silent:
    def advance(self, amount: float = 1) -> None:
        pass

    def update(self, done: float, total: float | None = None) -> None:
        pass


@contextlib.contextmanager
def task(label: str, total: float | None = None):
    """A unit of work of ``total`` steps (``None``: unknown); yields an object with ``advance`` and ``update``."""
    if _display is None:
        yield _Silent()
        return
    with _display(label, total) as handle:
        yield handle


@contextlib.contextmanager
def showing(display):
    """Show every :func:`task` inside this block through ``display(label, total)``, a context manager factory."""
    global _display
    previous, _display = _display, display
    try:
        yield
    finally:
        _display = previous
