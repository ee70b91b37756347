"""Every bound of docs/numerics.md against the worst case an adversarial search finds.

``testbench/bench/adversarial.py`` builds the worst cases the derivation
names and random variations around them. A bound holds if nothing found
exceeds it, and is tight if the worst found is within 1.5x of it. The fast
subset runs in ``make test``; ``make verify`` runs the large search over
every configuration and shininess (``docs/numerics.md``, "How tight the
bounds are", gives its table).
"""

import pytest

from gbump.testbench.bench.adversarial import CONFIGS, SHININESS, SIZE, search_all

TIGHT = 1.5


def check(name, shininess, size, lights=(1, 4)):
    rows = search_all(CONFIGS[name], shininess, lights, size)
    for quantity, (found, bound) in rows.items():
        assert found <= bound * (1 + 1e-9), f"{name} s={shininess} {quantity}: found {found} above bound {bound}"
        assert bound <= TIGHT * found, f"{name} s={shininess} {quantity}: bound {bound} > 1.5 x found {found}"
    return rows


def test_default_bounds_hold_and_are_tight_at_shininess_32():
    check("default", 32.0, size=4)


@pytest.mark.verify
@pytest.mark.parametrize("shininess", SHININESS)
@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_every_bound_holds_and_is_tight(name, shininess):
    check(name, shininess, size=SIZE)
