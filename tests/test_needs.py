"""The engine reduced to what a stream needs renders it bit for bit the same."""

import numpy as np
import pytest

from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.skip.needs import repack_stream, scene_config
from gbump.testbench.simulation.stimulus import random_stream


@pytest.mark.parametrize("source", ["direct", "palette"])
@pytest.mark.parametrize("interp", ["constant", "interpolated"])
def test_reduced_engine_is_lossless(source, interp):
    cfg = EngineConfig(normal_source=source, half_vector=interp)
    stream, _ = random_stream(cfg, 5000, 200, seed=2)
    # At most two lights per triangle, scattered over the four slots; no specular colour.
    rng = np.random.default_rng(0)
    slots = np.array([0b0101, 0b1000, 0b0110, 0b0011, 0])
    stream.triangles["enable"] = slots[rng.integers(0, len(slots), len(stream.triangles))]
    stream.triangles["specular_color"] = 0
    if source == "palette":
        stream.fragments["index"] %= 40
    reduced = scene_config(cfg, stream)
    assert reduced.n_lights == 2 and reduced.diffuse_unit and not reduced.specular_unit
    if source == "palette":
        assert reduced.palette_index_bits == 6
    repacked = repack_stream(stream, reduced)
    assert np.array_equal(fragment_stage_fixed(repacked), fragment_stage_fixed(stream))


def test_nothing_to_drop_keeps_the_configuration():
    cfg = EngineConfig(normal_source="direct")
    stream, _ = random_stream(cfg, 2000, 50, seed=3)
    stream.triangles["enable"] = 15
    assert scene_config(cfg, stream) == cfg
