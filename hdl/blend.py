"""The blending unit: one light cycle per clock, two accumulators, then the final combine."""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from . import stages
from .layouts import color_layout, op_layout, rgb_layout
from .rtl_config import rtl_config

__all__ = ["BlendingUnit", "LATENCY"]

# Register stages from an op's transfer into the unit to its colour on ``color``.
LATENCY = 6


class BlendingUnit(wiring.Component):
    """The diffuse and specular blending units of section 4, sharing one pipeline.

    Each op (one light of one fragment) flows through six register stages:

    1. B·L and B·H, exact;
    2. clamp and round to U1.f (diffuse), power-table address (specular; the
       table's read register is this stage's register), k saturated to 1.0;
    3. modulation by k;
    4. multiplication by the light's colour and accumulation, diffuse and
       specular apart; ``first`` restarts the sums;
    5. the sums onto the Gouraud colour (first half of ``combine_fixed``);
    6. texture modulation, specular sum and final saturation (second half).

    Stages 5 and 6 see only each fragment's ``last`` op. The whole pipeline
    advances together, whenever the output register is free or being read;
    that keeps the power table's read register and the accumulators in step
    with the ops. Only the units the configuration has are elaborated.

    Parameters
    ----------
    cfg : EngineConfig

    Attributes
    ----------
    ops : In(stream.Signature(op_layout(cfg)))
        One light cycle per clock at most; ``ops.ready`` depends only on ``color.ready``.
    color : Out(stream.Signature(color_layout(cfg)))
        One colour per fragment, in order.
    power_en, power_addr : Out
        Read port of the power table (specular unit only).
    power_data : In
        The table entry, one cycle after ``power_addr`` (specular unit only).
    busy : Out(1)
        An op or a colour is in the unit.
    """

    def __init__(self, cfg):
        self._cfg = cfg = rtl_config(cfg, "BlendingUnit")
        members = {
            "ops": In(stream.Signature(op_layout(cfg))),
            "color": Out(stream.Signature(color_layout(cfg))),
            "busy": Out(1),
        }
        if cfg.specular_unit:
            members.update({
                "power_en": Out(1),
                "power_addr": Out(cfg.power_addr_bits),
                "power_data": In(cfg.power_data_bits),
            })
        super().__init__(members)

    @property
    def cfg(self):
        return self._cfg

    def elaborate(self, platform):
        m = Module()
        cfg = self._cfg
        diffuse, specular = cfg.diffuse_unit, cfg.specular_unit
        advance = Signal()
        m.d.comb += [advance.eq(~self.color.valid | self.color.ready), self.ops.ready.eq(advance)]

        def stage(name, fields):
            # A pipeline register that loads on `advance`; `valid` marks an op in it.
            reg = Signal(data.StructLayout({"valid": 1, **fields}), name=name)
            return reg

        def load(reg, **values):
            with m.If(advance):
                m.d.sync += [reg[key].eq(value) for key, value in values.items()]

        rgb = rgb_layout(cfg)
        carry = {"first": 1, "last": 1, "gouraud": rgb, "texel": rgb}
        colours = {}
        if diffuse:
            colours["diffuse_color"] = rgb
        if specular:
            colours["specular_color"] = rgb
        dot = signed(cfg.dot_bits)
        intensity = unsigned(cfg.intensity_bits)
        accum = data.ArrayLayout(unsigned(cfg.accum_bits), 3)

        op = self.ops.p
        s1 = stage("dot", {**carry, **colours, "k": cfg.k_bits,
                           **({"dot_l": dot} if diffuse else {}), **({"dot_h": dot} if specular else {})})
        load(s1, valid=self.ops.valid, first=op.first, last=op.last, gouraud=op.gouraud, texel=op.texel,
             k=op.k, **{name: op[name] for name in colours},
             **({"dot_l": stages.raw_dot(op.normal, op.light)} if diffuse else {}),
             **({"dot_h": stages.raw_dot(op.normal, op.half)} if specular else {}))

        s2 = stage("intensity", {**carry, **colours, "k": cfg.k_bits,
                                 **({"fd": intensity} if diffuse else {})})
        load(s2, valid=s1.valid, first=s1.first, last=s1.last, gouraud=s1.gouraud, texel=s1.texel,
             k=stages.saturate_k(cfg, s1.k), **{name: s1[name] for name in colours},
             **({"fd": stages.diffuse_intensity(cfg, s1.dot_l)} if diffuse else {}))
        if specular:
            # The table's read register belongs to stage 2: it loads exactly when s2 does.
            m.d.comb += [self.power_en.eq(advance), self.power_addr.eq(stages.power_address(cfg, s1.dot_h))]

        s3 = stage("modulated", {**carry, **colours, **({"fdk": intensity} if diffuse else {}),
                                 **({"fsk": intensity} if specular else {})})
        load(s3, valid=s2.valid, first=s2.first, last=s2.last, gouraud=s2.gouraud, texel=s2.texel,
             **{name: s2[name] for name in colours},
             **({"fdk": stages.modulate_k(cfg, s2.fd, s2.k)} if diffuse else {}),
             **({"fsk": stages.modulate_k(cfg, stages.specular_intensity(cfg, self.power_data), s2.k)}
                if specular else {}))

        # Stage 4 holds the running sums; `valid` marks them final (the fragment's last op).
        s4 = stage("sums", {"gouraud": rgb, "texel": rgb, **({"acc_d": accum} if diffuse else {}),
                            **({"acc_s": accum} if specular else {})})
        with m.If(advance):
            m.d.sync += [s4.valid.eq(s3.valid & s3.last), s4.gouraud.eq(s3.gouraud), s4.texel.eq(s3.texel)]
            with m.If(s3.valid):
                for acc, intensity_of, colour_of in (("acc_d", "fdk", "diffuse_color"),
                                                     ("acc_s", "fsk", "specular_color")):
                    if colour_of in colours:
                        for c in range(3):
                            term = s3[intensity_of] * s3[colour_of][c]
                            m.d.sync += s4[acc][c].eq(Mux(s3.first, 0, s4[acc][c]) + term)

        def sums(reg, c):
            return (reg.acc_d[c] if diffuse else None), (reg.acc_s[c] if specular else None)

        s5 = stage("lit", {"lit": rgb, "texel": rgb, **({"acc_s": accum} if specular else {})})
        load(s5, valid=s4.valid, texel=s4.texel, **({"acc_s": s4.acc_s} if specular else {}))
        with m.If(advance):
            m.d.sync += [s5.lit[c].eq(stages.lit_colour(cfg, s4.gouraud[c], *sums(s4, c))) for c in range(3)]

        out = self.color
        with m.If(advance):
            m.d.sync += out.valid.eq(s5.valid)
            for c, name in enumerate(("r", "g", "b")):
                acc_s = s5.acc_s[c] if specular else None
                m.d.sync += out.p[name].eq(stages.final_colour(cfg, s5.lit[c], s5.texel[c], acc_s))

        m.d.comb += self.busy.eq(s1.valid | s2.valid | s3.valid | s4.valid | s5.valid | out.valid)
        return m
