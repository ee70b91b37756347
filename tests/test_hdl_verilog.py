"""The generated Verilog: Verilator lint, Yosys synthesis, ports.json, and ``gbump verilog``."""

import json
import re

import pytest

from gbump.__main__ import main
from gbump.hdl.verilog import LINT_WAIVERS, MODULE_NAME, generate_verilog
from gbump.testbench.gates.verilog_checks import LATCH_CELLS, run_lint, run_synth
from gbump.model.config import EngineConfig

CONFIGS = {
    "default": EngineConfig(),
    "minimal": EngineConfig(n_lights=1, specular_unit=False, normal_source="direct"),
}


@pytest.fixture(scope="module", params=sorted(CONFIGS))
def generated(request, tmp_path_factory):
    cfg = CONFIGS[request.param]
    out = tmp_path_factory.mktemp(f"verilog-{request.param}")
    verilog_path, ports_path = generate_verilog(cfg, out)
    return cfg, verilog_path, json.loads(ports_path.read_text())


def top_ports(verilog_text):
    """(direction, width) of every port declared in the top module."""
    top = verilog_text.split(f"module {MODULE_NAME}(", 1)[1].split("endmodule", 1)[0]
    ports = {}
    for direction, msb, name in re.findall(r"^\s*(input|output)\s+(?:\[(\d+):0\]\s+)?(\S+);", top, re.M):
        ports[name] = (direction, int(msb) + 1 if msb else 1)
    return ports


def test_lint_is_clean_with_the_documented_waivers(generated):
    _, verilog_path, _ = generated
    result = run_lint(verilog_path)
    assert result.ok, result.output[-3000:]


def test_every_waiver_is_needed_and_no_other_warning_appears(generated):
    _, verilog_path, _ = generated
    result = run_lint(verilog_path, waivers=())
    assert set(result.warnings) == set(LINT_WAIVERS)


def test_synthesis_passes_the_checks_and_leaves_no_latch(generated):
    _, verilog_path, _ = generated
    result = run_synth(verilog_path)
    assert result.ok, result.output[-3000:]
    assert result.cells["total"] > 1000
    assert not any(re.fullmatch(pattern.replace("$", r"\$").replace("*", ".*"), name)
                   for pattern in LATCH_CELLS for name in result.cells)


def test_ports_json_names_every_verilog_port_with_its_width(generated):
    cfg, verilog_path, doc = generated
    declared = top_ports(verilog_path.read_text())
    described = {p["name"]: (p["direction"], p["width"]) for p in doc["ports"]}
    assert described == declared
    assert doc["module"] == MODULE_NAME and doc["digest"] == cfg.digest()
    for port in doc["ports"]:
        if "fields" in port:
            # The fields tile the payload from bit 0 up, without gaps or overlaps.
            offset = 0
            for field in port["fields"]:
                assert field["offset"] == offset
                offset += field["width"]
            assert offset == port["width"]
    by_name = {p["name"]: p for p in doc["ports"]}
    frag = {f["name"]: f for f in by_name["frag__payload"]["fields"]}
    assert frag["end"]["offset"] == by_name["frag__payload"]["width"] - 1
    assert ("normal[0]" in frag) == (cfg.normal_source == "direct")
    assert ("index" in frag) == (cfg.normal_source == "palette")
    if "normal[2]" in frag:
        assert frag["normal[2]"]["signed"] and frag["normal[2]"]["width"] == cfg.normal_bits


def test_state_layout_leaves_out_absent_units():
    from gbump.hdl.verilog import port_description

    doc = port_description(CONFIGS["minimal"])
    state = [f["name"] for p in doc["ports"] if p["name"] == "state__payload" for f in p["fields"]]
    assert state == ["lights[0].light[0]", "lights[0].light[1]", "lights[0].light[2]", "lights[0].diffuse_color[0]",
                     "lights[0].diffuse_color[1]", "lights[0].diffuse_color[2]", "enable"]
    assert "power_we" not in {p["name"] for p in doc["ports"]}


def test_cli_writes_both_files(tmp_path, capsys):
    assert main(["verilog", "-o", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(tmp_path / "out" / f"{MODULE_NAME}.v"), str(tmp_path / "out" / "ports.json")]


def test_cli_reports_a_bad_configuration_in_one_line(tmp_path, capsys):
    config = tmp_path / "bad.toml"
    config.write_text("n_lights = 9\n")
    assert main(["verilog", "--config", str(config), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"gbump verilog: error: {config}: key 'n_lights': must be an integer between 1 and 8, not 9"
