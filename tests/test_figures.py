"""``gbump figures``: the gallery, and what each figure claims, measured."""

import json
import re
import subprocess
import sys

import pytest

from gbump.model.errors import GbumpError
from gbump.model.gallery.figures import FIGURES, select_figures


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    # Direct normals keep the run short (no palette to cluster); the claims hold either way.
    root = tmp_path_factory.mktemp("figures")
    config = root / "direct.toml"
    config.write_text('normal_source = "direct"\n')
    out = root / "gallery"
    p = subprocess.run([sys.executable, "-m", "gbump", "figures", "-o", str(out), "--size", "96x72",
                        "--config", str(config)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out, p.stdout, json.loads((out / "figures.json").read_text())["panels"]


def test_gallery_files(gallery):
    out, stdout, panels = gallery
    assert stdout.strip().endswith(f"gallery: {out / 'index.html'}")
    html = (out / "index.html").read_text()
    assert {f.number for f in FIGURES} == set(range(2, 11))
    for figure in FIGURES:
        assert f'id="figure{figure.number}"' in html
        for panel in figure.panels:
            for name in panels[panel.key]["files"].values():
                assert (out / name).stat().st_size > 100
                assert f'src="{name}"' in html
    # The metrics are under each panel.
    assert len(re.findall(r"PSNR against ideal", html)) == sum(len(f.panels) for f in FIGURES)


def test_figures_2_and_3_highlights_on_black_texels(gallery):
    panels = gallery[2]
    paper, classic = panels["2"], panels["3"]
    assert paper["black_texel_fragments"] == classic["black_texel_fragments"] > 100
    assert paper["black_texel_lsb"] > 3.0       # only highlights light a black texel
    assert classic["black_texel_lsb"] == 0.0    # the texture multiplied them away
    assert classic["mean_abs_lsb"] > 2 * paper["mean_abs_lsb"]


def test_figure_7_flat_shading_and_its_cures(gallery):
    panels = gallery[2]
    artifact, skip, interpolated = panels["7a"], panels["7b"], panels["7c"]
    assert artifact["flat_triangles"] > 0.3
    for cure in (skip, interpolated):
        assert cure["flat_triangles"] < 0.05
        assert cure["mean_abs_lsb"] < 0.6 * artifact["mean_abs_lsb"]


def test_figure_8_smooth_cylinder_from_a_baked_map(gallery):
    panels = gallery[2]
    baked, flat = panels["8"], panels["8-flat"]
    assert flat["flat_triangles"] > 0.9 and baked["flat_triangles"] == 0.0
    assert baked["mean_abs_lsb"] < 0.4 * flat["mean_abs_lsb"]
    # Figure 5B: a 16 x 1 map does about as well as the 64 x 1 one.
    assert panels["5b"]["mean_abs_lsb"] < 1.5 * baked["mean_abs_lsb"]


def test_figure_5_filtered_bump_vectors(gallery):
    panels = gallery[2]
    assert panels["5a"]["mean_abs_lsb"] < 0.8 * panels["5a-nearest"]["mean_abs_lsb"]


def test_figure_10_the_switch_off_removes_the_light_past_the_terminator_and_saves_cycles(gallery):
    panels = gallery[2]
    artifact, switched = panels["10a"], panels["10b"]
    assert switched["mean_abs_lsb"] < 0.3 * artifact["mean_abs_lsb"]
    assert switched["light_cycles"] < 0.8 * artifact["light_cycles"]


def test_unknown_figure():
    with pytest.raises(GbumpError, match="no figure 1"):
        select_figures([1, 2])
    p = subprocess.run([sys.executable, "-m", "gbump", "figures", "--only", "11"], capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "no figure 11" in p.stderr


def test_only_some_figures(tmp_path):
    p = subprocess.run([sys.executable, "-m", "gbump", "figures", "-o", str(tmp_path), "--only", "7",
                        "--size", "48x36"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    panels = json.loads((tmp_path / "figures.json").read_text())["panels"]
    assert set(panels) == {"7a", "7b", "7c"}
