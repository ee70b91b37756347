"""The long checks of the exported vectors and the cocotb kit: ``make verify`` (GBUMP_VERIFY=1) runs them.

- ``gbump vectors teapot-mexican-hat --size 64x64 --stall 0.3``: tb.v prints
  PASS in Icarus and in Verilator --binary, with the Verilator engine's cycles;
- ``gbump cosim torus-spheres --engine icarus --json`` at the default size
  reports ``"equal": true``;

(``make verify`` also runs the kit on Verilator, in ``tests/test_cocotb_kit.py``.)
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from gbump.__main__ import main
from gbump.model.config import EngineConfig
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import load_scene
from gbump.testbench.simulation.stalls import StallPattern
from gbump.testbench.simulation.verilator.engine import VerilatorEngine

from test_vectors import counters, verdict

pytestmark = pytest.mark.skipif(not os.environ.get("GBUMP_VERIFY"), reason="long check: run by make verify")
needs_icarus = pytest.mark.skipif(shutil.which("iverilog") is None,
                                  reason="Icarus Verilog is not installed (apt-get install iverilog)")


@needs_icarus
def test_the_teapot_at_64_with_30_percent_stalls_passes_in_icarus_and_verilator(tmp_path):
    out = tmp_path / "teapot"
    assert main(["vectors", "teapot-mexican-hat", "--size", "64x64", "--stall", "0.3", "-o", str(out)]) == 0
    env = dict(os.environ, VERILATOR=str(Path(sys.executable).with_name("verilator-cli")))
    outputs = {}
    for script in ("run_icarus.sh", "run_verilator.sh"):
        done = subprocess.run(["sh", str(out / script)], capture_output=True, text=True, env=env)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
        outputs[script] = done.stdout
        assert verdict(done.stdout).startswith("PASS"), done.stdout
    assert counters(outputs["run_icarus.sh"]) == counters(outputs["run_verilator.sh"])
    render = render_scene(load_scene("teapot-mexican-hat"), EngineConfig(), "fixed", (64, 64), skip=True)
    result = VerilatorEngine(EngineConfig()).run(render.stream, stalls=StallPattern(1, 0.3, 0.3))
    assert counters(outputs["run_icarus.sh"])["cycles"] == result.cycles


@needs_icarus
def test_the_default_frame_of_torus_spheres_on_icarus(capsys):
    assert main(["cosim", "torus-spheres", "--engine", "icarus", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["equal"] is True and doc["engine"] == "icarus" and doc["fragments"] > 10_000
