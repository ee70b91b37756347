"""The top's ports as an engine needs them, read from ``ports.json``.

``gbump.hdl.verilog.generate_verilog`` writes ``ports.json`` beside the
Verilog: every port with its direction and width, and the record and
scalar fields of each payload. :class:`PortMap` reads it and names the parts
a driver uses: the three streams (``state``, ``frag``, ``color``), the two
table write ports and ``idle``. A port map that lacks a port the
configuration needs, or whose payload fields differ from the record
description (``model/spec/record_fields.py``) the packer uses, raises
:class:`GbumpError` naming it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.packing import words_for
from gbump.model.spec.record_fields import leaves

__all__ = ["Port", "PortMap", "STREAMS"]

STREAMS = ("state", "frag", "color")


@dataclass(frozen=True)
class Port:
    """One Verilog port: ``name`` as in the Verilog, ``direction`` "input" or "output"."""

    name: str
    direction: str
    width: int

    @property
    def words(self) -> int:
        return words_for(self.width)


@dataclass(frozen=True)
class PortMap:
    """The ports of one generated top, by name.

    Attributes
    ----------
    top : str
        The Verilog module name.
    ports : dict of str to Port
    has_power, has_palette : bool
        The top has the power-table / palette write port.
    """

    top: str
    ports: dict

    @classmethod
    def load(cls, path, cfg: EngineConfig) -> "PortMap":
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise GbumpError(f"{path}: cannot read the port description: {e}") from None
        return cls.from_json(doc, cfg, str(path))

    @classmethod
    def from_json(cls, doc: dict, cfg: EngineConfig, source: str = "ports.json") -> "PortMap":
        try:
            ports = {p["name"]: Port(p["name"], str(p["direction"]), int(p["width"])) for p in doc["ports"]}
            records = {p["name"]: (str(p["record"]), list(p["fields"])) for p in doc["ports"] if "record" in p}
            top = str(doc["module"])
        except (KeyError, TypeError, ValueError) as e:
            raise GbumpError(f"{source}: malformed port description: {e!r}") from None
        result = cls(top, ports)
        result._check(cfg, source)
        for name, (kind, fields) in records.items():
            try:
                expected = [leaf.to_json() for leaf in leaves(kind, cfg)]
            except ValueError as e:
                raise GbumpError(f"{source}: port {name}: {e}") from None
            if fields != expected:
                raise GbumpError(f"{source}: the fields of port {name} differ from the {kind} record "
                                 "the packer uses (a build of another version?)")
        return result

    @property
    def has_power(self) -> bool:
        return "power_we" in self.ports

    @property
    def has_palette(self) -> bool:
        return "palette_we" in self.ports

    def stream(self, name: str, part: str) -> Port:
        """``part`` ("valid", "ready", "payload") of stream ``name``."""
        return self.ports[f"{name}__{part}"]

    def table_data(self, table: str) -> Port:
        return self.ports[f"{table}_data"]

    def _check(self, cfg: EngineConfig, source: str) -> None:
        needed = ["clk", "rst", "idle"] + [f"{s}__{p}" for s in STREAMS for p in ("valid", "ready", "payload")]
        if cfg.specular_unit:
            needed += ["power_we", "power_addr", "power_data"]
        if cfg.normal_source == "palette":
            needed += ["palette_we", "palette_addr", "palette_data"]
        missing = [name for name in needed if name not in self.ports]
        if missing:
            raise GbumpError(f"{source}: the top has no port {', '.join(missing)}")
