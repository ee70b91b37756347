"""A whole fragment stream as the payload words every engine drives.

Both engines drive the same words: the Verilator harness copies them into
its ports, the pysim driver turns each row into one integer. Everything is
packed column by column with NumPy (:mod:`gbump.testbench.simulation.payload`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbump.model.spec.records import FragmentStream

from gbump.testbench.simulation.payload import Field, pack, record_columns, unpack
from gbump.testbench.simulation.ports import PortMap
from gbump.testbench.simulation.protocol import DrivePlan

__all__ = ["PackedStream", "pack_stream"]


@dataclass(frozen=True)
class PackedStream:
    """uint32 payload words, one row per record, in sending order.

    Attributes
    ----------
    frag : (N, words) every fragment, with its ``first`` bit
    first : uint8 (N,)
    state : (S, words) the bump states in :attr:`DrivePlan.state_rows` order
    power : (tables, entries, words) the power tables (one dummy row without the unit)
    palette : (palettes, entries, words) the palettes (one dummy row in direct mode)
    color_fields : the colour payload's fields
    """

    frag: np.ndarray
    first: np.ndarray
    state: np.ndarray
    power: np.ndarray
    palette: np.ndarray
    color_fields: tuple

    def colors_from(self, words) -> np.ndarray:
        """(N, 3) uint16 colours from the colour payload words."""
        columns = unpack(self.color_fields, words)
        return np.stack([columns[name] for name in ("r", "g", "b")], axis=1).astype(np.uint16)


def pack_stream(stream: FragmentStream, plan: DrivePlan, ports: PortMap) -> PackedStream:
    cfg = stream.cfg
    frags, tris = stream.fragments, stream.triangles
    first = plan.first.astype(np.uint8)
    frag_port = ports.stream("frag", "payload")
    frag = pack(frag_port.fields, record_columns(frags, frag_port.fields, {"first": first}),
                len(frags), frag_port.width, "fragment")
    state_port = ports.stream("state", "payload")
    sent = tris[plan.state_rows]
    state = pack(state_port.fields, record_columns(sent, state_port.fields), len(sent), state_port.width,
                 "bump state of sent triangle")
    power = np.zeros((1, 1, 1), dtype=np.uint32)
    if ports.has_power:
        tables = np.asarray(stream.power_tables, dtype=np.int64)
        port = ports.table_data("power")
        field = (Field("entry", 0, port.width, False),)
        power = pack(field, {"entry": tables.reshape(-1)}, tables.size, port.width, "power-table entry")
        power = power.reshape(len(tables), cfg.power_entries, power.shape[-1])  # also for no table at all
    palette = np.zeros((1, 1, 1), dtype=np.uint32)
    if ports.has_palette:
        palettes = stream.palettes
        port = ports.table_data("palette")
        fields = port.fields or tuple(Field(f"[{c}]", c * cfg.normal_bits, cfg.normal_bits, True) for c in range(3))
        flat = palettes.reshape(-1, 3)
        columns = {f.name: flat[:, int(f.name.strip("[]"))] for f in fields}
        palette = pack(fields, columns, len(flat), port.width, "palette entry")
        palette = palette.reshape(len(palettes), cfg.palette_entries, palette.shape[-1])
    return PackedStream(frag, first, state, power, palette, ports.payload_fields("color"))
