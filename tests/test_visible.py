"""Shading only the visible fragments, batch by batch, gives the full stream's image bit for bit."""

import numpy as np
import pytest

import gbump.model.pipeline.raster as raster
import gbump.model.pipeline.visible as visible
from gbump.model.config import EngineConfig
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import build_frame, render_frame
from gbump.model.pipeline.visible import render_visible
from gbump.model.scene.builtin import BUILTIN_SCENES
from gbump.model.scene.description import load_scene
from stress_testing import obj_text, write_scene

SIZE = (48, 36)
KEYS = ("triangles", "drawn", "culled", "clipped_out", "zero_area", "zero_area_window", "degenerate_uv",
        "fragments", "dda_max_steps")


def _check(prepared, size=SIZE):
    frame = build_frame(prepared, size=size)
    for skip in (False, True):
        whole = render_frame(frame, "fixed", skip)
        part = render_visible(prepared, size, skip)
        assert np.array_equal(part.image, whole.image)
        assert {k: part.stats[k] for k in KEYS} == {k: whole.stats[k] for k in KEYS}
        assert part.stats["skip"]["light_culling"] == whole.stats["skip"]["light_culling"]
        assert part.stats["skip"]["triangles"] == whole.stats["skip"]["triangles"]
        assert np.array_equal(part.recompose(part.colors), whole.image)
        # Exactly the last writer of each written pixel is shaded.
        pix = whole.stream.fragments["y"].astype(np.int64) * size[0] + whole.stream.fragments["x"]
        assert part.stats["shaded"] == len(np.unique(pix))
    return part


@pytest.mark.parametrize("name", sorted(BUILTIN_SCENES))
def test_every_builtin_scene(name):
    _check(prepare_scene(load_scene(name), EngineConfig()))


@pytest.mark.parametrize("cfg", [EngineConfig(normal_source="direct", light_vector="interpolated"),
                                 EngineConfig(half_vector="interpolated")])
def test_other_configurations(cfg):
    _check(prepare_scene(load_scene("teapot-mexican-hat"), cfg))


@pytest.mark.parametrize("seed", range(4))
def test_random_overlapping_triangles(tmp_path, seed):
    # Triangles in random depth order over one another: most fragments of the stream are overdrawn.
    rng = np.random.default_rng(seed)
    count = 40
    positions = rng.uniform(-1.2, 1.2, (count * 3, 3)) * [1, 1, 0.6]
    uvs = rng.uniform(0, 1, (count * 3, 2)).tolist()
    scene = write_scene(tmp_path, f"soup{seed}", """
[camera]
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
[[light]]
type = "distant"
direction = [0.3, 0.4, 1.0]
[[object]]
mesh = "obj"
file = "{obj}"
cull = false
material = {specular = [0.6, 0.6, 0.6], shininess = 16}
bump = {pattern = "sphere-caps"}
""", obj_text(positions.tolist(), uvs))
    part = _check(prepare_scene(scene, EngineConfig()))
    assert part.stats["shaded"] < part.stats["fragments"]


def test_batches_and_row_splits(monkeypatch):
    # Batches of a few pixels split every piece into rows: the same image and counts.
    prepared = prepare_scene(load_scene("torus-spheres"), EngineConfig())
    whole = render_visible(prepared, SIZE, True)
    monkeypatch.setattr(raster, "_BATCH_AREA", 7)
    split = render_visible(prepared, SIZE, True)
    assert np.array_equal(split.image, whole.image)
    assert split.stats["skip"] == whole.stats["skip"]
    assert split.stats["fragments"] == whole.stats["fragments"]


@pytest.mark.parametrize("pixels", [1, 50])
def test_shading_parts_of_a_few_spans(monkeypatch, pixels):
    # Shading parts cut between spans (one span each, or a few): the same image, counts and colours.
    prepared = prepare_scene(load_scene("teapot-mexican-hat"), EngineConfig())
    whole = render_visible(prepared, SIZE, True)
    monkeypatch.setattr(visible, "_SHADE_PIXELS", pixels)
    split = render_visible(prepared, SIZE, True)
    assert np.array_equal(split.image, whole.image) and np.array_equal(split.colors, whole.colors)
    assert split.stats["skip"] == whole.stats["skip"] and split.stats["shaded"] == whole.stats["shaded"]


@pytest.mark.parametrize("jobs", [1, 3])
def test_row_bands_on_any_number_of_threads(jobs):
    # One band per thread: the same image, colours in stream order, counts and skip report.
    from gbump.model.pipeline import workers
    prepared = prepare_scene(load_scene("teapot-mexican-hat"), EngineConfig())
    whole = render_visible(prepared, SIZE, True)
    try:
        workers.set_jobs(jobs)
        banded = render_visible(prepared, SIZE, True)
    finally:
        workers.set_jobs(None)
    assert np.array_equal(banded.image, whole.image) and np.array_equal(banded.colors, whole.colors)
    assert all(np.array_equal(a, b) for a, b in zip(banded.xy, whole.xy))
    assert banded.stats == whole.stats


def test_row_bands_share_the_candidate_pixels():
    frame = build_frame(prepare_scene(load_scene("torus-spheres"), EngineConfig()), size=(64, 48))
    for count in (1, 2, 5, 100):
        bands = raster.row_bands(frame.setup, 48, count)
        assert bands[0][0] == 0 and bands[-1][1] == 48
        assert all(a < b for a, b in bands) and all(b == c for (_, b), (c, _) in zip(bands, bands[1:]))
        assert len(bands) <= min(count, 48)
