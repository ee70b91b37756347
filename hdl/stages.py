"""The fixed-point stages of ``gbump.model.spec.fragment`` as Amaranth expressions.

One function per function of the model, with the same name and the same
arithmetic: the model is the specification, and the tests compare each of
these against its namesake. Every rounding is round half up,
``(x + 2**(s-1)) >> s``, one adder; every clamp is one comparator and a
multiplexer. The functions build expressions, not registers: the blending
unit decides where the pipeline registers go.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Const, Mux, Value

from gbump.model.config import VECTOR_OF, EngineConfig

__all__ = [
    "round_shift", "mul_unorm", "at_most", "positive_part", "raw_dot", "dot_value", "diffuse_intensity",
    "power_address", "log_position", "specular_intensity", "interpolate_power",
    "switch_off", "sum_onto", "lit_colour", "final_colour", "interpolate_vector",
]


# --- gbump.model.spec.fixedpoint -------------------------------------------------------------------

def round_shift(value, shift: int) -> Value:
    """Round-half-up right shift of a non-negative value (a left shift for ``shift <= 0``)."""
    value = Value.cast(value)
    if shift <= 0:
        return value.shift_left(-shift)
    return (value + (1 << (shift - 1))).shift_right(shift)


def mul_unorm(a, b, bits: int) -> Value:
    """``round(a * b / (2**bits - 1))`` in the two-adder form of the model, no divider."""
    t = Value.cast(a) * b + (1 << (bits - 1))
    return (t + t.shift_right(bits)).shift_right(bits)


def at_most(value, limit: int) -> Value:
    """``min(value, limit)`` for an unsigned value."""
    return Mux(value > limit, limit, value)


def positive_part(value) -> Value:
    """``max(value, 0)`` of a signed value, as an unsigned value one bit narrower."""
    value = Value.cast(value)
    return Mux(value[-1], 0, value[:-1])


# --- gbump.model.spec.fragment ---------------------------------------------------------------------

def interpolate_vector(cfg: EngineConfig, vertices, weights) -> Value:
    """``(Σ_j w_j V_j + 2**(ifb-1)) >> ifb`` per component, an arithmetic shift (round half up).

    ``vertices[j][c]`` signed codes of the vector's width, ``weights[j]`` U1.ifb
    summing to 1.0: nine products and, per component, two adders and the
    rounding adder. A convex combination stays inside the codes' range, so
    the low bits of the shifted sum, as many as a code has, are the whole result;
    three signed components, x lowest, as a :func:`vector_layout` takes them.
    """
    ifb, vb = cfg.interp_frac_bits, len(Value.cast(vertices[0][0]))
    components = []
    for c in range(3):
        total = vertices[0][c] * weights[0] + vertices[1][c] * weights[1] + vertices[2][c] * weights[2]
        components.append((total + (1 << (ifb - 1))).shift_right(ifb)[:vb])
    return Cat(*components)


def raw_dot(normal, vector) -> Value:
    """B·V exactly: three signed products and two adders (``dot_bits_of(unit)`` wide)."""
    return normal[0] * vector[0] + normal[1] * vector[1] + normal[2] * vector[2]


def dot_value(cfg: EngineConfig, dot, unit: str) -> Value:
    """The unit's raw dot product rescaled to 1.0 = 2**dot_frac_bits_of(unit): two shifted adders.

    Codes carry 1.0 as ``2**(bits-1) - 1``; ``1 + 2**-(nb-1) + 2**-(vb-1)``
    undoes that scale (``gbump.model.spec.fragment.dot_value``). The shifts are
    arithmetic, so the sign of the raw product is kept.
    """
    vb = cfg.vector_bits_of(VECTOR_OF[unit])
    return dot + dot.shift_right(cfg.normal_bits - 1) + dot.shift_right(vb - 1)


def diffuse_intensity(cfg: EngineConfig, dot) -> Value:
    """``fd = min(round(max(B·L, 0)), 1.0)`` in U1.f, from the raw dot product."""
    shift = cfg.dot_frac_bits_of("diffuse") - cfg.intensity_frac_bits
    fd = round_shift(positive_part(dot_value(cfg, dot, "diffuse")), shift)
    return at_most(fd, cfg.intensity_one)[:cfg.intensity_bits]


def power_address(cfg: EngineConfig, dot) -> Value:
    """The power-table address with ``power_weight_frac`` fraction bits, saturated to the last entry.

    ``linear``: ``round(max(B·H, 0) · (2**a - 1))``, the product by ``2**a - 1``
    a shift and one subtractor. ``log``: :func:`log_position` of
    ``1 - min(max(B·H, 0), 1)``.
    """
    F, w = cfg.dot_frac_bits, cfg.power_weight_frac
    x = positive_part(dot_value(cfg, dot, "specular"))
    if cfg.power_addressing == "linear":
        scaled = x.shift_left(cfg.power_addr_bits) - x
        addr = round_shift(scaled.as_unsigned(), F - w)
    else:
        y = (1 << F) - at_most(x, 1 << F)
        addr = log_position(cfg, y.as_unsigned()[:F + 1])
    last = (cfg.power_entries - 1) << w
    return at_most(addr, last)[:cfg.power_addr_bits + w]


def _shifted(value, shift: int) -> Value:
    """``value >> shift``, a left shift for a negative ``shift``: wires only."""
    value = Value.cast(value)
    return value.shift_right(shift) if shift >= 0 else value.shift_left(-shift)


def log_position(cfg: EngineConfig, y) -> Value:
    """The octave-scale position of y (F fraction bits, at most 1.0), w fraction bits, rounded.

    A priority multiplexer on y's leading one selects the octave and the bits
    below that one (wires), and one adder rounds; as the model's ``log_position``.
    """
    F, m, w = cfg.dot_frac_bits, cfg.power_mantissa_bits, cfg.power_weight_frac
    base = F - cfg.power_octaves + 1
    y = Value.cast(y)
    width = m + w + 1
    # The octave above the top bit of y as a constant beside the bits below it; higher leads win.
    position = Cat(_shifted(y[:base], base - m - w - 1)[:width], Const(0, cfg.power_octave_bits + 1))
    for e in range(1, cfg.power_octaves + 1):
        lead = base + e - 1
        below = _shifted(y[:lead], lead - m - w - 1)[:width] if lead else Const(0, width)
        position = Mux(y[lead], Cat(below, Const(e, cfg.power_octave_bits + 1)), position)
    return (position + 1).shift_right(1)


def specular_intensity(cfg: EngineConfig, entry, following=None, weight=None) -> Value:
    """``fs`` in U1.f from the power-table read: the entry widened without loss (wires only),
    or, interpolating, :func:`interpolate_power` between it and the following entry."""
    if cfg.power_weight_frac:
        return interpolate_power(cfg, entry, following, weight)
    return Value.cast(entry).shift_left(cfg.intensity_frac_bits - cfg.power_data_bits + 1)


def interpolate_power(cfg: EngineConfig, entry, following, weight) -> Value:
    """``round(entry + weight · (following - entry))``: one subtractor, one multiply, two adders."""
    w = cfg.power_weight_frac
    entry = Value.cast(entry)
    # The difference of two unsigned entries, read as signed: a table need not be monotone.
    step = (Value.cast(following) - entry).as_signed()
    mixed = entry.shift_left(w) + Value.cast(weight) * step
    return round_shift(mixed.as_unsigned(), cfg.power_data_bits - 1 + w - cfg.intensity_frac_bits)[:cfg.intensity_bits]


def switch_off(intensity, off) -> Value:
    """The unit's intensity, 0 where the fragment switches the unit off: one AND per bit."""
    intensity = Value.cast(intensity)
    return Mux(off, 0, intensity)[:len(intensity)]


def sum_onto(cfg: EngineConfig, colour, sums) -> Value:
    """``min(round((colour << f) + Σ sums), color_max)``: light sums blended onto a colour code."""
    if not sums:
        return Value.cast(colour)
    f = cfg.intensity_frac_bits
    total = Value.cast(colour).shift_left(f)
    for s in sums:
        total = total + s
    return at_most(round_shift(total, f), cfg.color_max)[:cfg.color_bits]


def _present(*values):
    return [v for v in values if v is not None]


def lit_colour(cfg: EngineConfig, gouraud, acc_d, acc_s) -> Value:
    """The first half of ``combine_fixed``: the sums blended onto the Gouraud colour.

    Paper order: the diffuse sum only; classic order: both sums. A sum is
    ``None`` when the configuration has no such unit.
    """
    if cfg.pipeline_order == "diffuse-texture-specular":
        return sum_onto(cfg, gouraud, _present(acc_d))
    return sum_onto(cfg, gouraud, _present(acc_d, acc_s))


def final_colour(cfg: EngineConfig, lit, texel, acc_s) -> Value:
    """The second half of ``combine_fixed``: texture modulation, then (paper order) the specular sum."""
    textured = mul_unorm(lit, texel, cfg.color_bits)[:cfg.color_bits]
    if cfg.pipeline_order == "diffuse-texture-specular":
        return sum_onto(cfg, textured, _present(acc_s))
    return textured
