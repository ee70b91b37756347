"""Scenes, meshes, bump maps and their errors: one line, naming the file and the key."""

import subprocess
import sys

import numpy as np
import pytest

from gbump.model.config import EngineConfig
from gbump.model.errors import SceneError
from gbump.model.pipeline.geometry import bump_frames
from gbump.model.scene.heightfield import cylinder_normals, normals_from_heights, sphere_caps
from gbump.model.image_io import write_image
from gbump.model.scene.mesh import cylinder, rectangle, sphere, teapot, torus
from gbump.model.scene.obj import parse_obj
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.scene.description import BUILTIN_SCENES, load_scene, parse_scene
from gbump.model.scene.teapot import teapot_control_points
from scene_files import scene_text

MINIMAL = scene_text("minimal")


def scene_error(tmp_path, text, name="bad.toml"):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        prepare_scene(load_scene(path), EngineConfig())
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    return message


@pytest.mark.parametrize("name", list(BUILTIN_SCENES))
def test_builtin_scenes_load_and_prepare(name):
    scene = load_scene(name)
    prepared = prepare_scene(scene, EngineConfig(normal_source="direct"))
    assert len(scene.bump_lights) >= 1 and len(prepared.geometry.triangles) > 0


@pytest.mark.parametrize("text, key", [
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\nradius = "big"'), "object[0].radius"),
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\nradius = nan'), "object[0].radius"),
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\nsegments = [8]'), "object[0].segments"),
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\nsegments = [2, 8]'), "object[0].segments"),
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\nscale = 1e300'), "object[0].scale"),
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\nscale = 1e5\nradius = 1e5'), "object[0]"),
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "cube"'), "object[0].mesh"),
    (MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\ncolour = 1'), "object[0].colour"),
    (MINIMAL.replace('direction = [0, -1, 1]', 'direction = [0, 0, 0]'), "light[0].direction"),
    (MINIMAL.replace('direction = [0, -1, 1]', 'direction = [0, inf, 1]'), "light[0].direction"),
    (MINIMAL.replace('type = "distant"', 'type = "area"'), "light[0].type"),
    (MINIMAL.replace('position = [0, -4, 0]', 'position = [0, 0, 0]'), "camera.target"),
    (MINIMAL.replace('position = [0, -4, 0]', 'position = [0, -4, 0]\nfar = 0.01'), "camera.far"),
    (MINIMAL.replace('position = [0, -4, 0]', ''), "camera.position"),
    (MINIMAL + "[object.material]\ndiffuse = [1.5, 0, 0]\n", "object[0].material.diffuse"),
    (MINIMAL + "[object.material]\nshininess = -1\n", "object[0].material.shininess"),
    (MINIMAL + "[object.bump]\npattern = \"waves\"\n", "object[0].bump.pattern"),
    (MINIMAL + "[object.bump]\npattern = \"bricks\"\ncaps = 3\n", "object[0].bump.caps"),
    (MINIMAL + "[object.bump]\nfilter = \"bilinear\"\n", "object[0].bump.filter"),   # palette mode
    (MINIMAL + "[scene]\nbackground = [0, 0]\n", "scene.background"),
])
def test_bad_keys_are_named(tmp_path, text, key):
    assert f"'{key}'" in scene_error(tmp_path, text)


def test_invalid_toml_names_the_line(tmp_path):
    message = scene_error(tmp_path, MINIMAL + "[[object]\n")
    assert "not valid TOML" in message and "line" in message


def test_more_bump_lights_than_slots(tmp_path):
    lights = "".join(f'[[light]]\ntype = "distant"\ndirection = [0, -1, {i + 1}]\n' for i in range(5))
    text = MINIMAL.replace('[[light]]\ntype = "distant"\ndirection = [0, -1, 1]\n', lights)
    message = scene_error(tmp_path, text)
    assert "'light'" in message and "5 bump lights" in message and "n_lights" in message


def test_unknown_scene_name():
    with pytest.raises(SceneError, match="unknown scene 'no-such'.*torus-spheres"):
        load_scene("no-such")


def test_cli_prints_one_line_and_exits_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(MINIMAL.replace('mesh = "sphere"', 'mesh = "sphere"\nradius = -1'))
    done = subprocess.run([sys.executable, "-m", "gbump", "render", str(path)], capture_output=True, text=True)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "object[0].radius" in lines[0] and "Traceback" not in done.stderr


# --- OBJ -----------------------------------------------------------------------------------

QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"


def test_obj_polygons_indices_and_normals():
    mesh = parse_obj(QUAD + "f 1/1/1 2/2/1 3/3/1 4/4/1\n")
    assert mesh.triangles.tolist() == [[0, 1, 2], [0, 2, 3]]
    relative = parse_obj(QUAD + "f -4/-4/-1 -3/-3/-1 -2/-2/-1 -1/-1/-1\n")
    assert np.array_equal(relative.positions[relative.triangles], mesh.positions[mesh.triangles])
    smooth = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert np.allclose(smooth.normals, [0, 0, 1]) and np.all(smooth.uvs == 0)


@pytest.mark.parametrize("text, fragment", [
    ("v 0 0 0\nv 1 0 0\nl 1 2\n", "line 3: cannot read 'l'"),
    ("v 0 0 nan\n", "line 1: 'v' has a NaN"),
    ("v 0 0\n", "line 1: 'v' needs 3 to 4"),
    (QUAD + "f 1/1 2/2 9/3\n", "line 10: face corner '9/3' names vertex 9"),
    (QUAD + "f 1 2\n", "line 10: a face needs at least 3"),
    (QUAD + "f 1/x 2/2 3/3\n", "is not an integer"),
    ("v 0 0 0\n", "has no faces"),
    (QUAD + "f 1/1 2/2 3\n", "some face corners have texture coordinates"),
])
def test_obj_errors_name_the_line(text, fragment):
    with pytest.raises(SceneError) as info:
        parse_obj(text, "m.obj")
    assert fragment in str(info.value) and str(info.value).startswith("m.obj")


def test_obj_scene_with_degenerate_triangles(tmp_path):
    # One good triangle, one with all-equal UVs, one of zero area.
    (tmp_path / "m.obj").write_text(
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 0 0 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0.5 0.5\n"
        "f 1/1 2/2 3/3\nf 1/4 3/4 4/4\nf 1/1 5/2 3/3\n")
    (tmp_path / "s.toml").write_text("[camera]\nposition = [0, 0, 4]\nup = [0, 1, 0]\n"
                                     "[[light]]\ntype = \"distant\"\ndirection = [0, 0, 1]\n"
                                     "[[object]]\nmesh = \"obj\"\nfile = \"m.obj\"\ncull = false\n")
    from gbump.model.pipeline.render import render_scene
    result = render_scene(load_scene(tmp_path / "s.toml"), EngineConfig(), "fixed", (32, 32))
    assert result.stats["zero_area"] == 1 and result.stats["degenerate_uv"] == 1
    assert result.stats["drawn"] == 2
    floats = render_scene(load_scene(tmp_path / "s.toml"), EngineConfig(), "float", (32, 32))
    assert np.all(np.isfinite(floats.image))


# --- meshes ----------------------------------------------------------------------------------

def test_teapot_data_is_the_newell_set():
    patches, v = teapot_control_points()
    assert patches.shape == (32, 16) and v.shape == (306, 3)
    assert v[:, 2].min() == 0.0 and v[:, 2].max() == 3.15 and v[:, 0].max() == 3.525
    assert len(np.unique(patches)) == 302  # four near-pole points are listed but unused
    assert patches[0, :4].tolist() == [0, 1, 2, 3] and v[3].tolist() == [0.0, -1.4, 2.4]


@pytest.mark.parametrize("mesh", [sphere(1, 16, 8), torus(1, 0.4, 24, 12), cylinder(1, 2, 12, 2),
                                  rectangle(2, 1, 2, 3), teapot(6)], ids=["sphere", "torus", "cylinder", "rectangle", "teapot"])
def test_meshes_wind_outward_with_bump_frames_on_their_normals(mesh):
    t, b, n, zero, bad_uv = bump_frames(mesh.positions, mesh.uvs, mesh.triangles)
    good = ~zero
    assert not bad_uv[good].any()
    agree = np.einsum("ij,ij->i", n[good], mesh.normals[mesh.triangles[good]].mean(axis=1)) > 0
    assert agree.mean() > 0.99
    assert np.allclose(np.einsum("ij,ij->i", t, n), 0, atol=1e-9)
    assert np.allclose(np.abs(np.einsum("ij,ij->i", np.cross(t, b), n)), 1.0)
    right_handed = np.einsum("ij,ij->i", np.cross(t[good], b[good]), n[good]) > 0
    assert right_handed.mean() > 0.99   # UVs run along Pu × Pv = outward
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1)


# --- bump maps ----------------------------------------------------------------------------------

def test_equation_2_signs_and_flat_map():
    n = normals_from_heights(sphere_caps(65, 65, caps=1, radius=0.5))
    # Right of the cap's centre (column 32) the normal leans to +u, above it (row > 32) to +v.
    assert n[32, 40, 0] > 0.1 and abs(n[32, 40, 1]) < 1e-12
    assert n[40, 32, 1] > 0.1 and n[24, 32, 1] < -0.1 and n[32, 24, 0] < -0.1
    flat = normals_from_heights(np.zeros((8, 8)))
    assert np.array_equal(flat, np.tile([0.0, 0.0, 1.0], (8, 8, 1)))


def test_cylinder_map_holds_the_facet_normals():
    n = cylinder_normals(1, 100, angle_deg=30)
    angles = np.degrees(np.arctan2(n[0, :, 0], n[0, :, 2]))
    assert np.isclose(angles[0], -15 + 0.15) and np.isclose(angles[-1], 15 - 0.15)


def _image_bump(tmp_path, keys):
    """The bump map of a scene whose bump is a 16x16 image of a raised square, with ``keys`` added."""
    heights = np.zeros((16, 16, 3))
    heights[4:12, 4:12] = 1.0
    write_image(tmp_path / "h.png", heights)
    (tmp_path / "s.toml").write_text(MINIMAL + f'[object.bump]\npattern = "image"\nfile = "h.png"\n{keys}\n')
    return prepare_scene(load_scene(tmp_path / "s.toml"), EngineConfig(normal_source="direct")).bump_maps[0]


def test_height_map_from_image(tmp_path):
    n = _image_bump(tmp_path, "depth = 0.05").values
    assert n.shape == (16, 16, 3)
    assert n[8, 8, 2] == 1.0 and n[8, 4, 0] < -0.1   # rising edge on the left leans to −u
    missing = MINIMAL + '[object.bump]\npattern = "image"\nfile = "none.png"\n'
    assert "none.png" in scene_error(tmp_path, missing)


def test_an_image_bump_is_resampled_to_its_size(tmp_path):
    assert _image_bump(tmp_path, "size = [32, 8]").values.shape == (8, 32, 3)   # size is [cols, rows]


def test_repeat_and_filters():
    from gbump.model.scene.bumpmap import BumpMap

    values = np.zeros((2, 2, 3))
    values[..., 2] = 1.0
    values[0, 1] = (1.0, 0.0, 0.0)
    near = BumpMap(values, (2.0, 1.0), "nearest")
    uv = np.array([[0.3, 0.1], [0.8, 0.1], [0.05, 0.1]])
    assert np.array_equal(near.sample(uv)[:, 0], [1.0, 1.0, 0.0])   # repeated twice along u
    linear = BumpMap(values, (1.0, 1.0), "bilinear")
    mid = linear.sample(np.array([[0.5, 0.25]]))
    assert np.allclose(np.linalg.norm(mid, axis=1), 1.0) and np.allclose(mid[0, :2] / mid[0, 0], [1, 0])


def test_parse_scene_defaults():
    scene = parse_scene(MINIMAL)
    assert scene.camera.projection == "perspective" and scene.objects[0].cull
    assert scene.objects[0].bump.pattern == "flat" and scene.ambient == (0.2, 0.2, 0.2)


def test_the_documented_example_loads():
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "scenes.md").read_text()
    example = doc.split("```toml", 1)[1].split("```", 1)[0]
    scene = parse_scene(example, "docs/scenes.md")
    assert scene.name == "two-lights" and len(scene.bump_lights) == 1 and len(scene.gouraud_lights) == 1
    prepare_scene(scene, EngineConfig())
