"""The light-loop controller: n enabled lights of a fragment through one blending unit in n cycles."""

from __future__ import annotations

from amaranth.hdl import Cat, Module, Mux, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out

from gbump.hdl.layouts import normal_fragment_layout, op_layout, state_layout
from gbump.model.config import require_config

__all__ = ["LightLoop"]


class LightLoop(wiring.Component):
    """Holds the triangle's bump state and issues one light cycle per enabled light.

    A fragment with ``first`` set brings the next bump-state record: both
    streams transfer in the same cycle, when the previous fragment's last
    light cycle leaves (so no cycle is lost between triangles). The fragment
    then issues one op per enabled light slot, lowest slot first; disabled
    slots cost nothing, and a fragment without an enabled light (or skipped
    as unperturbed, or switching every unit off) issues one op with ``k = 0``.
    An interpolated vector leaves as the slot's three vertex vectors beside
    the fragment's weights.

    Parameters
    ----------
    cfg : EngineConfig

    Attributes
    ----------
    state : In(stream.Signature(state_layout(cfg)))
    frag : In(stream.Signature(normal_fragment_layout(cfg)))
    ops : Out(stream.Signature(op_layout(cfg)))
        Light cycles for :class:`gbump.hdl.blend.BlendingUnit`.
    busy : Out(1)
        A fragment is being sequenced.
    """

    def __init__(self, cfg):
        self._cfg = require_config(cfg, "LightLoop")
        super().__init__({
            "state": In(stream.Signature(state_layout(cfg))),
            "frag": In(stream.Signature(normal_fragment_layout(cfg))),
            "ops": Out(stream.Signature(op_layout(cfg))),
            "busy": Out(1),
        })

    @property
    def cfg(self):
        return self._cfg

    def elaborate(self, platform):
        # A fragment register with a mask of the light slots still to issue: each
        # op clears the lowest set bit, and the op that leaves the mask empty is
        # the fragment's last, in whose cycle the next fragment is taken.
        m = Module()
        cfg = self._cfg
        n = cfg.n_lights
        # The bump state and the fragment's fields need no reset: they are read only
        # under `held`, which is reset (a reset-free flip-flop saves a gate per bit).
        bump = Signal(state_layout(cfg), reset_less=True)
        # The fragment's fields that each of its ops repeats: normal, colours, weights.
        kept = {name: Signal(field.shape, name=name, reset_less=True)
                for name, field in normal_fragment_layout(cfg) if name != "first"}
        remaining = Signal(n)
        first_op = Signal()
        held = self.busy  # the fragment register holds a fragment

        slot = Signal(range(max(n, 2)))  # one bit even for one slot: no zero-width switch
        for i in reversed(range(n)):
            with m.If(remaining[i]):
                m.d.comb += slot.eq(i)
        later = Signal(n)
        m.d.comb += later.eq(remaining & (remaining - 1))
        last = ~later.any()

        ops = self.ops
        m.d.comb += [
            ops.valid.eq(held),
            ops.p.first.eq(first_op),
            ops.p.last.eq(last),
            *(ops.p[name].eq(value) for name, value in kept.items()),
        ]
        # The fields of the lowest slot still to issue, case by case (the last slot the
        # default, so the cases cover any n): fewer gates than the part-select `bump.lights[slot]`.
        k = Signal(cfg.k_bits)
        with m.Switch(slot):
            for i in range(n):
                with (m.Case(i) if i < n - 1 else m.Default()):
                    light = bump.lights[i]
                    m.d.comb += [k.eq(light.k), *(ops.p[name].eq(light[name]) for name, _ in light.shape() if name != "k")]
        # No light left means the fragment had none: k = 0 zeroes every term.
        m.d.comb += ops.p.k.eq(Mux(remaining.any(), k, 0))

        free = ~held | (ops.ready & last)
        frag, state = self.frag, self.state
        m.d.comb += [
            frag.ready.eq(free & (~frag.p.first | state.valid)),
            state.ready.eq(free & frag.valid & frag.p.first),
        ]
        enable = Mux(frag.p.first, state.p.enable, bump.enable)
        if cfg.skip_unperturbed:
            n_in = frag.p.normal
            unperturbed = ~n_in[0].any() & ~n_in[1].any() & (n_in[2] == cfg.normal_one - 1)
            enable = Mux(unperturbed, 0, enable)
        if cfg.unit_switch:
            # Every unit switched off: no light can add anything, so the fragment takes one cycle.
            every_off = Cat(*(frag.p[f"{unit}_off"] for unit in cfg.units)).all()
            enable = Mux(every_off, 0, enable)

        with m.If(frag.valid & frag.ready):
            m.d.sync += [
                *(value.eq(frag.p[name]) for name, value in kept.items()),
                remaining.eq(enable),
                first_op.eq(1),
                held.eq(1),
            ]
            with m.If(frag.p.first):
                m.d.sync += bump.eq(state.p)
        with m.Elif(ops.valid & ops.ready):
            m.d.sync += [remaining.eq(later), first_op.eq(0)]
            with m.If(last):
                m.d.sync += held.eq(0)
        return m
