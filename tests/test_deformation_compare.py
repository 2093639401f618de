"""The chapter's method comparison (one mesh, every method) and its pictures."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from animlib import deformation as dm


@pytest.fixture(scope="module")
def rows():
    return {row["method"].split(" (")[0]: row for row in dm.compare_methods(n_around=16, n_along=12)}


def test_every_method_bends_towards_barr(rows):
    """All methods land near Barr's bend; FFD and EFFD coincide (both cubic in z, linear in x and y)."""
    assert rows["Barr bend"]["distance_to_barr"] == 0.0
    assert abs(rows["Barr bend"]["volume_change"]) < 0.01          # det J = 1 - k z averages out
    np.testing.assert_allclose(rows["FFD"]["vertices"], rows["EFFD"]["vertices"], atol=1e-7)
    for name in ("FFD", "cage", "ARAP"):
        assert rows[name]["distance_to_barr"] < 0.3


def test_arap_beats_plain_laplacian_editing_on_stretch_and_volume(rows):
    """The rotation artefact: plain Laplacian editing stretches and shrinks the bar more than ARAP."""
    assert rows["ARAP"]["stretch"] < rows["Laplacian editing"]["stretch"]
    assert abs(rows["ARAP"]["volume_change"]) < abs(rows["Laplacian editing"]["volume_change"])


def test_bend_bar_keeps_centre_line_length():
    """The comparison's reference bend keeps the bar's axis 2 m long."""
    z = np.linspace(-1, 1, 2001)
    axis = np.stack([np.zeros_like(z), np.zeros_like(z), z], 1)
    out = dm.bend_bar(axis, np.pi / 2)
    assert abs(np.sum(np.linalg.norm(np.diff(out, axis=0), axis=1)) - 2.0) < 1e-6
    assert np.allclose(out[-1] - out[-2], [1e-3, 0, 0], atol=1e-6)   # ends pointing along +x
    assert np.allclose(out[-1], [4 / np.pi, 0, 4 / np.pi - 1], atol=1e-12)


def test_pictures_are_figures():
    """The chapter's cheap pictures build (matplotlib, no display)."""
    from animlib.viz import deformation as vz

    assert isinstance(vz.plot_cage_2d(3, 0.2, -0.1), Figure)
    assert isinstance(vz.plot_barr(0.2, 0.5, 45.0), Figure)
