"""Light culling is lossless: the image is the same bit for bit, with fewer light cycles."""

import numpy as np
import pytest

from gbump.model.spec.bounds import fragment_error_bound
from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import decode_signed, signed_code
from gbump.model.spec.fragment import fetch_normals, fragment_stage_fixed
from gbump.model.spec.records import FragmentStream
from gbump.model.skip.cones import cull_lights, tile_cones, triangle_cones
from gbump.testbench.simulation.stimulus import random_stream


def cone_normals(rng, count, cos_theta):
    z = rng.uniform(cos_theta, 1.0)
    a = rng.uniform(0, 2 * np.pi, count)
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(a), r * np.sin(a), z], axis=1)


def coned_stream(cfg, seed):
    rng = np.random.default_rng(seed)
    fixed, floats = random_stream(cfg, 20_000, 400, seed=seed, shininess=(0.0, 1.0, 8.0, 64.0))
    t = floats.fragments["triangle"]
    tilt = rng.uniform(0.2, 1.0, 400)[t]  # cos of each triangle's largest tilt
    normals = cone_normals(rng, len(t), tilt)
    floats.fragments["normal"] = normals
    fixed.fragments["normal"] = signed_code(normals, cfg.normal_bits)
    # Light directions spread over the whole sphere, many below the horizon.
    return fixed, floats


def per_triangle_cone(cfg, stream, vectors):
    t = stream.fragments["triangle"]
    length = np.linalg.norm(vectors, axis=1)
    cos = vectors[:, 2] / length
    n = len(stream.triangles)
    cone_cos = np.ones(n)
    np.minimum.at(cone_cos, t, cos)
    cone_len = np.zeros(n)
    np.maximum.at(cone_len, t, length)
    return cone_cos, cone_len


@pytest.mark.parametrize("order", ["diffuse-texture-specular", "texture-blend"])
def test_culling_from_code_cones_is_lossless(order):
    cfg = EngineConfig(normal_source="direct", pipeline_order=order)
    fixed, _ = coned_stream(cfg, 4)
    codes = decode_signed(fetch_normals(cfg, fixed.fragments, None), cfg.normal_bits)
    cos, length = per_triangle_cone(cfg, fixed, codes)
    culled, report = cull_lights(cfg, fixed.triangles, fixed.power_tables, cos, length)
    assert report["light_slots_disabled"] > 20
    after = FragmentStream(cfg, culled, fixed.fragments, fixed.power_tables)
    assert np.array_equal(fragment_stage_fixed(after), fragment_stage_fixed(fixed))
    before_cycles = np.bitwise_count(fixed.triangles["enable"]).sum()
    assert np.bitwise_count(culled["enable"]).sum() == before_cycles - report["light_slots_disabled"]


def test_culling_from_float_cones_with_quantization_slack_is_lossless():
    cfg = EngineConfig(normal_source="direct")
    fixed, floats = coned_stream(cfg, 9)
    cos, length = per_triangle_cone(cfg, fixed, floats.fragments["normal"])
    slack = fragment_error_bound(cfg, 1.0).normal
    culled, report = cull_lights(cfg, fixed.triangles, fixed.power_tables, cos, length, slack)
    assert report["light_slots_disabled"] > 20
    after = FragmentStream(cfg, culled, fixed.fragments, fixed.power_tables)
    assert np.array_equal(fragment_stage_fixed(after), fragment_stage_fixed(fixed))


def test_a_light_with_shininess_zero_is_never_culled_by_direction():
    cfg = EngineConfig(normal_source="direct", n_lights=1)
    fixed, _ = random_stream(cfg, 100, 10, seed=1, shininess=(0.0,))
    fixed.triangles["light"] = (0, 0, -(cfg.vector_one_of("light") - 1))  # straight below the surface
    fixed.triangles["half"] = (0, 0, -(cfg.vector_one_of("half") - 1))
    fixed.triangles["enable"] = 1
    culled, report = cull_lights(cfg, fixed.triangles, fixed.power_tables, np.ones(10), np.ones(10))
    assert report["light_slots_disabled"] == 0  # 0**0 = 1 lights every normal
    fixed.power_tables[:] = 0
    culled, report = cull_lights(cfg, fixed.triangles, fixed.power_tables, np.ones(10), np.ones(10))
    assert report["light_slots_disabled"] == 10


def test_tile_and_triangle_cones_cover_the_footprint():
    normals = np.zeros((64, 64, 3))
    normals[..., 2] = 1.0
    normals[40, 10] = (0.6, 0.0, 0.8)  # one tilted texel in tile (v=5, u=1) of 8x8 tiles
    cos, length = tile_cones(normals, 8)
    assert cos.shape == (8, 8) and cos[5, 1] == pytest.approx(0.8) and cos.sum() == pytest.approx(63 + 0.8)
    # A footprint touching texel (u=10, v=40) sees the tilt; one far away does not.
    tri_cos, _ = triangle_cones(cos, length, [[9.5, 39.5], [30, 5]], [[10.2, 40.2], [33, 7]], (64, 64), 8)
    assert tri_cos[0] == pytest.approx(0.8) and tri_cos[1] == pytest.approx(1.0)
    # Wrapping around the map, and footprints too wide to gather take the whole map.
    tri_cos, _ = triangle_cones(cos, length, [[64 + 9.0, 40.0], [0, 0]], [[64 + 9.5, 40.5], [64, 64]], (64, 64), 8)
    assert tri_cos[0] == pytest.approx(0.8) and tri_cos[1] == pytest.approx(0.8)
