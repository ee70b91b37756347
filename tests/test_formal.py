"""Bounded proofs on the blending unit and the light-loop controller, and that they can fail."""

import pytest
from amaranth.hdl import Module, Signal
from amaranth.lib import wiring

from gbump.hdl.blend import BlendingUnit, blend_latency
from gbump.hdl.light_loop import LightLoop
from gbump.model.config import EngineConfig
from gbump.testbench.formal.blend_props import BlendProperties
from gbump.testbench.formal.light_loop_props import LightLoopProperties
from gbump.testbench.formal.run import prove

# The narrowest widths the configuration allows: the proofs are about structure and
# saturation, which these widths exercise as well as wide ones, at a fraction of the cost.
SMALL = EngineConfig(n_lights=2, normal_bits=4, vector_bits=4, light_bits=4, intensity_frac_bits=4, power_addr_bits=2,
                     power_data_bits=3, color_bits=4, palette_index_bits=1, normal_source="direct")
# The same with both vectors interpolated: one stage more, weights of the fewest fraction bits.
INTERPOLATED = SMALL.replace(light_vector="interpolated", half_vector="interpolated", interp_frac_bits=8)
LOOP_DEPTH = 9  # four fragments of two lights each through the light loop, and one more


def blend_depth(cfg) -> int:
    """The blending unit's stages and four cycles more: a fragment through, and the next ones behind it."""
    return blend_latency(cfg) + 4


@pytest.mark.parametrize("cfg", [SMALL, INTERPOLATED], ids=["constant", "interpolated"])
def test_blending_unit_saturates_keeps_stream_rules_and_counts(tmp_path, cfg):
    depth = blend_depth(cfg)
    result = prove(BlendProperties(cfg), "blend", tmp_path, depth=depth)
    assert result.passed, result.message()
    assert result.message() == f"blend: proved to depth {depth}"


def test_light_loop_sequences_every_enabled_light_once_in_order(tmp_path):
    cfg = SMALL.replace(specular_unit=False, skip_unperturbed=True, unit_switch=True)
    result = prove(LightLoopProperties(cfg), "light_loop", tmp_path, depth=LOOP_DEPTH)
    assert result.passed, result.message()


class _Withdrawing(wiring.Component):
    """A light loop that drops ``ops.valid`` every other cycle, even while waiting for ready."""

    def __init__(self, cfg):
        self.inner = LightLoop(cfg)
        super().__init__(self.inner.signature)

    def elaborate(self, platform):
        m = Module()
        m.submodules.inner = inner = self.inner
        wiring.connect(m, wiring.flipped(self.state), inner.state)
        wiring.connect(m, wiring.flipped(self.frag), inner.frag)
        toggle = Signal()
        m.d.sync += toggle.eq(~toggle)
        m.d.comb += [
            self.ops.payload.eq(inner.ops.payload),
            self.ops.valid.eq(inner.ops.valid & ~toggle),
            inner.ops.ready.eq(self.ops.ready & ~toggle),
            self.busy.eq(inner.busy),
        ]
        return m


class _Wrapping(wiring.Component):
    """A blending unit whose red channel wraps past the maximum instead of saturating."""

    def __init__(self, cfg):
        self._cfg = cfg
        self.inner = BlendingUnit(cfg)
        super().__init__(self.inner.signature)

    def elaborate(self, platform):
        m = Module()
        m.submodules.inner = inner = self.inner
        wiring.connect(m, wiring.flipped(self.ops), inner.ops)
        m.d.comb += [
            self.color.valid.eq(inner.color.valid), inner.color.ready.eq(self.color.ready),
            self.color.p.r.eq(inner.color.p.r + 1), self.color.p.g.eq(inner.color.p.g),
            self.color.p.b.eq(inner.color.p.b), self.busy.eq(inner.busy),
            self.power_en.eq(inner.power_en), self.power_addr.eq(inner.power_addr),
            inner.power_data.eq(self.power_data),
        ]
        if self._cfg.power_weight_frac:
            m.d.comb += inner.power_next.eq(self.power_next)
        return m


def test_a_broken_stream_rule_fails_with_a_counterexample_trace(tmp_path):
    cfg = SMALL.replace(specular_unit=False)
    result = prove(LightLoopProperties(cfg, _Withdrawing(cfg)), "light_loop", tmp_path, depth=6)
    assert not result.passed
    assert result.trace is not None and result.trace.is_file() and result.trace.suffix == ".vcd"
    assert f"counterexample trace: {result.trace}" in result.message()


def test_a_wrapping_colour_fails_the_saturation_proof(tmp_path):
    result = prove(BlendProperties(SMALL, _Wrapping(SMALL)), "blend", tmp_path, depth=blend_depth(SMALL))
    assert not result.passed
    assert result.trace is not None and result.trace.is_file()
