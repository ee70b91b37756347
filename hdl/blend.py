"""The blending unit: one light cycle per clock, two accumulators, then the final combine."""

from __future__ import annotations

from functools import cache

from amaranth.hdl import Cat, Fragment, Module, Mux, ResetSignal, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gbump.hdl import stages
from gbump.hdl.layouts import color_layout, op_layout, rgb_layout, vector_layout
from gbump.model.config import VECTOR_OF, require_config
from gbump.model.spec.record_fields import interpolated_vectors

__all__ = ["BlendingUnit", "blend_latency"]


@cache
def blend_latency(cfg) -> int:
    """Cycles from an op's transfer into the unit of ``cfg`` to its colour on ``color``:
    the register stages an op passes, counted on an elaboration of the unit."""
    unit = BlendingUnit(cfg)
    Fragment.get(unit, None)
    return unit._stage_count


class BlendingUnit(wiring.Component):
    """The diffuse and specular blending units of section 4, sharing one pipeline.

    Each op (one light of one fragment) flows through four register stages,
    five with interpolated vectors (:func:`blend_latency`), and the colour of
    a fragment's last op through a fifth stage whose register is the
    consumer's (the output buffer's):

    0. (interpolated vectors only) each interpolated L or H from its three
       vertex vectors and the fragment's weights, nine products per vector;
    1. B·L and B·H, exact;
    2. clamp and round to U1.f (diffuse), power-table address (specular; the
       table's read register is this stage's register, beside the address's
       interpolation weight);
    3. (interpolating power tables) the interpolation between two entries;
       0 for a unit the fragment switches off (``unit_switch``);
    4. multiplication by the light's colour (k folded in by the host) and
       accumulation, diffuse and specular apart; ``first`` restarts the sums;
    5. ``combine_fixed``: the sums onto the Gouraud colour, texture modulation,
       the specular sum and the final saturation.

    Stage 5 sees only each fragment's ``last`` op. The whole pipeline
    advances together, whenever stage 4 holds no final sums or the consumer
    takes their colour;
    that keeps the power table's read register and the accumulators in step
    with the ops. Only the units the configuration has are elaborated.

    Parameters
    ----------
    cfg : EngineConfig

    Attributes
    ----------
    ops : In(stream.Signature(op_layout(cfg)))
        One light cycle per clock at most; ``ops.ready`` depends only on ``color.ready`` and a register.
    color : Out(stream.Signature(color_layout(cfg)))
        One colour per fragment, in order.
    power_en, power_addr : Out
        Read port of the power table (specular unit only).
    power_data : In
        The table entry, one cycle after ``power_addr`` (specular unit only).
    power_next : In
        The entry after it (interpolating power tables only).
    busy : Out(1)
        An op or a colour is in the unit.
    """

    def __init__(self, cfg):
        self._cfg = cfg = require_config(cfg, "BlendingUnit")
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
            if cfg.power_weight_frac:
                members["power_next"] = In(cfg.power_data_bits)
        super().__init__(members)

    @property
    def cfg(self):
        return self._cfg

    @property
    def latency(self) -> int:
        """Cycles from an op's transfer to its fragment's colour on ``color`` (its last op):
        :func:`blend_latency`."""
        return blend_latency(self._cfg)

    def elaborate(self, platform):
        # Each unit's values carry its name: `diffuse_dot`, `specular_intensity`, ...
        # An absent unit has no fields, so nothing of it is elaborated.
        m = Module()
        cfg = self._cfg
        units = cfg.units
        advance = Signal()
        m.d.comb += [advance.eq(~self.color.valid | self.color.ready), self.ops.ready.eq(advance)]

        rgb = rgb_layout(cfg)
        intensity = unsigned(cfg.intensity_bits)
        sums = data.ArrayLayout(unsigned(cfg.accum_bits), 3)
        # With the unit switch, each unit's off bit travels beside its colour to stage 3.
        switched = [unit for unit in units if cfg.unit_switch]
        carried = {"valid": 1, "first": 1, "last": 1, "gouraud": rgb, "texel": rgb,
                   **{f"{unit}_color": rgb for unit in units}, **{f"{unit}_off": 1 for unit in switched}}

        registers = []  # every register stage an op passes, in order; `color` is the last

        def register(name, fields, values):
            # A pipeline register: every field loads on `advance`, and only then.
            reg = Signal(data.StructLayout(fields), name=name, reset_less=True)
            with m.If(advance):
                m.d.sync += [reg[key].eq(value) for key, value in values.items()]
            clear_valid(reg)
            registers.append(reg)
            return reg

        def clear_valid(reg):
            # Only `valid` is reset: the data under a clear `valid` is never read, and a
            # reset-free data flip-flop saves the reset gate in front of each bit.
            with m.If(ResetSignal()):
                m.d.sync += reg.valid.eq(0)

        def carry(reg):
            return {key: reg[key] for key in carried}

        def sum_of(reg, unit, c):
            return reg[f"{unit}_sum"][c] if unit in units else None

        op, op_valid = self.ops.p, self.ops.valid
        if interpolated_vectors(cfg):
            op = _interpolation_stage(cfg, register, op, op_valid)
            op_valid = op.valid
        s1 = register("dot", {**carried, **{f"{unit}_dot": signed(cfg.dot_bits_of(unit)) for unit in units}}, {
            "valid": op_valid, **{key: op[key] for key in carried if key != "valid"},
            **{f"{unit}_dot": stages.raw_dot(op.normal, op[VECTOR_OF[unit]]) for unit in units},
        })

        fd = {"diffuse_intensity": stages.diffuse_intensity(cfg, s1.diffuse_dot)} if "diffuse" in units else {}
        weight = {}
        if "specular" in units:
            # The power table's read register is stage 2's specular intensity: it loads when s2 does.
            # An interpolating read keeps the address's fraction bits, the weight, beside it.
            address = stages.power_address(cfg, s1.specular_dot)
            w = cfg.power_weight_frac
            m.d.comb += [self.power_en.eq(advance), self.power_addr.eq(address[w:])]
            if w:
                weight = {"specular_weight": address[:w]}
        s2 = register("intensity", {**carried, **{key: intensity for key in fd},
                                    **{key: len(value) for key, value in weight.items()}},
                      {**carry(s1), **fd, **weight})

        def intensity_of(unit):
            if unit == "diffuse":
                return s2.diffuse_intensity
            if weight:
                return stages.specular_intensity(cfg, self.power_data, self.power_next, s2.specular_weight)
            return stages.specular_intensity(cfg, self.power_data)

        def switched_intensity(unit):
            value = intensity_of(unit)
            return stages.switch_off(value, s2[f"{unit}_off"]) if unit in switched else value

        # The off bits end at stage 3's multiplexers; the rest travels on.
        onward = {key: shape for key, shape in carried.items() if not key.endswith("_off")}
        s3 = register("term_intensity", {**onward, **{f"{unit}_intensity": intensity for unit in units}}, {
            **{key: s2[key] for key in onward}, **{f"{unit}_intensity": switched_intensity(unit) for unit in units},
        })

        # Stage 4 holds the running sums; its `valid` marks them final (the fragment's last light added).
        s4 = Signal(data.StructLayout({"valid": 1, "gouraud": rgb, "texel": rgb,
                                       **{f"{unit}_sum": sums for unit in units}}), name="sums", reset_less=True)
        registers.append(s4)
        with m.If(advance):
            m.d.sync += [s4.valid.eq(s3.valid & s3.last), s4.gouraud.eq(s3.gouraud), s4.texel.eq(s3.texel)]
            with m.If(s3.valid):
                for unit in units:
                    for c in range(3):
                        acc = s4[f"{unit}_sum"][c]
                        term = s3[f"{unit}_intensity"] * s3[f"{unit}_color"][c]
                        m.d.sync += acc.eq(Mux(s3.first, 0, acc) + term)
        clear_valid(s4)

        # The last stage: both halves of ``combine_fixed`` in one, the sums onto the Gouraud
        # colour, the texture modulation and the specular sum: one colour-wide multiplier between
        # adders, about as deep as stage 1's dot product (a wider multiplier and two adders). Its
        # register is the consumer's: the colour leaves while the sums are held.
        m.d.comb += self.color.valid.eq(s4.valid)
        for c, name in enumerate(("r", "g", "b")):
            lit = stages.lit_colour(cfg, s4.gouraud[c], sum_of(s4, "diffuse", c), sum_of(s4, "specular", c))
            colour = stages.final_colour(cfg, lit, s4.texel[c], sum_of(s4, "specular", c))
            m.d.comb += self.color.p[name].eq(colour)

        self._stage_count = len(registers)
        m.d.comb += self.busy.eq(Cat(*(reg.valid for reg in registers)).any())
        return m


def _interpolation_stage(cfg, register, op, valid):
    """Stage 0: each interpolated vector from its three vertex vectors and the weights.

    Every other field of the op passes unchanged, so stage 1 sees an op of
    constant vectors, whichever of them the configuration interpolates.
    """
    interpolated = interpolated_vectors(cfg)
    consumed = {"bary", *(f"{vector}_vertex" for vector in interpolated)}
    passed = {name: field.shape for name, field in op_layout(cfg) if name not in consumed}
    return register("interpolated", {"valid": 1, **passed,
                                     **{vector: vector_layout(cfg.vector_bits_of(vector)) for vector in interpolated}}, {
        "valid": valid, **{name: op[name] for name in passed},
        **{vector: stages.interpolate_vector(cfg, op[f"{vector}_vertex"], op.bary) for vector in interpolated},
    })
