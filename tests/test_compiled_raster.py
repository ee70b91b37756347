"""The raster kernel rasterizes a band as NumPy's batches do: the same depth buffer, last
writers, fragments per triangle and DDA walk, and every span that can show."""

import numpy as np
import pytest

import gbump.model.pipeline.compiled_raster as compiled
import gbump.model.pipeline.visible as visible
from gbump.model.config import EngineConfig
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.raster import row_bands
from gbump.model.pipeline.render import scan_frame
from gbump.model.scene.description import BUILTIN_SCENES, load_scene

pytestmark = pytest.mark.skipif(compiled._KERNEL.entry() is None, reason="no C compiler: NumPy's batches run")


def _spans(batches):
    spans = [np.stack([b.piece, b.y, b.x0, b.x1], axis=1) for b in batches]
    return np.concatenate(spans) if spans else np.zeros((0, 4), np.int64)


def _both(scan):
    kernel = visible._last_writers(scan, None, lambda: None, True)
    numpy = visible._last_writers(scan, None, lambda: None, False)
    return kernel, numpy


@pytest.mark.parametrize("name", sorted(BUILTIN_SCENES))
@pytest.mark.parametrize("size, cfg", [((96, 72), EngineConfig()),
                                       ((61, 47), EngineConfig(depth_bits=32, subpixel_bits=2))])
def test_the_kernel_is_numpys_batches(name, size, cfg):
    scan = scan_frame(prepare_scene(load_scene(name), cfg), size)
    kernel, numpy = _both(scan)
    zbuf, owner, per_source, steps, batches, _ = kernel
    assert zbuf.dtype == numpy[0].dtype and np.array_equal(zbuf, numpy[0])
    assert np.array_equal(owner, numpy[1]) and np.array_equal(per_source, numpy[2]) and steps == numpy[3]
    # The kernel's spans are NumPy's spans that hold a passing fragment; every shown pixel is in one.
    ours, theirs = _spans(batches), _spans(numpy[4])
    assert set(map(tuple, ours)) <= set(map(tuple, theirs))
    width = size[0]
    shown = {(int(owner[p]), p // width) for p in np.flatnonzero(owner >= 0)}
    assert shown <= {(int(p), int(y)) for p, y, _, _ in ours}
    assert per_source.sum() > 0


@pytest.mark.parametrize("bands", [1, 2, 3, 5])
def test_the_bands_add_up_to_the_frame(bands, monkeypatch):
    # A later piece in one band overdraws an earlier one; each band's kernel sees its rows alone.
    scan = scan_frame(prepare_scene(load_scene("teapot-mexican-hat"), EngineConfig()), (80, 64))
    monkeypatch.setattr(visible, "row_bands", lambda setup, height, count: row_bands(setup, height, bands))
    kernel, numpy = _both(scan)
    for ours, theirs in zip(kernel[:3], numpy[:3]):
        assert np.array_equal(ours, theirs)
    assert kernel[3] == numpy[3]


def test_a_frame_with_the_kernel_is_the_frame_without(monkeypatch):
    prepared = prepare_scene(load_scene("bench-torus"), EngineConfig())
    kernel = visible.render_visible(prepared, (160, 120), skip=True)
    monkeypatch.setattr(visible, "raster_band", lambda *args: None)
    numpy = visible.render_visible(prepared, (160, 120), skip=True)
    assert np.array_equal(kernel.image, numpy.image)
    assert np.array_equal(kernel.colors, numpy.colors) and all(np.array_equal(a, b) for a, b in zip(kernel.xy, numpy.xy))
    assert kernel.stats == numpy.stats


def test_an_equal_depth_fails_the_early_test():
    # Two copies of one rectangle: every fragment of the second meets its twin's depth exactly.
    from gbump.model.scene.description import parse_scene
    from scene_files import scene_text

    text = scene_text("rectangle")
    obj = text[text.index("[[object]]"):]
    scene = parse_scene(text + "\n" + obj.replace("[0.5, 0.6, 0.7]", "[0.1, 0.9, 0.1]"), "twins.toml")
    scan = scan_frame(prepare_scene(scene, EngineConfig()), (40, 40))
    kernel, numpy = _both(scan)
    for ours, theirs in zip(kernel[:3], numpy[:3]):
        assert np.array_equal(ours, theirs)
    shown = kernel[1][kernel[1] >= 0]
    objects = scan.prepared.geometry.triangle_object[scan.setup.source[shown]]
    assert len(shown) > 100 and np.all(objects == 0)
