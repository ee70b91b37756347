"""Random stress streams: the corners the paper scenes rarely reach.

``stress_stream`` draws a random stream (:mod:`gbump.testbench.simulation.stimulus`) and
pushes part of it to the saturation corners: bright light colours (lit and
final colours past the maximum), bump normals and
vectors longer than one at their largest codes (B·L and B·H above 1.0,
the power address past the last entry), several shininess values (power
table reloads) and, in palette mode, two palettes chosen per triangle
(palette reloads). The first ``2**n_lights`` triangles take every enable
pattern once.
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.records import FragmentStream

from gbump.testbench.simulation.stimulus import random_stream

__all__ = ["stress_stream"]


def stress_stream(cfg: EngineConfig, fragments: int = 2000, triangles: int = 40, seed: int = 0) -> FragmentStream:
    """A seeded stream of ``fragments`` fragments over ``triangles`` triangles, corners included."""
    rng = np.random.default_rng(seed)
    stream, _ = random_stream(cfg, fragments, triangles, seed=seed, shininess=(0.0, 1.0, 8.0, 64.0),
                              color_max=1.0, unperturbed_fraction=0.15)
    tri, frag = stream.triangles, stream.fragments
    # Every enable pattern at least once (when there are triangles enough), the rest at random.
    patterns = min(len(tri), 1 << cfg.n_lights)
    tri["enable"][:patterns] = rng.permutation(1 << cfg.n_lights)[:patterns]
    # A quarter of the triangles get vectors of length sqrt(3) at the largest code.
    long_vectors = rng.random(len(tri)) < 0.25
    for name in ("light", "half"):
        if name in tri.dtype.names:
            tri[name][long_vectors] = cfg.vector_one_of(name) - 1
    normal_top = cfg.normal_one - 1
    if cfg.normal_source == "direct":
        corner = rng.random(len(frag)) < 0.1
        frag["normal"][corner] = normal_top
        frag["normal"][rng.random(len(frag)) < 0.02] = -normal_top - 1
        return stream
    palette = np.asarray(stream.palette, dtype=np.int64).copy()
    palette[-1] = normal_top
    palette[-2] = -normal_top - 1
    corner = rng.random(len(frag)) < 0.1
    frag["index"][corner] = rng.choice([cfg.palette_entries - 1, cfg.palette_entries - 2], np.count_nonzero(corner))
    second = palette[rng.permutation(cfg.palette_entries)]
    tri["palette"] = rng.integers(0, 2, len(tri))
    return FragmentStream(cfg, tri, frag, stream.power_tables, np.stack([palette, second]))
