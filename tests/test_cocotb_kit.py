"""The cocotb kit (``gbump.testbench.cocotb``) through cocotb's runner on Icarus Verilog.

A stream with table reloads and stalls on both sides must come back equal to
the model, with the pysim engine's cycle count and counters, and ``gbump
cosim --engine icarus --json`` must report what the other engines report.
Icarus runs where ``iverilog`` is installed (``.ci/run`` installs it with
apt-get); without it these tests skip and say so. The kit on Verilator
(``cocotb-verilator``) builds for a minute: ``make verify`` runs it.
"""

import json
import os
import shutil

import numpy as np
import pytest

from gbump.__main__ import main
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.testbench import tools
from gbump.testbench.cocotb.engine import CocotbEngine
from gbump.testbench.simulation import pysim
from gbump.testbench.simulation.stalls import StallPattern

from hdl_testing import SMALL, code_stream

needs_icarus = pytest.mark.skipif(shutil.which("iverilog") is None,
                                  reason="Icarus Verilog is not installed (apt-get install iverilog)")
long_check = pytest.mark.skipif(not os.environ.get("GBUMP_VERIFY"), reason="long check: run by make verify")


@pytest.mark.parametrize("engine", [pytest.param("icarus", marks=needs_icarus),
                                    pytest.param("cocotb-verilator", marks=long_check)])
def test_the_kit_matches_the_model_and_the_pysim_engines_cycles(engine):
    stream = code_stream(SMALL, seed=51, triangles=7, per_triangle=[4, 1, 8, 2, 5, 3, 6], extreme=True,
                         tables=3, palettes=2)
    stalls = StallPattern(9, 0.3, 0.3)
    result = CocotbEngine(SMALL, engine).run(stream, stalls=stalls)
    assert np.array_equal(result.colors, fragment_stage_fixed(stream))
    assert result.counters == pysim.run(stream, stalls=stalls).counters
    assert result.engine == engine and result.counters["power_reloads"] > 1


@needs_icarus
def test_gbump_cosim_on_icarus_reports_like_every_engine(capsys):
    assert main(["cosim", "torus-spheres", "--engine", "icarus", "--size", "24x24", "--stall", "0.2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["engine"] == "icarus" and doc["equal"] and doc["mismatch_count"] == 0
    assert doc["fragments"] > 50 and doc["cycles"] == doc["counters"]["cycles"]
    assert doc["counters"]["colors_out"] == doc["fragments"]
    assert doc["coverage"]["input_stall_cycles"] == doc["counters"]["input_stall_cycles"] > 0


def test_a_missing_simulator_is_a_one_line_error(monkeypatch, capsys):
    monkeypatch.setattr(tools.shutil, "which", lambda name: None)
    assert main(["cosim", "torus-spheres", "--engine", "icarus", "--size", "16x16"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("the icarus engine cannot run: iverilog is not installed (apt-get install iverilog)")
    assert len(err.splitlines()) == 1
