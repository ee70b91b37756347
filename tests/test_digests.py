"""Images, fragment streams, cycle counts and RTL equal to ``tests/digests.json``.

A change that alters any of them on purpose regenerates the file in the same
commit (``make digests``); see ``tests/digests.py``.
"""

import pytest

from digests import (BUILTIN_SCENES, RTL_CONFIGS, RUNS, SIZES, cycle_digests, differences, load_reference,
                     render_digests, render_key, rtl_digests)
from gbump.model.config import EngineConfig

REFERENCE = load_reference()


def _check(section, got):
    expected = {key: REFERENCE[section].get(key) for key in got}
    lines = differences(expected, got, section)
    assert not lines, "digests differ (regenerate with `make digests` if meant):\n" + "\n".join(lines[:20])


@pytest.mark.parametrize("name", list(BUILTIN_SCENES))
def test_render(name):
    _check("render", render_digests(name, EngineConfig()))


def test_every_reference_is_checked():
    # The reference holds exactly what the tests compute: nothing unchecked, nothing missing.
    assert set(REFERENCE) == {"render", "cycles", "rtl"}
    assert set(REFERENCE["render"]) == {render_key(name, size, mode, skip) for name in BUILTIN_SCENES
                                        for size in SIZES for mode, skip in RUNS}
    assert set(REFERENCE["rtl"]) == set(RTL_CONFIGS)


@pytest.mark.xdist_group("verilator")
def test_cycles():
    got = cycle_digests(EngineConfig())
    assert set(got) == set(REFERENCE["cycles"])
    _check("cycles", got)


def test_rtl():
    _check("rtl", rtl_digests())


def test_a_changed_image_is_reported():
    # The comparison itself can fail: one changed digest is named.
    changed = {"render": {"x/64x64/fixed": {"image": "0", "stage": {"fragments": 3}}}}
    expected = {"render": {"x/64x64/fixed": {"image": "1", "stage": {"fragments": 3}}}}
    assert differences(expected, changed) == ["render/x/64x64/fixed/image: expected '1', got '0'"]
    assert differences(expected, {"render": {}}) == ["render/x/64x64/fixed: missing"]
