"""The paper's future work in the model: interpolated half and light vectors on whole frames."""

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.records import check_stream
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import load_scene
from gbump.__main__ import main
from gbump.testbench.bench.vectors import VARIANTS, format_table, gate_column, measure, variant_configs

SIZE = (64, 48)


def test_renderer_fills_weights_and_vertex_vectors():
    cfg = EngineConfig(half_vector="interpolated", light_vector="interpolated")
    result = render_scene(load_scene("torus-spheres"), cfg, "fixed", SIZE)
    stream = result.stream
    check_stream(stream)
    bary = stream.fragments["bary"].astype(np.int64)
    assert np.all(bary.sum(axis=1) == 1 << cfg.interp_frac_bits)
    assert np.ptp(bary[:, 0]) > (1 << cfg.interp_frac_bits) // 2   # weights vary across triangles
    tri = stream.triangles[np.unique(stream.fragments["triangle"])]
    for name in ("light_vertex", "half_vertex"):
        vectors = tri[name][:, :2].astype(np.float64) / (cfg.vector_one_of(name.removesuffix("_vertex")) - 1)   # 1.0 is one below; the scene's two bump lights
        assert np.allclose(np.linalg.norm(vectors, axis=-1), 1.0, atol=1e-3)
        # The three vertices' vectors differ: each is in its own vertex's frame.
        assert np.abs(vectors[:, :, 0] - vectors[:, :, 1]).max() > 0.01


def test_interpolated_vectors_cure_flat_shading():
    configs = variant_configs(EngineConfig(normal_source="direct"))
    assert list(configs) == list(VARIANTS)
    m = {name: measure("flat-artifact", cfg, SIZE) for name, cfg in configs.items()}
    assert m["constant"]["flat_triangles"] > 0.3
    assert m["interpolated L and H"]["flat_triangles"] == 0.0
    assert m["interpolated L and H"]["mean_abs_lsb"] < m["interpolated H"]["mean_abs_lsb"] < m["constant"]["mean_abs_lsb"]


def test_table_and_gate_column(capsys):
    cfg = EngineConfig()
    assert gate_column(cfg, synthesize=False) == "-"
    # A comparison's figures: the whole frame's, and the covered pixels' under "covered" (the table's).
    rows = [("s", name, {"psnr_db": 40.0, "mean_abs_lsb": 0.5, "max_abs_lsb": 9.0, "flat_triangles": 0.5,
                         "covered": {"psnr_db": 30.0, "mean_abs_lsb": 1.0, "max_abs_lsb": 9.0, "pixels": 100}})
            for name in VARIANTS]
    table = format_table(rows, {"constant": 1000.0, "interpolated H": 1500.0, "interpolated L and H": "-"})
    assert table.count("| s |") == 3 and "50.0 %" in table
    assert table.count("| 30.00 | 1.000 | 9.0 |") == 3 and "40.00" not in table
    assert "| interpolated H | 1,500 | × 1.50 |" in table and "| interpolated L and H | - | - |" in table
    assert main(["bench", "vectors", "--scenes", "flat-artifact", "--size", "24x18"]) == 0
    out = capsys.readouterr().out
    assert out.count("| flat-artifact |") == 3
    assert main(["bench", "vectors", "--scenes", "no-such-scene", "--size", "24x18"]) == 2
