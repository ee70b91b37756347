"""The gate counter: documented figures of tiny circuits, monotonicity of the engine, cache, CLI."""

import json

import pytest
from amaranth.hdl import Module, Signal
from amaranth.lib import memory, wiring
from amaranth.lib.wiring import In, Out

from gbump.__main__ import main
from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError
from gbump.testbench.gates.estimate import (CELL_TRANSISTORS, FLOWS, GLUE, SynthesisError, cell_ge, gate_report,
                                   synthesize)
from gbump.testbench.gates.sweep import ACCURACY_SWEEP, PAPER_SWEEP, parse_sweep

# One worker runs every test here, so that the synthesis cache of the module fixtures is shared.
pytestmark = pytest.mark.xdist_group("gates")

# A small engine: the same units as the paper's, narrow enough to synthesize in seconds.
SMALL = EngineConfig(n_lights=1, normal_bits=6, vector_bits=6, light_bits=6, intensity_frac_bits=6, power_addr_bits=4,
                     power_data_bits=5, color_bits=4, palette_index_bits=3)


class RegisteredXor(wiring.Component):
    """``o <= a ^ b``, 8 bits: 8 XOR2 and 8 flip-flops (plus a reset gate per bit if ``with_reset``)."""

    a: In(8)
    b: In(8)
    o: Out(8)

    def __init__(self, with_reset: bool):
        self.with_reset = with_reset
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        q = Signal(8, reset_less=not self.with_reset)
        m.d.sync += q.eq(self.a ^ self.b)
        m.d.comb += self.o.eq(q)
        return m


class Table(wiring.Component):
    """A 16 x 9 memory with a write port and a synchronous read port."""

    w_en: In(1)
    w_addr: In(4)
    w_data: In(9)
    r_addr: In(4)
    r_data: Out(9)

    def __init__(self):
        super().__init__()
        self.memory = memory.Memory(shape=9, depth=16, init=[])

    def elaborate(self, platform):
        m = Module()
        m.submodules.memory = self.memory
        wp, rp = self.memory.write_port(), self.memory.read_port()
        m.d.comb += [wp.en.eq(self.w_en), wp.addr.eq(self.w_addr), wp.data.eq(self.w_data),
                     rp.addr.eq(self.r_addr), self.r_data.eq(rp.data)]
        return m


class TwoXors(wiring.Component):
    """Two registered-XOR units (one unused: synthesis removes it) and a glue XOR."""

    a: In(8)
    b: In(8)
    o: Out(8)

    def elaborate(self, platform):
        m = Module()
        m.submodules.used = used = RegisteredXor(with_reset=False)
        m.submodules.unused = unused = RegisteredXor(with_reset=False)
        m.d.comb += [used.a.eq(self.a), used.b.eq(self.b), unused.a.eq(self.a), unused.b.eq(self.b),
                     self.o.eq(used.o ^ self.a)]
        return m


# --- the documented figures (docs/gates.md, "A circuit to check the weights") --------------------

def test_registered_xor_gets_the_documented_figure():
    plain = synthesize(RegisteredXor(with_reset=False), flows=("flat", "ice40"))
    assert (plain.total.ge, plain.total.ff, plain.total.ram_bits) == (56.0, 8, 0)  # 8 x (3 + 4)
    assert plain.transistors == 4 * plain.total.ge  # Yosys's own estimate agrees with the weights
    assert plain.cells == {"$_XOR_": 8, "$_DFF_P_": 8}
    assert (plain.ice40["lut4"], plain.ice40["ff"], plain.ice40["bram"]) == (8, 8, 0)
    reset = synthesize(RegisteredXor(with_reset=True), flows=("flat",))
    assert (reset.total.ge, reset.total.ff) == (64.0, 8)  # the sync reset adds a NOR2 per bit


def test_memory_is_counted_as_ram_bits_and_as_logic():
    report = synthesize(Table(), flows=("flat", "units_logic"))
    assert report.total.ram_bits == 16 * 9 and report.total.ff == 0
    assert [(m["depth"], m["width"], m["read_ports"], m["write_ports"]) for m in report.memories] == [(16, 9, 1, 1)]
    # As logic: a flip-flop per bit plus the read register, and write decode and read multiplexers.
    assert report.logic.ff == 16 * 9 + 9
    assert report.logic.ge > 4 * report.logic.ff and report.logic.ram_bits == 0


def test_units_are_counted_apart_and_the_unused_one_is_gone():
    report = synthesize(TwoXors(), units={"RegisteredXor": "xor unit"}, flows=("flat", "units"))
    assert [(r.path, r.unit) for r in report.units] == [("top.used", "xor unit"), ("top", GLUE)]
    assert report.units[0].ram.ge == 56.0 and report.units[1].ram.ge == 8 * 3
    assert report.hierarchical.ge == sum(r.ram.ge for r in report.units) == report.total.ge


def test_progress_is_called_once_per_flow():
    seen = []
    synthesize(RegisteredXor(with_reset=False), flows=("flat", "units"), progress=seen.append)
    assert sorted(seen) == ["flat", "units"]


def test_a_cell_without_a_weight_is_an_error_not_zero():
    assert cell_ge({"$_NAND_": 2, "$_DFF_P_": 1, "$mem_v2": 1, "top.sub": 1}, submodules={"top.sub"}).ge == 6.0
    with pytest.raises(SynthesisError, match=r"\$_DLATCH_P_"):
        cell_ge({"$_DLATCH_P_": 1})
    assert CELL_TRANSISTORS["$_NAND_"] == 4  # the unit of a gate equivalent


def test_unknown_flow_is_rejected():
    with pytest.raises(ValueError, match="no synthesis flow"):
        synthesize(RegisteredXor(with_reset=False), flows=("asic",))


# --- the engine ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def gate_cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        root = tmp_path_factory.mktemp("gbump-cache")
        mp.setenv("GBUMP_CACHE", str(root))
        yield root


@pytest.fixture(scope="module")
def engine_reports(gate_cache):
    """Flat figures of the small engine and of one change each; per-unit ones of the small engine."""
    return {
        "small": gate_report(SMALL, flows=("flat", "units"), jobs=2),
        "two lights": gate_report(SMALL.replace(n_lights=2), flows=("flat",)),
        "8-bit normals": gate_report(SMALL.replace(normal_bits=8), flows=("flat",)),
        "no specular": gate_report(SMALL.replace(specular_unit=False), jobs=2),  # every flow: CLI tests reuse it
    }


def test_more_lights_or_wider_normals_never_cost_fewer_gates(engine_reports):
    small = engine_reports["small"].total
    assert engine_reports["two lights"].total.ge >= small.ge
    assert engine_reports["two lights"].total.ff >= small.ff
    assert engine_reports["8-bit normals"].total.ge >= small.ge
    assert engine_reports["8-bit normals"].total.ram_bits > small.ram_bits  # palette entries are wider


def test_removing_the_specular_unit_saves_gates_and_the_power_table(engine_reports):
    small, plain = engine_reports["small"], engine_reports["no specular"]
    assert plain.total.ge < small.total.ge
    assert plain.total.ram_bits == small.total.ram_bits - SMALL.power_entries * SMALL.power_data_bits


def test_engine_units_and_memories_follow_the_configuration(engine_reports):
    report = engine_reports["small"]
    units = report.by_unit()
    assert list(units) == ["blending unit", "light-loop controller", "palette", "power table", GLUE]
    assert sum(r.ram.ge for r in report.units) == report.hierarchical.ge
    bits = {}
    for m in report.memories:  # an interpolating power table is two banks
        bits[m["unit"]] = bits.get(m["unit"], 0) + m["bits"]
    assert bits == {"palette": SMALL.palette_entries * 3 * SMALL.normal_bits,
                    "power table": SMALL.power_entries * SMALL.power_data_bits}
    assert report.transistors == 4 * report.total.ge
    assert report.config_digest == SMALL.digest() and report.yosys_version.startswith("0.")


def test_second_run_comes_from_the_cache(engine_reports, gate_cache):
    again = gate_report(SMALL.replace(n_lights=2), flows=("flat",))
    assert again.cached and again.total == engine_reports["two lights"].total
    # A report of every flow serves a request for fewer.
    subset = gate_report(SMALL.replace(specular_unit=False), flows=("units",))
    assert subset.cached and subset.flows == list(FLOWS)
    assert any(p.name.startswith(SMALL.digest()) for p in (gate_cache / "gates").iterdir())


# --- command line ----------------------------------------------------------------------------------

def test_cli_report_and_sweep(engine_reports, tmp_path, capsys):
    plain = SMALL.replace(specular_unit=False)
    cfg_path = tmp_path / "plain.toml"
    plain.save(cfg_path)
    assert main(["gates", "--config", str(cfg_path), "--per-unit"]) == 0
    out = capsys.readouterr().out
    assert "[cached]" in out and f"{engine_reports['no specular'].total.ge:,.0f} GE" in out
    assert "light-loop controller" in out and "iCE40" in out

    assert main(["gates", "--config", str(cfg_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["total"]["ge"] == engine_reports["no specular"].total.ge and doc["paper_range"] == [10000, 25000]

    sweep = tmp_path / "one.toml"
    sweep.write_text('mode = "grid"\n[values]\nspecular_unit = [false]\n')
    out_dir = tmp_path / "out"
    assert main(["gates", "--config", str(cfg_path), "--sweep", str(sweep), "--out", str(out_dir)]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in out_dir.iterdir()) == ["one.csv", "one.md", "one.png"]
    csv_lines = (out_dir / "one.csv").read_text().splitlines()
    assert len(csv_lines) == 2 and "ge_memories_as_logic" in csv_lines[0]
    assert "| off |" in (out_dir / "one.md").read_text()
    assert (out_dir / "one.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("text, message", [
    ("[values]\nn_lights = [1, 9]\n", "bad.toml: [values] n_lights = 9: EngineConfig.n_lights must be"),
    ("[values]\ncolour_bits = [8]\n", "bad.toml: [values] unknown configuration field 'colour_bits'"),
    ("mode = 'all'\n[values]\nn_lights = [1]\n", "bad.toml: key 'mode' must be one of"),
    ("[values]\nn_lights = 2\n", "bad.toml: [values] key 'n_lights' must be a non-empty list"),
    ("[base]\nn_lights = 2\n", "bad.toml: needs a [values] table"),
    ("sweep = 1\n", "bad.toml: unknown key 'sweep'"),
])
def test_bad_sweep_file_is_one_line_naming_file_and_key(tmp_path, capsys, monkeypatch, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_sweep(text, str(path))
    monkeypatch.chdir(tmp_path)
    assert main(["gates", "--sweep", "bad.toml"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gbump gates: error: bad.toml: ") and err.count("\n") == 1


def test_bad_config_and_jobs_exit_2(tmp_path, capsys):
    bad = tmp_path / "engine.toml"
    bad.write_text("[engine]\nn_lights = 0\n")
    assert main(["gates", "--config", str(bad)]) == 2
    assert "engine.toml: key 'n_lights'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["gates", "--jobs", "0"])
    assert e.value.code == 2


def test_sweep_points_each_and_grid():
    default = EngineConfig()
    each = parse_sweep(f"[values]\nn_lights = [1, 2]\nnormal_bits = [6, {default.normal_bits}]\n")
    # n_lights = 4 and the default normal_bits are the base: the base appears once.
    assert default.n_lights == 4
    nb = default.normal_bits
    assert [(c.n_lights, c.normal_bits) for c in each.configs()] == [(1, nb), (2, nb), (4, 6), (4, nb)]
    grid = parse_sweep("mode = 'grid'\n[base]\nn_lights = 2\n[values]\nspecular_unit = [true, false]\n"
                       "normal_source = ['palette', 'direct']\n")
    assert len(grid.configs()) == 4 and all(c.n_lights == 2 for c in grid.configs())
    paper = PAPER_SWEEP.configs()
    # Every swept value off the default is a point of its own; the values equal to the default are the one base.
    off_default = sum(v != getattr(default, name) for name, vals in PAPER_SWEEP.values.items() for v in vals)
    assert len(paper) == len({c.digest() for c in paper}) == off_default + 1
    assert {c.n_lights for c in paper} == {1, 2, 3, 4} and {c.power_entries for c in paper} == {64, 128, 256, 512, 1024}
    accuracy = ACCURACY_SWEEP.configs()
    assert len(accuracy) == 11 and all(c.n_lights in (1, 4) for c in accuracy)
