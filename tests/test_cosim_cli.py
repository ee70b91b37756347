"""``gbump cosim``: exit 0 only on equal frames; a mismatch is reported and imaged."""

import json

import numpy as np
import pytest

from cosim_testing import verilator
from gbump.__main__ import main
from gbump.testbench.simulation import cosim


def test_the_default_scene_co_verifies(capsys):
    verilator("default")
    assert main(["cosim", "torus-spheres", "--size", "64x48", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["equal"] and doc["mismatch_count"] == 0 and doc["engine"] == "verilator"
    assert doc["fragments"] > 100
    assert doc["cycles_per_fragment"] == doc["cycles"] / doc["fragments"]
    assert set(doc["seconds"]) == {"render", "engine", "build"}
    assert doc["coverage"]["lights_used_2"] == doc["fragments"]
    assert doc["counters"]["input_stall_cycles"] > 0
    # The frames compared as every comparison is: whole frame, and the covered pixels.
    compare = doc["compare"]
    assert compare["against"] == "model" and compare["pixels"] == 64 * 48
    assert compare["max_abs_lsb"] == 0 and compare["psnr_db"] is None
    assert set(compare["covered"]) == {"psnr_db", "mean_abs_lsb", "max_abs_lsb", "pixels"}
    assert 0 < compare["covered"]["pixels"] < compare["pixels"] and compare["covered"]["max_abs_lsb"] == 0


class _Corrupting:
    """An engine whose RTL gets one colour channel wrong in every 50th fragment."""

    def __init__(self, engine):
        self.engine, self.name = engine, engine.name

    def run(self, stream, *args, **kwargs):
        result = self.engine.run(stream, *args, **kwargs)
        result.colors[::50, 1] ^= 1
        return result


def test_a_mismatch_exits_1_with_the_first_mismatches_and_images(tmp_path, capsys, monkeypatch):
    real = verilator("default")
    monkeypatch.setattr(cosim, "make_engine", lambda name, cfg: _Corrupting(real))
    out = tmp_path / "cosim"
    assert main(["cosim", "torus-spheres", "--size", "64x48", "-o", str(out)]) == 1
    text = capsys.readouterr().out
    assert "pixels differ" in text
    lines = [line for line in text.splitlines() if line.strip().startswith("pixel")]
    assert len(lines) == cosim.MISMATCHES_SHOWN
    assert "expected" in lines[0] and "got" in lines[0] and "triangle" in lines[0] and "gouraud" in lines[0]
    assert {p.name for p in out.iterdir()} == {"model.png", "rtl.png", "diff.png"}


def test_json_mismatches_name_pixel_triangle_inputs_expected_and_got(tmp_path, capsys, monkeypatch):
    real = verilator("default")
    monkeypatch.setattr(cosim, "make_engine", lambda name, cfg: _Corrupting(real))
    assert main(["cosim", "torus-spheres", "--size", "64x48", "--json", "-o", str(tmp_path)]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert not doc["equal"] and doc["mismatch_count"] > 0
    first = doc["mismatches"][0]
    assert set(first) == {"pixel", "fragment", "triangle", "inputs", "expected", "got"}
    assert abs(np.array(first["expected"]) - np.array(first["got"])).sum() == 1
    assert "normal" in first["inputs"] and "index" in first["inputs"]
    # One LSB off in one channel, on covered pixels only: the covered mean is the larger.
    whole, covered = doc["compare"], doc["compare"]["covered"]
    assert whole["max_abs_lsb"] == covered["max_abs_lsb"] == pytest.approx(1.0)
    assert covered["mean_abs_lsb"] > whole["mean_abs_lsb"] > 0


def test_bad_input_exits_2(capsys, tmp_path):
    assert main(["cosim", "no-such-scene", "--size", "32x32"]) == 2
    assert "unknown scene 'no-such-scene'" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text("n_lights = 99\n")
    assert main(["cosim", "torus-spheres", "--config", str(bad)]) == 2
    assert "n_lights" in capsys.readouterr().err


def _frame_parts(frame: cosim.FrameComparison):
    return frame.image.tolist(), frame.mismatch_count, frame.mismatches, frame.compare


def test_colours_equal_to_the_model_skip_the_frame_comparison_with_the_same_report():
    from gbump.model.config import EngineConfig
    from gbump.model.pipeline.render import render_scene
    from gbump.model.scene.description import load_scene

    render = render_scene(load_scene("torus-spheres"), EngineConfig(), "fixed", (64, 48), skip=True)
    same = render.colors.copy()
    short = cosim.compare_frames(render, same)
    assert short.image is render.image   # nothing composed
    assert _frame_parts(short) == _frame_parts(cosim.compare_frames(render, same, shortcut=False))
    assert short.mismatch_count == 0 and short.compare["max_abs_lsb"] == 0
    # One channel off by one LSB in some fragments: the whole comparison, shortcut or not.
    off = same.copy()
    off[::50, 1] ^= 1
    short = cosim.compare_frames(render, off)
    assert short.mismatch_count > 0 and short.image is not render.image
    assert _frame_parts(short) == _frame_parts(cosim.compare_frames(render, off, shortcut=False))
