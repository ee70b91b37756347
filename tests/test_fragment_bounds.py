"""Fixed against float, stage by stage: within the documented bound, and the bound is reached."""

import numpy as np
import pytest

from gbump.model.spec.bounds import fragment_error_bound, power_modulus, specular_profile
from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import decode_signed, signed_code, signed_scale
from gbump.model.spec.fragment import (diffuse_intensity, dot_value, fragment_stage_fixed, fragment_stage_float,
                                  power_address, raw_dot, specular_intensity)
from gbump.model.spec.power_table import power_table
from gbump.model.spec.quantize import quantize_stream
from gbump.model.spec.records import FloatFragmentStream, fill, float_fragment_dtype, float_triangle_dtype
from gbump.testbench.simulation.stimulus import random_stream, unit

CONFIGS = [
    EngineConfig(normal_source="direct"),
    EngineConfig(normal_source="direct", normal_bits=6, vector_bits=8, light_bits=8, intensity_frac_bits=8,
                 power_addr_bits=6, power_data_bits=7),
    EngineConfig(normal_source="direct", normal_bits=16, vector_bits=16, light_bits=16, power_addr_bits=10,
                 intensity_frac_bits=14, power_data_bits=12, pipeline_order="texture-blend"),
]


def worst_case_dot_inputs(cfg, count, rng, candidates=400_000):
    """Normals whose three components all round by almost half an LSB, and
    vectors pointing against that error: the dot product's error is then
    close to |e_B| |V|, the bound's worst case."""
    normals = unit(rng.normal(size=(candidates, 3)))
    lsb = 1.0 / signed_scale(cfg.normal_bits)
    error = decode_signed(signed_code(normals, cfg.normal_bits), cfg.normal_bits) - normals
    keep = np.abs(error).min(axis=1) > 0.45 * lsb
    normals, error = normals[keep][:count], error[keep][:count]
    return normals, unit(-error)


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"nb{c.normal_bits}")
def test_dot_stage_within_bound_and_tight(cfg):
    rng = np.random.default_rng(1)
    bound = fragment_error_bound(cfg, 1.0)
    normals = unit(rng.normal(size=(200_000, 3)))
    vectors = unit(rng.normal(size=(200_000, 3)))
    worst_n, worst_v = worst_case_dot_inputs(cfg, 1000, rng)
    normals, vectors = np.vstack([normals, worst_n]), np.vstack([vectors, worst_v])
    b = signed_code(normals, cfg.normal_bits)
    v = signed_code(vectors, cfg.vector_bits)
    assert np.linalg.norm(decode_signed(b, cfg.normal_bits) - normals, axis=1).max() <= bound.normal
    dot = raw_dot(b, v)
    err = np.abs(dot_value(cfg, dot, "specular") / 2.0 ** cfg.dot_frac_bits - np.einsum("ij,ij->i", normals, vectors))
    assert err.max() <= bound.dot
    # Reached where the normal's error dominates (the default); where normal and
    # vector widths are close, both errors cannot be worst at once.
    tight = 0.85 if cfg.vector_bits - cfg.normal_bits >= 6 else 0.6
    assert err.max() >= tight * bound.dot
    # The diffuse intensity from B·L, L at light_bits.
    fd = diffuse_intensity(cfg, raw_dot(b, signed_code(vectors, cfg.light_bits))) / cfg.intensity_one
    fd_err = np.abs(fd - np.clip(np.einsum("ij,ij->i", normals, vectors), 0, 1))
    assert fd_err.max() <= bound.diffuse
    tight = 0.85 if cfg.light_bits - cfg.normal_bits >= 6 else 0.6
    assert fd_err.max() >= 0.8 * tight * bound.diffuse


GENERATORS = [dict(power_interp=i, power_addressing=a) for i in ("nearest", "linear") for a in ("linear", "log")]


@pytest.mark.parametrize("generator", GENERATORS, ids=lambda g: f"{g['power_interp']}-{g['power_addressing']}")
@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"a{c.power_addr_bits}")
@pytest.mark.parametrize("shininess", [0.0, 0.5, 1.0, 8.0, 32.0, 128.0])
def test_power_table_stage_within_bound_and_tight(cfg, generator, shininess):
    cfg = cfg.replace(**generator)
    table = power_table(cfg, shininess)[None, :]
    x = np.concatenate([np.linspace(0, 1, 100_001), 1 - np.linspace(0, 4, 4001) / cfg.power_entries,
                        np.geomspace(1e-6, 1, 20_001), 1 - np.geomspace(1e-7, 1, 20_001)])
    dot = np.floor(x * 2.0 ** cfg.dot_frac_bits).astype(np.int64)
    exact = np.minimum(dot_value(cfg, dot, "specular") / 2.0 ** cfg.dot_frac_bits, 1.0) ** shininess
    fs = specular_intensity(cfg, table, np.zeros(len(x), np.intp), power_address(cfg, dot)) / cfg.intensity_one
    err = np.abs(fs - exact)
    # With an exact dot product only the address's and the entries' roundings remain.
    bound = specular_profile(cfg, shininess, 0.0).bound.max()
    assert err.max() <= bound
    if shininess == 0:
        assert err.max() == 0.0
    else:
        assert err.max() >= bound / 1.5


def test_specular_bound_includes_the_dot_error():
    cfg = CONFIGS[0].replace(power_interp="nearest")
    b = fragment_error_bound(cfg, 32.0)
    # For the nearest entry of linear addressing the bound is the closed form.
    # For the nearest entry of linear addressing: at most the closed form of docs/numerics.md
    # (the bound reads the entries as loaded, so their actual roundings, not the worst).
    closed = 2.0 ** -cfg.power_data_bits + power_modulus(32.0, b.dot + 0.5 / (cfg.power_entries - 1))
    assert closed / 1.05 <= b.specular <= closed
    assert fragment_error_bound(cfg, 64.0).specular > b.specular
    assert fragment_error_bound(cfg.replace(power_addr_bits=10), 32.0).specular < b.specular
    assert fragment_error_bound(cfg.replace(power_interp="linear"), 32.0).specular < b.specular


INTERPOLATED = [
    EngineConfig(normal_source="direct", half_vector="interpolated"),
    EngineConfig(normal_source="direct", half_vector="interpolated", light_vector="interpolated",
                 interp_frac_bits=10, vector_bits=12),
]


# Random streams switch each unit off on a third of the fragments: the bound holds for every fragment.
SWITCHED = [EngineConfig(normal_source="direct", unit_switch=True)]


@pytest.mark.parametrize("cfg", CONFIGS + [EngineConfig()] + INTERPOLATED + SWITCHED,
                         ids=lambda c: f"{c.normal_source}-{c.pipeline_order}-{c.normal_bits}-{c.half_vector}-"
                                       f"{c.light_vector}{'-switch' if c.unit_switch else ''}")
def test_whole_stage_within_bound_on_random_streams(cfg):
    fixed, floats = random_stream(cfg, 60_000, 300, seed=3, color_max=0.6)
    out = fragment_stage_fixed(fixed)
    ref = fragment_stage_float(floats) * cfg.color_max
    shininess = floats.triangles["shininess"][floats.fragments["triangle"]]
    for s in np.unique(shininess):
        rows = shininess == s
        assert np.abs(out[rows] - ref[rows]).max() <= fragment_error_bound(cfg, s).output_lsb


def aligned_diffuse_stream(cfg, count, rng):
    """The worst case of the diffuse sum: every light slot holds the same light, the
    normal's three components all round by almost half an LSB, the light points
    against that error, each light adds under 1/n (so nothing saturates), and the
    light colour sits half an LSB under a code."""
    n, lsb = cfg.n_lights, 1.0 / signed_scale(cfg.normal_bits)
    normals = unit(rng.normal(size=(400 * count, 3)))
    error = (decode_signed(signed_code(normals, cfg.normal_bits), cfg.normal_bits) - normals) / lsb
    lights = unit(-error)
    fd = np.einsum("ij,ij->i", normals, lights)
    keep = (np.abs(error).min(axis=1) > 0.45) & (fd > 0.05) & (fd < 1.0 / n)
    normals, lights = normals[keep][:count], lights[keep][:count]
    count = len(normals)
    tri = fill("bump_state", np.zeros(count, dtype=float_triangle_dtype(cfg)), light=lights[:, None, :],
               half=(0.0, 0.0, 1.0), diffuse_color=(cfg.color_max - 0.5 - 1e-6) / cfg.color_max,
               enable=(1 << n) - 1, shininess=1.0)
    frag = np.zeros(count, dtype=float_fragment_dtype(cfg))
    frag["triangle"] = np.arange(count)
    frag["texel"] = (cfg.color_max - 1) / cfg.color_max  # a texel below 1.0 rounds
    frag["normal"] = normals
    return FloatFragmentStream(cfg, tri, frag)


def rounding_diffuse_stream(cfg, count, rng):
    """The worst case of the whole diffuse path: every light slot holds the same light, at
    any incidence, where the fixed fd errs most; each light's colour half a code below a
    small code, so that it rounds up and the fixed sum gains half an LSB per light at full
    intensity while the float sum stays far from saturation; on each triangle every
    Gouraud code and four texels below 1.0, so that the lit colour's rounding and the
    texel product's rounding each reach almost half a code the same way."""
    n, cmax = cfg.n_lights, cfg.color_max
    normals = unit(rng.normal(size=(400 * count, 3)))
    normals[:, 2] = np.abs(normals[:, 2])
    tilt = rng.choice([0.0, 0.1, 0.3, 0.6], (len(normals), 1))
    lights = unit(normals + rng.normal(size=normals.shape) * tilt)
    fd = np.clip(np.einsum("ij,ij->i", normals, lights), 0, 1)
    dot = raw_dot(signed_code(normals, cfg.normal_bits), signed_code(lights, cfg.light_bits))
    best = np.argsort(diffuse_intensity(cfg, dot) / cfg.intensity_one - fd)[:count]
    normals, lights = normals[best], lights[best]
    codes, texels = cmax + 1, np.array([cmax, cmax - 1, cmax - 2, cmax - 3])
    per = codes * len(texels)
    tri = fill("bump_state", np.zeros(count, dtype=float_triangle_dtype(cfg)), light=lights[:, None, :],
               half=(0.0, 0.0, 1.0), enable=(1 << n) - 1, shininess=1.0)
    tri["diffuse_color"] = ((rng.integers(1, 4, count) - 0.5 + 1e-6) / cmax)[:, None, None]
    frag = np.zeros(count * per, dtype=float_fragment_dtype(cfg))
    frag["triangle"] = np.repeat(np.arange(count), per)
    frag["normal"] = np.repeat(normals, per, axis=0)
    frag["gouraud"] = (np.tile(np.arange(codes), count * len(texels)) / cmax)[:, None]
    frag["texel"] = (np.tile(np.repeat(texels, codes), count) / cmax)[:, None]
    return FloatFragmentStream(cfg, tri, frag)


@pytest.mark.parametrize("widths,reached", [({}, 0.8), ({"normal_bits": 10, "intensity_frac_bits": 10, "light_bits": 14}, 1 / 1.5)],
                         ids=["default", "nb10"])
def test_whole_diffuse_path_nearly_reaches_its_bound(widths, reached):
    # nb10: 10-bit normals beside 10 intensity bits, where the normal's rounding dominates the fd
    # error; it is held to the bounds' rule (within 1.5x of the worst found), the default to more
    # (its 11-bit L rounds by up to half a code per component, which the search meets only in part).
    cfg = EngineConfig(normal_source="direct", specular_unit=False).replace(**widths)
    floats = rounding_diffuse_stream(cfg, 300, np.random.default_rng(5))
    fixed = quantize_stream(floats)
    err = np.abs(fragment_stage_fixed(fixed) - fragment_stage_float(floats) * cfg.color_max)
    bound = fragment_error_bound(cfg, 1.0).output_lsb
    assert err.max() <= bound
    # The colours' half codes (n of them at full intensity), the lit colour's and the
    # texel product's roundings line up; what is left is the fd error, which the
    # bound charges every light at once and which the wider normals make small.
    assert err.max() >= reached * bound


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"nb{c.normal_bits}-vb{c.vector_bits}")
def test_a_highlight_peak_reads_the_last_entry_and_diffuse_reaches_one(cfg):
    """±1.0 are codes: B = H = L along an axis give exactly 1.0 in both units
    (where the rescale's shortfall is under half a table step: docs/numerics.md)."""
    if 2.0 ** (-2 * (cfg.normal_bits - 1)) * (cfg.power_entries - 1) * 2 ** cfg.power_weight_frac >= 0.5:
        # Coarse normals (nb = 6): the shortfall exceeds half a weight LSB, so an
        # interpolating read falls short of the peak (docs/numerics.md); the
        # nearest entry absorbs it (under half a table step).
        cfg = cfg.replace(power_interp="nearest")
    axes = np.vstack([np.eye(3), -np.eye(3)])
    b = signed_code(axes, cfg.normal_bits)
    # The last entry with weight 0 (the address carries the weight's fraction bits).
    assert np.all(power_address(cfg, raw_dot(b, signed_code(axes, cfg.vector_bits)))
                  == (cfg.power_entries - 1) << cfg.power_weight_frac)
    assert np.all(diffuse_intensity(cfg, raw_dot(b, signed_code(axes, cfg.light_bits))) == cfg.intensity_one)
    # The whole stage: a white highlight on a black texel is white.
    floats = aligned_diffuse_stream(cfg.replace(n_lights=1), 1, np.random.default_rng(0))
    floats.triangles["light"] = (0.0, 0.0, 1.0)
    floats.triangles["half"] = (0.0, 0.0, 1.0)
    floats.triangles["diffuse_color"] = 0.0
    floats.triangles["specular_color"] = 1.0
    floats.triangles["shininess"] = 32.0
    floats.fragments["normal"] = (0.0, 0.0, 1.0)
    floats.fragments["texel"] = 0.0
    fixed = quantize_stream(floats)
    assert np.all(fragment_stage_fixed(fixed) == cfg.color_max)


def test_the_specular_profile_needs_only_the_specular_widths():
    # 4-bit normals and 18-bit H allow 14 intensity bits for B·H; the default 11-bit L would not
    # (4 + 11 - 2 = 13), but L has its own width here, and the profile reads H's alone.
    cfg = EngineConfig(normal_bits=4, vector_bits=18, light_bits=12, intensity_frac_bits=14, power_data_bits=12)
    assert 0 < fragment_error_bound(cfg, 32.0).output_lsb <= cfg.color_max
