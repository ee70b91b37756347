"""``holder``: the dataclass of the model's objects that hold arrays.

They generate no ``__eq__`` and no ``__repr__``: arrays compare element by
element (``==`` of two such objects could only raise), nothing prints one,
and each method a dataclass generates is compiled when its module loads, at
every start-up of the command.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["holder"]


def holder(cls=None, /, **options):
    """``@dataclass(eq=False, repr=False, **options)``, used as ``@holder`` or ``@holder(frozen=True)``."""
    if cls is None:
        return lambda cls: holder(cls, **options)
    return dataclass(cls, eq=False, repr=False, **options)
