"""Numerical stress of values: grazing and aligned lights, shininess corners, power-table boundaries,
saturating lights, NaN and infinity, a palette of one orientation."""

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cosim_testing import DEFAULT, verilator
from gbump.__main__ import main
from gbump.model.errors import GbumpError, SceneError
from gbump.model.spec.fixedpoint import signed_code
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.image_io import write_image
from gbump.model.spec.palette import build_palette
from gbump.model.spec.power_table import power_table
from gbump.model.spec.quantize import quantize_stream
from gbump.model.scene.description import parse_scene
from gbump.testbench.simulation.stimulus import random_float_stream, unit
from gbump.testbench.simulation.width_audit import audit_stream, overflows
from hdl_testing import code_stream
from stress_testing import check_frame, write_scene

FACING = """
[camera]
projection = "orthographic"
position = [0, 0, 4]
up = [0, 1, 0]
height = 2.5
{lights}
[[object]]
mesh = "rectangle"
[object.material]
diffuse = [0.7, 0.7, 0.7]
specular = [0.8, 0.8, 0.8]
shininess = {shininess}
[object.bump]
pattern = "{pattern}"
size = [16, 16]
"""


def facing(lights, shininess=20, pattern="flat"):
    text = "".join(f'[[light]]\ntype = "distant"\ndirection = [{d}]\ncolor = [{c}, {c}, {c}]\n' for d, c in lights)
    return parse_scene(FACING.replace("{lights}", text).replace("{shininess}", str(shininess))
                       .replace("{pattern}", pattern))


def test_lights_along_the_normal_grazing_and_in_the_plane():
    along, _ = check_frame(facing([("0, 0, 1", 0.8)]))
    grazing, _ = check_frame(facing([("1, 0, 1e-7", 0.8)]))
    # The three lights off the normal meet the flat map at B·H = cos 45°: with a shininess whose power there
    # rounds to zero in every entry the read can touch (the nearest or the two interpolated, plus one), their
    # specular term is exactly zero, whatever the width of the power table's entries.
    shininess = 40
    table = np.asarray(power_table(DEFAULT, shininess))
    reach = int(np.floor(np.sqrt(0.5) * (DEFAULT.power_entries - 1) + 0.5)) + 2
    assert not np.any(table[:reach]) and np.any(table)
    both, _ = check_frame(facing([("0, 0, 1", 0.5), ("1, 0, 1e-7", 0.5), ("0, 1, 0", 0.5), ("-1, -1, 0", 0.5)],
                                 shininess))
    inside = along.image.sum(axis=2) > 0
    assert inside.sum() > 300
    assert np.all(along.image[inside] > grazing.image[inside])
    # The light along the normal meets the unperturbed normal: B·L and B·H are as large as codes get.
    stage = along.stats["stage"]
    assert stage["diffuse_clamp_zero"] == 0 and stage["specular_clamp_zero"] == 0
    # Lights in the plane add nothing to a flat map and are culled, without changing a bit.
    assert both.stats["skip"]["light_culling"]["light_slots_disabled"] >= 2 * len(both.stream.triangles)


@pytest.mark.parametrize("shininess", [0, 1, 1024])
def test_shininess_zero_one_and_the_largest(shininess):
    lights = [("0.3, 0.2, 1", 0.7), ("-0.5, 0.1, 0.8", 0.4)]
    render, _ = check_frame(facing(lights, shininess, "sphere-caps"))
    table = power_table(DEFAULT, shininess)
    if shininess == 0:
        assert np.all(table == DEFAULT.power_one)  # 0**0 = 1: a constant table of 1.0
        assert render.stats["stage"]["final_saturate"] > 0
    else:
        assert table[0] == 0 and table[-1] == DEFAULT.power_one
        assert shininess == 1 or np.count_nonzero(table) <= 2


BOUNDARY_ENTRIES = [0, 1, DEFAULT.power_one - 1, DEFAULT.power_one, DEFAULT.power_one + 1,
                    (1 << DEFAULT.power_data_bits) - 1]


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**20), entries=st.lists(st.sampled_from(BOUNDARY_ENTRIES), min_size=2, max_size=6))
def test_power_table_entries_at_their_boundaries(seed, entries):
    rng = np.random.default_rng(seed)
    stream = code_stream(DEFAULT, seed, 8, 40, extreme=True, tables=3)
    stream.power_tables = rng.choice(entries, stream.power_tables.shape)
    stream.power_tables[:, [0, -1]] = rng.choice(entries, (3, 2))   # the first and last address too
    stream.triangles["enable"] = rng.integers(1, 16, len(stream.triangles))
    result = verilator("default").run(stream)
    assert np.array_equal(result.colors, fragment_stage_fixed(stream))
    assert result.counters["colors_out"] == len(stream.fragments)
    assert overflows(audit_stream(stream)) == []


BRIGHT = """
[scene]
ambient = [{a}, {a}, {a}]
[camera]
position = [0, -4, 0.5]
{lights}
[[object]]
mesh = "sphere"
segments = [24, 12]
[object.material]
diffuse = [1, 1, 1]
specular = [1, 1, 1]
shininess = {s}
[object.bump]
pattern = "bricks"
size = [32, 32]
repeat = [4, 2]
"""

DIRECTIONS = ["0, -1, 0", "1, -1, 0.5", "-1, -1, 0.5", "0, -1, 1", "0.2, -0.3, -1"]


def bright(level, directions, shininess, ambient):
    lights = "".join(f'[[light]]\ntype = "distant"\ndirection = [{d}]\ncolor = [{level}, {level}, {level}]\n'
                     for d in directions)
    return parse_scene(BRIGHT.replace("{lights}", lights).replace("{s}", str(shininess))
                       .replace("{a}", str(ambient)))


@settings(max_examples=8, deadline=None)
@given(levels=st.lists(st.floats(0, 1), min_size=2, max_size=2),
       directions=st.lists(st.sampled_from(DIRECTIONS), min_size=1, max_size=4),
       shininess=st.sampled_from([0, 1, 8]), ambient=st.sampled_from([0.0, 0.5, 1.0]))
def test_brighter_lights_never_give_a_darker_pixel(levels, directions, shininess, ambient):
    # Every stage is monotonic in the light colour; a wrapped sum would break that.
    low, high = sorted(levels)
    dim, _ = check_frame(bright(low, directions, shininess, ambient))
    lit, _ = check_frame(bright(high, directions, shininess, ambient))
    assert np.all(lit.image >= dim.image)


def test_four_white_lights_saturate_every_stage():
    render, _ = check_frame(bright(1.0, DIRECTIONS[:4], 1, 1.0))
    stage = render.stats["stage"]
    assert stage["diffuse_saturate"] > 0 and stage["final_saturate"] > 0
    assert np.mean(render.image[render.image.sum(axis=2) > 0] == DEFAULT.color_max) > 0.5
    audit = audit_stream(render.stream)
    assert audit["acc_d"].high > 3 * (DEFAULT.intensity_one * 200)   # four large terms summed


NAN_SCENES = [
    ("camera.position", '[camera]\nposition = [nan, -4, 0]\n[[object]]\nmesh = "sphere"\n'),
    ("light[0].direction", '[camera]\nposition = [0, -4, 0]\n[[light]]\ntype = "distant"\ndirection = [inf, 0, 1]\n'
                           '[[object]]\nmesh = "sphere"\n'),
    ("object[0].material.shininess", '[camera]\nposition = [0, -4, 0]\n[[object]]\nmesh = "sphere"\n'
                                     '[object.material]\nshininess = nan\n'),
    ("object[0].translate", '[camera]\nposition = [0, -4, 0]\n[[object]]\nmesh = "sphere"\ntranslate = [0, -inf, 0]\n'),
]


@pytest.mark.parametrize("key, text", NAN_SCENES, ids=[k for k, _ in NAN_SCENES])
def test_nan_and_infinity_in_a_scene_are_refused_naming_the_key(tmp_path, capsys, key, text):
    with pytest.raises(SceneError, match=rf"bad\.toml: key '{re.escape(key)}'"):
        write_scene(tmp_path, "bad", text)
    assert main(["render", str(tmp_path / "bad.toml"), "--size", "16x16"]) == 2
    err = capsys.readouterr().err
    assert key in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_nan_and_infinity_in_meshes_images_streams_and_tables_are_refused(tmp_path):
    mesh = '[camera]\nposition = [0, -4, 0]\n[[object]]\nmesh = "obj"\nfile = "{obj}"\n'
    with pytest.raises(SceneError, match=r"nan\.obj: line 2: 'v' has a NaN or infinite value"):
        check_frame(write_scene(tmp_path, "nan", mesh, "v 0 0 0\nv nan 0 0\nv 0 0 1\nf 1 2 3\n"))
    heights = np.zeros((8, 8, 3))
    heights[3, 4, 1] = np.nan
    write_image(tmp_path / "h.exr", heights)
    image = '[camera]\nposition = [0, -4, 0]\n[[object]]\nmesh = "sphere"\n[object.bump]\npattern = "image"\nfile = "h.exr"\n'
    with pytest.raises(SceneError, match=r"h\.exr.*NaN or infinite"):
        check_frame(write_scene(tmp_path, "img", image))
    floats = random_float_stream(DEFAULT.replace(normal_source="direct"), 50, 4, seed=1)
    floats.fragments["gouraud"][17, 2] = np.inf
    with pytest.raises(GbumpError, match="fragment 17 has a NaN or infinite 'gouraud'"):
        quantize_stream(floats)
    floats = random_float_stream(DEFAULT.replace(normal_source="direct"), 50, 4, seed=1)
    floats.triangles["light"][2, 1, 0] = np.nan
    with pytest.raises(GbumpError, match="triangle 2 has a NaN or infinite 'light'"):
        quantize_stream(floats)
    with pytest.raises(GbumpError, match="shininess must be a finite number"):
        power_table(DEFAULT, float("nan"))


def test_a_palette_from_a_constant_map():
    tilted = unit([0.3, -0.1, 0.9])
    palette = build_palette(DEFAULT, np.broadcast_to(tilted, (8, 8, 3)))
    assert np.all(palette.codes == signed_code(tilted, DEFAULT.normal_bits))
    assert np.all(palette.indices == 0) and palette.max_error_deg < 1e-5
    flat = build_palette(DEFAULT, np.broadcast_to([0.0, 0.0, 1.0], (4, 4, 3)))
    assert np.all(flat.codes == (0, 0, DEFAULT.normal_one - 1))
    render, _ = check_frame(facing([("0.2, 0.1, 1", 0.8), ("0, -1, 0.3", 0.5)], 12, "flat"))
    assert np.all(render.stream.palette == (0, 0, DEFAULT.normal_one - 1))
