"""The non-dominated points of an exploration.

:data:`OBJECTIVES` are the four figures the front is taken over (gates,
bump storage per texel, worst-case bound, covered mean error, all to be
small) and the light slots, to be many: without them an engine that has
fewer slots than another, and otherwise the same widths, would dominate it
by being unable to do what the other does.
"""

from __future__ import annotations

import numpy as np

__all__ = ["OBJECTIVES", "STORAGE_CLASSES", "non_dominated", "storage_class", "front_2d"]

OBJECTIVES = (
    ("ge", "minimize"),
    ("storage_bits_per_texel", "minimize"),
    ("bound_lsb", "minimize"),
    ("covered_mean_float", "minimize"),
    ("light_slots", "maximize"),
)

STORAGE_CLASSES = ("palette", "direct")


def _costs(rows, objectives):
    """(N, k) array in which smaller is better for every column."""
    return np.array([[row[name] if goal == "minimize" else -row[name] for name, goal in objectives]
                     for row in rows], dtype=np.float64).reshape(len(rows), len(objectives))


def non_dominated(rows, objectives=OBJECTIVES) -> np.ndarray:
    """Bool mask of the rows no other row dominates (at least as good in every objective,
    better in one); equal rows do not dominate each other."""
    c = _costs(rows, objectives)
    no_worse = np.all(c[:, None, :] <= c[None, :, :], axis=2)   # [j, i]: j no worse than i everywhere
    better = np.any(c[:, None, :] < c[None, :, :], axis=2)
    return ~np.any(no_worse & better, axis=0)


def storage_class(row) -> str:
    return row["normal_source"]


def front_2d(rows, x: str, y: str) -> list:
    """The rows on the two-objective front of ``x`` and ``y`` (both to be small), by ``x``."""
    mask = non_dominated(rows, ((x, "minimize"), (y, "minimize")))
    return sorted((row for row, keep in zip(rows, mask) if keep), key=lambda r: (r[x], r[y]))
