"""Properties of the fixed fragment stage that hold for every input the RTL can receive."""

import numpy as np
from hypothesis import given, settings, strategies as st

from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import mul_unorm
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.records import FragmentStream, fill, fragment_dtype, triangle_dtype

configs = st.builds(
    EngineConfig,
    n_lights=st.integers(1, 4),
    normal_source=st.sampled_from(["direct", "palette"]),
    palette_index_bits=st.integers(1, 4),
    normal_bits=st.integers(6, 12),
    vector_bits=st.integers(8, 16),
    power_addr_bits=st.integers(3, 8),
    color_bits=st.integers(4, 10),
    pipeline_order=st.sampled_from(["diffuse-texture-specular", "texture-blend"]),
    skip_unperturbed=st.booleans(),
    intensity_frac_bits=st.just(8), power_data_bits=st.just(6),
)


def any_codes_stream(cfg, seed, fragments=64, extreme=False):
    """Arbitrary codes in every field, across each field's whole range (not only what
    the geometry stage would send): normals down to -2**(nb-1)."""
    rng = np.random.default_rng(seed)
    n, t = cfg.n_lights, 4
    lo_v, hi_v = -(1 << (cfg.vector_bits - 1)), (1 << (cfg.vector_bits - 1)) - 1
    lo_n, hi_n = -(1 << (cfg.normal_bits - 1)), (1 << (cfg.normal_bits - 1)) - 1
    tri = np.zeros(t, dtype=triangle_dtype(cfg))
    tri["light"] = rng.integers(lo_v, hi_v + 1, (t, n, 3))
    tri["half"] = rng.integers(lo_v, hi_v + 1, (t, n, 3))
    top = cfg.color_max
    tri["diffuse_color"] = top if extreme else rng.integers(0, top + 1, (t, n, 3))
    tri["specular_color"] = top if extreme else rng.integers(0, top + 1, (t, n, 3))
    tri["enable"] = rng.integers(0, 1 << n, t)
    tri["power_table"] = rng.integers(0, 2, t)
    tables = rng.integers(0, 1 << cfg.power_data_bits, (2, cfg.power_entries))
    frag = np.zeros(fragments, dtype=fragment_dtype(cfg))
    frag["triangle"] = np.sort(rng.integers(0, t, fragments))
    frag["gouraud"] = rng.integers(0, top + 1, (fragments, 3))
    frag["texel"] = rng.integers(0, top + 1, (fragments, 3))
    normals = rng.integers(lo_n, hi_n + 1, (fragments, 3))
    normals[::5] = (0, 0, hi_n)
    fill("fragment", frag, normal=normals, index=rng.integers(0, cfg.palette_entries, fragments))
    palette = rng.integers(lo_n, hi_n + 1, (cfg.palette_entries, 3))
    palette[0] = (0, 0, hi_n)
    return FragmentStream(cfg, tri, frag, tables, palette if cfg.normal_source == "palette" else None)


@settings(max_examples=60, deadline=None)
@given(cfg=configs, seed=st.integers(0, 2**32 - 1), extreme=st.booleans())
def test_outputs_never_wrap(cfg, seed, extreme):
    stream = any_codes_stream(cfg, seed, extreme=extreme)
    out = fragment_stage_fixed(stream).astype(np.int64)
    assert out.min() >= 0 and out.max() <= cfg.color_max
    # Saturation instead of wrapping: adding light can only push towards white.
    brighter = any_codes_stream(cfg, seed, extreme=True)
    brighter.fragments["texel"] = cfg.color_max
    assert np.all(fragment_stage_fixed(brighter) >= brighter.fragments["gouraud"])


@settings(max_examples=60, deadline=None)
@given(cfg=configs, seed=st.integers(0, 2**32 - 1), light=st.integers(0, 3), channel=st.integers(0, 2),
       gain=st.integers(1, 200))
def test_monotonic_in_light_intensity(cfg, seed, light, channel, gain):
    light %= cfg.n_lights
    stream = any_codes_stream(cfg, seed)
    before = fragment_stage_fixed(stream).astype(np.int64)
    for field in ("diffuse_color", "specular_color"):
        c = stream.triangles[field][:, light, channel].astype(np.int64)
        stream.triangles[field][:, light, channel] = np.minimum(c + gain, cfg.color_max)
    after = fragment_stage_fixed(stream).astype(np.int64)
    assert np.all(after >= before)


@settings(max_examples=60, deadline=None)
@given(cfg=configs, seed=st.integers(0, 2**32 - 1))
def test_zero_lights_give_gouraud_times_texture(cfg, seed):
    stream = any_codes_stream(cfg, seed)
    stream.triangles["enable"] = 0
    expected = mul_unorm(stream.fragments["gouraud"], stream.fragments["texel"], cfg.color_bits)
    assert np.array_equal(fragment_stage_fixed(stream), expected)


@settings(max_examples=60, deadline=None)
@given(cfg=configs, seed=st.integers(0, 2**32 - 1))
def test_unperturbed_skip_changes_exactly_the_unperturbed_fragments(cfg, seed):
    stream = any_codes_stream(cfg, seed)
    with_skip = FragmentStream(cfg.replace(skip_unperturbed=True), stream.triangles, stream.fragments,
                               stream.power_tables, stream.palette)
    without = FragmentStream(cfg.replace(skip_unperturbed=False), stream.triangles, stream.fragments,
                             stream.power_tables, stream.palette)
    a, b = fragment_stage_fixed(with_skip), fragment_stage_fixed(without)
    if cfg.normal_source == "palette":
        normals = stream.palette[stream.fragments["index"]]
    else:
        normals = stream.fragments["normal"]
    flat = np.all(normals == (0, 0, cfg.normal_one - 1), axis=1)
    assert np.array_equal(a[~flat], b[~flat])
    plain = mul_unorm(stream.fragments["gouraud"], stream.fragments["texel"], cfg.color_bits)
    assert np.array_equal(a[flat], plain[flat])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_triangles_select_their_palette(seed):
    cfg = EngineConfig(normal_source="palette", palette_index_bits=3, n_lights=2)
    stream = any_codes_stream(cfg, seed)
    rng = np.random.default_rng(seed)
    second = rng.integers(-(cfg.normal_one - 1), cfg.normal_one, stream.palette.shape)
    stream.triangles["palette"] = rng.integers(0, 2, len(stream.triangles))
    both = FragmentStream(cfg, stream.triangles, stream.fragments, stream.power_tables,
                          np.stack([stream.palette, second]))
    out = fragment_stage_fixed(both)
    uses_second = stream.triangles["palette"][stream.fragments["triangle"]] == 1
    single = stream.triangles.copy()
    single["palette"] = 0
    only_first = fragment_stage_fixed(FragmentStream(cfg, single, stream.fragments, stream.power_tables, stream.palette))
    only_second = fragment_stage_fixed(FragmentStream(cfg, single, stream.fragments, stream.power_tables, second))
    assert np.array_equal(out[~uses_second], only_first[~uses_second])
    assert np.array_equal(out[uses_second], only_second[uses_second])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), which=st.sampled_from(["half", "light", "both"]))
def test_interpolating_equal_vertex_vectors_is_the_constant_engine(seed, which):
    base = EngineConfig(normal_source="direct", n_lights=2, interp_frac_bits=12)
    cfg = base.replace(half_vector="interpolated" if which != "light" else "constant",
                       light_vector="interpolated" if which != "half" else "constant")
    stream = any_codes_stream(base, seed)
    tri = np.zeros(len(stream.triangles), dtype=triangle_dtype(cfg))
    frag = np.zeros(len(stream.fragments), dtype=fragment_dtype(cfg))
    fill("bump_state", tri, **{name: stream.triangles[name] for name in stream.triangles.dtype.names})
    fill("fragment", frag, **{name: stream.fragments[name] for name in stream.fragments.dtype.names})
    for name in ("light", "half"):
        if name + "_vertex" in tri.dtype.names:
            assert name not in tri.dtype.names  # the vertex vectors replace the triangle's one
            tri[name + "_vertex"] = stream.triangles[name][:, :, None, :]
    rng = np.random.default_rng(seed)
    w0 = rng.integers(0, 4097, len(frag))
    w1 = rng.integers(0, 4097 - w0)
    frag["bary"] = np.stack([w0, w1, 4096 - w0 - w1], axis=1)
    interpolated = FragmentStream(cfg, tri, frag, stream.power_tables)
    assert np.array_equal(fragment_stage_fixed(interpolated), fragment_stage_fixed(stream))
