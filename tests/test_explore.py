"""``gbump explore``: the four outputs, the default on the front, the same points on a Dask cluster.

The exploration is small (six points, one scene at 32 x 24) and its gate
counts come from the gate counter's cache, shared with every other run on
this machine: a cold cache costs the synthesis of the six points once.
"""

import csv
import json

import pytest

from gbump.__main__ import main
from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError
from gbump.model.presets import PRESETS, preset_config
from gbump.testbench.executor import Executor
from gbump.testbench.explore.front import non_dominated
from gbump.testbench.explore.space import HELD, full_space

pytestmark = pytest.mark.xdist_group("explore")

ARGS = ["explore", "--budget", "6", "--scenes", "torus-spheres", "--size", "32x24"]
OUTPUTS = {"points.csv", "front.json", "front_bound.png", "front_error.png", "index.html"}
# What may differ between two evaluations of the same point: where its figures came from.
PROVENANCE = ("source", "cached")


def _points(out):
    with open(out / "points.csv") as f:
        return [{k: v for k, v in row.items() if k not in PROVENANCE} for row in csv.DictReader(f)]


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("explore") / "local"
    assert main([*ARGS, "--jobs", "2", "-o", str(out)]) == 0
    return out


def test_exploration_writes_the_outputs_with_the_default_on_the_front(local_run):
    assert OUTPUTS <= {p.name for p in local_run.iterdir()}
    front = json.loads((local_run / "front.json").read_text())
    assert front["objectives"][:4] == ["ge", "storage_bits_per_texel", "bound_lsb", "covered_mean_float"]
    assert front["points_evaluated"] == 6 and front["points_cached"] == 0
    defaults = [p for p in front["points"] if p["is_default"]]
    assert len(defaults) == 1 and defaults[0]["digest"] == EngineConfig().digest()
    rows = _points(local_run)
    assert len(rows) == 6 and {r["name"] for r in rows} >= set(PRESETS)
    assert sum(r["on_front"] == "True" for r in rows) == len(front["points"])
    # Each comparison over the whole frames and over the covered pixels (fewer, worse on average).
    for point in front["points"]:
        for mode in ("float", "ideal"):
            assert point[f"covered_max_{mode}"] == point[f"max_{mode}"] > 0
            assert point[f"covered_mean_{mode}"] > point[f"mean_{mode}"] > 0
            assert point[f"covered_psnr_{mode}"] < point[f"psnr_{mode}"]
        assert 0 < point["covered_pixels"] < 32 * 24
    for name in ("front_bound.png", "front_error.png"):
        assert (local_run / name).read_bytes()[:4] == b"\x89PNG"
    assert 'src="front_bound.png"' in (local_run / "index.html").read_text()


def test_a_second_run_with_resume_evaluates_nothing(local_run, tmp_path, capsys):
    assert main([*ARGS, "--resume", "-o", str(tmp_path)]) == 0
    assert "(0 evaluated, 6 cached" in capsys.readouterr().out
    assert _points(tmp_path) == _points(local_run)


def test_a_two_worker_dask_cluster_gives_the_same_points(local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:
        assert main([*ARGS, "--scheduler", cluster.scheduler_address, "-o", str(tmp_path)]) == 0
        with Executor(scheduler=cluster.scheduler_address) as executor:
            assert executor.map(abs, [-3, 2, -1]) == [3, 2, 1]
    front = json.loads((tmp_path / "front.json").read_text())
    assert front["points_evaluated"] == 6 and front["executor"].startswith("Dask scheduler tcp://127.0.0.1:")
    assert _points(tmp_path) == _points(local_run)


def test_unreachable_scheduler_is_one_line(tmp_path, capsys):
    assert main([*ARGS, "--scheduler", "localhost:1", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gbump explore: error: --scheduler must be a Dask scheduler address") and err.count("\n") == 1


def test_every_configuration_field_but_the_rasterizers_and_the_unit_switch_is_an_axis():
    space = full_space(EngineConfig(), min_lights=2)
    assert set(space.axes) == set(EngineConfig.field_docs()) - set(HELD)
    assert space.axes["n_lights"] == list(range(2, 9)) and space.axes["normal_source"] == ["palette", "direct"]
    assert space.config({"power_data_bits": 17, "intensity_frac_bits": 4}) is None  # contradicting fields
    assert space.contains(EngineConfig()) and all(space.contains(preset_config(n)) for n in PRESETS)


def test_front_keeps_exactly_the_non_dominated_points():
    rows = [{"a": 1, "b": 3}, {"a": 2, "b": 2}, {"a": 2, "b": 3}, {"a": 1, "b": 3}, {"a": 3, "b": 1}]
    mask = non_dominated(rows, (("a", "minimize"), ("b", "minimize")))
    assert mask.tolist() == [True, True, False, True, True]
    assert non_dominated(rows, (("a", "maximize"),)).tolist() == [False, False, False, False, True]


def test_presets_on_every_config_verb(tmp_path, capsys):
    assert main(["config", "--show", "--preset", "paper-lean"]) == 0
    shown = EngineConfig.from_toml(capsys.readouterr().out)
    assert shown == preset_config("paper-lean") and shown.n_lights == PRESETS["paper-lean"]["n_lights"]
    with pytest.raises(SystemExit):
        main(["config", "--preset", "paper-lean", "--config", "x.toml"])  # one or the other
    with pytest.raises(SystemExit):
        main(["render", "torus-spheres", "--preset", "no-such", "-o", str(tmp_path / "x.png")])
    with pytest.raises(ConfigError, match="unknown preset 'fast'; known presets: paper-lean, default"):
        preset_config("fast")


def test_an_engine_without_a_unit_has_a_valid_reference_with_both():
    from gbump.model.config import EngineConfig
    from gbump.testbench.explore.evaluate import with_both_units

    # Specular only, with 4-bit normals and 18-bit H beside 14 intensity bits: an 11-bit L
    # could not have them (4 + 11 - 2 < 14); diffuse only, the other way round.
    specular = EngineConfig(diffuse_unit=False, normal_bits=4, vector_bits=18, intensity_frac_bits=14,
                            power_data_bits=12)
    diffuse = EngineConfig(specular_unit=False, normal_bits=4, light_bits=18, vector_bits=4,
                           intensity_frac_bits=14, power_data_bits=12)
    for cfg in (specular, diffuse):
        full = with_both_units(cfg)
        assert full.units == ("diffuse", "specular")
        assert full.normal_bits == cfg.normal_bits and full.intensity_frac_bits == cfg.intensity_frac_bits
