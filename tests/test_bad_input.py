"""Bad input, case by case: one line on stderr naming what is wrong, the exit code, and no lost output.

Each case runs ``gbump`` in this process (as ``main(argv)``) in a folder that
holds the case's input files and an old output, ``old.png``, that no case
may harm. A case names the exit code and the words its one line must hold:
the offending key, file or value.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass, field

import numpy as np
import pytest

from gbump.__main__ import main
from gbump.model.image_io import write_image

OLD = b"an earlier output, which must survive every case\n"

SCENE = """
[camera]
position = [0, -5, 0]
{camera}
[[light]]
type = "{light}"
{light_keys}
[[object]]
mesh = "{mesh}"
{object_keys}
{bump}
"""


def scene(camera="", light="distant", light_keys='direction = [1, -1, 1]', mesh="sphere", object_keys="",
          bump=""):
    return SCENE.format(camera=camera, light=light, light_keys=light_keys, mesh=mesh, object_keys=object_keys,
                        bump=bump)


def obj(normal):
    return f"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn {normal}\nf 1//1 2//2 3//1\n"


@dataclass
class Case:
    id: str
    argv: list
    code: int
    named: tuple                   # words the one line must hold ({tmp} is the case's folder)
    files: dict = field(default_factory=dict)   # name -> text, or "heights:<value>" for an EXR


RENDER = ["render", "{tmp}/s.toml", "--size", "32x24"]

CASES = [
    # Outputs: folders for files and files for folders, checked before the work.
    Case("render -o a folder", ["render", "torus-spheres", "-o", "{tmp}"], 2, ("{tmp}", "is a folder, not a file")),
    Case("render -o under a file", ["render", "torus-spheres", "-o", "{tmp}/old.png/x.png"], 2,
         ("{tmp}/old.png", "is a file, not a folder")),
    Case("render -o unknown format", ["render", "torus-spheres", "-o", "{tmp}/x.nope"], 2, ("x.nope", "format")),
    Case("render bad --error-image before -o is written",
         ["render", "torus-spheres", "--size", "16x12", "-o", "{tmp}/old.png", "--compare", "float",
          "--error-image", "{tmp}"], 2, ("{tmp}", "is a folder")),
    Case("--error-image without --compare", ["render", "torus-spheres", "--error-image", "{tmp}/e.png"], 2,
         ("--error-image", "--compare")),
    Case("config --write a folder", ["config", "--write", "{tmp}"], 2, ("{tmp}", "is a folder, not a file")),
    Case("config --write under a file", ["config", "--write", "{tmp}/old.png/c.toml"], 2, ("old.png", "is a file")),
    Case("cosim -o a file", ["cosim", "torus-spheres", "-o", "{tmp}/old.png"], 2, ("old.png", "is a file, not a folder")),
    Case("figures -o a file", ["figures", "-o", "{tmp}/old.png"], 2, ("old.png", "is a file, not a folder")),
    Case("verilog -o a file", ["verilog", "-o", "{tmp}/old.png"], 2, ("old.png", "is a file, not a folder")),
    Case("compare -o a file", ["compare", "torus-spheres", "-o", "{tmp}/old.png"], 2, ("old.png", "is a file")),
    Case("bench -o a file", ["bench", "--quick", "-o", "{tmp}/old.png"], 2, ("old.png", "is a file, not a folder")),
    Case("vectors -o a file", ["vectors", "torus-spheres", "-o", "{tmp}/old.png"], 2, ("old.png", "is a file")),
    Case("explore -o a file", ["explore", "-o", "{tmp}/old.png"], 2, ("old.png", "is a file, not a folder")),
    Case("gates sweep --out a file", ["gates", "--sweep", "paper", "--out", "{tmp}/old.png"], 2, ("old.png", "is a file")),
    # Sizes: refused up front, naming the limit and the memory.
    Case("frame side over 16384", ["render", "torus-spheres", "--size", "20000x10"], 2, ("--size", "16384")),
    Case("frame size not WxH", ["render", "torus-spheres", "--size", "big"], 2, ("--size", "'big'")),
    Case("frame size zero", ["cosim", "torus-spheres", "--size", "0x10"], 2, ("--size", "0x10")),
    Case("cosim stream over the memory limit", ["cosim", "torus-spheres", "--size", "4096x4096"], 2,
         ("--size", "fragment stream", "4096x4096", "GiB")),
    Case("vectors stream over the memory limit", ["vectors", "torus-spheres", "--size", "8192x8192", "-o", "{tmp}/v"],
         2, ("--size", "fragment stream", "8192x8192", "GiB")),
    Case("mesh segments over the memory limit", RENDER, 2, ("object[0].segments", "triangles", "GiB"),
         {"s.toml": scene(object_keys="segments = [4096, 4096]")}),
    Case("mesh segments over 4096", RENDER, 2, ("object[0].segments", "5000"),
         {"s.toml": scene(object_keys="segments = [5000, 8]")}),
    Case("teapot density over 256", RENDER, 2, ("object[0].density", "300"),
         {"s.toml": scene(mesh="teapot", object_keys="density = 300")}),
    Case("bump size over 4096", RENDER, 2, ("object[0].bump.size", "8192"),
         {"s.toml": scene(bump='[object.bump]\npattern = "sphere-caps"\nsize = [8192, 8192]')}),
    Case("image bump resampled over 4096", RENDER, 2, ("object[0].bump.size",),
         {"s.toml": scene(bump='[object.bump]\npattern = "image"\nfile = "h.exr"\nsize = [8192, 8]'),
          "h.exr": "heights:0.5"}),
    # Near-zero vectors: a relative tolerance, the key named.
    Case("camera target 1e-200 from the position", RENDER, 2, ("camera.target", "too short"),
         {"s.toml": scene(camera="target = [0, -5, 1e-200]")}),
    Case("camera up of 1e-200", RENDER, 2, ("camera.up", "too short", "1e-200"),
         {"s.toml": scene(camera="up = [0, 0, 1e-200]")}),
    Case("camera up along the view", RENDER, 2, ("camera.up", "parallel"),
         {"s.toml": scene(camera="up = [0, 1, 0]")}),
    Case("light direction of 1e-320", RENDER, 2, ("light[0].direction", "too short"),
         {"s.toml": scene(light_keys="direction = [1e-320, 0, 0]")}),
    Case("spot direction of 1e-320", RENDER, 2, ("light[0].direction", "too short"),
         {"s.toml": scene(light="spot", light_keys="position = [0, -3, 0]\ndirection = [0, 1e-320, 0]")}),
    Case("zero attenuation", RENDER, 2, ("light[0].attenuation",),
         {"s.toml": scene(light="point", light_keys="position = [0, -3, 0]\nattenuation = [0, 0, 0]")}),
    Case("OBJ zero normal names its line", RENDER, 2, ("m.obj", "line 5", "vn"),
         {"s.toml": scene(mesh="obj", object_keys='file = "m.obj"'), "m.obj": obj("0 0 0")}),
    Case("OBJ 1e-200 normal is too short, not zero", RENDER, 2, ("m.obj", "line 5", "too short"),
         {"s.toml": scene(mesh="obj", object_keys='file = "m.obj"'), "m.obj": obj("0 1e-200 0")}),
    # Messages that say what is wrong.
    Case("scene path is a folder", ["render", "{tmp}"], 2, ("{tmp}", "is a folder, not a scene file")),
    Case("--config is a folder", ["render", "torus-spheres", "--config", "{tmp}"], 2, ("{tmp}", "is a folder")),
    Case("--config missing", ["config", "--config", "{tmp}/none.toml"], 2, ("none.toml", "no such")),
    Case("engine file with an extra table", ["config", "--config", "{tmp}/e.toml"], 2, ("e.toml", "'extra'"),
         {"e.toml": "[engine]\nn_lights = 2\n[extra]\nx = 1\n"}),
    Case("engine value out of range", ["config", "--config", "{tmp}/e.toml"], 2, ("e.toml", "n_lights"),
         {"e.toml": "[engine]\nn_lights = 0\n"}),
    Case("unknown scene", ["render", "no-such-scene"], 2, ("no-such-scene", "built-in")),
    Case("bump image missing", RENDER, 2, ("bump.file", "h.png", "no such file"),
         {"s.toml": scene(bump='[object.bump]\npattern = "image"\nfile = "h.png"')}),
    Case("bump heights outside [0, 1]", RENDER, 2, ("bump.file", "h.exr", "outside [0, 1]"),
         {"s.toml": scene(bump='[object.bump]\npattern = "image"\nfile = "h.exr"'), "h.exr": "heights:2.0"}),
    Case("texture outside [0, 1]", RENDER, 2, ("material.texture", "t.exr", "outside [0, 1]"),
         {"s.toml": scene(bump='[object.material]\ntexture = "t.exr"'), "t.exr": "heights:-1.0"}),
    # The clear ones that already worked stay clear.
    Case("scene not TOML", RENDER, 2, ("s.toml", "not valid TOML"), {"s.toml": "[camera\n"}),
    Case("unknown scene key", RENDER, 2, ("object[0].colour", "unknown key"),
         {"s.toml": scene(object_keys="colour = 1")}),
    Case("fov of 180", RENDER, 2, ("camera.fov", "180"), {"s.toml": scene(camera="fov = 180")}),
    Case("far before near", RENDER, 2, ("camera.far", "near"), {"s.toml": scene(camera="near = 5\nfar = 1")}),
    Case("light k over 1", RENDER, 2, ("light[0].k", "1.5"), {"s.toml": scene(light_keys="direction = [1, 0, 0]\nk = 1.5")}),
    Case("torus minor over major", RENDER, 2, ("object[0].minor",),
         {"s.toml": scene(mesh="torus", object_keys="major = 1\nminor = 2")}),
    Case("unknown mesh", RENDER, 2, ("object[0].mesh", "'cube'"), {"s.toml": scene(mesh="cube")}),
    Case("texture repeat zero", RENDER, 2, ("material.texture_repeat",),
         {"s.toml": scene(bump="[object.material]\ntexture_repeat = [0, 1]")}),
    Case("unknown unit setting", RENDER, 2, ("s.toml", "material.specular_blend", "'dark'"),
         {"s.toml": scene(bump='[object.material]\nspecular_blend = "dark"')}),
    Case("unit setting not a string", RENDER, 2, ("s.toml", "material.diffuse_blend"),
         {"s.toml": scene(bump="[object.material]\ndiffuse_blend = false")}),
    Case("unit switched off without unit_switch", RENDER, 2, ("s.toml", "material.diffuse_blend", "unit_switch"),
         {"s.toml": scene(bump='[object.material]\ndiffuse_blend = "facing"')}),
    Case("unit_switch not a boolean", ["render", "torus-spheres", "--config", "{tmp}/e.toml"], 2,
         ("e.toml", "unit_switch", "true or false"), {"e.toml": 'unit_switch = "yes"\n'}),
    Case("zero scale", RENDER, 2, ("object[0].scale",), {"s.toml": scene(object_keys="scale = 0")}),
    Case("palette takes nearest only", RENDER, 2, ("bump.filter", "palette"),
         {"s.toml": scene(bump='[object.bump]\npattern = "bricks"\nfilter = "bilinear"')}),
    Case("OBJ face names a missing vertex", RENDER, 2, ("m.obj", "line 3", "vertex 9"),
         {"s.toml": scene(mesh="obj", object_keys='file = "m.obj"'), "m.obj": "v 0 0 0\nv 1 0 0\nf 1 2 9\n"}),
    Case("stall probability of 1.5", ["cosim", "torus-spheres", "--stall", "1.5"], 2, ("stall", "1.5")),
    Case("unknown figure", ["figures", "--only", "x", "-o", "{tmp}/g"], 2, ("--only", "'x'")),
]


def _make_files(folder, files):
    for name, content in files.items():
        if content.startswith("heights:"):
            write_image(folder / name, np.full((4, 4, 3), float(content.split(":")[1])))
        else:
            (folder / name).write_text(content)


def run_case(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as e:   # argparse's usage errors
        code = e.code
    captured = capsys.readouterr()
    return code, captured.err


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case, tmp_path, capsys):
    _make_files(tmp_path, case.files)
    old = tmp_path / "old.png"
    old.write_bytes(OLD)
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = [a.replace("{tmp}", str(tmp_path)) for a in case.argv]
    code, err = run_case(argv, capsys)
    lines = err.splitlines()
    assert code == case.code, err
    assert len(lines) == 1, err
    for word in case.named:
        assert word.replace("{tmp}", str(tmp_path)) in lines[0], lines[0]
    assert "Traceback" not in err and "nan" not in lines[0].lower().split(":")[-1]
    assert old.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing half-written left behind


def test_suite_covers_enough_cases():
    assert len(CASES) >= 40


# What needs a process of its own: a closed pipe, resource limits, signals.

def _gbump(*argv, **options):
    return subprocess.run([sys.executable, "-m", "gbump", *argv], capture_output=True, text=True, **options)


def test_a_closed_stdout_ends_quietly():
    read, write = os.pipe()
    os.close(read)            # the reader is gone before gbump writes: every write is EPIPE
    try:
        done = subprocess.run([sys.executable, "-m", "gbump", "config", "--show"], stdout=write,
                              stderr=subprocess.PIPE, text=True)
    finally:
        os.close(write)
    assert done.stderr == ""
    assert done.returncode == 141


_LIMITED = textwrap.dedent("""
    import resource, sys
    kind, limit = getattr(resource, sys.argv[1]), int(sys.argv[2])
    resource.setrlimit(kind, (limit, resource.getrlimit(kind)[1]))
    from gbump.__main__ import main
    sys.exit(main(sys.argv[3:]))
""")


@pytest.mark.parametrize("kind, limit, words", [
    ("RLIMIT_FSIZE", 64, "file-size limit"),
    ("RLIMIT_AS", 3 << 30, "out of memory"),
], ids=["file-size", "memory"])
def test_yosys_under_a_resource_limit_says_so(tmp_path, kind, limit, words):
    engine = tmp_path / "small.toml"   # the smallest engine: elaboration is not what is tested
    engine.write_text("[engine]\nn_lights = 1\n")
    done = subprocess.run([sys.executable, "-c", _LIMITED, kind, str(limit), "verilog", "--config", str(engine),
                           "-o", str(tmp_path / "v")], capture_output=True, text=True)
    lines = done.stderr.splitlines()
    assert done.returncode == 2
    assert len(lines) == 1 and "Yosys" in lines[0] and words in lines[0], done.stderr


_GROUP = textwrap.dedent("""
    import sys
    from gbump.testbench import children
    print("started", flush=True)
    children.run(["sh", "-c", "sleep 60 & sleep 60 & echo $$ $(jobs -p); wait"])
""")


def _interruptible():
    # A child started from a job whose shell ignores SIGINT (a background job of a
    # script) inherits that; the tests' children start as a terminal's job would.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_an_interrupt_ends_the_child_process_group():
    parent = subprocess.Popen([sys.executable, "-c", _GROUP], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, preexec_fn=_interruptible)
    assert parent.stdout.readline().strip() == "started"
    time.sleep(1.0)           # the shell and its two sleeps are running
    group = [int(p) for p in subprocess.run(["pgrep", "-P", str(parent.pid)], capture_output=True,
                                             text=True).stdout.split()]
    assert len(group) == 1
    parent.send_signal(signal.SIGINT)
    parent.wait(5)
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        alive = subprocess.run(["pgrep", "-g", str(group[0])], capture_output=True, text=True).stdout.split()
        if not alive:
            break
        time.sleep(0.1)
    assert not alive, f"still running after the interrupt: {alive}"


_PALETTE = textwrap.dedent("""
    import numpy as np
    from gbump.model.config import EngineConfig
    from gbump.model.spec.palette import build_palette
    normals = np.random.default_rng(1).normal(size=(1 << 22, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    print("building", flush=True)
    while True:   # a build takes a second or two here: the interrupt comes during one, whatever the machine
        build_palette(EngineConfig(), normals)
""")


def test_an_interrupt_stops_a_palette_build_within_a_second():
    child = subprocess.Popen([sys.executable, "-c", _PALETTE], stdout=subprocess.PIPE, text=True,
                             preexec_fn=_interruptible)
    assert child.stdout.readline().strip() == "building"
    time.sleep(2.0)           # inside the sort by now: without the fix the interrupt waits for its end
    child.send_signal(signal.SIGINT)
    start = time.monotonic()
    child.wait(30)
    assert time.monotonic() - start < 1.0
    assert child.returncode == -signal.SIGINT


def test_warnings_are_held_back_beside_an_error(monkeypatch, capsys):
    import warnings

    from gbump.model.errors import GbumpError
    from gbump.verbs import config

    def run(args):
        warnings.warn("invalid value encountered in divide", RuntimeWarning)
        raise GbumpError("scene.toml: key 'x': bad")

    monkeypatch.setattr(config, "run", run)
    code, err = run_case(["config"], capsys)
    assert code == 2 and err.splitlines() == ["gbump config: error: scene.toml: key 'x': bad"]


def test_a_damaged_image_gives_one_line_and_no_libpng_chatter(tmp_path, capfd):
    write_image(tmp_path / "t.png", np.full((64, 64, 3), 0.5))
    data = (tmp_path / "t.png").read_bytes()
    (tmp_path / "t.png").write_bytes(data[:len(data) // 2])
    (tmp_path / "s.toml").write_text(scene(bump='[object.material]\ntexture = "t.png"'))
    try:
        code = main(["render", str(tmp_path / "s.toml"), "--size", "16x12"])
    except SystemExit as e:
        code = e.code
    err = capfd.readouterr().err   # the process's own stderr: what libpng would print lands here
    assert code == 2
    assert len(err.splitlines()) == 1 and "t.png" in err, err


def test_a_frame_over_the_memory_limit_is_refused_up_front(monkeypatch, capsys):
    from gbump.model import limits

    # Every side up to 16384 fits the limit now (docs/scenes.md); a lower limit shows the refusal.
    assert limits.frame_memory(16384, 16384) <= limits.MEMORY_LIMIT
    monkeypatch.setattr(limits, "MEMORY_LIMIT", limits.frame_memory(16384, 16384) - 1)
    code, err = run_case(["render", "torus-spheres", "--size", "16384x16384"], capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    for word in ("--size", "16384x16384", "GiB", "memory limit"):
        assert word in err, err


def test_an_image_file_too_large_is_refused_from_its_header():
    from gbump.model.errors import GbumpError
    from gbump.model.limits import check_image

    with pytest.raises(GbumpError, match=r"h\.exr: an image of 30000x30000x3 would take about .* GiB"):
        check_image(30000, 30000, 3, "h.exr")


def test_progress_is_silent_off_a_terminal_and_with_quiet_or_json(monkeypatch):
    import argparse

    from gbump.common import progress_display

    monkeypatch.setattr(sys.stdout, "isatty", lambda: True)
    assert progress_display(argparse.Namespace(quiet=False, json=False)) is not None
    assert progress_display(argparse.Namespace(quiet=True, json=False)) is None
    assert progress_display(argparse.Namespace(quiet=False, json=True)) is None
    monkeypatch.setattr(sys.stdout, "isatty", lambda: False)
    assert progress_display(argparse.Namespace(quiet=False, json=False)) is None


def test_an_image_bump_over_the_limit_is_refused_before_its_pixels_are_read(tmp_path, capsys, monkeypatch):
    from gbump.model import limits

    # A limit that a 64x64 image exceeds stands in for an 8192² one (which would take a minute to write).
    monkeypatch.setattr(limits, "MEMORY_LIMIT", limits.image_memory(32, 32, 3))
    write_image(tmp_path / "h.png", np.full((64, 64, 3), 0.5))
    text = scene(object_keys="segments = [3, 2]", bump='[object.bump]\npattern = "image"\nfile = "h.png"')
    (tmp_path / "s.toml").write_text(text)
    code, err = run_case(["render", str(tmp_path / "s.toml"), "--size", "8x8", "--quiet"], capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert "bump.file" in err and "64x64" in err and "memory limit" in err, err
