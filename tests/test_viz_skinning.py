"""The skinning pictures' helper ``twist_transforms`` builds the rotation it says, and checks its input."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animlib.viz import skinning as vs


def test_twist_transforms_rotate_about_the_line_through_the_joint():
    """Bone 1's transform is SciPy's rotation by `twist` about the (normalised) axis through `joint`; bone 0 is still."""
    rng = np.random.default_rng(71)
    for _ in range(5):
        twist = rng.uniform(-np.pi, np.pi)
        joint = rng.normal(size=3)
        axis = rng.normal(size=3) * rng.uniform(0.1, 5.0)
        T = vs.twist_transforms(twist, joint, axis)
        R = Rotation.from_rotvec(twist * axis / np.linalg.norm(axis)).as_matrix()
        points = rng.normal(size=(7, 3))
        moved = points @ T[1, :3, :3].T + T[1, :3, 3]
        np.testing.assert_allclose(moved, (points - joint) @ R.T + joint, atol=1e-12)
        np.testing.assert_allclose(T[0], np.eye(4), atol=1e-15)


def test_twist_transforms_reject_bad_input_by_name():
    """A zero or malformed axis, a malformed joint and a non-finite twist raise, naming the argument."""
    with pytest.raises(ValueError, match="`axis` to be a non-zero vector"):
        vs.twist_transforms(0.5, axis=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"`axis` to have shape \(3,\)"):
        vs.twist_transforms(0.5, axis=(1.0, 0.0))
    with pytest.raises(ValueError, match=r"`joint` to have shape \(3,\)"):
        vs.twist_transforms(0.5, joint=(1.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="`twist`"):
        vs.twist_transforms(np.nan)
    with pytest.raises(TypeError, match="`twist`"):
        vs.twist_transforms("half a turn")


def test_draw_mesh_colours_faces_by_their_mean_value():
    """A face's colour is the colour map at the mean of its vertex values, scaled to [vmin, vmax]."""
    from matplotlib import colormaps

    from animlib.viz._common import new_figure

    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    F = np.array([[0, 1, 2]])
    values = np.array([0.2, 0.5, 0.8, 0.0])
    ax = new_figure().add_subplot(projection="3d")
    poly = vs.draw_mesh(ax, V, F, values, vmin=0.0, vmax=2.0)
    np.testing.assert_allclose(poly.get_facecolor()[0], colormaps["viridis"](0.25), atol=1e-12)


def test_draw_mesh_rejects_bad_input_by_name():
    """Equal vmin and vmax (was a silent division by zero), wrong values, faces or vertices raise by name."""
    from animlib.viz._common import new_figure

    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2]])
    ax = new_figure().add_subplot(projection="3d")
    with pytest.raises(ValueError, match="`vmax`"):
        vs.draw_mesh(ax, V, F, np.zeros(3), vmin=1.0, vmax=1.0)
    with pytest.raises(ValueError, match=r"`values` to have shape \(3,\)"):
        vs.draw_mesh(ax, V, F, np.zeros(4))
    with pytest.raises(ValueError, match="`faces`"):
        vs.draw_mesh(ax, V, np.array([[0, 1, 3]]))
    with pytest.raises(ValueError, match=r"`vertices` to have shape \(n, 3\)"):
        vs.draw_mesh(ax, V[:, :2], F)
