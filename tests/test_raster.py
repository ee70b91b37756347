"""The rasterizer: coverage rule, clipping, culling, early depth, DDA and perspective."""

import numpy as np
import pytest

from gbump.model.spec.bounds import dda_error_bound
from gbump.model.pipeline.color_dda import dda_colors, dda_setup
from gbump.model.config import EngineConfig
from gbump.model.pipeline.interpolate import linear_attribute
from gbump.model.pipeline.raster import coverage, rasterize, setup_triangles

CFG = EngineConfig()


def ortho_clip(points_px, size, z=0.0):
    """Window pixel positions (N, 2) → clip coordinates of an identity orthographic view."""
    w, h = size
    p = np.asarray(points_px, dtype=np.float64)
    zs = np.broadcast_to(z, len(p))
    return np.stack([p[:, 0] / w * 2 - 1, 1 - p[:, 1] / h * 2, zs, np.ones(len(p))], 1)


def front(tri):
    """Reorder each triangle (pixel coordinates, y down) to the front-facing winding."""
    tri = np.array(tri)
    return tri if _area(tri) > 0 else tri[[0, 2, 1]]


def _area(t):
    return (t[2, 0] - t[0, 0]) * (t[1, 1] - t[0, 1]) - (t[1, 0] - t[0, 0]) * (t[2, 1] - t[0, 1])


def run(points, triangles, size, cull=True, cfg=CFG, z=0.0):
    stats = {}
    clip = ortho_clip(points, size, z)
    setup = setup_triangles(cfg, clip, np.asarray(triangles), np.full(len(triangles), cull), size, stats)
    return setup, stats


def covered_counts(points, triangles, size, cfg=CFG):
    setup, _ = run(points, triangles, size, cfg=cfg)
    _, x, y = coverage(cfg, setup, size)
    counts = np.zeros(size[::-1], int)
    np.add.at(counts, (y, x), 1)
    return counts


def test_pixel_centres_on_edges_follow_top_left_rule():
    # A 4x4 square whose edges pass exactly through pixel centres (x.5).
    pts = [(0.5, 0.5), (4.5, 0.5), (4.5, 4.5), (0.5, 4.5)]
    tris = [front([pts[0], pts[1], pts[2]]), front([pts[0], pts[2], pts[3]])]
    points = np.concatenate(tris)
    counts = covered_counts(points, np.arange(6).reshape(2, 3), (8, 8))
    expected = np.zeros((8, 8), int)
    expected[0:4, 0:4] = 1   # left and top edges in, right and bottom edges out
    assert np.array_equal(counts, expected)


def _jittered_grid(n, size, rng, snap):
    """A grid mesh over the whole viewport with jittered interior vertices (sub-pixel positions)."""
    w, h = size
    u, v = np.meshgrid(np.linspace(0, w, n + 1), np.linspace(0, h, n + 1), indexing="ij")
    p = np.stack([u.ravel(), v.ravel()], 1)
    interior = (p[:, 0] > 0) & (p[:, 0] < w) & (p[:, 1] > 0) & (p[:, 1] < h)
    p[interior] += rng.uniform(-0.3, 0.3, (interior.sum(), 2)) * (w / n)
    p = np.round(p * snap) / snap
    tris = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
            for t in ((a, b, c), (a, c, d)):
                tris.append(t if _area(p[list(t)]) > 0 else (t[0], t[2], t[1]))
    return p, np.array(tris)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_shared_edges_drawn_once_without_gaps(seed):
    rng = np.random.default_rng(seed)
    size = (37, 29)
    # Snap to half pixels too, so that many vertices and edges hit pixel centres exactly.
    points, tris = _jittered_grid(7, size, rng, snap=2 if seed == 0 else 16)
    counts = covered_counts(points, tris, size)
    assert counts.min() == 1 and counts.max() == 1


def test_spans_equal_brute_force_edge_test():
    rng = np.random.default_rng(5)
    size = (40, 30)
    cfg = EngineConfig(subpixel_bits=2)
    for _ in range(60):
        tri = front(np.round(rng.uniform(-5, 45, (3, 2)) * 2) / 2)
        if _area(tri) == 0:
            continue
        setup, _ = run(tri, [[0, 1, 2]], size, cfg=cfg)
        _, x, y = coverage(cfg, setup, size)
        got = np.zeros(size[::-1], bool)
        got[y, x] = True
        assert len(x) == got.sum()  # never twice
        # Brute force: every pixel centre against the three edges and their biases.
        yy, xx = np.mgrid[0:size[1], 0:size[0]]
        xc, yc = (2 * xx + 1) * setup.half, (2 * yy + 1) * setup.half
        inside = np.ones(size[::-1], bool)
        for k in range(3):
            f = setup.edge_a[0, k] * xc + setup.edge_b[0, k] * yc + setup.edge_c[0, k]
            inside &= f >= setup.bias[0, k]
        assert np.array_equal(got, inside)


def test_back_faces_are_culled_or_drawn_reversed():
    tri = front([(1, 1), (9, 2), (3, 8)])
    back = tri[[0, 2, 1]]
    setup, stats = run(back, [[0, 1, 2]], (12, 12), cull=True)
    assert stats["culled"] == 1 and len(setup.source) == 0
    drawn, _ = run(back, [[0, 1, 2]], (12, 12), cull=False)
    reference, _ = run(tri, [[0, 1, 2]], (12, 12))
    a = coverage(CFG, drawn, (12, 12))
    b = coverage(CFG, reference, (12, 12))
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2]) and len(a[1]) > 10


def test_zero_area_triangle_is_counted_and_skipped():
    setup, stats = run([(1, 1), (5, 5), (3, 3)], [[0, 1, 2]], (8, 8))
    assert stats["zero_area_window"] == 1 and len(setup.source) == 0


def _perspective_clip(points, near=0.1, far=10.0):
    """Eye-space points (looking down −z) → OpenGL perspective clip coordinates (fov 90°)."""
    p = np.asarray(points, dtype=np.float64)
    a, b = -(far + near) / (far - near), -2 * far * near / (far - near)
    return np.stack([p[:, 0], p[:, 1], a * p[:, 2] + b, -p[:, 2]], 1)


def test_near_plane_clipping_gives_finite_pieces_in_order():
    # Triangle 0 crosses the near plane, triangle 1 lies behind the eye, triangle 2 is in front.
    pts = [(-1, -1, -2), (1, -1, -2), (0, 1, 1.0),
           (-1, -1, 2), (1, -1, 2), (0, 1, 3),
           (-0.5, -0.5, -3), (0.5, -0.5, -3), (0, 0.5, -3)]
    clip = _perspective_clip(pts)
    stats = {}
    size = (64, 64)
    setup = setup_triangles(CFG, clip, np.arange(9).reshape(3, 3), np.ones(3, bool), size, stats)
    assert stats["clipped_out"] == 1
    assert set(setup.source.tolist()) == {0, 2}
    assert np.all(np.diff(setup.source) >= 0)
    assert np.all(np.isfinite(setup.w)) and np.all(setup.w > 0)
    spans, frags = rasterize(CFG, setup, size)
    assert len(frags.x) > 0 and frags.x.min() >= 0 and frags.x.max() < 64
    assert np.all(np.diff(setup.source[frags.piece]) >= 0)


def test_early_depth_test_keeps_stream_order():
    size = (16, 16)
    quad = [(0, 0), (16, 0), (16, 16), (0, 16)]
    pts = np.array([quad[0], quad[1], quad[2], quad[0], quad[2], quad[3]], float)
    tris = np.array([front(pts[:3]), front(pts[3:])])
    flat = tris.reshape(-1, 2)
    for first_z, second_z, second_passes in ((0.5, -0.5, True), (-0.5, 0.5, False)):
        z = np.array([first_z] * 6 + [second_z] * 6)
        clip = ortho_clip(np.concatenate([flat, flat]), size, z)
        setup = setup_triangles(CFG, clip, np.arange(12).reshape(4, 3), np.ones(4, bool), size, {})
        _, frags = rasterize(CFG, setup, size)
        later = setup.source[frags.piece] >= 2
        assert np.count_nonzero(~later) == 256
        assert np.count_nonzero(later) == (256 if second_passes else 0)


def test_color_dda_within_its_bound():
    rng = np.random.default_rng(3)
    size = (120, 90)
    for bits in (4, 8, 12):
        cfg = EngineConfig(color_dda_frac_bits=bits)
        tri = front(rng.uniform(0, 120, (3, 2)))
        setup, _ = run(tri, [[0, 1, 2]], size, cfg=cfg)
        spans, frags = rasterize(cfg, setup, size)
        colors = rng.uniform(0, 1, (1, 3, 3))
        codes = dda_colors(cfg, setup, spans, frags, dda_setup(cfg, setup, colors))
        exact = linear_attribute(setup, spans, frags, colors) * cfg.color_max
        steps = int(((frags.x - setup.px0[0]) + (frags.y - setup.py0[0])).max())
        err = np.abs(codes - exact).max()
        assert err <= dda_error_bound(cfg, steps)
        assert err > 0.3  # the comparison sees the rounding, not a copy of the exact value


def test_perspective_correct_uvs_match_ray_casting():
    from gbump.model.pipeline.render import build_frame
    from gbump.model.scene.description import parse_scene

    scene = parse_scene("""
[camera]
position = [0.3, -3.0, 1.2]
fov = 50
[[object]]
mesh = "rectangle"
width = 3
height = 3
""")
    frame = build_frame(scene, EngineConfig(subpixel_bits=8), (64, 48))
    view, frags = frame.view, frame.fragments
    # Ray through each fragment's pixel centre, intersected with the plane z = 0.
    ndc = np.stack([(frags.x + 0.5) / 32 - 1, 1 - (frags.y + 0.5) / 24, np.ones(len(frags.x)), np.ones(len(frags.x))], 1)
    inv = np.linalg.inv(view.projection @ view.view)
    far = ndc @ inv.T
    far = far[:, :3] / far[:, 3:]
    eye = view.eye
    t = -eye[2] / (far[:, 2] - eye[2])
    hit = eye + t[:, None] * (far - eye)
    uv = hit[:, :2] / 3 + 0.5
    assert len(uv) > 500
    # Vertex snapping (1/256 pixel) moves the rectangle by about 1e-4 in uv; a
    # screen-linear interpolation would be off by about 1e-2 here.
    assert np.abs(frame.uv - uv).max() < 4e-4


def test_batches_do_not_change_the_stream(monkeypatch):
    import gbump.model.pipeline.raster as raster
    from gbump.model.pipeline.render import render_scene
    from gbump.model.scene.description import load_scene

    cfg = EngineConfig(normal_source="direct")
    scene = load_scene("teapot-mexican-hat")   # overlaps itself: later batches meet earlier depths
    whole = render_scene(scene, cfg, "fixed", (64, 48))
    monkeypatch.setattr(raster, "_BATCH_AREA", 97)
    split = render_scene(scene, cfg, "fixed", (64, 48))
    assert np.array_equal(whole.stream.fragments, split.stream.fragments)
    assert np.array_equal(whole.image, split.image)


def test_the_plane_sides_are_those_of_the_planes_dot_products():
    from gbump.model.pipeline.clipping import _PLANES, _plane_sides
    rng = np.random.default_rng(7)
    # Small integers put many corners exactly on a plane; the floats anywhere near them.
    corners = np.concatenate([rng.integers(-3, 4, (4000, 3, 4)).astype(np.float64),
                              rng.normal(0, 2, (4000, 3, 4)) * rng.choice([1e-300, 1.0, 1e300], (4000, 1, 1))])
    below = np.einsum("tkc,pc->tkp", corners, _PLANES) < 0
    outside = np.any(np.all(below, axis=1), axis=1)
    crossing = ~outside & np.any(below, axis=(1, 2))
    got = _plane_sides(corners)
    assert np.array_equal(got[0], outside) and np.array_equal(got[1], crossing)
    assert outside.any() and crossing.any() and (~outside & ~crossing).any()
