"""The compiled fragment stage is the specification, bit for bit, in every configuration."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gbump.model.spec.compiled_stage as compiled
from gbump.model.config import EngineConfig
from gbump.model.spec.compiled_stage import fragment_stage_compiled, kernel_available
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.testbench.simulation.stress import stress_stream
from test_fast_stage import CONFIGS, drawn_stream

MORE = CONFIGS + [
    EngineConfig(power_addressing="log"),
    EngineConfig(power_interp="nearest", power_addr_bits=5),
    EngineConfig(power_addressing="log", power_interp="nearest", pipeline_order="texture-blend", n_lights=8),
    EngineConfig(normal_bits=6, vector_bits=5, light_bits=4, intensity_frac_bits=4, power_data_bits=5,
                 color_bits=4, palette_index_bits=2),
    EngineConfig(normal_bits=18, vector_bits=18, light_bits=18, intensity_frac_bits=16, power_data_bits=17,
                 power_addr_bits=12, power_weight_bits=12, color_bits=12),
    EngineConfig(unit_switch=True, specular_unit=False, normal_source="direct"),
    EngineConfig(unit_switch=True, diffuse_unit=False, half_vector="interpolated", interp_frac_bits=24),
]

pytestmark = pytest.mark.skipif(not kernel_available(), reason="no C compiler: the NumPy stage runs instead")


@settings(max_examples=60, deadline=None)
@given(config=st.integers(0, len(MORE) - 1), seed=st.integers(0, 2**16), dark=st.floats(0, 1),
       black=st.floats(0, 1), extreme=st.booleans(), palettes=st.integers(1, 3))
def test_the_compiled_stage_is_the_specification(config, seed, dark, black, extreme, palettes):
    stream = drawn_stream(MORE[config], seed, dark, black, extreme, palettes)
    assert np.array_equal(fragment_stage_compiled(stream), fragment_stage_fixed(stream))


def test_a_strided_part_of_a_stream():
    # Records read where they lie: a slice of every other fragment.
    stream = stress_stream(EngineConfig(), 500, 9, seed=3)
    part = type(stream)(stream.cfg, stream.triangles, stream.fragments[1::2], stream.power_tables, stream.palette)
    assert np.array_equal(fragment_stage_compiled(part), fragment_stage_fixed(part))
    empty = type(stream)(stream.cfg, stream.triangles, stream.fragments[:0], stream.power_tables, stream.palette)
    assert fragment_stage_compiled(empty).shape == (0, 3)


def test_counts_and_a_missing_compiler_take_the_numpy_stage(monkeypatch, tmp_path):
    stream = stress_stream(EngineConfig(), 300, 6, seed=1)
    expected_stats, stats = {}, {}
    expected = fragment_stage_fixed(stream, expected_stats)
    assert np.array_equal(fragment_stage_compiled(stream, stats), expected) and stats == expected_stats
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setattr(compiled, "_KERNEL", compiled.Kernel(compiled.SOURCE, "gbump_stage", compiled._Stage))
    assert not kernel_available()
    assert np.array_equal(fragment_stage_compiled(stream), expected)


def test_the_kernel_reads_each_field_as_the_records_define_it(monkeypatch):
    from gbump.model.spec.record_fields import fields_of
    for kind, table in (("fragment", compiled._FRAGMENT_FIELDS), ("bump_state", compiled._TRIANGLE_FIELDS)):
        defined = {f.name: np.dtype(f.dtype) for f in fields_of(kind)}
        assert {name: np.dtype(code) for name, code in table.items()} == {n: defined[n] for n in table}
    # A record layout the kernel was not written for is refused, not misread.
    monkeypatch.setitem(compiled._FRAGMENT_FIELDS, "texel", "u4")
    with pytest.raises(TypeError, match="fragment field 'texel' is uint16, the compiled stage reads uint32"):
        fragment_stage_compiled(stress_stream(EngineConfig(), 20, 2, seed=2))
