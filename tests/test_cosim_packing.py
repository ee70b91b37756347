"""The one packer of payload words, the port map and the build's generated header."""

import numpy as np
import pytest

from gbump.hdl.verilog import port_description
from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.packing import as_ints, from_ints, pack, unpack, words_for
from gbump.model.spec.record_fields import RECORDS, field_axes, leaves, record_width
from gbump.testbench.simulation.packing import pack_fragments, pack_stream
from gbump.testbench.simulation.ports import PortMap
from gbump.testbench.simulation.protocol import plan_stream
from gbump.testbench.simulation.stimulus import random_stream
from gbump.testbench.simulation.verilator.build import cpp_name, header_text

CFG = EngineConfig()
WIDE = EngineConfig(n_lights=3, normal_source="direct", half_vector="interpolated", light_vector="interpolated",
                    vector_bits=17, interp_frac_bits=23)


def _random_records(kind, cfg, rng, count):
    """Random codes over each field's whole range, by the description."""
    columns = {}
    for name, axes in field_axes(kind, cfg).items():
        leaf = next(leaf for leaf in leaves(kind, cfg) if leaf.field == name)
        lo, hi = (-(1 << (leaf.width - 1)), 1 << (leaf.width - 1)) if leaf.signed else (0, 1 << leaf.width)
        columns[name] = rng.integers(lo, hi, (count,) + axes)
    return columns


@pytest.mark.parametrize("cfg", [CFG, WIDE], ids=["default", "wide-interpolated"])
@pytest.mark.parametrize("kind", sorted(RECORDS))
def test_every_record_round_trips_across_word_boundaries(kind, cfg):
    columns = _random_records(kind, cfg, np.random.default_rng(0), 300)
    words = pack(kind, cfg, columns)
    assert words.shape == (300, words_for(record_width(kind, cfg))) and words.dtype == np.uint32
    back = unpack(kind, cfg, words)
    assert back.keys() == columns.keys()
    for name in columns:
        assert np.array_equal(back[name], columns[name])
    assert np.array_equal(from_ints(as_ints(words), record_width(kind, cfg)), words)
    nothing = pack(kind, cfg, {name: column[:0] for name, column in columns.items()})
    assert nothing.shape == (0, words.shape[1]) and as_ints(nothing) == []
    assert all(len(column) == 0 for column in unpack(kind, cfg, nothing).values())


def test_packing_matches_a_reference_integer():
    cfg = EngineConfig(n_lights=1, specular_unit=False, normal_source="direct")
    record = {"light": np.array([[[-3, 5, 2]]]), "diffuse_color": np.array([[[200, 0, 7]]]),
              "enable": np.array([1])}
    (value,) = as_ints(pack("bump_state", cfg, record))
    vb, cb = cfg.light_bits, cfg.color_bits  # L's width
    expected = ((-3) & (2**vb - 1)) | (5 << vb) | (2 << 2 * vb)
    expected |= (200 | 7 << 2 * cb) << 3 * vb
    expected |= 1 << (3 * vb + 3 * cb)
    assert value == expected


def test_a_value_out_of_its_field_is_an_error_naming_record_index_and_field():
    colours = {"r": np.array([0, 255, 256]), "g": np.zeros(3, int), "b": np.zeros(3, int)}
    assert CFG.color_bits == 8  # the colours above are 8-bit codes
    with pytest.raises(GbumpError, match=r"^color 2: field r = 256 does not fit 8 unsigned bits$"):
        pack("color", CFG, colours)
    low = -(1 << (CFG.normal_bits - 1)) - 1
    with pytest.raises(GbumpError, match=rf"^palette entry 0: field normal\[2\] = {low} does not fit {CFG.normal_bits} signed bits$"):
        pack("palette_entry", CFG, {"normal": np.array([[0, 0, low]])})
    with pytest.raises(GbumpError, match=r"^color: the records have no field 'b'$"):
        pack("color", CFG, {"r": colours["g"], "g": colours["g"]})


def test_a_colour_code_past_its_width_is_reported_with_the_triangle():
    stream, _ = random_stream(CFG, 50, 4, seed=1)
    stream.triangles["specular_color"][2, 1, 2] = 1 << CFG.color_bits
    with pytest.raises(GbumpError, match=rf"^bump state 2: field lights\[1\]\.specular_color\[2\] = {1 << CFG.color_bits} "
                                         rf"does not fit {CFG.color_bits} unsigned bits$"):
        pack_stream(stream, plan_stream(stream))


def test_fragments_packed_in_pieces_join_into_the_whole_stream_words():
    stream, _ = random_stream(CFG, 300, 7, seed=4)
    plan = plan_stream(stream)
    whole = pack_stream(stream, plan).frag
    pieces = [pack_fragments(stream, plan, slice(start, start + 37)) for start in range(0, 300, 37)]
    assert np.array_equal(np.concatenate(pieces), whole) and np.array_equal(pack_fragments(stream, plan), whole)
    assert pack_stream(stream, plan, fragments=False).frag.shape == (0, whole.shape[1])


def test_packed_fragments_carry_their_fields_and_end_bit():
    stream, _ = random_stream(CFG, 300, 7, seed=2)
    plan = plan_stream(stream)
    packed = pack_stream(stream, plan)
    back = unpack("fragment", CFG, packed.frag)
    assert np.array_equal(back["end"], plan.end)
    assert np.array_equal(plan.first[1:], plan.end[:-1]) and plan.first[0] and plan.end[-1]
    assert np.array_equal(back["texel"], stream.fragments["texel"])
    assert np.array_equal(back["index"], stream.fragments["index"])
    state = unpack("bump_state", CFG, packed.state)
    assert np.array_equal(state["half"], stream.triangles["half"][plan.state_rows])
    assert packed.power.shape == (len(stream.power_tables), CFG.power_entries, 1)


def test_the_port_map_names_a_missing_port():
    doc = port_description(CFG)
    doc["ports"] = [p for p in doc["ports"] if p["name"] != "palette_we"]
    with pytest.raises(GbumpError, match="no port palette_we"):
        PortMap.from_json(doc, CFG, "ports.json")
    with pytest.raises(GbumpError, match="malformed"):
        PortMap.from_json({"ports": []}, CFG)
    doc = port_description(CFG)
    state = next(p for p in doc["ports"] if p["name"] == "state__payload")
    state["fields"][0]["width"] += 1
    with pytest.raises(GbumpError, match="fields of port state__payload differ from the bump_state record"):
        PortMap.from_json(doc, CFG, "ports.json")


def test_the_header_uses_verilator_member_names():
    assert cpp_name("frag__valid") == "frag___05Fvalid"
    assert cpp_name("a___b") == "a___05F__05Fb"
    assert cpp_name("power_we") == "power_we"
    doc = port_description(CFG)
    text = header_text(PortMap.from_json(doc, CFG), CFG)
    assert "#define GBUMP_STATE_PAYLOAD state___05Fpayload" in text
    width = next(p["width"] for p in doc["ports"] if p["name"] == "state__payload")
    assert f"#define STATE_WORDS {words_for(width)}" in text
    assert "#define POWER_ENTRIES 256" in text and "#define GBUMP_HAS_PALETTE 1" in text
    direct = EngineConfig(normal_source="direct", specular_unit=False)
    text = header_text(PortMap.from_json(port_description(direct), direct), direct)
    assert "#define GBUMP_HAS_PALETTE 0" in text and "#define GBUMP_HAS_POWER 0" in text
