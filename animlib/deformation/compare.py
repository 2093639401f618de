r"""The sheet's comparison of deformation methods, measured on one mesh.

:func:`compare_methods` bends one detailed bar (a cylinder with six ridges
along it) by 90 degrees with every method of the chapter and measures

* **detail preservation** -- the mean change of the magnitude of the uniform
  δ-coordinates relative to their mean,
  :math:`\langle\,\big||\delta_i'| - |\delta_i|\big|\,\rangle / \langle|\delta_i|\rangle`
  (rotation invariant: a rigidly turned ridge keeps its δ length);
* **speed** -- set-up time and the time of one update (ms);
* **intuitiveness** -- how many control values the user sets for the edit;
* **physical plausibility** -- volume change and mean edge stretch (a real
  elastic bar bent this way keeps its volume and barely stretches).

Barr's bend is the reference shape: the lattices, the cage and the handles
are all moved to where Barr's operator puts them, so every method is asked
for the same edit.  See ``course/13_deformation.ipynb``.
"""

from __future__ import annotations

import time

import numpy as np

from animlib._validation import check_array, check_scalar

from .barr import bend
from .cages import cage_deform, mean_value_coordinates
from .effd import cylindrical_lattice, effd, effd_parameters
from .ffd import ffd, lattice_control_points
from .laplacian import ARAPEditor, LaplacianEditor, delta_coordinates
from .meshes import cylinder_mesh, mesh_volume

__all__ = ["comparison_mesh", "bend_bar", "compare_methods"]

_LENGTH = 2.0


def comparison_mesh(n_around=36, n_along=40):
    """The detailed bar: radius 0.2 m (± 8 % ridges, six around), 2 m long along z, capped.

    Parameters
    ----------
    n_around : int, optional
        Vertices around each ring, ``>= 3``.
    n_along : int, optional
        Segments along the bar, ``>= 1``.

    Returns
    -------
    V : numpy.ndarray, shape (nv, 3)
        Vertices, metres, the bar from z = -1 to z = 1.
    F : numpy.ndarray of int, shape (nf, 3)
        Triangles, counter-clockwise seen from outside.

    Raises
    ------
    ValueError
        If ``n_around < 3`` or ``n_along < 1``.
    TypeError
        If a count is not an integer.

    See Also
    --------
    animlib.deformation.meshes.cylinder_mesh : the base mesh.
    compare_methods : the methods bend it.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> V, F = comparison_mesh(12, 8)
    >>> V.shape
    (110, 3)
    """
    V, F = cylinder_mesh(0.2, _LENGTH, n_around, n_along)
    phi = np.arctan2(V[:, 1], V[:, 0])
    ring = np.hypot(V[:, 0], V[:, 1]) > 1e-9
    V[ring, :2] *= (1.0 + 0.08 * np.cos(6 * phi[ring]))[:, None]
    return V, F


def bend_bar(points, angle=np.pi / 2):
    r"""Barr's bend of a bar along z (2 m, z in [-1, 1]) by ``angle``, bending towards +x.

    Barr's operator bends a bar along y in the y-z plane; the axes are
    relabelled cyclically (the bar's z becomes Barr's y, x becomes Barr's z),
    bent about the bottom end (:math:`y_0 = y_{\min} = -1`, :math:`k = \text{angle} / 2`)
    and relabelled back.  The top of the axis ends at
    :math:`(1/k)(1 - \cos 2k,\ 0,\ \sin 2k) + (0, 0, -1)`.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points of the bar, metres.
    angle : float, optional
        Total bend angle of the bar's axis, radians.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The bent points, metres.

    Raises
    ------
    ValueError
        If ``points`` is not a finite ``(N, 3)`` or ``angle`` is not finite.
    TypeError
        If ``angle`` is not a real number.

    See Also
    --------
    animlib.deformation.barr.bend : Barr's bend.
    compare_methods : the reference every method is measured against.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> np.round(bend_bar(np.array([[0.0, 0.0, 1.0]])), 6)        # 4/pi, 0, 4/pi - 1
    array([[1.27324, 0.     , 0.27324]])
    """
    points = check_array(points, "points", shape=(None, 3))
    angle = check_scalar(angle, "angle")
    k = angle / _LENGTH
    local = points[:, [1, 2, 0]]                       # (x, y, z) := (y, z, x): the bar along y
    out = bend(local, k, -1.0, -1.0, 1.0)
    return out[:, [2, 0, 1]]


def _timed(func, repeats=3):
    best = np.inf
    result = None
    for _ in range(repeats):
        start = time.perf_counter()
        result = func()
        best = min(best, time.perf_counter() - start)
    return result, best


def compare_methods(angle=np.pi / 2, n_around=36, n_along=40):
    r"""Bend the detailed bar with every method; one row (a dict) per method.

    Keys: ``method``, ``setup_ms``, ``update_ms``, ``controls``,
    ``detail_error`` (mean δ-length change over the mean δ length), ``volume_change``
    (relative), ``stretch`` (mean relative edge-length change),
    ``distance_to_barr`` (largest distance to Barr's bend, m), ``vertices``
    (the deformed mesh, for plotting) and ``faces``.

    Parameters
    ----------
    angle : float, optional
        Bend angle of the bar, radians.
    n_around, n_along : int, optional
        Resolution of `comparison_mesh`.

    Returns
    -------
    list of dict
        One row per method with the keys listed above.

    Raises
    ------
    ValueError
        If a count is out of range or ``angle`` is not finite (as in
        `comparison_mesh` and `bend_bar`).

    See Also
    --------
    comparison_mesh, bend_bar : the test case.
    animlib.deformation.ffd, animlib.deformation.effd, animlib.deformation.laplacian : the methods compared.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> rows = compare_methods(n_around=12, n_along=10)
    >>> [row["method"] for row in rows][:3]
    ['Barr bend', 'FFD (4x4x4 lattice)', 'EFFD (cylindrical lattice)']
    """
    V, F = comparison_mesh(n_around, n_along)
    delta0 = np.linalg.norm(delta_coordinates(V, F, "uniform"), axis=1)
    edges = np.unique(np.sort(np.concatenate([F[:, :2], F[:, 1:], F[:, ::2]]), axis=1), axis=0)
    length0 = np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1)
    volume0 = mesh_volume(V, F)
    rows = []

    def add(name, setup, update, controls, out):
        delta = np.linalg.norm(delta_coordinates(out, F, "uniform"), axis=1)
        length = np.linalg.norm(out[edges[:, 0]] - out[edges[:, 1]], axis=1)
        rows.append({
            "method": name, "setup_ms": 1e3 * setup, "update_ms": 1e3 * update,
            "controls": controls,
            "detail_error": float(np.mean(np.abs(delta - delta0)) / np.mean(delta0)),
            "volume_change": mesh_volume(out, F) / volume0 - 1.0,
            "stretch": float(np.mean(np.abs(length / length0 - 1.0))),
            "distance_to_barr": float(np.abs(out - reference).max()),
            "vertices": out, "faces": F,
        })

    reference, t = _timed(lambda: bend_bar(V, angle))
    add("Barr bend", 0.0, t, 1, reference)

    origin, axes = np.array([-0.3, -0.3, -1.0]), np.diag([0.6, 0.6, _LENGTH])
    rest = lattice_control_points(origin, axes, (4, 4, 4))
    moved = bend_bar(rest.reshape(-1, 3), angle).reshape(rest.shape)
    out, t = _timed(lambda: ffd(V, origin, axes, moved))
    add("FFD (4x4x4 lattice)", 0.0, t, rest.shape[0] * rest.shape[1] * rest.shape[2], out)

    lattice = cylindrical_lattice(0.3, _LENGTH, height_degree=3)
    params, t_setup = _timed(lambda: effd_parameters(V, lattice), repeats=1)
    moved = bend_bar(lattice.control_points.reshape(-1, 3), angle).reshape(lattice.control_points.shape)
    out, t = _timed(lambda: effd(V, lattice, moved, params=params))
    add("EFFD (cylindrical lattice)", t_setup, t, lattice.control_points[..., 0].size, out)

    cage, cage_faces = cylinder_mesh(0.32, _LENGTH + 0.1, 8, 4)
    W, t_setup = _timed(lambda: mean_value_coordinates(V, cage, cage_faces), repeats=1)
    scale = _LENGTH / (_LENGTH + 0.1)
    moved_cage = bend_bar(cage * [1.0, 1.0, scale], angle)
    out, t = _timed(lambda: cage_deform(W, moved_cage))
    # the cage was bent as if it had the bar's length: ends move with the bar
    add("cage (3D mean value coordinates)", t_setup, t, len(cage), out)

    top = np.flatnonzero(V[:, 2] > _LENGTH / 2 - 1e-9)
    bottom = np.flatnonzero(V[:, 2] < -_LENGTH / 2 + 1e-9)
    target = reference[top]
    editor, t_setup = _timed(lambda: LaplacianEditor(V, F, top, bottom), repeats=1)
    out, t = _timed(lambda: editor.solve(target))
    add("Laplacian editing (cotangent)", t_setup, t, 1, out)
    laplacian_result = out

    arap_editor, t_setup = _timed(lambda: ARAPEditor(V, F, top, bottom), repeats=1)
    import warnings

    from animlib.errors import ConvergenceWarning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        (out, report), t = _timed(lambda: arap_editor.solve(target, initial=laplacian_result,
                                                            iterations=40, tol=1e-6), repeats=1)
    add(f"ARAP ({report['iterations']} iterations)", t_setup, t, 1, out)
    return rows
