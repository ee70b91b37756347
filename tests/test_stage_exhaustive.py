"""Every stage function of the blending unit through Verilator against its namesake in the model.

``testbench/simulation/stage_checks.py`` lists the stages; each is driven
with every combination of its inputs where they total 24 bits or fewer, and
with every corner and 10^7 random vectors otherwise. ``make test`` runs the
reduced configuration's stages of 20 bits or fewer exhaustively and the rest
on their corners and 10^5 random vectors; ``make verify`` runs the whole
check on the reduced configuration and on the default
(``docs/verification.md``, "Exhaustive stage checks", gives its figures).
"""

import numpy as np
import pytest

from gbump.model.config import EngineConfig
from gbump.model.spec import fragment as model
from gbump.testbench.simulation.stage_checks import EXHAUSTIVE_BITS, RANDOM, REDUCED, run_checks, stage_checks

pytestmark = pytest.mark.xdist_group("stage-circuit")


def check(cfg, limit, random):
    results, _ = run_checks(cfg, random=random, limit=limit)
    by_stage = {(c.name, c.label): c for c in stage_checks(cfg)}
    for r in results:
        assert r.mismatches == 0, f"{r.stage} ({r.label}): {r.mismatches} of {r.vectors} differ, first {r.first}"
        c = by_stage[r.stage, r.label]
        if r.how == "exhaustive":
            assert c.exhaustive(limit) and r.vectors == c.combinations
        else:
            assert r.vectors >= random
    return results


def test_the_reduced_stages_of_20_bits_are_checked_exhaustively():
    results = check(REDUCED, limit=20, random=100_000)
    exhaustive = {r.stage for r in results if r.how == "exhaustive"}
    # Every stage of the power generator, in every form, is within reach of enumeration.
    assert {"power_address", "log_position", "interpolate_power", "specular_intensity",
            "diffuse_intensity", "dot_value", "mul_unorm"} <= exhaustive


def test_a_wrong_model_is_caught(monkeypatch):
    """The check can fail: a model that errs by one on one input code of one stage."""
    real = model.diffuse_intensity
    monkeypatch.setattr(model, "diffuse_intensity", lambda cfg, dot: real(cfg, dot) + (np.asarray(dot) == 37))
    results, _ = run_checks(REDUCED, random=1000, limit=20, only=lambda c: c.name == "diffuse_intensity")
    (r,) = results
    assert r.mismatches == 1 and r.first["inputs"] == {"dot": 37}
    assert r.first["model"]["fd"] == r.first["rtl"]["fd"] + 1


def test_the_reduced_configuration_keeps_most_stages_within_24_bits():
    """The reduced widths are chosen so that enumeration reaches all but the wide blends."""
    wide = {c.name for c in stage_checks(REDUCED) if not c.exhaustive()}
    assert wide == {"combine_fixed", "interpolate_vector"}


@pytest.mark.verify
@pytest.mark.parametrize("cfg", [REDUCED, EngineConfig()], ids=["reduced", "default"])
def test_every_stage_on_every_combination_or_corners_and_ten_million(cfg):
    check(cfg, EXHAUSTIVE_BITS, RANDOM)
