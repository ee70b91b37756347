"""A whole fragment stream as the payload words every engine drives.

Both engines drive the same words: the Verilator harness copies them into
its ports, the pysim driver turns each row into one integer. The words come
from the one packer, :mod:`gbump.model.spec.packing`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.packing import as_ints, from_ints, pack, unpack
from gbump.model.spec.record_fields import record_width
from gbump.model.spec.records import FragmentStream

from gbump.testbench.simulation.protocol import DrivePlan, plan_stream

__all__ = ["PackedStream", "pack_stream", "pack_fragments", "prepare"]


@dataclass(frozen=True)
class PackedStream:
    """uint32 payload words, one row per record, in sending order.

    Attributes
    ----------
    frag : (N, words) every fragment, with its ``end`` bit
    first : uint8 (N,)
        The fragment is its triangle's first (the drivers' rule for offering ``state``).
    state : (S, words) the bump states in :attr:`DrivePlan.state_rows` order
    power : (tables, entries, words) the power tables (one dummy row without the unit)
    palette : (palettes, entries, words) the palettes (one dummy row in direct mode)
    cfg : EngineConfig
    """

    frag: np.ndarray
    first: np.ndarray
    state: np.ndarray
    power: np.ndarray
    palette: np.ndarray
    cfg: EngineConfig

    def colors_from(self, words) -> np.ndarray:
        """(N, 3) uint16 colours from the colour payload words."""
        columns = unpack("color", self.cfg, words)
        colors = np.empty((len(columns["r"]), 3), dtype=np.uint16)
        for channel, name in enumerate(("r", "g", "b")):
            colors[:, channel] = columns[name]
        return colors

    def colors_from_ints(self, payloads) -> np.ndarray:
        """(N, 3) uint16 colours from colour payloads as integers (what a simulator's port gives)."""
        return self.colors_from(from_ints(payloads, record_width("color", self.cfg)))


def pack_stream(stream: FragmentStream, plan: DrivePlan, fragments: bool = True) -> PackedStream:
    """Every record of ``stream`` as payload words; ``fragments=False`` leaves ``frag``
    with no row, for a driver that packs them in pieces with :func:`pack_fragments`."""
    cfg = stream.cfg
    first = plan.first.astype(np.uint8)
    frag = pack_fragments(stream, plan, slice(0, len(stream.fragments) if fragments else 0))
    # Every triangle is packed, so that an error names its index; the sent ones are driven.
    state = pack("bump_state", cfg, stream.triangles)[plan.state_rows]
    power = np.zeros((1, 1, 1), dtype=np.uint32)
    if cfg.specular_unit:
        tables = np.asarray(stream.power_tables, dtype=np.int64)
        power = pack("power_entry", cfg, {"entry": tables.reshape(-1)})
        power = power.reshape(len(tables), cfg.power_entries, power.shape[-1])  # also for no table at all
    palette = np.zeros((1, 1, 1), dtype=np.uint32)
    if cfg.normal_source == "palette":
        palettes = stream.palettes
        palette = pack("palette_entry", cfg, {"normal": palettes.reshape(-1, 3)})
        palette = palette.reshape(len(palettes), cfg.palette_entries, palette.shape[-1])
    return PackedStream(frag, first, state, power, palette, cfg)


def pack_fragments(stream: FragmentStream, plan: DrivePlan, rows: slice = slice(None)) -> np.ndarray:
    """(rows, words) the payload words of the fragments ``rows``, with their ``end`` bits.

    Each row's words depend on that fragment alone, so pieces packed apart join into
    the whole stream's words; a value that does not fit names its index in ``rows``.
    """
    return pack("fragment", stream.cfg, stream.fragments[rows], end=plan.end[rows])


class _Payloads:
    """A packed stream as the integers the simulator's ports take."""

    def __init__(self, packed: PackedStream, plan: DrivePlan):
        self.frag = as_ints(packed.frag)
        self.first = packed.first.astype(bool).tolist()
        self.state = as_ints(packed.state)
        self.power = [as_ints(table) for table in packed.power]
        self.palette = [as_ints(palette) for palette in packed.palette]
        self.load_at = plan.load_at.tolist()
        self.load_power = plan.load_power.tolist()
        self.load_palette = plan.load_palette.tolist()


def prepare(stream: FragmentStream):
    """The drive plan of ``stream`` and its payloads packed for the pipeline's ports."""
    plan = plan_stream(stream)
    return plan, pack_stream(stream, plan)
