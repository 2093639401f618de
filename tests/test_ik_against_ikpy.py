"""animlib.ik against ikpy (an independent IK library) on the same chains: forward kinematics,
the Jacobian (finite differences of ikpy's FK) and IK solutions (same end-effector positions)."""

import warnings

import ikpy.chain as ikpy_chain
import ikpy.link as ikpy_link
import numpy as np
import pytest

from animlib import ik
from animlib.testing import assert_array_close


def _to_ikpy(chain):
    """The same chain in ikpy: origin link, one URDF link per joint, a fixed end link."""
    links = [ikpy_link.OriginLink()]
    for i in range(chain.n_joints):
        low, high = chain.limits[i]
        bounds = (low, high) if np.all(np.isfinite(chain.limits[i])) else None
        links.append(ikpy_link.URDFLink(
            name=f"joint{i}", origin_translation=np.array(chain.offsets[i]),
            origin_orientation=np.zeros(3), rotation=np.array(chain.axes[i]), bounds=bounds))
    links.append(ikpy_link.URDFLink(name="end", origin_translation=np.array(chain.offsets[-1]),
                                    origin_orientation=np.zeros(3), joint_type="fixed"))
    mask = [False] + [True] * chain.n_joints + [False]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ikpy_chain.Chain(links, active_links_mask=mask, jax_precompile=False)


def _ikpy_fk(other, angles):
    return other.forward_kinematics(np.concatenate([[0.0], angles, [0.0]]))


def test_fk_equals_ikpy():
    """End position and orientation of animlib's FK equal ikpy's on random chains and angles."""
    rng = np.random.default_rng(0)
    for n in (1, 7, 12):
        chain = ik.random_chain(n, rng=rng)
        other = _to_ikpy(chain)
        for angles in rng.uniform(-np.pi, np.pi, (3, n)):
            frame = _ikpy_fk(other, angles)
            positions, _, rotation = ik.chain_forward_kinematics(chain, angles)
            assert_array_close(positions[-1], frame[:3, 3], atol=1e-12)
            assert_array_close(rotation, frame[:3, :3], atol=1e-12)


def test_jacobian_equals_finite_differences_of_ikpy_fk():
    """animlib's analytic Jacobian (position rows) equals central differences of ikpy's FK."""
    rng = np.random.default_rng(1)
    chain = ik.random_chain(7, rng=rng)
    other = _to_ikpy(chain)
    angles = rng.uniform(-2, 2, 7)
    h = 1e-6
    fd = np.stack([(_ikpy_fk(other, angles + h * e)[:3, 3] - _ikpy_fk(other, angles - h * e)[:3, 3])
                   / (2 * h) for e in np.eye(7)], axis=1)
    assert_array_close(ik.jacobian(chain, angles)[:3], fd, atol=1e-8)


@pytest.mark.parametrize("method", ["dls", "sdls", "ccd", "optimisation"])
def test_solutions_reach_the_same_end_positions_as_ikpy(method):
    """Where ikpy converges (1e-6 m), animlib reaches the same end position; ikpy's FK agrees."""
    chain = ik.random_chain(7, rng=2)
    other = _to_ikpy(chain)
    targets = ik.random_targets(chain, 4, rng=3)
    compared = 0
    for target in targets:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            solution = other.inverse_kinematics(target)
        ikpy_end = _ikpy_fk(other, solution[1:-1])[:3, 3]
        if np.linalg.norm(ikpy_end - target) > 1e-6:
            continue
        compared += 1
        result = ik.solve(chain, target, method=method)
        ours = _ikpy_fk(other, result.angles)[:3, 3]  # our angles through ikpy's FK
        assert np.linalg.norm(ours - ikpy_end) <= 2e-6
        assert np.linalg.norm(ours - target) <= 1e-6
    assert compared >= 3


def test_limited_chain_solutions_within_ikpy_bounds():
    """With joint limits, animlib's solution is within the bounds ikpy was given and reaches the
    target that ikpy reaches."""
    base = ik.random_chain(6, rng=4)
    limits = np.tile([-1.2, 1.2], (6, 1))
    chain = ik.serial_chain(base.axes, base.offsets, limits)
    other = _to_ikpy(chain)
    targets = ik.random_targets(chain, 4, rng=5)
    for target in targets:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            solution = other.inverse_kinematics(target)
        assert np.all(np.abs(solution[1:-1]) <= 1.2 + 1e-9)
        if np.linalg.norm(_ikpy_fk(other, solution[1:-1])[:3, 3] - target) > 1e-6:
            continue
        result = ik.solve(chain, target, method="optimisation")
        assert np.all(np.abs(result.angles) <= 1.2 + 1e-12)
        assert np.linalg.norm(_ikpy_fk(other, result.angles)[:3, 3] - target) <= 1e-6
