"""The fragment pipeline: the Gouraud bump-mapping engine's top, with streams on every side."""

from __future__ import annotations

from amaranth.hdl import Cat, Module
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out

from gbump.hdl.blend import BlendingUnit, blend_latency
from gbump.hdl.layouts import color_layout, fragment_layout, palette_entry_layout, state_layout
from gbump.hdl.light_loop import LightLoop
from gbump.hdl.palette import BumpPalette
from gbump.hdl.power_table import PowerTable
from gbump.hdl.skid_buffer import SkidBuffer
from gbump.model.config import require_config

__all__ = ["FragmentPipeline", "pipeline_signature", "fragment_latency"]


def fragment_latency(cfg) -> int:
    """Cycles from a fragment's transfer on ``frag`` to its colour's ``color.valid``, one light.

    Each further enabled light adds one cycle. The stages: the palette read
    (palette mode), the blending unit's registers (one stage more with
    interpolated vectors), the output buffer, whose register holds the
    blending unit's last stage, the combine; the light loop issues a fragment's first op
    in the cycle the fragment reaches it.
    """
    return (cfg.normal_source == "palette") + blend_latency(cfg) + 1


def pipeline_signature(cfg) -> wiring.Signature:
    """The ports of :class:`FragmentPipeline` for ``cfg``: what the Verilog top's ports are made of."""
    cfg = require_config(cfg, "FragmentPipeline")
    members = {
        "state": In(stream.Signature(state_layout(cfg))),
        "frag": In(stream.Signature(fragment_layout(cfg))),
        "color": Out(stream.Signature(color_layout(cfg))),
        "idle": Out(1),
    }
    if cfg.specular_unit:
        members.update({
            "power_we": In(1),
            "power_addr": In(cfg.power_addr_bits),
            "power_data": In(cfg.power_data_bits),
        })
    if cfg.normal_source == "palette":
        members.update({
            "palette_we": In(1),
            "palette_addr": In(cfg.palette_index_bits),
            "palette_data": In(palette_entry_layout(cfg)),
        })
    return wiring.Signature(members)


class FragmentPipeline(wiring.Component):
    """Palette → light loop → blending unit (with the power table) → output buffer.

    ``docs/rtl.md`` gives the Verilog port names, payload bit maps, protocol
    and timing. In short: ``state`` is a stream of its own, one record per
    triangle, read by the light loop while the triangle's fragments pass and
    taken with the last light cycle of the fragment whose ``end`` bit is set;
    one colour per fragment, in order; a fragment
    with n enabled lights occupies the blending unit n cycles (one if none).

    Parameters
    ----------
    cfg : EngineConfig

    Attributes
    ----------
    state : In(stream.Signature(state_layout(cfg)))
    frag : In(stream.Signature(fragment_layout(cfg)))
    color : Out(stream.Signature(color_layout(cfg)))
    power_we, power_addr, power_data : In
        Power-table write port (specular unit only).
    palette_we, palette_addr, palette_data : In
        Palette write port (palette mode only).
    idle : Out(1)
        No fragment is in flight: every colour sent has left on ``color``.
    """

    def __init__(self, cfg):
        self._cfg = require_config(cfg, "FragmentPipeline")
        super().__init__(pipeline_signature(cfg))

    @property
    def cfg(self):
        return self._cfg

    def elaborate(self, platform):
        m = Module()
        cfg = self._cfg
        m.submodules.light_loop = light_loop = LightLoop(cfg)
        m.submodules.blend = blend = BlendingUnit(cfg)
        m.submodules.out_buffer = out_buffer = SkidBuffer(color_layout(cfg))
        busy = [light_loop.busy, blend.busy, out_buffer.busy]

        if cfg.normal_source == "palette":
            m.submodules.palette = palette = BumpPalette(cfg)
            m.d.comb += [palette.w_en.eq(self.palette_we), palette.w_addr.eq(self.palette_addr),
                         palette.w_data.eq(self.palette_data.normal)]
            wiring.connect(m, wiring.flipped(self.frag), palette.i)
            wiring.connect(m, palette.o, light_loop.frag)
            busy.append(palette.busy)
        else:
            wiring.connect(m, wiring.flipped(self.frag), light_loop.frag)

        if cfg.specular_unit:
            m.submodules.power_table = power_table = PowerTable(cfg)
            m.d.comb += [
                power_table.w_en.eq(self.power_we),
                power_table.w_addr.eq(self.power_addr),
                power_table.w_data.eq(self.power_data),
                power_table.r_en.eq(blend.power_en),
                power_table.r_addr.eq(blend.power_addr),
                blend.power_data.eq(power_table.r_data),
            ]
            if cfg.power_weight_frac:
                m.d.comb += blend.power_next.eq(power_table.r_next)

        wiring.connect(m, wiring.flipped(self.state), light_loop.state)
        wiring.connect(m, light_loop.ops, blend.ops)
        wiring.connect(m, blend.color, out_buffer.i)
        wiring.connect(m, out_buffer.o, wiring.flipped(self.color))
        m.d.comb += self.idle.eq(~Cat(*busy).any())
        return m
