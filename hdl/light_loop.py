"""The light-loop controller: n enabled lights of a fragment through one blending unit in n cycles."""

from __future__ import annotations

from amaranth.hdl import Cat, Module, Mux, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out

from gbump.hdl.layouts import normal_fragment_layout, op_layout, state_layout
from gbump.model.config import require_config

__all__ = ["LightLoop"]


class LightLoop(wiring.Component):
    """Issues one light cycle per enabled light of the fragment at the head of ``frag``.

    The loop keeps no copy of its inputs: the stream rule holds a payload on
    its port until the transfer, so the fragment is read from ``frag`` and the
    triangle's bump state from ``state`` for as long as they are needed. The
    fragment is taken in the cycle its last op leaves, and the state with the
    last op of the fragment that ``ends`` its triangle (so no cycle is lost
    between fragments or triangles). A fragment issues one op per enabled
    light slot, lowest slot first; disabled slots cost nothing, and a fragment
    without an enabled light (or skipped as unperturbed, or switching every
    unit off) issues one op with black colours, which zeroes every term. An
    interpolated vector leaves as the slot's three vertex vectors beside the
    fragment's weights.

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
        A fragment has issued some but not all of its ops.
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
        # The slots still to issue are the enabled ones for the fragment's first op, then a
        # register: each op clears the lowest set bit, and the op that leaves none is the last.
        m = Module()
        cfg = self._cfg
        n = cfg.n_lights
        frag, state, ops = self.frag, self.state, self.ops
        started = self.busy  # the head fragment's first op has left
        # Read only while `started`, which is reset: a reset-free flip-flop saves a gate per bit.
        remaining = Signal(n, reset_less=True)

        enable = state.p.enable
        if cfg.skip_unperturbed:
            n_in = frag.p.normal
            unperturbed = ~n_in[0].any() & ~n_in[1].any() & (n_in[2] == cfg.normal_one - 1)
            enable = Mux(unperturbed, 0, enable)
        if cfg.unit_switch:
            # Every unit switched off: no light can add anything, so the fragment takes one cycle.
            every_off = Cat(*(frag.p[f"{unit}_off"] for unit in cfg.units)).all()
            enable = Mux(every_off, 0, enable)
        mask = Signal(n)
        m.d.comb += mask.eq(Mux(started, remaining, enable))

        slot = Signal(range(max(n, 2)))  # one bit even for one slot: no zero-width switch
        for i in reversed(range(n)):
            with m.If(mask[i]):
                m.d.comb += slot.eq(i)
        later = Signal(n)
        m.d.comb += later.eq(mask & (mask - 1))
        last = ~later.any()

        m.d.comb += [
            ops.valid.eq(frag.valid & state.valid),
            ops.p.first.eq(~started),
            ops.p.last.eq(last),
            *(ops.p[name].eq(frag.p[name]) for name, _ in normal_fragment_layout(cfg) if name != "end"),
        ]
        # The fields of the lowest slot still to issue, case by case (the last slot the
        # default, so the cases cover any n): fewer gates than the part-select `lights[slot]`.
        # No slot left means the fragment had no light: its one op's colours are black, so
        # every term is 0 (k is folded into the colours; this costs the multiplexer's enable).
        colours = [f"{unit}_color" for unit in cfg.units]
        with m.Switch(slot):
            for i in range(n):
                with (m.Case(i) if i < n - 1 else m.Default()):
                    light = state.p.lights[i]
                    m.d.comb += [ops.p[name].eq(light[name]) for name, _ in light.shape() if name not in colours]
                    with m.If(mask.any()):
                        m.d.comb += [ops.p[name].eq(light[name]) for name in colours]

        issue = ops.valid & ops.ready
        m.d.comb += [
            frag.ready.eq(issue & last),
            state.ready.eq(issue & last & frag.p.end),
        ]
        with m.If(issue):
            m.d.sync += [remaining.eq(later), started.eq(~last)]
        return m
