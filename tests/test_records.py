"""The one record description against everything derived from it: NumPy dtypes,
Amaranth layouts, ``ports.json`` and the packer, over a varied set of configurations."""

import numpy as np
import pytest
from amaranth.hdl import Shape
from amaranth.lib import data

from gbump.hdl.layouts import record_layout
from gbump.hdl.verilog import PAYLOAD_RECORDS, port_description
from gbump.model.config import EngineConfig
from gbump.model.spec.packing import pack, unpack
from gbump.model.spec.record_fields import RECORDS, Slots, fields_of, interpolates, leaves, present, record_width
from gbump.model.spec.records import fill, fragment_dtype, record_dtype, triangle_dtype
from gbump.testbench.simulation.ports import PortMap

from hdl_testing import code_stream

CONFIGS = {
    "default": EngineConfig(),
    "direct": EngineConfig(normal_source="direct"),
    "no-diffuse": EngineConfig(diffuse_unit=False, n_lights=3),
    "no-specular-direct": EngineConfig(specular_unit=False, normal_source="direct", n_lights=1),
    "light-interpolated": EngineConfig(light_vector="interpolated", n_lights=2),
    "half-interpolated-direct": EngineConfig(half_vector="interpolated", normal_source="direct", n_lights=5),
    "both-interpolated-8": EngineConfig(light_vector="interpolated", half_vector="interpolated", n_lights=8),
    "absent-unit-interpolated": EngineConfig(diffuse_unit=False, light_vector="interpolated", n_lights=2),
    "narrow-7": EngineConfig(n_lights=7, normal_bits=4, vector_bits=5, color_bits=4, palette_index_bits=1,
                             intensity_frac_bits=4, power_data_bits=3, power_addr_bits=2),
}
PAYLOADS = ("bump_state", "fragment", "normal_fragment", "light_op", "color", "palette_entry")


def _locate(layout, path):
    """Bit offset and shape of the member at ``path`` (names and indices) of an Amaranth layout."""
    offset, shape = 0, layout
    for key in path:
        if isinstance(shape, data.ArrayLayout):
            offset += key * Shape.cast(shape.elem_shape).width
            shape = shape.elem_shape
        else:
            offset += shape[key].offset
            shape = shape[key].shape
    return offset, Shape.cast(shape)


def _layout_path(kind, cfg, leaf):
    slots = [item for item in present(kind, cfg) if isinstance(item, Slots)]
    if slots and leaf.field in {f.name for f in slots[0].fields}:
        return (slots[0].name, leaf.index[0], leaf.field, *leaf.index[1:])
    return (leaf.field, *leaf.index)


@pytest.mark.parametrize("cfg", CONFIGS.values(), ids=CONFIGS.keys())
def test_layouts_and_ports_json_are_the_description(cfg):
    for kind in PAYLOADS:
        layout = record_layout(kind, cfg)
        fields = leaves(kind, cfg)
        assert layout.size == record_width(kind, cfg) == sum(leaf.width for leaf in fields)
        for leaf in fields:
            offset, shape = _locate(layout, _layout_path(kind, cfg, leaf))
            assert (offset, shape.width, shape.signed) == (leaf.offset, leaf.width, leaf.signed), leaf.name
    doc = port_description(cfg)
    described = {p["name"]: p for p in doc["ports"] if "fields" in p}
    assert set(described) == {name for name in PAYLOAD_RECORDS if name in {p["name"] for p in doc["ports"]}}
    for name, port in described.items():
        assert port["record"] == PAYLOAD_RECORDS[name]
        assert port["fields"] == [leaf.to_json() for leaf in leaves(port["record"], cfg)]
    PortMap.from_json(doc, cfg)


@pytest.mark.parametrize("cfg", CONFIGS.values(), ids=CONFIGS.keys())
def test_the_model_records_hold_every_rtl_field_and_the_model_only_ones(cfg):
    for kind, dtype in (("bump_state", triangle_dtype(cfg)), ("fragment", fragment_dtype(cfg))):
        rtl = {leaf.field for leaf in leaves(kind, cfg)} - {"end"}
        model_only = {f.name for f in fields_of(kind) if not f.rtl and f.dtype is not None}
        assert set(dtype.names) == rtl | model_only
        for leaf in leaves(kind, cfg):
            if leaf.field in dtype.names:
                info = np.iinfo(dtype[leaf.field].base)
                assert info.min <= (-(1 << (leaf.width - 1)) if leaf.signed else 0)
                assert info.max >= (1 << leaf.width) - 1
    # One "interpolates": the model's weights, the RTL's and the float records' come and go together.
    has_bary = interpolates(cfg)
    assert ("bary" in fragment_dtype(cfg).names) == has_bary
    assert ("bary" in record_layout("fragment", cfg).members) == has_bary
    assert ("bary" in record_dtype("fragment", cfg, "float").names) == has_bary
    assert ("bary" in record_layout("light_op", cfg).members) == has_bary
    # The float records always carry the normal, never a palette index.
    assert "normal" in record_dtype("fragment", cfg, "float").names
    assert "index" not in record_dtype("fragment", cfg, "float").names


@pytest.mark.parametrize("cfg", CONFIGS.values(), ids=CONFIGS.keys())
def test_a_stream_round_trips_through_the_packer(cfg):
    stream = code_stream(cfg, seed=3, triangles=5, per_triangle=4, extreme=True)
    end = np.zeros(len(stream.fragments), np.int64)
    end[3::4] = 1
    for kind, records, extra in (("bump_state", stream.triangles, {}),
                                 ("fragment", stream.fragments, {"end": end})):
        back = unpack(kind, cfg, pack(kind, cfg, records, **extra))
        for name, column in back.items():
            expected = extra[name] if name in extra else records[name]
            assert np.array_equal(column, expected), (kind, name)


def test_adding_a_field_is_one_line():
    from gbump.model.spec import record_fields
    from dataclasses import replace

    flag = record_fields.Field("switch_off", lambda cfg: 2, dtype="u1", when=lambda cfg: cfg.n_lights > 1)
    fragment = RECORDS["fragment"]
    extended = replace(fragment, items=fragment.items[:-1] + (flag,) + fragment.items[-1:])
    cfg = EngineConfig()
    saved = dict(RECORDS)
    try:
        RECORDS["fragment"] = extended
        record_fields.leaves.cache_clear()
        assert "switch_off" in fragment_dtype(cfg).names
        assert "switch_off" in record_layout("fragment", cfg).members
        names = [leaf.name for leaf in leaves("fragment", cfg)]
        assert names[-2:] == ["switch_off", "end"]
        assert "switch_off" not in fragment_dtype(cfg.replace(n_lights=1)).names
    finally:
        RECORDS.clear()
        RECORDS.update(saved)
        record_fields.leaves.cache_clear()


def test_fill_keeps_the_fields_the_configuration_has_and_refuses_unknown_names():
    cfg = CONFIGS["no-diffuse"]
    tri = fill("bump_state", np.zeros(2, triangle_dtype(cfg)), light=1, half=2, specular_color=3)
    assert "light" not in tri.dtype.names and np.all(tri["half"] == 2) and np.all(tri["specular_color"] == 3)
    with pytest.raises(ValueError, match="bump_state records have no field lamp"):
        fill("bump_state", tri, lamp=1)
    with pytest.raises(ValueError, match="no record 'triangle'"):
        leaves("triangle", cfg)
