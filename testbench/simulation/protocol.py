"""What every simulation engine does with a fragment stream, written once.

An engine (``pysim``: Amaranth's simulator; ``verilator``: the compiled
Verilog) drives the RTL top's ports cycle by cycle with the same *drive plan*
and the same :class:`~gbump.testbench.simulation.stalls.StallPattern`, so both report the
same colours and the same cycle counts. The plan says which bump-state record
goes with which fragment and where the driver reloads the power table or the
palette. The per-cycle rules below are implemented twice, decision for
decision: in the pysim driver (``testbench/simulation/pysim.py``) and in the C++
harness (``testbench/simulation/verilator/harness.cpp``).

The rules, per clock cycle ``c`` (``docs/verification.md`` has the long form):

1. While a table load runs, write entry ``e`` of the new power table and/or
   palette (both ports at once), offer nothing; the load ends after the
   longer table.
2. Otherwise, if no fragment is offered and the next one has a load before
   it, wait until ``idle`` reads high (counted in ``load_wait_cycles``), then
   start the load in that cycle.
3. Otherwise, if no fragment is offered, offer the next one unless the input
   stall pattern withholds ``valid`` in cycle ``c`` (``input_stall_cycles``).
   Once offered, ``valid`` stays high until the transfer (the stream rule).
   A triangle's ``state`` record is offered from the cycle its first
   fragment is offered until the RTL takes it.
4. ``color.ready`` is high unless the output stall pattern withholds it
   (``output_stall_cycles`` counts the cycles a colour waited for it).

The run ends in the cycle the last colour leaves; ``cycles`` counts every
clock edge after reset, loads included.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gbump.model.spec.records import FragmentStream, check_stream

__all__ = ["DrivePlan", "plan_stream", "EngineResult", "COUNTERS", "EngineError", "WATCHDOG_CYCLES"]

# Driver-side counters, in the order the C++ harness returns them.
COUNTERS = (
    "cycles",               # clock edges from the end of reset to the last colour
    "fragments_in",         # fragments transferred on `frag`
    "states_in",            # bump states transferred on `state`
    "colors_out",           # colours transferred on `color`
    "input_stall_cycles",   # cycles the input pattern withheld `frag.valid`
    "input_wait_cycles",    # cycles a fragment was offered and `frag.ready` was low
    "output_stall_cycles",  # cycles a colour was valid and the output pattern withheld `ready`
    "load_wait_cycles",     # cycles spent waiting for `idle` before a load
    "load_cycles",          # cycles spent writing table entries
    "power_reloads",        # power-table loads
    "palette_reloads",      # palette loads
)

# An engine gives up when nothing moves on any port for this many cycles.
WATCHDOG_CYCLES = 100_000


class EngineError(RuntimeError):
    """The RTL broke the protocol (deadlock, a colour too many, a fragment taken without its state)."""


@dataclass(frozen=True)
class DrivePlan:
    """The order of everything an engine sends, from one fragment stream.

    Attributes
    ----------
    end : bool ndarray (N,)
        The fragment is its triangle's last (its ``end`` bit): the RTL takes
        the ``state`` record with its last light cycle.
    state_rows : int ndarray (S,)
        Triangle index of each ``state`` record sent, in order (triangles
        without fragments are never sent).
    load_at : int ndarray (L,)
        Fragment index before which load ``l`` happens (always a first fragment).
    load_power : int ndarray (L,)
        Power table loaded by load ``l``, or -1 when it keeps the loaded one.
    load_palette : int ndarray (L,)
        Palette loaded by load ``l``, or -1.
    """

    end: np.ndarray
    state_rows: np.ndarray
    load_at: np.ndarray
    load_power: np.ndarray
    load_palette: np.ndarray

    @property
    def first(self) -> np.ndarray:
        """(N,) the fragment is its triangle's first, the one after an ``end``: the driver offers
        the triangle's ``state`` record from this fragment's offer on."""
        return _first_of(self.end)

    @property
    def power_reloads(self) -> int:
        return int(np.count_nonzero(self.load_power >= 0))

    @property
    def palette_reloads(self) -> int:
        return int(np.count_nonzero(self.load_palette >= 0))


def plan_stream(stream: FragmentStream) -> DrivePlan:
    """The drive plan of ``stream``: a table is (re)loaded before the first fragment
    of each triangle whose selection differs from the one loaded."""
    check_stream(stream)
    cfg = stream.cfg
    t = stream.fragments["triangle"].astype(np.int64)
    end = np.ones(len(t), dtype=bool)
    end[:-1] = t[1:] != t[:-1]
    starts = np.flatnonzero(_first_of(end))
    rows = t[starts]
    no_load = np.full(len(rows), -1, dtype=np.int64)
    power = _changes(stream.triangles["power_table"][rows]) if cfg.specular_unit else no_load
    palette = _changes(stream.triangles["palette"][rows]) if cfg.normal_source == "palette" else no_load
    loads = (power >= 0) | (palette >= 0)
    return DrivePlan(end, rows, starts[loads], power[loads], palette[loads])


def _first_of(end):
    """The fragments after an ``end`` (and the stream's first): each triangle's first."""
    first = np.ones(len(end), dtype=bool)
    first[1:] = end[:-1]
    return first


def _changes(selection):
    """The selection where it differs from the previous one (always at the start), else -1."""
    selection = np.asarray(selection, dtype=np.int64)
    changed = np.ones(len(selection), dtype=bool)
    changed[1:] = selection[1:] != selection[:-1]
    return np.where(changed, selection, -1)


@dataclass
class EngineResult:
    """What one engine run of one stream returns.

    Attributes
    ----------
    colors : uint16 ndarray (N, 3)
        The RTL's colour of every fragment, in stream order.
    cycles : int
        Clock cycles used, loads and stalls included.
    engine : str
        ``"pysim"`` or ``"verilator"``.
    counters : dict
        Every name of :data:`COUNTERS`.
    seconds : float
        Wall time of the run (packing and unpacking included, a build excluded).
    build_seconds : float
        Time spent compiling the simulation (0 when a cached build was used).
    head_start : str
        The Verilator engine's: whether the run was begun before the command loaded
        (``taken``), ``none`` when nothing was cached for the command, ``refused (...)``
        with what differed (``gbump.testbench.simulation.verilator.head_start``).
    """

    colors: np.ndarray
    cycles: int
    engine: str
    counters: dict = field(default_factory=dict)
    seconds: float = 0.0
    build_seconds: float = 0.0
    head_start: str = "none"
