"""Payload packing from ports.json, the port map and the build's generated header."""

import numpy as np
import pytest

from gbump.hdl.verilog import port_description
from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.testbench.simulation.packing import pack_stream
from gbump.testbench.simulation.payload import Field, pack, unpack, words_for
from gbump.testbench.simulation.ports import PortMap
from gbump.testbench.simulation.protocol import plan_stream
from gbump.testbench.simulation.stimulus import random_stream
from gbump.testbench.simulation.verilator.build import cpp_name, header_text

CFG = EngineConfig()


def test_fields_round_trip_across_word_boundaries():
    rng = np.random.default_rng(0)
    fields = [Field("a", 0, 30, True), Field("b", 30, 5, False), Field("c", 35, 17, True), Field("d", 52, 32, False)]
    columns = {f.name: rng.integers(f.lowest, f.highest + 1, 500) for f in fields}
    words = pack(fields, columns, 500, 84, "record")
    assert words.shape == (500, 3) and words.dtype == np.uint32
    back = unpack(fields, words)
    for f in fields:
        assert np.array_equal(back[f.name], columns[f.name])


def test_packing_matches_a_reference_integer():
    fields = [Field("x", 0, 4, True), Field("y", 4, 8, False), Field("z", 12, 40, False)]
    words = pack(fields, {"x": np.array([-3]), "y": np.array([200]), "z": np.array([2**39 + 5])}, 1, 52, "r")
    value = int.from_bytes(words[0].astype("<u4").tobytes(), "little")
    assert value == ((-3) & 0xF) | (200 << 4) | ((2**39 + 5) << 12)


def test_a_value_out_of_its_field_is_an_error_not_a_wrap():
    with pytest.raises(GbumpError, match=r"fragment 2: field y = 256 does not fit 8 unsigned bits"):
        pack([Field("y", 0, 8, False)], {"y": np.array([0, 255, 256])}, 3, 8, "fragment")
    with pytest.raises(GbumpError, match=r"does not fit 4 signed bits"):
        pack([Field("x", 0, 4, True)], {"x": np.array([-9])}, 1, 4, "state")


def test_a_k_code_past_its_width_is_reported_with_the_triangle():
    stream, _ = random_stream(CFG, 50, 4, seed=1)
    stream.triangles["k"][2, 1] = 1 << CFG.k_bits
    ports = PortMap.from_json(port_description(CFG), CFG)
    with pytest.raises(GbumpError, match=r"bump state of sent triangle 2: field k_1 = 512 does not fit 9"):
        pack_stream(stream, plan_stream(stream), ports)


def test_packed_fragments_carry_their_fields_and_first_bit():
    stream, _ = random_stream(CFG, 300, 7, seed=2)
    ports = PortMap.from_json(port_description(CFG), CFG)
    plan = plan_stream(stream)
    packed = pack_stream(stream, plan, ports)
    back = unpack(ports.payload_fields("frag"), packed.frag)
    assert np.array_equal(back["first"], plan.first)
    assert np.array_equal(back["texel[1]"], stream.fragments["texel"][:, 1])
    assert np.array_equal(back["index"], stream.fragments["index"])
    state = unpack(ports.payload_fields("state"), packed.state)
    assert np.array_equal(state["half_3[2]"], stream.triangles["half"][plan.state_rows, 3, 2])
    assert packed.power.shape == (len(stream.power_tables), CFG.power_entries, 1)


def test_the_port_map_names_a_missing_port():
    doc = port_description(CFG)
    doc["ports"] = [p for p in doc["ports"] if p["name"] != "palette_we"]
    with pytest.raises(GbumpError, match="no port palette_we"):
        PortMap.from_json(doc, CFG, "ports.json")
    with pytest.raises(GbumpError, match="malformed"):
        PortMap.from_json({"ports": []}, CFG)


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
