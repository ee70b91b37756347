import numpy as np
import pytest

from gbump.model.spec.fixedpoint import mul_unorm, round_shift, signed_code, unorm_code


@pytest.mark.parametrize("bits", range(4, 13))
def test_mul_unorm_is_exact_rounding_for_every_pair(bits):
    top = (1 << bits) - 1
    a = np.arange(top + 1, dtype=np.int64)
    exact = (2 * a[:, None] * a[None, :] + top) // (2 * top)
    assert np.array_equal(mul_unorm(a[:, None], a[None, :], bits), exact)


def test_round_shift_is_half_up():
    assert list(round_shift(np.array([0, 1, 2, 3, 4, 5, 6]), 2)) == [0, 0, 1, 1, 1, 1, 2]
    assert list(round_shift(np.array([3]), 0)) == [3]


def test_signed_code_holds_one_exactly_and_saturates_beyond():
    assert list(signed_code([1.0, -1.0, 0.0, 0.5, 0.25 / 127, 1.5, -2.0], 8)) == [127, -127, 0, 64, 0, 127, -127]
    assert list(signed_code([0.5 / 127], 8)) == [1]  # half up


def test_unorm_code():
    assert list(unorm_code([0.0, 1.0, 0.5, 2.0, -1.0], 255)) == [0, 255, 128, 255, 0]
