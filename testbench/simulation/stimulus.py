"""Random and directed fragment streams, for tests and benchmarks.

``random_float_stream`` draws a float stream (unit vectors, colours in [0, 1]);
``quantize_stream`` turns it into the codes the RTL receives. Draws are seeded
and reproducible.
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.palette import build_palette
from gbump.model.spec.quantize import quantize_stream
from gbump.model.spec.records import FloatFragmentStream, fill, float_fragment_dtype, float_triangle_dtype

__all__ = ["unit", "random_float_stream", "random_stream"]


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_float_stream(cfg: EngineConfig, fragments: int, triangles: int, seed: int = 0,
                        shininess=(1.0, 8.0, 32.0), color_max: float = 0.4,
                        unperturbed_fraction: float = 0.1) -> FloatFragmentStream:
    """A stream of random triangles (random L, H, colours, enables) and fragments.

    Normals face up (z >= 0) as a bump map's do; ``unperturbed_fraction`` of
    them are exactly (0, 0, 1).
    """
    rng = np.random.default_rng(seed)
    n = cfg.n_lights
    tri = np.zeros(triangles, dtype=float_triangle_dtype(cfg))
    light = unit(rng.normal(size=(triangles, n, 3)))
    half = unit(rng.normal(size=(triangles, n, 3)))
    columns = dict(light=light, half=half,
                   diffuse_color=rng.uniform(0, color_max, (triangles, n, 3)),
                   specular_color=rng.uniform(0, color_max, (triangles, n, 3)),
                   enable=rng.integers(0, 1 << n, triangles),
                   shininess=rng.choice(np.asarray(shininess, dtype=np.float64), triangles))
    for name, centre in (("light_vertex", light), ("half_vertex", half)):
        if name in tri.dtype.names:
            # Vertex vectors spread around the triangle's own vector, as on a curved surface.
            columns[name] = unit(centre[:, :, None, :] + rng.normal(scale=0.3, size=(triangles, n, 3, 3)))
    fill("bump_state", tri, **columns)
    frag = np.zeros(fragments, dtype=float_fragment_dtype(cfg))
    frag["triangle"] = np.sort(rng.integers(0, triangles, fragments))
    frag["x"] = rng.integers(0, 1 << 12, fragments)
    frag["y"] = rng.integers(0, 1 << 12, fragments)
    frag["gouraud"] = rng.integers(0, cfg.color_max + 1, (fragments, 3)) / cfg.color_max
    frag["texel"] = rng.integers(0, cfg.color_max + 1, (fragments, 3)) / cfg.color_max
    normals = unit(rng.normal(size=(fragments, 3)))
    normals[:, 2] = np.abs(normals[:, 2])
    normals[rng.random(fragments) < unperturbed_fraction] = (0.0, 0.0, 1.0)
    frag["normal"] = normals
    if "bary" in frag.dtype.names:
        frag["bary"] = rng.dirichlet((1.0, 1.0, 1.0), fragments)
    # With the unit switch, a unit is off on a third of the fragments (both off on a ninth);
    # drawn last, so that the other fields stay as without the switch.
    for name in ("diffuse_off", "specular_off"):
        if name in frag.dtype.names:
            frag[name] = rng.random(fragments) < 1 / 3
    return FloatFragmentStream(cfg, tri, frag)


def random_stream(cfg: EngineConfig, fragments: int, triangles: int, seed: int = 0, **kwargs):
    """The fixed stream and its float counterpart; in palette mode the float normals
    are replaced by the palette's orientations so that both see the same normals."""
    fs = random_float_stream(cfg, fragments, triangles, seed, **kwargs)
    if cfg.normal_source == "direct":
        return quantize_stream(fs), fs
    palette = build_palette(cfg, fs.fragments["normal"])
    fs.fragments["normal"] = palette.normals[palette.indices]
    return quantize_stream(fs, palette.codes, palette.indices), fs
