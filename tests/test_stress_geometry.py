"""Numerical stress of geometry: degenerate, far, huge, tiny and clipped triangles, odd UVs and normals.

Each frame goes through every check of ``stress_testing.check_frame``: model
and RTL equal bit for bit, skipping lossless, every fragment out exactly
once, nothing wrapped, the error within the documented bound.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gbump.model.errors import SceneError
from stress_testing import check_frame, obj_text, write_scene
from scene_files import scene_text

SCENE = scene_text("obj-three-lights")

QUAD = [(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, -1), (1, 0, 1), (-1, 0, 1)]
QUAD_UV = [(0, 0), (1, 0), (1, 1), (0, 0), (1, 1), (0, 1)]


def test_degenerate_and_sliver_triangles(tmp_path):
    positions = QUAD + [
        (-0.5, 0, 0), (0, 0, 0), (0.5, 0, 0),                 # collinear: zero area
        (-1.5, -0.1, -0.9), (1.5, -0.1, -0.9), (-1.5, -0.1, -0.8999),  # a needle across the frame
        (0.2, -0.2, 0.2), (0.2001, -0.2, 0.2), (0.2, -0.2, 0.2001),    # far below one pixel
        (0.3, -0.3, 0.3), (0.3, -0.3, 0.3), (0.3, -0.3, 0.3),          # one point three times
    ]
    uvs = QUAD_UV + [(0.1, 0.2), (0.4, 0.5), (0.7, 0.9)] * 4
    scene = write_scene(tmp_path, "slivers", SCENE, obj_text(positions, uvs))
    render, frame = check_frame(scene)
    assert frame.stats["zero_area"] >= 2 and render.stats["fragments"] > 200


def test_triangles_far_outside_the_viewport_and_through_the_near_plane(tmp_path):
    positions = [
        (-50, -50, -1), (50, -50, -1), (50, 50, -1),          # a floor under and behind the camera
        (-50, -50, -1), (50, 50, -1), (-50, 50, -1),
        (9e5, 10, 0), (9e5 + 1, 10, 0), (9e5, 10, 1),         # far outside, beyond the guard band
        (12, 10, -1), (13, 10, -1), (12, 10, 1),              # outside the view, inside the guard band
    ]
    uvs = [(0, 0), (40, 0), (40, 40), (0, 0), (40, 40), (0, 40)] + [(0, 0), (1, 0), (0, 1)] * 2
    scene = write_scene(tmp_path, "far", SCENE, obj_text(positions, uvs))
    render, frame = check_frame(scene)
    assert frame.setup.clipped.any(), "the floor crosses the near plane and must be cut"
    assert frame.stats["clipped_out"] >= 1 and render.stats["skip"]["triangles"]["offscreen"] >= 1
    assert render.stats["fragments"] > 100


SPHERE = """
[camera]
position = [0, {d}, {h}]
near = {near}
far = {far}
[[light]]
type = "distant"
direction = [0.4, -1, 0.7]
[[light]]
type = "distant"
direction = [0, 1, 0.3]
color = [0.6, 0.6, 0.2]
[[object]]
mesh = "sphere"
segments = [24, 12]
scale = {s}
translate = [{t}, 0, 0]
[object.material]
specular = [0.5, 0.5, 0.5]
shininess = 20
[object.bump]
pattern = "bricks"
size = [32, 32]
repeat = [4, 2]
"""


def _sphere(tmp_path, name, s):
    values = {"d": -4 * s, "h": 1 * s, "near": 0.1 * s, "far": 10 * s, "s": s, "t": 0.25 * s}
    text = SPHERE
    for key, value in values.items():
        text = text.replace("{" + key + "}", repr(float(value)))
    return write_scene(tmp_path, name, text)


def test_huge_and_tiny_coordinates_give_the_same_image(tmp_path):
    # Powers of two scale every coordinate exactly, so the projection sees the same numbers.
    unit, _ = check_frame(_sphere(tmp_path, "unit", 1.0))
    huge, _ = check_frame(_sphere(tmp_path, "huge", 2.0 ** 16))
    tiny, _ = check_frame(_sphere(tmp_path, "tiny", 2.0 ** -14))
    assert unit.stats["fragments"] > 100
    assert np.array_equal(unit.image, huge.image) and np.array_equal(unit.image, tiny.image)


def test_degenerate_repeated_and_huge_uvs(tmp_path):
    uvs = [(0.5, 0.5)] * 3 + [(0.2, 0.2), (0.2, 0.2), (0.9, 0.1)] + [(1e5 + 0.3, -1e5), (1e5 + 2.3, -1e5), (1e5, 3 - 1e5)]
    positions = QUAD[:3] + [(-1, -0.1, -1), (1, -0.1, 1), (-1, -0.1, 1)] + [(-1, -0.2, 0), (0, -0.2, 0), (0, -0.2, 1)]
    scene = write_scene(tmp_path, "uvs", SCENE, obj_text(positions, uvs))
    render, frame = check_frame(scene)
    assert render.stats["degenerate_uv"] >= 2 and render.stats["fragments"] > 100


def test_a_zero_normal_is_refused_and_a_long_one_is_normalized(tmp_path):
    normals = [(0, -1, 0)] * 6
    bad = obj_text(QUAD, QUAD_UV, normals[:5] + [(0, 0, 0)])
    with pytest.raises(SceneError, match=r"zero\.obj: line \d+: 'vn' is too short to give a direction"):
        check_frame(write_scene(tmp_path, "zero", SCENE, bad))
    unit, _ = check_frame(write_scene(tmp_path, "unit", SCENE, obj_text(QUAD, QUAD_UV, normals)))
    long, _ = check_frame(write_scene(tmp_path, "long", SCENE, obj_text(QUAD, QUAD_UV, [(0, -7.5, 0)] * 6)))
    tilted, _ = check_frame(write_scene(tmp_path, "tilted", SCENE, obj_text(QUAD, QUAD_UV, [(0.3, -2, 0.1)] * 6)))
    assert np.array_equal(unit.image, long.image)
    assert not np.array_equal(unit.image, tilted.image)  # the normals do reach the Gouraud colour (bump = false)


coordinate = st.one_of(st.floats(-3, 3), st.floats(-2e5, 2e5), st.floats(-1e-4, 1e-4),
                       st.sampled_from([0.0, 1.0, -1.0]))


@st.composite
def meshes(draw):
    count = draw(st.integers(1, 4))
    centre = np.array([draw(st.floats(-1, 1)), draw(st.floats(-2, 2)), draw(st.floats(-1, 1))])
    positions, uvs = [], []
    for _ in range(3 * count):
        offset = np.array([draw(coordinate), draw(coordinate), draw(coordinate)])
        positions.append(tuple(float(v) for v in centre + offset))
        uvs.append(draw(st.sampled_from([(0.0, 0.0), (0.5, 0.5)])) if draw(st.booleans())
                   else (draw(st.floats(-10, 10)), draw(st.floats(-10, 10))))
    normals = [tuple(draw(st.sampled_from([-3.0, -1.0, 0.2, 1.0, 5.0])) for _ in range(3))
               for _ in range(3 * count)]
    return positions, uvs, normals


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mesh=meshes(), shininess=st.sampled_from([0, 1, 7.5, 128, 1024]),
       direction=st.sampled_from(["0, -1, 0", "0, 1, 0", "1, 0, 0", "0.001, -1, 0", "0.3, -1, 0.6"]),
       pattern=st.sampled_from(["flat", "sphere-caps", "bricks"]))
def test_random_triangles_anywhere(tmp_path_factory, mesh, shininess, direction, pattern):
    positions, uvs, normals = mesh
    text = (SCENE.replace("shininess = 16", f"shininess = {shininess}")
            .replace("direction = [0.3, -1, 0.6]", f"direction = [{direction}]")
            .replace('pattern = "sphere-caps"', f'pattern = "{pattern}"'))
    scene = write_scene(tmp_path_factory.mktemp("random"), "random", text, obj_text(positions, uvs, normals))
    check_frame(scene, size=(24, 18))
