"""Whole frames: the fixed engine against its float twin, the stream contract, the CLI."""

import json
import subprocess
import sys
from importlib.resources import files

import numpy as np
import pytest

from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.frame_bounds import frame_error_bound, shininess_warning
from gbump.model.image_io import WRITTEN_ALWAYS, read_image
from gbump.model.errors import GbumpError
from gbump.model.metrics import compare_images, coverage_mask, error_image
from gbump.model.spec.records import check_stream
from gbump.model.spec.fixedpoint import unorm_code
from gbump.model.pipeline.render import build_frame, compose, put_rows, render_frame, render_scene
from gbump.model.scene.description import load_scene, parse_scene
from scene_files import scene_text

SIZE = (96, 72)
CONFIGS = {
    "palette": EngineConfig(),
    "direct": EngineConfig(normal_source="direct"),
    "classic-skip": EngineConfig(normal_source="direct", pipeline_order="texture-blend", skip_unperturbed=True),
    "narrow": EngineConfig(normal_source="direct", normal_bits=8, vector_bits=10, intensity_frac_bits=8,
                           power_addr_bits=6, power_data_bits=8, color_dda_frac_bits=6),
    "interpolated": EngineConfig(half_vector="interpolated", light_vector="interpolated"),
}
SCENES = ["torus-spheres", "sphere-bricks", "cylinder-smooth", "teapot-mexican-hat", "flat-artifact",
          "checker-highlights"]


@pytest.mark.parametrize("config", list(CONFIGS))
@pytest.mark.parametrize("name", SCENES)
def test_fixed_within_documented_bound_of_float(name, config):
    cfg = CONFIGS[config]
    scene = load_scene(name)
    frame = build_frame(scene, cfg, SIZE)
    fixed, floats = render_frame(frame, "fixed"), render_frame(frame, "float")
    error = np.abs(fixed.image.astype(np.float64) - floats.image * cfg.color_max)
    bound = frame_error_bound(cfg, scene, frame.stats["dda_max_steps"])
    assert error.max() <= bound
    # The two renderings really differ (quantization shows), and the frame is not empty.
    assert error.max() > 0 and frame.stats["fragments"] > 500


def test_stream_rebuilds_the_image():
    result = render_scene(load_scene("teapot-mexican-hat"), EngineConfig(), "fixed", SIZE)
    stream = result.stream
    check_stream(stream)
    frags = stream.fragments
    assert frags["x"].min() >= 0 and frags["x"].max() < SIZE[0] and frags["y"].max() < SIZE[1]
    assert np.array_equal(fragment_stage_fixed(stream), result.colors)
    assert np.array_equal(result.recompose(fragment_stage_fixed(stream)), result.image)
    other = np.zeros_like(result.colors)
    rebuilt = result.recompose(other)
    covered = np.zeros(SIZE[::-1], bool)
    covered[frags["y"], frags["x"]] = True
    assert np.all(rebuilt[covered] == 0) and np.array_equal(rebuilt[~covered], result.image[~covered])


@pytest.mark.parametrize("dtype", [np.uint16, np.float64, np.int64])
def test_put_rows_writes_what_indexing_writes(dtype):
    rng = np.random.default_rng(7)
    for pixels, count, width in ((1, 1, 3), (1000, 0, 3), (1000, 999, 3), (4096, 1500, 4)):
        image = rng.integers(0, 4000, (pixels, width)).astype(dtype)
        rows = rng.integers(0, 4000, (count, width)).astype(dtype)
        if dtype == np.float64 and count:
            rows.flat[:3] = (-0.0, np.nan, np.inf)    # written bit for bit
        index = rng.permutation(pixels)[:count]
        expected = image.copy()
        expected[index] = rows
        put_rows(image, index, np.asfortranarray(rows))   # rows of any layout
        assert image.tobytes() == expected.tobytes()


def test_depth_is_early_and_in_order():
    scene = load_scene("teapot-mexican-hat")
    frame = build_frame(scene, EngineConfig(), SIZE)
    f = frame.fragments
    pix = f.y * SIZE[0] + f.x
    order = np.lexsort((np.arange(len(pix)), pix))
    same = pix[order][1:] == pix[order][:-1]
    # Every later fragment at a pixel is strictly nearer than the one before it.
    assert np.all(f.depth[order][1:][same] < f.depth[order][:-1][same])
    assert same.any()   # the teapot overlaps itself (spout, handle)


def test_compose_last_write_wins():
    image = compose((3, 2), [0, 1, 0, 2], [0, 0, 0, 1], np.array([[1], [2], [3], [4]]) * np.ones(3, int), [9, 9, 9])
    assert image[:, :, 0].tolist() == [[3, 2, 9], [9, 9, 4]]


def test_palettes_per_bump_map():
    text = scene_text("two-palettes")
    cfg = EngineConfig()
    scene = parse_scene(text)
    result = render_scene(scene, cfg, "fixed", SIZE)
    stream = result.stream
    assert stream.palettes.shape == (2, cfg.palette_entries, 3)
    assert set(np.unique(stream.triangles["palette"])) == {0, 1}
    frame = build_frame(scene, cfg, SIZE)
    error = np.abs(render_frame(frame, "fixed").image - render_frame(frame, "float").image * cfg.color_max)
    assert error.max() <= frame_error_bound(cfg, scene, frame.stats["dda_max_steps"])


def test_specular_free_material_and_k_factors():
    text = scene_text("k-factors")
    cfg = EngineConfig(normal_source="direct")
    scene = parse_scene(text)
    frame = build_frame(scene, cfg, SIZE)
    fixed = render_frame(frame, "fixed")
    assert np.all(fixed.stream.triangles["specular_color"] == 0)
    # k = 0.5 is folded into the (white) light's diffuse colour, rounded once at colour precision.
    assert np.all(fixed.stream.triangles["diffuse_color"][:, 0] == unorm_code(0.5 * np.array([0.6, 0.4, 0.2]),
                                                                               cfg.color_max))
    floats = render_frame(frame, "float")
    error = np.abs(fixed.image - floats.image * cfg.color_max)
    assert error.max() <= frame_error_bound(cfg, scene, frame.stats["dda_max_steps"])


def test_k_rounds_once_in_the_folded_colour_by_up_to_half_a_code():
    # A k that puts k · 0.6 just below the half code 100.5 / 255: the folded red rounds down by
    # almost half a code, the colour term the bound charges (no k term of its own), and no more.
    cfg = EngineConfig(normal_source="direct")
    k = (100.5 - 1e-6) / (0.6 * cfg.color_max)
    scene = parse_scene(scene_text("k-factors").replace("k = 0.5", f"k = {k!r}"))
    frame = build_frame(scene, cfg, SIZE)
    fixed, floats = render_frame(frame, "fixed"), render_frame(frame, "float")
    folded = floats.float_stream.triangles["diffuse_color"][:, 0]
    assert np.allclose(folded, k * np.array([0.6, 0.4, 0.2]), rtol=0, atol=1e-15)
    rounding = np.abs(fixed.stream.triangles["diffuse_color"][:, 0] - folded * cfg.color_max)
    assert 0.4999 < rounding.max() <= 0.5
    error = np.abs(fixed.image - floats.image * cfg.color_max)
    assert error.max() <= frame_error_bound(cfg, scene, frame.stats["dda_max_steps"])


def test_metrics():
    a = np.zeros((4, 4, 3))
    b = a.copy()
    b[0, 0, 0] = 2 / 255
    m = compare_images(a, b)
    assert m["differing_pixels"] == 1 and np.isclose(m["max_abs_lsb"], 2)
    assert np.isclose(m["mean_abs_lsb"], 2 / 48)
    assert np.isclose(m["psnr_db"], 10 * np.log10(48 / (2 / 255) ** 2))
    assert compare_images(a, a)["psnr_db"] == float("inf")
    codes = np.full((4, 4, 3), 255, np.uint16)
    assert compare_images(codes, np.ones((4, 4, 3)), 255)["max_abs_lsb"] == 0
    assert error_image(a, b, gain=8)[0, 0, 0] == pytest.approx(16 / 255)
    # Over the covered pixels only: the error is no longer diluted by the equal background.
    covered = coverage_mask(a.shape, ([0, 1], [0, 0]))
    c = compare_images(a, b, covered=covered)["covered"]
    assert c["pixels"] == 2 and np.isclose(c["max_abs_lsb"], 2) and np.isclose(c["mean_abs_lsb"], 2 / 6)
    assert np.isclose(c["psnr_db"], 10 * np.log10(6 / (2 / 255) ** 2))
    with pytest.raises(GbumpError, match="coverage mask of shape"):
        compare_images(a, b, covered=np.ones((2, 2), bool))
    # Equal codes take a shortcut, with the figures of the float comparison.
    codes = np.arange(48, dtype=np.uint16).reshape(4, 4, 3)
    assert compare_images(codes, codes.copy(), 47, 47, covered) == compare_images(codes / 47, codes / 47, covered=covered)
    nothing = np.zeros((4, 4), bool)
    assert compare_images(codes, codes.copy(), 47, 47, nothing) == compare_images(codes / 47, codes / 47, covered=nothing)
    with pytest.raises(GbumpError, match="coverage mask of shape"):
        compare_images(codes, codes, 47, 47, covered=np.ones((2, 2), bool))


def test_a_shininess_the_table_cannot_represent_warns_once_naming_the_material(tmp_path):
    scene = tmp_path / "shiny.toml"
    text = (files("gbump.model.scene") / "data" / "cylinder-smooth.toml").read_text()
    scene.write_text(text.replace("shininess = 40", "shininess = 400"))
    done = subprocess.run([sys.executable, "-m", "gbump", "render", str(scene), "--size", "16x16"],
                          capture_output=True, text=True)
    assert done.returncode == 0
    lines = [line for line in done.stderr.splitlines() if "warning" in line]
    assert len(lines) == 1 and "object[0]: material shininess 400" in lines[0] and "LSB" in lines[0]
    assert shininess_warning(EngineConfig(), load_scene("cylinder-smooth")) is None


def test_cli_render_json_and_image(tmp_path):
    out = tmp_path / "frame.png"
    done = subprocess.run([sys.executable, "-m", "gbump", "render", "flat-artifact", "--size", "64x48",
                           "-o", str(out), "--compare", "float", "--json"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["fragments"] > 0 and report["triangles"]["culled"] > 0
    assert report["compare"]["max_abs_lsb"] <= report["compare"]["bound_lsb"]
    covered = report["compare"]["covered"]
    assert 0 < covered["pixels"] < report["compare"]["pixels"]
    assert covered["max_abs_lsb"] == report["compare"]["max_abs_lsb"]
    assert covered["mean_abs_lsb"] >= report["compare"]["mean_abs_lsb"]
    assert set(report["seconds"]) >= {"geometry", "raster", "fragment", "frame"}
    image = read_image(out)
    assert image.shape == (48, 64, 3) and image.max() > 0.2


_LOADED = """
import sys
from gbump.__main__ import main
code = main(["render", "flat-artifact", "--size", "32x24", "--json"])
print(" ".join(sorted(sys.modules)), file=sys.stderr)
sys.exit(code)
"""


def test_a_render_loads_only_what_it_needs():
    done = subprocess.run([sys.executable, "-c", _LOADED], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    loaded = done.stderr.split()
    # The RTL, the testbench, the plots, the surveyed engines and (without -o) the image library.
    unneeded = ("amaranth", "matplotlib", "optuna", "rich", "cocotb", "gbump.hdl", "gbump.testbench",
                "gbump.model.engines.base", "gbump.model.engines.blinn", "gbump.model.engines.attributes",
                "OpenImageIO")
    assert not [name for name in loaded if name.startswith(unneeded)]
    assert json.loads(done.stdout)["fragments"] > 0


def test_cli_writes_exr_and_error_image(tmp_path):
    done = subprocess.run([sys.executable, "-m", "gbump", "render", "sphere-bricks", "--size", "48x36",
                           "--mode", "float", "-o", str(tmp_path / "f.exr"), "--compare", "ideal",
                           "--error-image", str(tmp_path / "e.png")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "PSNR" in done.stdout
    assert read_image(tmp_path / "f.exr").shape == (36, 48, 3)
    assert read_image(tmp_path / "e.png").max() > 0


def test_two_halves_give_one_result(monkeypatch):
    import gbump.model.pipeline.render as render

    frame = build_frame(load_scene("torus-spheres"), EngineConfig(), SIZE)
    whole = render_frame(frame, "fixed")
    monkeypatch.setattr(render, "_PARALLEL_FRAGMENTS", 100)
    split = render_frame(frame, "fixed")
    assert np.array_equal(whole.image, split.image)
    assert whole.stats["stage"] == split.stats["stage"] and split.stats["stage"]["fragments"] > 100


@pytest.mark.parametrize("name, color_max, dtype", [
    ("a.png", 255, np.int64), ("b.png", 1023, np.int64), ("c.tif", None, None), ("d.exr", None, None),
    ("e.png", 255, np.uint16), ("f.png", 100, np.int16), ("g.tif", 4095, np.int32)])
def test_an_image_written_a_few_rows_at_a_time_is_the_whole_conversion(tmp_path, monkeypatch, name, color_max,
                                                                         dtype):
    import OpenImageIO as oiio
    from gbump.model import image_io

    rng = np.random.default_rng(7)
    image = rng.integers(0, color_max + 1, (37, 11, 3)).astype(dtype) if color_max else rng.random((37, 11, 3))
    if color_max and color_max != 1023:
        # Codes beyond either end convert as the end (signed codes below 0, any code above the maximum).
        image[0, :4, 0] = [color_max + 1, np.iinfo(dtype).max, np.iinfo(dtype).min, 0]
    monkeypatch.setattr(image_io, "_CONVERT_PIXELS", 50)   # blocks of 4 rows
    image_io.write_image(tmp_path / name, image, color_max)
    pixels = image_io.to_float(image, color_max)
    whole = {".png": np.floor(np.clip(pixels, 0, 1) * 255 + 0.5), ".tif": np.floor(np.clip(pixels, 0, 1) * 65535 + 0.5),
             ".exr": pixels.astype(np.float32)}[(tmp_path / name).suffix]
    if color_max == 1023:
        whole = np.floor(np.clip(pixels, 0, 1) * 65535 + 0.5)
    inp = oiio.ImageInput.open(str(tmp_path / name))
    back = inp.read_image(format=inp.spec().format)
    inp.close()
    assert np.array_equal(np.asarray(back).reshape(image.shape), whole)


@pytest.mark.parametrize("suffix", sorted(WRITTEN_ALWAYS))
def test_the_installed_openimageio_writes_every_format_checked_without_it(tmp_path, suffix):
    # check_image_output passes these suffixes without loading OpenImageIO: the library must write each.
    import OpenImageIO as oiio
    from gbump.model import image_io

    image_io.write_image(tmp_path / f"a{suffix}", np.full((5, 7, 3), 0.5))
    assert oiio.ImageInput.open(str(tmp_path / f"a{suffix}")) is not None


def test_an_unknown_image_suffix_is_refused_before_the_work(tmp_path):
    from gbump.model import image_io

    with pytest.raises(GbumpError, match="cannot write this image format"):
        image_io.check_image_output(tmp_path / "a.notaformat")
