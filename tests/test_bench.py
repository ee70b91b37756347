"""``gbump bench``: the measurements, the outputs, the Pareto fronts, the peer."""

import csv
import json
import math

import pytest

from cosim_testing import MINIMAL, verilator
from gbump.__main__ import main
from gbump.testbench.bench.sweep import BenchOptions, peer_comparison, run_bench
from gbump.testbench.bench.points import FULL, QUICK, BenchPoint, point_scene
from gbump.testbench.bench.report import pareto_front, pooled_psnr, summarize
from gbump.model.errors import ConfigError
from gbump.model.scene.description import load_scene


def test_a_quick_bench_point_measures_error_time_cycles_and_skips(tmp_path, capsys):
    verilator("default")
    out = tmp_path / "bench"
    argv = ["bench", "--quick", "--points", "default", "--scenes", "teapot-mexican-hat", "--size", "40x30",
            "--no-gates", "--no-peer", "-o", str(out)]
    assert main(argv) == 0
    assert "| default | palette | nearest |" in capsys.readouterr().out
    assert {p.name for p in out.iterdir()} >= {"bench.csv", "summary.csv", "skips.csv", "bench.md", "bench.json",
                                              "pareto_time.png"}
    rows = list(csv.DictReader(open(out / "bench.csv")))
    assert len(rows) == 1
    row = json.loads((out / "bench.json").read_text())["rows"][0]
    assert row["model_equal"] and row["rtl_equal"] and row["fragments_out"] == row["fragments"] > 100
    assert 0 < row["mean_float"] <= row["max_float"] <= row["bound_float"]
    assert row["mean_ideal"] > row["mean_float"]   # the algorithm costs more than the quantization
    # Every fragment-light cycle the culling saved is a clock cycle the RTL did not spend.
    saved = row["light_cycles_no_skip"] - row["light_cycles"]
    assert saved > 0 and row["rtl_cycles_no_skip"] - row["rtl_cycles"] == saved
    assert row["frame_us"] == pytest.approx(row["rtl_cycles"] / 100)
    assert row["ops_saved_enabled_only"] > 0
    text = (out / "bench.md").read_text()
    assert "## What skipping saves" in text and "## The fragment stage's shortcuts" in text
    assert "gbump bench --quick --points default" in text


@pytest.mark.xdist_group("bench-gates")
def test_a_bench_with_gate_counts_draws_its_fronts(tmp_path):
    verilator("minimal")
    point = BenchPoint("minimal", MINIMAL)
    options = BenchOptions(points=(point,), scenes=("flat-artifact",), size=(24, 18), out=tmp_path, sweep="test",
                           peer=False, fast_path_repeat=1)
    report = run_bench(options)
    summary = report["summaries"][0]
    assert summary["ge"] > 1000 and summary["equal"] and summary["within_bound"]
    assert all(members == ["minimal"] for members in report["fronts"].values())
    assert (tmp_path / "pareto_gates.png").stat().st_size > 10_000


def test_pareto_fronts_keep_what_nothing_beats():
    items = [{"point": "a", "ge": 10, "err": 5.0}, {"point": "b", "ge": 20, "err": 1.0},
             {"point": "c", "ge": 15, "err": 6.0}, {"point": "d", "ge": 20, "err": 0.5},
             {"point": "e", "ge": 10, "err": 5.0}, {"point": "f", "ge": 30, "err": 0.5}]
    assert [s["point"] for s in pareto_front(items, "ge", "err")] == ["a", "e", "d"]
    assert pareto_front([{"point": "x", "ge": 1}], "ge", "err") == []


def test_summaries_pool_the_scenes():
    row = {"point": "p", "normal_source": "palette", "bump_filter": "nearest", "normal_bits": 10, "vector_bits": 16,
           "light_bits": 11, "color_bits": 8, "power_addr_bits": 8, "power_data_bits": 9, "model_ms": 2.0, "model_equal": True,
           "bound_float": 9.0}
    rows = [dict(row, psnr_float=40.0, max_float=3.0, mean_float=0.2, psnr_ideal=30.0, max_ideal=9.0, mean_ideal=1.0),
            dict(row, psnr_float=math.inf, max_float=0.0, mean_float=0.0, psnr_ideal=30.0, max_ideal=4.0,
                 mean_ideal=3.0)]
    (s,) = summarize(rows)
    assert s["psnr_float"] == pytest.approx(40 + 10 * math.log10(2))   # half the pixels error-free
    assert s["psnr_ideal"] == pytest.approx(30.0) and s["max_ideal"] == 9.0 and s["mean_ideal"] == 2.0
    assert s["model_ms"] == 2.0 and s["within_bound"] and s["equal"]
    assert pooled_psnr([math.inf, math.inf]) == math.inf


def test_the_sweeps_hold_what_the_issue_asks_for():
    names = [p.name for p in FULL]
    assert len(set(names)) == len(names) and {p.name for p in QUICK} <= set(names)
    varied = {field for p in FULL for field in ("normal_bits", "vector_bits", "light_bits", "color_bits",
                                                 "power_addr_bits", "power_data_bits", "normal_source")
              if getattr(p.cfg, field) != getattr(FULL[0].cfg, field)}
    assert varied == {"normal_bits", "vector_bits", "light_bits", "color_bits", "power_addr_bits",
                      "power_data_bits", "normal_source"}
    assert {p.bump_filter for p in FULL} == {"nearest", "bilinear"}
    with pytest.raises(ConfigError, match="nearest bump filtering only"):
        BenchPoint("bad", FULL[0].cfg, "bilinear")
    scene = point_scene(load_scene("torus-spheres"), FULL[-1])
    assert {obj.bump.filter for obj in scene.objects} == {"bilinear"}


def test_unknown_points_and_scenes_exit_2(tmp_path, capsys):
    assert main(["bench", "--points", "nope", "-o", str(tmp_path)]) == 2
    assert "unknown bench point 'nope'" in capsys.readouterr().err
    assert main(["bench", "--scenes", "no-such-scene", "-o", str(tmp_path)]) == 2
    assert "unknown scene" in capsys.readouterr().err


def test_the_peer_is_timed_before_and_after_the_model_in_the_same_run(tmp_path):
    # A stand-in peer with the real one's output: the comparison's arithmetic, whatever is installed.
    peer = tmp_path / "peer.py"
    peer.write_text("import sys\nprint(f'llvmpipe {sys.argv[1]}: median 12.5 ms/frame')\n")
    result = peer_comparison(32, 1, peer)
    assert result["runs_ms"] == [12.5, 12.5] and result["peer_ms"] == 12.5
    assert result["ratio"] == pytest.approx(result["model"]["frame_ms"] / 12.5)
    assert result["model"]["fragments"] > 0


def test_a_peer_that_cannot_run_says_why(tmp_path):
    assert peer_comparison(32, 1, tmp_path / "absent.py")["skipped"] == f"no peer script at {tmp_path / 'absent.py'}"
    peer = tmp_path / "peer.py"
    peer.write_text("raise SystemExit('ModuleNotFoundError: No module named moderngl')\n")
    reason = peer_comparison(32, 1, peer)["skipped"]
    assert reason.startswith("ModuleNotFoundError: No module named moderngl") and "'peer' extra" in reason


def test_the_render_bench_times_palette_builds_and_names_a_bad_pattern():
    import subprocess
    import sys

    from gbump.testbench.bench.render import table, time_palettes

    palettes = time_palettes(["sphere-caps", "mexican-hat"], side=64)
    assert set(palettes) == {"sphere-caps", "mexican-hat"}
    assert all(p["seconds"] > 0 and 0 < p["distinct_normals"] <= 64 * 64 for p in palettes.values())
    lines = table({"size": 64, "model": {"frame_ms": 1.0, "stages_ms": {}, "fragments": 1, "shaded": 1,
                                         "triangles_drawn": 1, "triangles": 1},
                   "process": {"process_s": 1.0}, "memory": {}, "palette": palettes, "peer": {"skipped": "x"}})
    assert any("palette build, mexican-hat 64²" in line for line in lines)
    done = subprocess.run([sys.executable, "-m", "gbump", "bench", "render", "--palette", "waves"],
                          capture_output=True, text=True)
    assert done.returncode == 2 and "pattern must be one of" in done.stderr and "'waves'" in done.stderr


def test_the_render_bench_times_start_up_to_the_first_work():
    from gbump.testbench.bench.render import table, time_startup

    startup = time_startup(64, runs=1)
    assert len(startup["runs_s"]) == 1 and 0 < startup["startup_s"] < 60
    assert len(startup["numpy_runs_s"]) == 1 and 0 < startup["numpy_s"] < 60
    lines = table({"size": 64, "model": {"frame_ms": 1.0, "stages_ms": {}, "fragments": 1, "shaded": 1,
                                         "triangles_drawn": 1, "triangles": 1},
                   "process": {"process_s": 1.0}, "startup": startup, "memory": {}, "peer": {"skipped": "x"}})
    assert any(line.startswith("| its start-up to the first work, median of 1 warm") for line in lines)
    assert any(line.startswith("| beside it, Python importing NumPy alone") for line in lines)
