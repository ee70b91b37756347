"""``gbump verilog --for-scene``: only the hardware a scene needs, and it still renders the scene."""

import json

import numpy as np
import pytest

from cosim_testing import MINIMAL
from gbump.__main__ import main
from gbump.model.config import EngineConfig
from gbump.model.scene.description import load_scene
from gbump.testbench.simulation.pysim import PysimEngine
from gbump.testbench.gates.scene_hardware import gate_comparison, scene_hardware
from scene_files import scene_text


def test_the_reduced_engine_renders_the_scene_bit_for_bit():
    hardware = scene_hardware(load_scene("torus-spheres"), EngineConfig(), (20, 16))
    assert hardware.changes() == {"n_lights": (4, 2)}
    render = hardware.render
    result = PysimEngine(hardware.reduced).run(hardware.stream)
    assert np.array_equal(render.recompose(result.colors), render.image)
    assert result.counters["colors_out"] == len(render.stream.fragments) > 30


def test_a_scene_without_highlights_drops_the_specular_unit(tmp_path, capsys):
    scene = tmp_path / "matte.toml"
    scene.write_text(scene_text("matte"))
    out = tmp_path / "rtl"
    assert main(["verilog", "--for-scene", str(scene), "--size", "32x24", "--no-gates", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "n_lights 4 -> 1" in text and "specular_unit True -> False" in text
    reduced = EngineConfig.load(out / "engine.toml")
    assert (reduced.n_lights, reduced.specular_unit, reduced.diffuse_unit) == (1, False, True)
    ports = {p["name"]: p for p in json.loads((out / "ports.json").read_text())["ports"]}
    assert "power_we" not in ports
    assert ports["state__payload"]["width"] < 153   # one slot, no half vector or specular colour
    assert "module gbump_fragment_pipeline" in (out / "gbump_fragment_pipeline.v").read_text()


@pytest.mark.xdist_group("bench-gates")
def test_the_gate_count_of_the_scene_engine(tmp_path, capsys):
    config = tmp_path / "minimal.toml"
    MINIMAL.save(config)
    assert main(["verilog", "--for-scene", "flat-artifact", "--config", str(config), "--size", "24x18",
                 "-o", str(tmp_path / "rtl")]) == 0
    assert "nothing to drop" in capsys.readouterr().out
    gates = gate_comparison(scene_hardware(load_scene("flat-artifact"), MINIMAL, (24, 18)))
    assert gates["reduced"]["ge"] == gates["full"]["ge"] > 1000 and gates["ratio"] == 1.0
    assert gates["full"]["cached"]   # counted once, by the command above
