import dataclasses
import json
import subprocess
import sys

import pytest

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError

INT_FIELDS = {f.name: f.metadata["range"] for f in dataclasses.fields(EngineConfig) if f.metadata["kind"] == "int"}
CHOICE_FIELDS = {f.name: f.metadata["choices"] for f in dataclasses.fields(EngineConfig) if f.metadata["kind"] == "choice"}
BOOL_FIELDS = [f.name for f in dataclasses.fields(EngineConfig) if f.metadata["kind"] == "bool"]


def test_defaults_are_the_papers_engine():
    cfg = EngineConfig()
    # H and L fit the paper's three 16-bit words per triangle.
    assert cfg.n_lights == 4 and cfg.vector_bits <= 16 and cfg.color_bits == 8
    assert cfg.normal_source == "palette" and cfg.palette_entries == 256
    assert cfg.pipeline_order == "diffuse-texture-specular"
    assert cfg.diffuse_unit and cfg.specular_unit


@pytest.mark.parametrize("name", sorted(INT_FIELDS))
def test_int_field_out_of_range_names_field_range_and_value(name):
    lo, hi = INT_FIELDS[name]
    for bad in (lo - 1, hi + 1):
        with pytest.raises(ConfigError) as e:
            EngineConfig(**{name: bad})
        assert str(e.value) == f"EngineConfig.{name} must be an integer between {lo} and {hi}, not {bad}"
    with pytest.raises(ValueError, match=f"EngineConfig.{name} must be an integer"):
        EngineConfig(**{name: True})
    with pytest.raises(ValueError, match=f"EngineConfig.{name} must be an integer"):
        EngineConfig(**{name: 4.0})


@pytest.mark.parametrize("name", sorted(CHOICE_FIELDS))
def test_choice_field_names_choices(name):
    with pytest.raises(ConfigError) as e:
        EngineConfig(**{name: "bogus"})
    choices = ", ".join(repr(c) for c in CHOICE_FIELDS[name])
    assert str(e.value) == f"EngineConfig.{name} must be one of {choices}, not 'bogus'"


@pytest.mark.parametrize("name", BOOL_FIELDS)
def test_bool_field_rejects_int(name):
    with pytest.raises(ConfigError, match=f"EngineConfig.{name} must be true or false, not 1"):
        EngineConfig(**{name: 1})


def test_relations_between_fields():
    with pytest.raises(ConfigError, match=r"intensity_frac_bits must be at most normal_bits \+ vector_bits - 2 = 6, not 8"):
        EngineConfig(normal_bits=4, vector_bits=4, intensity_frac_bits=8, power_data_bits=5)
    with pytest.raises(ConfigError, match=r"intensity_frac_bits must be at most normal_bits \+ light_bits - 2 = 7, not 8"):
        EngineConfig(normal_bits=4, light_bits=5, intensity_frac_bits=8, power_data_bits=5)
    limit = EngineConfig().intensity_frac_bits + 1
    with pytest.raises(ConfigError, match=f"power_data_bits must be at most intensity_frac_bits \\+ 1 = {limit}, not 12"):
        EngineConfig(power_data_bits=12)
    with pytest.raises(ConfigError, match="at least one of diffuse_unit and specular_unit"):
        EngineConfig(diffuse_unit=False, specular_unit=False)


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        EngineConfig().n_lights = 2


def test_toml_round_trip(tmp_path):
    cfg = EngineConfig(n_lights=2, normal_source="direct", pipeline_order="texture-blend", skip_unperturbed=True)
    path = tmp_path / "engine.toml"
    cfg.save(path)
    assert EngineConfig.load(path) == cfg
    assert EngineConfig.load(path).digest() == cfg.digest() != EngineConfig().digest()


def test_toml_flat_keys_accepted():
    assert EngineConfig.from_toml("n_lights = 3").n_lights == 3


@pytest.mark.parametrize("text, message", [
    ("[engine]\nlights = 3", "f.toml: unknown key 'lights' (known keys: n_lights,"),
    ("[engine]\nn_lights = 'four'", "f.toml: key 'n_lights': must be an integer between 1 and 8, not 'four'"),
    ("[engine]\nn_lights = 0", "f.toml: key 'n_lights': must be an integer between 1 and 8, not 0"),
    ("[engine]\nspecular_unit = 'yes'", "f.toml: key 'specular_unit': must be true or false, not 'yes'"),
    ("[engine]\nnormal_source = 'map'", "f.toml: key 'normal_source': must be one of 'palette', 'direct', not 'map'"),
    ("[engine]\ndiffuse_unit = false\nspecular_unit = false", "f.toml: EngineConfig needs at least one of"),
    ("[engine\n", "f.toml: not valid TOML"),
    ("[engine]\nk_bits = 9", "f.toml: key 'k_bits' is no longer a configuration field: the host folds each light's "
                             "spot/attenuation factor k into the slot's colours, so the engine holds no k; delete the line"),
])
def test_toml_errors_name_file_and_key(text, message):
    with pytest.raises(ConfigError) as e:
        EngineConfig.from_toml(text, "f.toml")
    assert str(e.value).startswith(message)
    assert "\n" not in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read configuration"):
        EngineConfig.load(tmp_path / "none.toml")


def test_cli_config_show_and_bad_file(tmp_path):
    out = subprocess.run([sys.executable, "-m", "gbump", "config", "--show"], capture_output=True, text=True)
    assert out.returncode == 0 and EngineConfig.from_toml(out.stdout) == EngineConfig()
    bad = tmp_path / "bad.toml"
    bad.write_text("[engine]\nnormal_bits = 40\n")
    out = subprocess.run([sys.executable, "-m", "gbump", "config", "--config", str(bad)], capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip() == f"gbump config: error: {bad}: key 'normal_bits': must be an integer between 4 and 18, not 40"
    assert "Traceback" not in out.stderr


def test_cli_bounds_for_some_lights_lit(capsys):
    from gbump.__main__ import main
    from gbump.model.spec.bounds import fragment_error_bound

    assert main(["config", "--bounds", "--lights", "1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["bounds"]["lights"] == 1
    assert doc["bounds"]["output_lsb"] == fragment_error_bound(EngineConfig(), 32.0, lights=1).output_lsb
    assert doc["bounds"]["output_lsb"] < fragment_error_bound(EngineConfig(), 32.0).output_lsb
    for key in ("dot", "diffuse", "specular", "diffuse_sum", "specular_sum", "lit", "textured", "output"):
        assert key in doc["bounds"]
    assert main(["config", "--bounds", "--lights", "5"]) == 2
    assert capsys.readouterr().err.strip() == "gbump config: error: --lights 5: the engine has 4 light slots (n_lights)"
