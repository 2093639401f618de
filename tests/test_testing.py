"""animlib.testing: the assertion helpers pass equal data, fail different data, and refuse bad tolerances."""

import numpy as np
import pytest

from animlib.rotations import matrix_from_quat, quat_normalize
from animlib.testing import assert_array_close, assert_quat_close, assert_rotation_close


def test_quaternions_pass_up_to_sign_and_fail_otherwise():
    """q and -q pass (the double cover); a different rotation fails naming the batch index."""
    rng = np.random.default_rng(71)
    q = quat_normalize(rng.normal(size=(5, 4)))
    assert_quat_close(q, -q)
    other = q.copy()
    other[3] = quat_normalize(rng.normal(size=4))
    with pytest.raises(AssertionError, match=r"at batch index \((np\.int64\()?3\b"):
        assert_quat_close(other, q)


def test_rotation_matrices_compare_elementwise():
    """Matrices of the same quaternions pass; a shape mismatch fails before any arithmetic."""
    rng = np.random.default_rng(72)
    R = matrix_from_quat(quat_normalize(rng.normal(size=(4, 4))))
    assert_rotation_close(R, R + 1e-12)
    with pytest.raises(AssertionError, match="shape mismatch"):
        assert_rotation_close(R[:3], R)


def test_array_close_never_broadcasts():
    """A (4, 1) result against a (4,) expectation fails although NumPy would broadcast it."""
    with pytest.raises(AssertionError, match=r"shape mismatch: got \(4, 1\), expected \(4,\)"):
        assert_array_close(np.zeros((4, 1)), np.zeros(4))


@pytest.mark.parametrize("call, error, match", [
    (lambda: assert_array_close([1.0], [1.0], rtol=-1e-3), ValueError, "`rtol` >= 0"),
    (lambda: assert_array_close([1.0], [1.0], atol="tight"), TypeError, "`atol` to be a real number"),
    (lambda: assert_quat_close([1.0, 0, 0, 0], [1.0, 0, 0, 0], atol=np.nan), ValueError, "`atol` to be finite"),
    (lambda: assert_rotation_close(np.eye(3), np.eye(3), atol=-1.0), ValueError, "`atol` >= 0"),
])
def test_bad_tolerances_raise_naming_the_argument(call, error, match):
    """A negative, NaN or non-numeric tolerance is the test's mistake: ValueError/TypeError, not a pass."""
    with pytest.raises(error, match=match):
        call()
