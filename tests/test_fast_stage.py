"""The fast fragment stage is the specification, bit for bit and count for count."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gbump.model.config import EngineConfig
from gbump.model.spec.fast_stage import FAST_PATHS, fast_path_work, fragment_stage_fast, unlit_fragments
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.testbench.simulation.stress import stress_stream
from hdl_testing import code_stream

CONFIGS = [
    EngineConfig(),
    EngineConfig(normal_source="direct", skip_unperturbed=True, pipeline_order="texture-blend"),
    EngineConfig(n_lights=2, specular_unit=False, normal_source="direct"),
    EngineConfig(n_lights=3, diffuse_unit=False),
    EngineConfig(half_vector="interpolated", light_vector="interpolated", normal_source="direct"),
    EngineConfig(unit_switch=True, skip_unperturbed=True, n_lights=3),
]
SUBSETS = [paths for r in range(len(FAST_PATHS) + 1) for paths in itertools.combinations(FAST_PATHS, r)]


def shape_stream(stream, rng, dark, black):
    """Triangles with every light off and black light colours (k = 0 among them), at random."""
    cfg, tri = stream.cfg, stream.triangles
    tri["enable"][rng.random(len(tri)) < dark] = 0
    for name in ("diffuse_color", "specular_color"):
        blacked = rng.random((len(tri), cfg.n_lights)) < black
        if name in tri.dtype.names:  # the colours of the units the engine has
            tri[name][blacked] = 0
    return stream


def drawn_stream(cfg, seed, dark, black, extreme, palettes=2):
    """A code-level stream drawn from ``seed`` (a stress stream for interpolated vectors), shaped
    by :func:`shape_stream`."""
    rng = np.random.default_rng(seed)
    if "interpolated" in (cfg.half_vector, cfg.light_vector):
        stream = stress_stream(cfg, 600, 12, seed=seed)
    else:
        stream = code_stream(cfg, seed, 12, rng.integers(0, 90, 12), extreme=extreme, palettes=palettes)
    return shape_stream(stream, rng, dark, black)


@settings(max_examples=30, deadline=None)
@given(config=st.integers(0, len(CONFIGS) - 1), seed=st.integers(0, 2**16), dark=st.floats(0, 1),
       black=st.floats(0, 1), paths=st.sampled_from(SUBSETS), extreme=st.booleans())
def test_the_fast_stage_is_the_specification(config, seed, dark, black, paths, extreme):
    stream = drawn_stream(CONFIGS[config], seed, dark, black, extreme)
    expected_stats, stats = {}, {}
    expected = fragment_stage_fixed(stream, expected_stats)
    assert np.array_equal(fragment_stage_fast(stream, stats, paths), expected)
    assert stats == expected_stats
    assert np.array_equal(fragment_stage_fast(stream, None, paths), expected)


@pytest.mark.parametrize("cfg", CONFIGS[:3], ids=["default", "direct-skip", "diffuse"])
def test_the_work_left_out_is_counted_per_fragment(cfg):
    stream = shape_stream(stress_stream(cfg, 3000, 60, seed=5), np.random.default_rng(1), 0.2, 0.3)
    work = fast_path_work(stream)
    t = stream.fragments["triangle"]
    tri = stream.triangles
    blends = ~unlit_fragments(stream)
    units = [n for n, on in (("diffuse_color", cfg.diffuse_unit), ("specular_color", cfg.specular_unit)) if on]
    evaluated = black = 0
    for j in range(len(t)):   # one fragment at a time: the plain reading of each shortcut
        for i in range(cfg.n_lights):
            if blends[j] and tri["enable"][t[j]] >> i & 1:
                evaluated += len(units)
                black += sum(int(not tri[n][t[j], i].any()) for n in units)
    assert work["specification"] == len(t) * cfg.n_lights * len(units)
    assert work["enabled_only"] == work["specification"] - evaluated
    assert work["black_colour"] == black
    assert min(work["enabled_only"], work["black_colour"]) > 0


def test_an_unknown_shortcut_is_refused():
    stream = stress_stream(EngineConfig(), 10, 2)
    with pytest.raises(ValueError, match="unknown fast paths"):
        fragment_stage_fast(stream, None, ("enabled_only", "guess"))
