"""The span kernel gives the shown fragments and their attributes as the NumPy steps do, bit for bit."""

import numpy as np
import pytest

import gbump.model.pipeline.compiled_spans as compiled
from gbump.model.config import EngineConfig
from gbump.model.pipeline.color_dda import dda_colors, dda_setup
from gbump.model.pipeline.interpolate import perspective_attribute, span_edges
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.raster import Fragments, Spans, rasterize
from gbump.model.pipeline.render import scan_frame
from gbump.model.scene.description import load_scene

pytestmark = pytest.mark.skipif(compiled._KERNEL.entry() is None, reason="no C compiler: the NumPy steps run")


@pytest.mark.parametrize("name, cfg", [("teapot-mexican-hat", EngineConfig()),                  # perspective
                                       ("bench-torus", EngineConfig()),                         # orthographic
                                       ("torus-spheres", EngineConfig(color_dda_frac_bits=4))])
def test_the_kernel_is_the_numpy_steps(name, cfg):
    scan = scan_frame(prepare_scene(load_scene(name), cfg), (96, 72))
    spans, frags = rasterize(cfg, scan.setup, scan.size)
    width, height = scan.size
    rng = np.random.default_rng(1)
    # Some pixels' last writer is another piece, or none, as in a frame with overdraw.
    owner = np.full(width * height, -1, np.int32)
    owner[frags.y * width + frags.x] = np.where(rng.random(len(frags.x)) < 0.8, frags.piece, -1)
    dda = dda_setup(cfg, scan.setup, scan.corner_colors)
    edges = span_edges(scan.setup, spans)
    row, x, pix, uv, gouraud = compiled.shown_spans(scan, spans, owner, dda)
    keep = owner[frags.y * width + frags.x] == frags.piece
    shown = Fragments(*(getattr(frags, f)[keep] for f in ("row", "piece", "x", "y", "depth")))
    assert np.array_equal(row, shown.row) and np.array_equal(x, shown.x)
    assert np.array_equal(pix, shown.y * width + shown.x)
    # Bit for bit, the signs of zeros too: the kernel makes each span's values in the NumPy steps' order.
    assert uv.tobytes() == perspective_attribute(scan.setup, spans, shown, scan.corner_uv, edges).tobytes()
    assert np.array_equal(gouraud, dda_colors(cfg, scan.setup, spans, shown, dda))
    assert 0 < len(row) < len(frags.x)


def test_no_span_and_no_shown_fragment():
    cfg = EngineConfig()
    scan = scan_frame(prepare_scene(load_scene("torus-spheres"), cfg), (32, 24))
    dda = dda_setup(cfg, scan.setup, scan.corner_colors)
    spans, _ = rasterize(cfg, scan.setup, scan.size)
    nobody = np.full(32 * 24, -1, np.int32)
    for part in (Spans(*(getattr(spans, f)[:0] for f in ("piece", "y", "x0", "x1"))), spans):
        row, x, pix, uv, gouraud = compiled.shown_spans(scan, part, nobody, dda)
        assert len(row) == len(x) == len(pix) == 0 and uv.shape == (0, 2) and gouraud.shape == (0, 3)
