"""The surveyed bump engines (model/engines): conventions, costs, the comparison and the CLI."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gbump.model.config import EngineConfig
from gbump.model.engines import ENGINE_NAMES, ENGINES, GOURAUD, FragmentAttributes, render_engine
from gbump.model.engines.compare import compare_engines, format_table, ops_breakdown, ops_table
from gbump.model.engines.d3d6 import coordinate_derivative, map_coordinate
from gbump.model.engines.gouraud import gouraud_ops
from gbump.model.engines.ops import OpCount
from gbump.model.engines.visa_quaternion import frame_quaternions, quaternion_axes
from gbump.model.metrics import compare_images
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import build_frame, render_frame
from gbump.model.scene.description import load_scene, parse_scene
from scene_files import scene_text

SIZE = (64, 48)

# A tilted flat rectangle seen by an orthographic camera: every engine's frame, light and
# half vectors are exact here (orthonormal Pu, Pv, one normal, one view vector), so any
# per-pixel engine must give the ideal rendering; a sign or axis slip would not.
FLAT = scene_text("flat-rectangle")


@pytest.fixture(scope="module")
def flat_frame():
    return build_frame(parse_scene(FLAT), EngineConfig(normal_source="direct"), SIZE)


@pytest.fixture(scope="module")
def torus_frame():
    return build_frame(load_scene("torus-spheres"), EngineConfig(), SIZE)


@pytest.mark.parametrize("name", [n for n in ENGINES if n != "d3d6"])
def test_per_pixel_engines_are_exact_on_a_flat_orthographic_patch(flat_frame, name):
    ideal = render_frame(flat_frame, "ideal")
    result = render_engine(flat_frame, name)
    assert result.mode == name
    assert np.abs(result.colors - ideal.colors).max() < 1e-9
    # The bump map really perturbs: with the unperturbed normal the image would differ.
    assert np.ptp(FragmentAttributes(flat_frame).bump[:, 0]) > 0.5


def test_environment_map_engine_is_close_only_for_small_bumps(flat_frame):
    ideal = render_frame(flat_frame, "ideal")
    bumpy = compare_images(render_engine(flat_frame, "d3d6").image, ideal.image)
    smooth_frame = build_frame(parse_scene(FLAT.replace('pattern = "sphere-caps"', 'pattern = "flat"')
                                           .replace("caps = 2\nradius = 0.4\ndepth = 0.4\n", "")),
                               EngineConfig(normal_source="direct"), SIZE)
    smooth = compare_images(render_engine(smooth_frame, "d3d6").image, render_frame(smooth_frame, "ideal").image)
    # Without bumps only the map's resolution and bilinear filter remain; steep bumps add
    # the error of a linear perturbation of the map coordinate.
    assert smooth["max_abs_lsb"] < 1.0
    assert bumpy["mean_abs_lsb"] > 4 * smooth["mean_abs_lsb"] and bumpy["max_abs_lsb"] > 5


def test_engines_on_a_curved_surface(torus_frame):
    ideal = render_frame(torus_frame, "ideal")
    attrs = FragmentAttributes(torus_frame)
    errors = {}
    for name in ENGINES:
        result = render_engine(torus_frame, name, attrs)
        assert result.image.shape == (SIZE[1], SIZE[0], 3)
        assert result.colors.min() >= 0 and result.colors.max() <= 1
        errors[name] = compare_images(result.image, ideal.image)["mean_abs_lsb"]
    fixed = render_frame(torus_frame, "fixed")
    gouraud = compare_images(fixed.image, ideal.image, fixed.color_max)["mean_abs_lsb"]
    # The per-pixel frames follow the ideal closely; a frame per triangle (Visa+) jumps at
    # edges, the quaternions cure it; the environment map and the Gouraud engine trade quality for cost.
    for name in ("blinn", "texram", "visa-quaternion", "sgi", "harmony"):
        assert errors[name] < 0.1, name
    assert errors["visa"] > 5 * errors["visa-quaternion"]
    assert errors["d3d6"] > errors["visa"] and gouraud > errors["visa"]


def test_registry_and_costs():
    assert ENGINE_NAMES == (GOURAUD, *ENGINES) and all(name == e.name for name, e in ENGINES.items())
    paper = gouraud_ops(EngineConfig())
    assert paper.per_fragment == OpCount(mul=3, lookup=1)
    assert paper.per_light == OpCount(mul=14, lookup=1)
    assert gouraud_ops(EngineConfig(normal_source="direct")).per_fragment.lookup == 0
    interpolated = gouraud_ops(EngineConfig(half_vector="interpolated", light_vector="interpolated"))
    assert interpolated.per_light.mul == paper.per_light.mul + 18 and interpolated.per_fragment.interp == 2
    for engine in ENGINES.values():
        ops = engine.ops
        assert ops.total(3) == ops.per_fragment + ops.per_light * 3
        if engine.name == "d3d6":
            assert ops.per_light == OpCount()     # every light is in the map
        else:
            # Per-pixel lighting normalizes something per fragment or per light; the Gouraud engine does not.
            assert ops.total(1).sqrt >= 1 and ops.total(1).div >= 1
    assert paper.total(4).sqrt == 0 and paper.total(4).div == 0


def test_ops_table_in_the_docs_is_the_registry():
    from pathlib import Path

    docs = (Path(__file__).resolve().parents[1] / "docs" / "engines.md").read_text()
    assert ops_table() in docs and ops_breakdown() in docs


def test_quaternions_round_trip():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(200, 3))
    t = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(t, rng.normal(size=(200, 3)))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    n = np.cross(t, b)
    for got, want in zip(quaternion_axes(frame_quaternions(t, b, n)), (t, b, n)):
        assert np.abs(got - want).max() < 1e-12


def test_sphere_map_coordinate_and_its_derivative():
    rng = np.random.default_rng(3)
    n = rng.normal(size=(100, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n = n[n[:, 2] > -0.9]
    axis = np.cross(n, rng.normal(size=n.shape))
    c = map_coordinate(n)
    assert np.all(np.linalg.norm(c, axis=1) <= 1)
    eps = 1e-6
    moved = n + eps * axis
    numeric = (map_coordinate(moved / np.linalg.norm(moved, axis=1, keepdims=True)) - c) / eps
    assert np.abs(numeric - coordinate_derivative(n, axis)).max() < 1e-4


def test_unknown_engine():
    frame = build_frame(parse_scene(FLAT), EngineConfig(normal_source="direct"), (8, 8))
    with pytest.raises(ValueError, match="engine must be one of"):
        render_engine(frame, "phong")


def test_comparison_table():
    prepared = prepare_scene(load_scene("flat-artifact"), EngineConfig(normal_source="direct"))
    comparison = compare_engines(prepared, (48, 36), ["blinn", "d3d6"])
    names = [row.name for row in comparison.rows]
    assert names == ["gouraud (fixed)", "gouraud (float)", "blinn", "d3d6"]
    table = format_table(comparison)
    assert table.count("\n| ") == 5 and "| blinn |" in table
    data = comparison.as_dict()
    assert data["bump_lights"] == 1
    assert data["engines"][2]["total"] == ENGINES["blinn"].ops.total(1).as_dict()
    with pytest.raises(ValueError):
        compare_engines(prepared, (8, 8), ["nope"])


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "gbump", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_render_engine(tmp_path):
    out = tmp_path / "harmony.png"
    p = _cli("render", "flat-artifact", "--engine", "harmony", "--size", "40x30", "--compare", "float",
             "--json", "-o", str(out))
    assert p.returncode == 0, p.stderr
    report = json.loads(p.stdout)
    assert report["engine"] == "harmony" and report["mode"] == "harmony"
    assert "bound_lsb" not in report["compare"] and out.is_file()


def test_cli_compare(tmp_path):
    p = _cli("compare", "flat-artifact", "--size", "40x30", "--engines", "sgi,visa", "-o", str(tmp_path / "c"))
    assert p.returncode == 0, p.stderr
    assert "| sgi |" in p.stdout and "| gouraud (fixed) |" in p.stdout
    files = {f.name for f in (tmp_path / "c").iterdir()}
    assert {"compare.md", "compare.json", "ideal.png", "sgi.png", "sgi-error.png", "gouraud-fixed.png"} <= files
    bad = _cli("compare", "flat-artifact", "--engines", "phong")
    assert bad.returncode == 2 and "--engines" in bad.stderr
