"""A fresh, non-editable install carries its data files (scenes, the teapot, the engines' descriptions, the
compiled kernels' sources) and finds them."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from gbump.model.scene.builtin import BUILTIN_SCENES

ROOT = Path(__file__).resolve().parents[1]

CHECK = """
import sys
from pathlib import Path
import gbump
assert Path(gbump.__file__).is_relative_to(sys.argv[1]), gbump.__file__
from gbump.model.scene.builtin import BUILTIN_SCENES
from gbump.model.scene.description import load_scene
from gbump.model.scene.teapot import teapot_control_points
from gbump.model.gallery.figures import FIGURES, _scene
for name in BUILTIN_SCENES:
    load_scene(name)
for figure in FIGURES:
    for panel in figure.panels:
        _scene(panel.scene)
from gbump.model.engines import ENGINES
from gbump.model.spec.compiled_stage import SOURCE
from gbump.model.pipeline.compiled_spans import SOURCE as SPANS
assert SOURCE.is_file() and SPANS.is_file(), (SOURCE, SPANS)
patches, vertices = teapot_control_points()
print(" ".join(BUILTIN_SCENES), patches.shape[0], vertices.shape[0], len(ENGINES))
"""


@pytest.mark.slow
def test_a_wheel_install_finds_its_data(tmp_path):
    source = tmp_path / "source"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    for name in ("cli", "model", "hdl", "testbench"):
        shutil.copytree(ROOT / name, source / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-compile",
                    "--target", str(target), str(source)], check=True, capture_output=True)
    env = {**os.environ, "PYTHONPATH": str(target)}
    p = subprocess.run([sys.executable, "-c", CHECK, str(target)], capture_output=True, text=True, env=env,
                       cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == [*BUILTIN_SCENES, "32", "306", "7"]


def test_builtin_scenes_are_the_data_files():
    assert "torus-spheres" in BUILTIN_SCENES and "teapot" not in BUILTIN_SCENES
    assert all(text.lstrip().startswith("#") and "[camera]" in text for text in BUILTIN_SCENES.values())
