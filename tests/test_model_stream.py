"""Co-simulation's model render from the cache: the very stream, colours and image of a fresh render."""

import dataclasses

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import load_scene
from gbump.testbench.simulation.model_stream import model_render, scene_key


def test_a_second_render_comes_from_the_cache_unchanged(tmp_path, monkeypatch):
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    scene, cfg, size = load_scene("teapot-mexican-hat"), EngineConfig(), (40, 30)
    first, cached = model_render(scene, cfg, size, True)
    assert not cached
    again, cached = model_render(scene, cfg, size, True)
    assert cached
    fresh = render_scene(scene, cfg, "fixed", size, skip=True)
    for got in (first, again):
        assert np.array_equal(got.stream.fragments, fresh.stream.fragments)
        assert np.array_equal(got.stream.triangles, fresh.stream.triangles)
        assert np.array_equal(got.stream.power_tables, fresh.stream.power_tables)
        assert np.array_equal(got.stream.palette, fresh.stream.palette)
        assert np.array_equal(got.image, fresh.image) and np.array_equal(got.colors, fresh.colors)
        assert got.stats["stage"] == fresh.stats["stage"] and got.stats["skip"] == fresh.stats["skip"]
        assert np.array_equal(got.recompose(got.colors), fresh.image)
    assert not model_render(scene, cfg, size, False)[1]   # skipping off is another entry


def test_the_key_sees_every_part_of_the_scene():
    scene = load_scene("torus-spheres")
    light = dataclasses.replace(scene.lights[0], color=(0.9, 0.9, 0.8))
    moved = dataclasses.replace(scene, lights=(light, *scene.lights[1:]))
    assert scene_key(scene) == scene_key(load_scene("torus-spheres"))
    assert scene_key(moved) != scene_key(scene)


def test_the_stream_is_handed_on_before_the_model_colours_it(tmp_path, monkeypatch):
    from gbump.model.pipeline import render

    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    scene, cfg, size = load_scene("torus-spheres"), EngineConfig(), (24, 20)
    coloured = []
    stage = render.fixed_colors
    monkeypatch.setattr(render, "fixed_colors", lambda *a: coloured.append(True) or stage(*a))
    for cached in (False, True):
        seen, before = [], len(coloured)
        result, hit = model_render(scene, cfg, size, True, lambda stream: seen.append((stream, len(coloured))))
        assert hit == cached and len(seen) == 1
        stream, colourings_before = seen[0]
        assert stream is result.stream and colourings_before == before


def test_an_entry_gone_after_its_stream_was_read_is_rendered_again_and_the_stream_handed_on_once(tmp_path, monkeypatch):
    from gbump.testbench.simulation import model_stream

    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    scene, cfg, size = load_scene("torus-spheres"), EngineConfig(), (24, 20)
    model_render(scene, cfg, size, True)
    load = model_stream._STREAMS.load

    def stream_only(key, names=None):
        # Another process prunes the entry between the stream's read and the rest's.
        return load(key, names) if names == model_stream._STREAM_ARRAYS else None

    monkeypatch.setattr(model_stream._STREAMS, "load", stream_only)
    seen = []
    result, hit = model_render(scene, cfg, size, True, seen.append)
    assert not hit and len(seen) == 1
    assert np.array_equal(seen[0].fragments, result.stream.fragments)
    assert np.array_equal(result.image, render_scene(scene, cfg, "fixed", size, skip=True).image)
