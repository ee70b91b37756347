"""The ideal rendering against cases computed by hand."""

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import parse_scene
from scene_files import scene_text

RECTANGLE = scene_text("rectangle")


def _rectangle_pixels(size, half_extent):
    """Pixel centres inside the rectangle |x|, |y| < 1 of a 4-unit-high orthographic view."""
    w, h = size
    xs = ((np.arange(w) + 0.5) / w * 2 - 1) * half_extent * w / h
    ys = (1 - (np.arange(h) + 0.5) / h * 2) * half_extent
    return (np.abs(ys)[:, None] < 1) & (np.abs(xs)[None, :] < 1)


def test_flat_rectangle_one_distant_light_by_hand():
    size = (40, 32)   # 8 pixels per unit: the rectangle's edges fall between pixel centres
    result = render_scene(parse_scene(RECTANGLE), EngineConfig(), "ideal", size)
    l_vec = np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0])
    h_vec = (l_vec + [0, 0, 1]) / np.linalg.norm(l_vec + [0, 0, 1])
    lc, md, ms = np.array([0.9, 0.8, 0.7]), np.array([0.5, 0.6, 0.7]), 0.4
    gouraud = np.array([0.2, 0.1, 0.05]) * md            # global ambient × ambient (= diffuse) colour
    expected = np.minimum(gouraud + l_vec[2] * lc * md, 1.0) + h_vec[2] ** 10 * lc * ms
    inside = _rectangle_pixels(size, 2.0)
    assert inside.sum() == 16 * 16
    assert np.allclose(result.image[inside], np.minimum(expected, 1.0), atol=1e-12)
    assert np.array_equal(result.image[~inside], np.tile([0.0, 0.0, 1.0], ((~inside).sum(), 1)))


def test_point_light_attenuation_per_pixel_by_hand():
    text = RECTANGLE.replace('''[[light]]
type = "distant"
direction = [0.3, 0.4, 1.0]
color = [0.9, 0.8, 0.7]''', '''[[light]]
type = "point"
position = [0.5, -0.25, 1.0]
color = [1.0, 1.0, 1.0]
attenuation = [0.5, 0.3, 0.2]''')
    size = (32, 24)
    result = render_scene(parse_scene(text), EngineConfig(), "ideal", size)
    inside = _rectangle_pixels(size, 2.0)
    w, h = size
    x = ((np.arange(w) + 0.5) / w * 2 - 1) * 2 * w / h
    y = (1 - (np.arange(h) + 0.5) / h * 2) * 2
    px, py = np.meshgrid(x, y)
    to_light = np.stack([0.5 - px, -0.25 - py, np.ones_like(px)], -1)
    d = np.linalg.norm(to_light, axis=-1)
    l_vec = to_light / d[..., None]
    att = 1 / (0.5 + 0.3 * d + 0.2 * d * d)
    half = l_vec + [0, 0, 1]
    half /= np.linalg.norm(half, axis=-1, keepdims=True)
    md = np.array([0.5, 0.6, 0.7])
    color = np.array([0.2, 0.1, 0.05]) * md + att[..., None] * (
        l_vec[..., 2:] * md + half[..., 2:] ** 10 * 0.4)
    assert np.allclose(result.image[inside], np.clip(color, 0, 1)[inside], atol=1e-9)


def test_sphere_matches_analytic_phong():
    # An orthographic unit sphere: the true normal at a pixel is (x, y, sqrt(1 - x² - y²)).
    text = scene_text("orthographic-sphere")
    size = (48, 48)
    result = render_scene(parse_scene(text), EngineConfig(), "ideal", size)
    coords = ((np.arange(48) + 0.5) / 48 * 2 - 1) * 1.2
    px, py = np.meshgrid(coords, -coords)
    r2 = px ** 2 + py ** 2
    inside = r2 < 0.9 ** 2    # away from the silhouette, where the tessellation differs
    n = np.stack([px, py, np.sqrt(np.maximum(1 - r2, 0))], -1)
    l_vec = np.array([0.5, 0.5, 1.0]) / np.linalg.norm([0.5, 0.5, 1.0])
    h_vec = (l_vec + [0, 0, 1]) / np.linalg.norm(l_vec + [0, 0, 1])
    fd = np.clip(n @ l_vec, 0, 1)
    fs = np.clip(n @ h_vec, 0, 1) ** 8
    expected = np.minimum(fd * 0.8, 1)[..., None] + (fs * 0.3)[..., None]
    error = np.abs(result.image[inside] - np.minimum(expected, 1)[inside])
    assert error.max() < 0.02
