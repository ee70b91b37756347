"""Skipping is lossless: every built-in scene, model and RTL, the same image with skipping on and off."""

import json

import numpy as np
import pytest

from cosim_testing import CONFIGS, verilator
from gbump.__main__ import main
from gbump.model.scene.builtin import BUILTIN_SCENES
from gbump.model.config import EngineConfig
from gbump.model.skip.frame import cone_tile, light_cycles, map_cones
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import build_frame, render_frame
from gbump.model.scene.description import load_scene, parse_scene
from scene_files import scene_text

SIZE = (48, 36)


def frames_both_ways(scene, cfg, size=SIZE):
    frame = build_frame(prepare_scene(scene, cfg), size=size)
    return render_frame(frame, "fixed", skip=True), render_frame(frame, "fixed")


def rtl_image(name, render):
    result = verilator(name).run(render.stream)
    assert result.counters["colors_out"] == result.counters["fragments_in"] == len(render.stream.fragments)
    return render.recompose(result.colors), result.cycles


@pytest.mark.parametrize("engine", ["default", "minimal"])
def test_every_builtin_scene_is_the_same_with_and_without_skipping(engine):
    cfg = CONFIGS[engine]
    disabled = 0
    for name in BUILTIN_SCENES:
        scene = load_scene(name)
        if len(scene.bump_lights) > cfg.n_lights:
            continue  # the one-slot engine takes the single-light scenes
        on, off = frames_both_ways(scene, cfg)
        assert np.array_equal(on.image, off.image), name
        image_on, cycles_on = rtl_image(engine, on)
        image_off, cycles_off = rtl_image(engine, off)
        assert np.array_equal(image_on, on.image) and np.array_equal(image_off, off.image), name
        saved = on.stats["skip"]["light_culling"]["light_cycles_saved"]
        assert cycles_off - cycles_on == saved >= 0, name
        disabled += on.stats["skip"]["light_culling"]["light_slots_disabled"]
    assert disabled > 0  # the skip did something somewhere, or the test proves nothing


BACK_LIGHT = scene_text("back-light")


@pytest.mark.parametrize("source, bump_filter", [("palette", "nearest"), ("direct", "nearest"),
                                                 ("direct", "bilinear")])
def test_a_light_behind_the_object_is_culled_and_costs_no_cycle(source, bump_filter):
    cfg = EngineConfig(normal_source=source)
    scene = parse_scene(BACK_LIGHT.replace("{filter}", bump_filter))
    on, off = frames_both_ways(scene, cfg, (64, 48))
    assert np.array_equal(on.image, off.image)
    report = on.stats["skip"]["light_culling"]
    assert report["light_cycles"] < 0.75 * report["light_cycles_before"]
    assert light_cycles(on.stream) == report["light_cycles"]
    if source == "palette":
        image, cycles = rtl_image("default", on)
        assert np.array_equal(image, on.image)
        assert cycles == rtl_image("default", off)[1] - report["light_cycles_saved"]


def test_an_unperturbed_map_under_skip_unperturbed_disables_every_light():
    cfg = CONFIGS["minimal"]   # direct normals, unperturbed skip
    on, off = frames_both_ways(load_scene("flat-artifact"), cfg)
    report = on.stats["skip"]
    assert np.all(on.stream.triangles["enable"] == 0)
    assert report["light_culling"]["triangles_dark"] == len(on.stream.triangles)
    assert report["unperturbed"]["fragments"] == len(on.stream.fragments)
    assert np.array_equal(rtl_image("minimal", on)[0], off.image)


def test_cones_follow_the_palette_codes_and_tiles_divide_the_map():
    assert cone_tile(256, 256) == 16 and cone_tile(64, 1) == 1 and cone_tile(48, 40) == 8 and cone_tile(3, 5) == 1
    cfg = EngineConfig(skip_unperturbed=True)
    prepared = prepare_scene(load_scene("torus-spheres"), cfg)
    cones = map_cones(prepared, 0)
    assert cones.tile == 16 and cones.cos.shape == (16, 16)
    palette = prepared.palettes[0]
    codes = palette.codes[prepared.palette_indices[0]].reshape(256, 256, 3) / cfg.normal_one
    tile = codes[:16, :16].reshape(-1, 3)
    flat = np.all(palette.codes[prepared.palette_indices[0]].reshape(256, 256, 3)[:16, :16].reshape(-1, 3)
                  == (0, 0, cfg.normal_one - 1), axis=1)
    tilt = tile[~flat, 2] / np.linalg.norm(tile[~flat], axis=1)
    assert cones.cos[0, 0] == pytest.approx(tilt.min()) and map_cones(prepared, 0) is cones


def test_triangles_off_the_screen_are_counted_before_any_fragment_work():
    scene = parse_scene(scene_text("offscreen-sphere"))
    on, _ = frames_both_ways(scene, EngineConfig())
    counts = on.stats["skip"]["triangles"]
    assert counts["offscreen"] > 0 and counts["drawn"] > 0
    assert counts["drawn"] == len(on.stream.triangles)


def test_render_and_cosim_report_what_was_skipped(capsys):
    verilator("default")
    args = ["teapot-mexican-hat", "--size", "48x36", "--json"]
    assert main(["render", *args]) == 0
    skipped = json.loads(capsys.readouterr().out)["skip"]
    assert main(["render", *args, "--no-skip"]) == 0
    plain = json.loads(capsys.readouterr().out)["skip"]
    assert skipped["enabled"] and not plain["enabled"]
    assert skipped["light_culling"]["light_slots_disabled"] > 0
    assert skipped["light_culling"]["light_cycles"] < plain["light_culling"]["light_cycles"]
    assert plain["light_culling"]["light_cycles_saved"] == 0
    assert main(["cosim", *args, "--stall", "0"]) == 0
    on = json.loads(capsys.readouterr().out)
    assert main(["cosim", *args, "--stall", "0", "--no-skip"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert on["equal"] and off["equal"] and on["skip"]["enabled"] and not off["skip"]["enabled"]
    assert off["cycles"] - on["cycles"] == on["skip"]["light_culling"]["light_cycles_saved"] > 0
