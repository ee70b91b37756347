"""Checked reading of TOML tables: every error names the file and the key.

A :class:`Table` wraps one TOML table; each getter checks type, range and
finiteness of one key and records that the key was read, and :meth:`done`
rejects the keys nobody read (misspellings). Messages have the form
``scene.toml: key 'object[1].material.diffuse': must be …, not …``.
"""

from __future__ import annotations

import math

from gbump.model.errors import SceneError

__all__ = ["Table", "REQUIRED", "LIMIT", "NEAR_ZERO", "too_short"]

REQUIRED = object()
LIMIT = 1e6  # no number of a scene may exceed this magnitude: products of coordinates stay finite
# A vector that must give a direction is at least this long: 1e-15 of the largest coordinate, a few
# units in the last place of double precision, so that normalizing it neither underflows nor amplifies noise.
NEAR_ZERO = 1e-15 * LIMIT


def too_short(values) -> str | None:
    """Why ``values`` cannot give a direction, or None if it can."""
    length = math.hypot(*values)
    if length < NEAR_ZERO:
        return f"is too short to give a direction (length {length:.3g}, at least {NEAR_ZERO:g} is needed)"
    return None


class Table:
    def __init__(self, data, source: str, path: str = ""):
        if not isinstance(data, dict):
            raise SceneError(f"{source}: key '{path}': must be a table, not {data!r}")
        self.data, self.source, self.path = data, source, path
        self.read: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error(self, name: str, detail: str) -> SceneError:
        return SceneError(f"{self.source}: key '{self.key(name)}': {detail}")

    def _raw(self, name, default):
        self.read.add(name)
        if name not in self.data:
            if default is REQUIRED:
                raise SceneError(f"{self.source}: missing key '{self.key(name)}'")
            return default, False
        return self.data[name], True

    def number(self, name, default=REQUIRED, lo=-LIMIT, hi=LIMIT, lo_open=False):
        value, given = self._raw(name, default)
        if not given:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.error(name, f"must be a finite number, not {value!r}")
        if value < lo or value > hi or (lo_open and value == lo):
            low = f"greater than {lo:g}" if lo_open else f"at least {lo:g}"
            raise self.error(name, f"must be {low} and at most {hi:g}, not {value!r}")
        return float(value)

    def integer(self, name, default=REQUIRED, lo=-(2 ** 31), hi=2 ** 31):
        value, given = self._raw(name, default)
        if given and (isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi):
            raise self.error(name, f"must be an integer between {lo} and {hi}, not {value!r}")
        return value

    def boolean(self, name, default=REQUIRED):
        value, given = self._raw(name, default)
        if given and not isinstance(value, bool):
            raise self.error(name, f"must be true or false, not {value!r}")
        return value

    def string(self, name, default=REQUIRED):
        value, given = self._raw(name, default)
        if given and not isinstance(value, str):
            raise self.error(name, f"must be a string, not {value!r}")
        return value

    def choice(self, name, choices, default=REQUIRED):
        value, given = self._raw(name, default)
        if given and value not in choices:
            raise self.error(name, f"must be one of {', '.join(repr(c) for c in choices)}, not {value!r}")
        return value

    def vector(self, name, size, default=REQUIRED, lo=-LIMIT, hi=LIMIT, nonzero=False, integer=False):
        value, given = self._raw(name, default)
        if not given:
            return None if value is None else tuple(value)
        kind = "integers" if integer else "finite numbers"
        bounds = f" between {lo:g} and {hi:g}"
        ok = isinstance(value, list) and len(value) == size and all(
            not isinstance(x, bool) and isinstance(x, int if integer else (int, float))
            and math.isfinite(x) and lo <= x <= hi for x in value)
        if not ok:
            raise self.error(name, f"must be a list of {size} {kind}{bounds}, not {value!r}")
        if nonzero and too_short(value):
            raise self.error(name, too_short(value))
        return tuple(value) if integer else tuple(float(x) for x in value)

    def color(self, name, default=REQUIRED):
        return self.vector(name, 3, default, 0.0, 1.0)

    def table(self, name, default=REQUIRED) -> "Table | None":
        value, given = self._raw(name, default)
        if not given:
            return None if value is None else Table(value, self.source, self.key(name))
        return Table(value, self.source, self.key(name))

    def tables(self, name) -> list["Table"]:
        value, given = self._raw(name, [])
        if given and not (isinstance(value, list) and all(isinstance(v, dict) for v in value)):
            raise self.error(name, f"must be an array of tables ([[{name}]]), not {value!r}")
        return [Table(v, self.source, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def done(self) -> None:
        unknown = [k for k in self.data if k not in self.read]
        if unknown:
            known = ", ".join(sorted(self.read))
            raise self.error(unknown[0], f"unknown key (known here: {known})")
