"""The RTL's fixed-point stages (hdl/stages.py) against their namesakes in model/spec/fragment.py.

Each stage is built as a combinational circuit and evaluated on directed
corners (clamp points, rounding ties, saturation) and random vectors over the
whole input range, for the default configuration and for the narrowest and
widest ones the configuration allows.
"""

import numpy as np
import pytest
from amaranth.hdl import signed, unsigned
from amaranth.lib import data

from gbump.hdl import stages
from gbump.model.spec import fragment as model
from gbump.model.config import EngineConfig

from hdl_testing import comb_eval

CONFIGS = {
    "default": EngineConfig(),
    "narrow": EngineConfig(n_lights=2, normal_bits=4, vector_bits=4, light_bits=4, intensity_frac_bits=4, power_addr_bits=2,
                           power_data_bits=2, color_bits=4),
    "wide": EngineConfig(n_lights=8, normal_bits=18, vector_bits=18, light_bits=18, intensity_frac_bits=16, power_addr_bits=12,
                         power_data_bits=17, color_bits=12),
    "odd": EngineConfig(n_lights=3, normal_bits=7, vector_bits=11, light_bits=5, intensity_frac_bits=9, power_addr_bits=5,
                        power_data_bits=4, color_bits=6, pipeline_order="texture-blend"),
}


@pytest.fixture(params=sorted(CONFIGS))
def cfg(request):
    return CONFIGS[request.param]


def signed_codes(rng, bits, count):
    lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    corners = np.array([lo, lo + 1, -1, 0, 1, hi - 1, hi])
    return np.concatenate([corners, rng.integers(lo, hi + 1, count)])


def dot_values(cfg, rng, count=600, unit="specular"):
    """The unit's dot products across their range, with the points where the clamps and roundings turn."""
    F, f = cfg.dot_frac_bits_of(unit), cfg.intensity_frac_bits
    lo, hi = -3 << F, 3 << F
    s = F - f
    one = 1 << F
    special = [lo, -1, 0, 1, one - 1, one, one + 1, hi]
    if s > 0:
        half = 1 << (s - 1)
        special += [half - 1, half, half + 1, one - half - 1, one - half, one + half - 1, one + half]
    last = cfg.power_entries - 1
    # Power-address rounding ties: x * last = (j + 1/2) * 2**F.
    j = rng.integers(0, last, 40)
    special += list(((2 * j + 1) << (F - 1)) // last) + list(((2 * j + 1) << (F - 1)) // last + 1)
    values = np.concatenate([np.array(special, dtype=np.int64), rng.integers(lo, hi + 1, count),
                             rng.integers(-one, one + 1, count)])
    return np.clip(values, lo, hi)


def test_raw_dot(cfg):
    rng = np.random.default_rng(1)
    n = signed_codes(rng, cfg.normal_bits, 500)
    count = len(n)
    normals = np.stack([n, rng.permutation(n), rng.permutation(n)], axis=1)
    vectors = np.stack([signed_codes(rng, cfg.vector_bits, count - 7) for _ in range(3)], axis=1)
    # Worst cases of the width: all components at -2**(bits-1).
    normals[:3] = -(1 << (cfg.normal_bits - 1))
    vectors[:3] = -(1 << (cfg.vector_bits - 1))
    vectors[1] = -vectors[1] - 1
    vec3 = lambda bits: data.ArrayLayout(signed(bits), 3)  # noqa: E731
    inputs = {"n": vec3(cfg.normal_bits), "v": vec3(cfg.vector_bits)}
    packed_n = sum((normals[:, c] & ((1 << cfg.normal_bits) - 1)) << (c * cfg.normal_bits) for c in range(3))
    packed_v = sum((vectors[:, c] & ((1 << cfg.vector_bits) - 1)) << (c * cfg.vector_bits) for c in range(3))

    def build(x):
        n_view = data.View(inputs["n"], x["n"])
        v_view = data.View(inputs["v"], x["v"])
        return {"dot": stages.raw_dot(n_view, v_view)}

    got = comb_eval(build, {"n": unsigned(3 * cfg.normal_bits), "v": unsigned(3 * cfg.vector_bits)},
                    {"n": packed_n, "v": packed_v})
    assert np.array_equal(got["dot"], model.raw_dot(normals, vectors))
    assert max(abs(got["dot"])) < 1 << (cfg.dot_bits_of("specular") - 1)


def test_diffuse_intensity(cfg):
    dots = dot_values(cfg, np.random.default_rng(2), unit="diffuse")
    got = comb_eval(lambda x: {"fd": stages.diffuse_intensity(cfg, x["dot"])},
                    {"dot": signed(cfg.dot_bits_of("diffuse"))}, {"dot": dots})
    assert np.array_equal(got["fd"], model.diffuse_intensity(cfg, dots))
    assert got["fd"].max() == cfg.intensity_one


GENERATORS = [(interp, addressing) for interp in ("nearest", "linear") for addressing in ("linear", "log")]


def log_steps(cfg, rng):
    """Dot products at and beside the log scale's octave and step boundaries, and near 1.0."""
    F = cfg.dot_frac_bits
    y = np.concatenate([[1 << p for p in range(F + 1)], rng.integers(0, 1 << F, 40),
                        (1 << rng.integers(0, F + 1, 60)) + rng.integers(-3, 4, 60)])
    x = np.clip((1 << F) - y, 0, 1 << F)
    # Raw dots whose rescaled value lands on x or next to it (the rescale is monotone).
    raw = np.floor(x / (1 + 2.0 ** -(cfg.normal_bits - 1) + 2.0 ** -(cfg.vector_bits - 1))).astype(np.int64)
    return np.concatenate([raw - 1, raw, raw + 1])


@pytest.mark.parametrize("generator", GENERATORS, ids=["-".join(g) for g in GENERATORS])
def test_power_address(cfg, generator):
    interp, addressing = generator
    cfg = cfg.replace(power_interp=interp, power_addressing=addressing)
    rng = np.random.default_rng(2)
    dots = np.concatenate([dot_values(cfg, rng), log_steps(cfg, rng)])
    # pysim compiles the log scale's multiplexers slowly, once per lane: few lanes.
    got = comb_eval(lambda x: {"addr": stages.power_address(cfg, x["dot"])},
                    {"dot": signed(cfg.dot_bits_of("specular"))}, {"dot": dots}, lanes=2 if addressing == "log" else 32)
    assert np.array_equal(got["addr"], model.power_address(cfg, dots))
    assert got["addr"].max() == (cfg.power_entries - 1) << cfg.power_weight_frac
    assert got["addr"].min() == 0


@pytest.mark.parametrize("weight_bits", [1, 12])
def test_interpolate_power(cfg, weight_bits):
    cfg = cfg.replace(power_interp="linear", power_weight_bits=weight_bits)
    rng = np.random.default_rng(7)
    d, w = cfg.power_data_bits, cfg.power_weight_frac
    top = (1 << d) - 1
    corners = np.array([0, 1, cfg.power_one - 1, cfg.power_one, top])
    e0, e1, t = (a.ravel() for a in np.meshgrid(corners, corners, [0, 1, (1 << w) - 1]))
    entry = np.concatenate([e0, rng.integers(0, top + 1, 300)])
    following = np.concatenate([e1, rng.integers(0, top + 1, 300)])
    weight = np.concatenate([t, rng.integers(0, 1 << w, 300)])
    got = comb_eval(lambda x: {"fs": stages.interpolate_power(cfg, x["e"], x["f"], x["w"])},
                    {"e": unsigned(d), "f": unsigned(d), "w": unsigned(w)}, {"e": entry, "f": following, "w": weight})
    assert np.array_equal(got["fs"], model.interpolate_power(cfg, entry, following, weight))


def test_switch_off(cfg):
    rng = np.random.default_rng(5)
    top = (1 << cfg.intensity_bits) - 1
    intensity = np.concatenate([[0, 0, top, top, cfg.intensity_one], rng.integers(0, top + 1, 400)])
    off = np.concatenate([[0, 1, 0, 1, 1], rng.integers(0, 2, 400)])
    got = comb_eval(lambda x: {"out": stages.switch_off(x["i"], x["off"])},
                    {"i": unsigned(cfg.intensity_bits), "off": unsigned(1)}, {"i": intensity, "off": off})
    assert np.array_equal(got["out"], model.switch_off(intensity, off == 1))


@pytest.mark.parametrize("units", ["both", "diffuse", "specular"])
@pytest.mark.parametrize("order", ["diffuse-texture-specular", "texture-blend"])
def test_combine(cfg, units, order):
    cfg = cfg.replace(pipeline_order=order, diffuse_unit=units != "specular", specular_unit=units != "diffuse")
    rng = np.random.default_rng(4)
    top = (1 << cfg.accum_bits) - 1
    cmax = cfg.color_max
    count = 1200
    g = np.concatenate([[0, cmax, cmax, 0, 1], rng.integers(0, cmax + 1, count)])
    t = np.concatenate([[cmax, cmax, 0, 0, 1], rng.integers(0, cmax + 1, count)])
    acc_d = np.concatenate([[top, 0, top, 0, 1], rng.integers(0, top + 1, count // 2),
                            rng.integers(0, (cmax << cfg.intensity_frac_bits) // 2, count - count // 2)])
    acc_s = rng.permutation(acc_d)
    if not cfg.diffuse_unit:
        acc_d = np.zeros_like(acc_d)
    if not cfg.specular_unit:
        acc_s = np.zeros_like(acc_s)
    c = unsigned(cfg.color_bits)
    a = unsigned(cfg.accum_bits)

    def build(x):
        d = x["acc_d"] if cfg.diffuse_unit else None
        s = x["acc_s"] if cfg.specular_unit else None
        lit = stages.lit_colour(cfg, x["g"], d, s)
        return {"out": stages.final_colour(cfg, lit, x["t"], s)}

    got = comb_eval(build, {"g": c, "t": c, "acc_d": a, "acc_s": a}, {"g": g, "t": t, "acc_d": acc_d, "acc_s": acc_s})
    assert np.array_equal(got["out"], model.combine_fixed(cfg, g, t, acc_d, acc_s))


@pytest.mark.parametrize("bits", [4, 8, 12])
def test_mul_unorm_two_adder_form(bits):
    rng = np.random.default_rng(bits)
    top = (1 << bits) - 1
    a = np.concatenate([[0, top, top, 1], rng.integers(0, top + 1, 1500)])
    b = np.concatenate([[top, top, 0, 1], rng.integers(0, top + 1, 1500)])
    got = comb_eval(lambda x: {"p": stages.mul_unorm(x["a"], x["b"], bits)},
                    {"a": unsigned(bits), "b": unsigned(bits)}, {"a": a, "b": b})
    assert np.array_equal(got["p"], np.floor(a * b / top + 0.5).astype(np.int64))
