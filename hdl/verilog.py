"""Verilog of the fragment pipeline, and ``ports.json`` for a co-simulation harness."""

from __future__ import annotations

from pathlib import Path

from amaranth._toolchain.yosys import YosysError
from amaranth.back import verilog
from amaranth.hdl import Shape
from amaranth.lib import data, wiring

from gbump.model.errors import ToolError, limit_reached
from gbump.model.files import output_folder, write_json, write_text
from gbump.hdl.top import FragmentPipeline, fragment_latency, pipeline_signature
from gbump.model.config import require_config
from gbump.model.spec.record_fields import leaves, record_width

__all__ = ["MODULE_NAME", "LINT_WAIVERS", "PAYLOAD_RECORDS", "generate_verilog", "port_description"]

MODULE_NAME = "gbump_fragment_pipeline"

# The record (model/spec/record_fields.py) that each structured port carries.
PAYLOAD_RECORDS = {
    "state__payload": "bump_state",
    "frag__payload": "fragment",
    "color__payload": "color",
    "palette_data": "palette_entry",
}

# Verilator -Wall warnings that Amaranth's Verilog output always raises and that
# do not point at a design fault; docs/rtl.md says why each one is harmless.
LINT_WAIVERS = ("DECLFILENAME", "PROCASSINIT", "UNUSEDSIGNAL", "WIDTHEXPAND")


def generate_verilog(cfg, out_dir) -> list[Path]:
    """Write ``gbump_fragment_pipeline.v`` and ``ports.json`` into ``out_dir``; return their paths."""
    require_config(cfg, "FragmentPipeline")  # before the component exists: a refused one would warn unused
    top = FragmentPipeline(cfg)
    # No source locations: the output depends on the configuration only, not on the checkout.
    text = _convert(top)
    out = output_folder(out_dir)
    return [write_text(out / f"{MODULE_NAME}.v", text), write_json(out / "ports.json", port_description(cfg))]


def _convert(top) -> str:
    try:
        return verilog.convert(top, name=MODULE_NAME, emit_src=False, strip_internal_attrs=True)
    except YosysError as e:
        # Amaranth's Yosys is WebAssembly under wasmtime, which reports a resource limit
        # (memory, file size) as a Python traceback of its own: the cause is in its text.
        text = str(e)
        why = limit_reached(text) or ([line for line in text.splitlines() if line.strip()] or ["failed"])[-1].strip()
        raise ToolError(f"Yosys (Amaranth's WebAssembly build) could not convert the design: {why}") from None


def port_description(cfg) -> dict:
    """The module's ports as the generated Verilog names them, with payload bit maps."""
    ports = [
        {"name": "clk", "direction": "input", "width": 1},
        {"name": "rst", "direction": "input", "width": 1},
    ]
    for path, member in pipeline_signature(cfg).members.flatten():
        if not member.is_port:
            continue
        entry = {
            "name": "__".join(map(str, path)),
            "direction": "input" if member.flow == wiring.In else "output",
            "width": Shape.cast(member.shape).width,
        }
        if isinstance(member.shape, data.Layout):
            kind = PAYLOAD_RECORDS[entry["name"]]
            assert entry["width"] == record_width(kind, cfg), f"{entry['name']} is not a {kind} record"
            entry["record"] = kind
            entry["fields"] = [leaf.to_json() for leaf in leaves(kind, cfg)]
        ports.append(entry)
    return {
        "module": MODULE_NAME,
        "config": {name: getattr(cfg, name) for name in cfg.field_docs()},
        "digest": cfg.digest(),
        "timing": {
            "latency_one_light": fragment_latency(cfg),
            "cycles_per_fragment": "max(1, enabled lights of the fragment)",
        },
        "lint_waivers": list(LINT_WAIVERS),
        "ports": ports,
    }
