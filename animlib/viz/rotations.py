"""Pictures, animations and the interactive gimbal of the rotations chapter.

See ``course/00_conventions.ipynb`` and ``course/03_rotations.ipynb``. All the
maths comes from :mod:`animlib.rotations` (quaternions scalar-first
``(w, x, y, z)``, active rotations ``p' = R p``, point sets rotated as
``P @ R.T``, radians); this module only draws. Degrees appear only in labels
and on the widget's sliders.

Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure` that is
not registered with ``pyplot``: end a notebook cell with it to show it once.
``animate_*`` return a :class:`matplotlib.animation.FuncAnimation`; show it with
``IPython.display.HTML(anim.to_jshtml())``.
"""

from __future__ import annotations

from dataclasses import dataclass

import ipywidgets as widgets
import numpy as np
from matplotlib import animation
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from animlib import rotations as rot
from animlib._validation import check_array, check_scalar
from animlib.viz._common import (
    AXIS_COLORS,
    airplane_mesh,
    circle_points,
    draw_frame,
    figure_to_png,
    new_axes_3d,
    new_figure,
    style_axes_3d,
)

__all__ = [
    "GimbalGeometry",
    "GimbalView",
    "GimbalWidget",
    "gimbal_geometry",
    "draw_body",
    "draw_gimbal",
    "gimbal_widget",
    "plot_gimbal_lock_demo",
    "plot_quat_from_matrix_error",
    "plot_interpolation_comparison",
    "plot_spline_comparison",
    "animate_orientations",
    "animate_slerp",
    "plot_right_handed_frame",
    "plot_active_rotation",
    "plot_point_set_rotation",
    "plot_fixed_vs_euler",
    "plot_double_cover",
    "plot_scalar_order",
    "plot_batch_orientations",
    "plot_angle_units",
]

#: Radii of the outer, middle and inner gimbal rings.
RING_RADII = (1.15, 0.97, 0.80)
#: Size of the airplane inside the gimbal.
BODY_SCALE = 0.62
#: Colours of the airplane's fuselage, wings and tail fin (the fin points to local +z).
PART_COLORS = ("#b0b4b8", "#4e79a7", "#f28e2b")
#: Below this distance to lock (rad) the gimbal is reported as locked.
LOCK_TOLERANCE = np.radians(0.5)
_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


# --------------------------------------------------------------------------
# the gimbal
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class GimbalGeometry:
    """Where the parts of a three-ring gimbal are, for one angle triple.

    Rings are listed from the outermost (mounted on the world) to the innermost
    (which carries the body). Ring ``k`` turns by ``angles[angle_index[k]]``
    about its axle ``axis_names[k]``, an axis of the ring that holds it.

    Attributes
    ----------
    frames : ndarray, shape (3, 3, 3)
        Orientation of each ring; ``frames[2]`` is the body's rotation matrix.
    axles : ndarray, shape (3, 3)
        World direction of each ring's axle (unit vectors).
    rings : ndarray, shape (3, n_points, 3)
        Points of each ring: the circle of radius ``radii[k]`` in the plane of
        its own axle and the next inner axle, rotated by ``frames[k]``.
    planes : tuple of (int, int)
        The local coordinate plane of each ring before rotation.
    angle_index : tuple of int
        Which angle (slider) turns each ring.
    axis_names : tuple of str
        The axle letter of each ring.
    lock_distance : float
        :func:`animlib.rotations.gimbal_lock_distance` of the angles (rad).

    See Also
    --------
    course/03_rotations.ipynb : the chapter notebook.
    """

    frames: np.ndarray
    axles: np.ndarray
    rings: np.ndarray
    planes: tuple
    angle_index: tuple
    axis_names: tuple
    lock_distance: float


def _check_kind(kind):
    if kind not in ("euler", "fixed"):
        raise ValueError(f"Expected `kind` to be 'euler' or 'fixed', got {kind!r}")
    return kind


def _matrix_function(kind):
    return rot.matrix_from_euler_angles if kind == "euler" else rot.matrix_from_fixed_angles


def gimbal_geometry(angles, order="xyz", kind="euler", *, radii=RING_RADII, n_points=97):
    r"""Geometry of the gimbal that realises ``angles`` (rad) in the given order.

    Euler angles (local axes) ``order="xyz"`` are a gimbal whose outer ring
    turns about world x by ``a``, whose middle ring turns about the outer
    ring's y by ``b`` and whose inner ring turns about the middle ring's z by
    ``c``: the frame of the ring ``k`` is the Euler matrix with the angles
    after ``k`` set to zero. Fixed angles (global axes) apply the *first*
    angle innermost: fixed ``"xyz"`` is ``R_z(c) R_y(b) R_x(a)``, so the outer
    ring turns about z by ``c``.

    .. math::

        M_1 = E(a, 0, 0),\quad M_2 = E(a, b, 0),\quad M_3 = E(a, b, c) = R

    At gimbal lock (万向节死锁) the inner axle ``M_3 e_3`` is parallel to the
    outer one ``M_1 e_1`` and the outer and middle rings lie in one plane.

    Parameters
    ----------
    angles : array_like, shape (3,)
        The angle triple in radians, in the order the rotations are applied.
    order : str
        Axis order, one of :data:`animlib.rotations.AXIS_ORDERS`.
    kind : {"euler", "fixed"}
    radii : tuple of 3 floats
        Radii of the outer, middle and inner ring.
    n_points : int
        Points per ring (the last repeats the first).

    Returns
    -------
    GimbalGeometry

    Raises
    ------
    ValueError
        If ``angles`` or ``radii`` do not have shape (3,) or are not finite, ``order`` is not an
        axis order, ``kind`` is neither "euler" nor "fixed", or ``n_points`` < 3.
    TypeError
        If ``n_points`` is not an integer or an array is not numeric.

    See Also
    --------
    animlib.rotations.gimbal_lock_distance : the distance to lock.
    animlib.rotations.matrix_from_euler_angles : the ring frames.
    draw_gimbal : draws this geometry.
    course/03_rotations.ipynb : the chapter notebook.

    Examples
    --------
    >>> g = gimbal_geometry([0.0, np.pi / 2, 0.0], "xyz")
    >>> round(float(abs(g.axles[0] @ g.axles[2])), 12)  # inner axle along the outer one: locked
    1.0
    """
    angles = check_array(angles, "angles", shape=(3,))
    _check_kind(kind)
    lock = float(rot.gimbal_lock_distance(angles, order, kind))  # validates `order`
    n_points = check_scalar(n_points, "n_points", low=3, integer=True)
    radii = check_array(radii, "radii", shape=(3,))
    angle_index = (0, 1, 2) if kind == "euler" else (2, 1, 0)
    # ring k keeps the angles of rings 0..k and zeroes the others
    keep = np.tril(np.ones((3, 3)))[:, np.argsort(angle_index)]
    frames = _matrix_function(kind)(keep * angles, order)
    names = tuple(order[i] for i in angle_index)
    planes = []
    for k in range(3):
        own = _AXIS_INDEX[names[k]]
        if k < 2:
            other = _AXIS_INDEX[names[k + 1]]
        else:
            other = ({0, 1, 2} - {own, _AXIS_INDEX[names[1]]}).pop()
        planes.append((own, other))
    circles = np.stack([circle_points(n_points, plane, radius)
                        for plane, radius in zip(planes, radii)])
    rings = np.einsum("kij,knj->kni", frames, circles)
    axles = np.stack([frames[k][:, planes[k][0]] for k in range(3)])
    return GimbalGeometry(frames=frames, axles=axles, rings=rings, planes=tuple(planes),
                          angle_index=angle_index, axis_names=names, lock_distance=lock)


def _body_triangles(matrix, scale=BODY_SCALE):
    vertices, faces, _ = airplane_mesh(scale)
    return (vertices @ np.asarray(matrix).T)[faces]


def draw_body(ax, matrix=None, *, scale=BODY_SCALE, alpha=1.0, edgecolor="k"):
    """Draw the airplane rotated by ``matrix`` (points ``P @ R.T``) into a 3D axes.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    matrix : array_like, shape (3, 3), optional
        Rotation matrix R of the body (identity if None). The nose points along the body's x
        axis, the wings along y and the tail fin along +z.
    scale : float, optional
        Size of the airplane (nose at ``x = scale``), in scene units.
    alpha : float, optional
        Opacity of the faces in [0, 1].
    edgecolor : colour, optional
        Colour of the triangle edges.

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The airplane's faces, coloured by part (:data:`PART_COLORS`).

    Raises
    ------
    ValueError
        If ``matrix`` is not a rotation matrix of shape (3, 3) (orthonormal, det 1).

    See Also
    --------
    animlib.rotations.matrix_from_quat : a body matrix from a quaternion.
    animlib.viz._common.airplane_mesh : the mesh drawn.
    course/03_rotations.ipynb : the chapter notebook.
    """
    matrix = np.eye(3) if matrix is None else rot.check_rotation_matrix(matrix, name="matrix")
    _, _, parts = airplane_mesh(scale)
    collection = Poly3DCollection(_body_triangles(matrix, scale),
                                  facecolors=[PART_COLORS[p] for p in parts],
                                  edgecolors=edgecolor, linewidths=0.4, alpha=alpha)
    ax.add_collection3d(collection)
    return collection


def _angle_names(order):
    return tuple(f"{'abc'[i]} ({order[i]})" for i in range(3))


class GimbalView:
    """The artists of a gimbal drawn into a 3D axes; :meth:`update` moves them.

    Attributes
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
    order, kind : str
    angles : ndarray, shape (3,)
        The angles drawn (rad).
    geometry : GimbalGeometry
    rings, axles : list of Line3D
        Outermost first; their data are ``geometry.rings`` and the axle segments.
    body : Poly3DCollection
        The airplane.
    body_vertices : ndarray, shape (n, 3)
        The airplane's vertices as drawn (``vertices @ R.T``).
    status : matplotlib.text.Text
        Distance-to-lock readout in the corner.

    See Also
    --------
    course/03_rotations.ipynb : the chapter notebook.
    """

    def __init__(self, ax, angles=(0.0, 0.0, 0.0), order="xyz", kind="euler", *,
                 radii=RING_RADII, show_world_frame=True):
        self.ax = ax
        self.order = order
        self.kind = _check_kind(kind)
        self.radii = tuple(float(r) for r in radii)
        geometry = gimbal_geometry(angles, order, kind, radii=self.radii)
        if show_world_frame:
            draw_frame(ax, length=1.35, linewidth=0.8, alpha=0.45)
        names = _angle_names(order)
        self.rings = []
        self.axles = []
        for k in range(3):
            color = AXIS_COLORS[geometry.axis_names[k]]
            label = f"{['outer', 'middle', 'inner'][k]} ring: {names[geometry.angle_index[k]]}"
            (ring,) = ax.plot(*geometry.rings[k].T, color=color, linewidth=3.2, label=label)
            (axle,) = ax.plot(*np.zeros((3, 2)), color=color, linewidth=1.2, linestyle="--")
            self.rings.append(ring)
            self.axles.append(axle)
        self.body = draw_body(ax, geometry.frames[2])
        self.status = ax.text2D(0.02, 0.97, "", transform=ax.transAxes, fontsize=10,
                                va="top", ha="left")
        ax.legend(loc="lower left", fontsize=7, frameon=False, borderaxespad=1.5)
        self.update(angles)

    def update(self, angles):
        """Move the rings, axles and body to ``angles`` (rad) and refresh the readout."""
        geometry = gimbal_geometry(angles, self.order, self.kind, radii=self.radii)
        self.geometry = geometry
        self.angles = np.array(angles, dtype=float)
        stand = self.radii[0] + 0.15
        for k in range(3):
            self.rings[k].set_data_3d(*geometry.rings[k].T)
            length = stand if k == 0 else self.radii[k - 1]
            segment = np.outer([-length, length], geometry.axles[k])
            self.axles[k].set_data_3d(*segment.T)
        self.body_vertices = airplane_mesh(BODY_SCALE)[0] @ geometry.frames[2].T
        self.body.set_verts(_body_triangles(geometry.frames[2]))
        distance = np.degrees(geometry.lock_distance)
        if geometry.lock_distance <= LOCK_TOLERANCE:
            self.status.set_text("GIMBAL LOCK")
            self.status.set_color("#c00000")
        else:
            self.status.set_text(f"distance to lock {distance:.1f}°")
            self.status.set_color("#c00000" if distance < 10 else "black")
        return self


def draw_gimbal(ax, angles=(0.0, 0.0, 0.0), order="xyz", kind="euler", **kwargs):
    """Draw a three-ring gimbal and the airplane it carries; return a :class:`GimbalView`.

    Each ring is drawn in the colour of its axle (x red, y green, z blue), its
    axle dashed; the status text gives
    :func:`animlib.rotations.gimbal_lock_distance` in degrees.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    angles : array_like, shape (3,)
        The angle triple in rad, in the order the rotations are applied.
    order : str, optional
        Axis order, one of :data:`animlib.rotations.AXIS_ORDERS`.
    kind : {"euler", "fixed"}, optional
        Euler angles (local axes) or fixed angles (global axes).
    **kwargs
        ``radii`` and ``show_world_frame``, passed to :class:`GimbalView`.

    Returns
    -------
    GimbalView
        The rings, axles, body and readout drawn; ``update(angles)`` moves them.

    Raises
    ------
    ValueError
        If ``angles`` does not have shape (3,), ``order`` is not an axis order or ``kind`` is
        neither "euler" nor "fixed".

    See Also
    --------
    gimbal_geometry : where the parts are.
    animlib.rotations.gimbal_lock_distance : the readout.
    gimbal_widget : the interactive version.
    course/03_rotations.ipynb : the chapter notebook.
    """
    return GimbalView(ax, angles, order, kind, **kwargs)


class GimbalWidget(widgets.VBox):
    """Three sliders (degrees) driving a gimbal picture, a lock readout and two buttons.

    Attributes
    ----------
    sliders : tuple of ipywidgets.FloatSlider
        The three angles in degrees (the only place degrees appear).
    image : ipywidgets.Image
        PNG of the gimbal, re-rendered on every change.
    readout : ipywidgets.HTML
        Distance to lock and, at lock, the one angle the pose still depends on.
    lock_button, reset_button : ipywidgets.Button
        Move the middle angle to its nearest lock value; go back to the start.
    view : GimbalView
    figure : matplotlib.figure.Figure

    See Also
    --------
    course/03_rotations.ipynb : the chapter notebook.
    """

    def __init__(self, angles=(0.0, 0.0, 0.0), order="xyz", kind="euler", *,
                 figsize=(4.4, 4.4), dpi=80):
        angles = check_array(angles, "angles", shape=(3,))
        rot.gimbal_lock_distance(angles, order, kind)  # validates order and kind
        self.order = order
        self.kind = kind
        self._initial = np.degrees(angles)
        self._muted = False
        self.figure = Figure(figsize=figsize, dpi=dpi)
        ax = style_axes_3d(self.figure.add_axes((0.0, 0.0, 1.0, 1.0), projection="3d"), 0.98)
        self.view = draw_gimbal(ax, angles, order, kind)
        names = _angle_names(order)
        self.sliders = tuple(
            widgets.FloatSlider(value=float(self._initial[i]), min=-180.0, max=180.0, step=1.0,
                                description=f"{names[i]} [°]", continuous_update=True,
                                readout_format=".0f", style={"description_width": "60px"},
                                layout=widgets.Layout(width="330px"))
            for i in range(3))
        self.image = widgets.Image(format="png",
                                   layout=widgets.Layout(width=f"{int(figsize[0] * dpi)}px"))
        self.readout = widgets.HTML(layout=widgets.Layout(width="330px"))
        self.lock_button = widgets.Button(description="go to lock", icon="lock")
        self.reset_button = widgets.Button(description="reset", icon="undo")
        self.lock_button.on_click(lambda _: self.go_to_lock())
        self.reset_button.on_click(lambda _: self.set_angles(np.radians(self._initial)))
        title = widgets.HTML(f"<b>{kind.capitalize()} angles, order <code>{order}</code></b>")
        controls = widgets.VBox([title, *self.sliders,
                                 widgets.HBox([self.lock_button, self.reset_button]),
                                 self.readout])
        super().__init__([widgets.HBox([self.image, controls])])
        self.add_class("animlib-gimbal")
        for slider in self.sliders:
            slider.observe(self._on_change, names="value")
        self.render()

    @property
    def angles(self):
        """The sliders' angles in radians, shape (3,)."""
        return np.radians([slider.value for slider in self.sliders])

    def set_angles(self, angles):
        """Set all three sliders (``angles`` in rad) and render once."""
        angles = check_array(angles, "angles", shape=(3,))
        self._muted = True
        try:
            for slider, value in zip(self.sliders, np.degrees(angles)):
                slider.value = float(np.clip(value, slider.min, slider.max))
        finally:
            self._muted = False
        self.render()

    def go_to_lock(self):
        """Move the middle angle to its nearest lock value (±90° or 0°/180°)."""
        angles = self.angles
        b = angles[1]
        if self.order[0] == self.order[2]:
            lock = np.pi * np.round(b / np.pi)
        else:
            lock = np.pi / 2 if np.sin(b) >= 0 else -np.pi / 2
        angles[1] = lock
        self.set_angles(angles)

    def _on_change(self, change):
        if not self._muted:
            self.render()

    def render(self):
        """Redraw the gimbal for the sliders' angles and update the image and readout."""
        angles = self.angles
        self.view.update(angles)
        self.image.value = figure_to_png(self.figure)
        self.readout.value = self._readout_html(angles)

    def _readout_html(self, angles):
        distance = float(rot.gimbal_lock_distance(angles, self.order, self.kind))
        text = f"distance to gimbal lock: <b>{np.degrees(distance):.1f}°</b>"
        if distance <= LOCK_TOLERANCE:
            gamma = float(rot.locked_combination(angles, self.order, self.kind))
            # locked_combination is a + c or a - c: its value at (0, b, 1) gives the sign
            unit = rot.locked_combination([0.0, angles[1], 1.0], self.order, self.kind)
            sign = "+" if unit > 0 else "−"
            text += (
                "<br><span style='color:#c00000'><b>locked</b>: the first and third sliders "
                "turn the body about the same world axis. The pose depends only on "
                f"a {sign} c = {np.degrees(gamma):.0f}°.</span>")
        return text


def gimbal_widget(angles=(0.0, 0.0, 0.0), order="xyz", kind="euler", **kwargs):
    """An interactive gimbal: three sliders, the rings and the body, a lock readout.

    Parameters
    ----------
    angles : array_like, shape (3,)
        Starting angles in radians (the sliders show degrees).
    order : str
        Axis order, e.g. ``"xyz"`` or ``"zxz"``.
    kind : {"euler", "fixed"}
        Euler angles (local axes) or fixed angles (global axes).
    **kwargs
        ``figsize`` (inches) and ``dpi`` of the rendered picture, passed to :class:`GimbalWidget`.

    Returns
    -------
    GimbalWidget
        An ``ipywidgets.VBox``; display it as a cell's last expression.

    See Also
    --------
    draw_gimbal, course/03_rotations.ipynb

    Examples
    --------
    >>> w = gimbal_widget([0.0, np.radians(90.0), 0.0], "xyz")
    >>> "locked" in w.readout.value
    True
    """
    return GimbalWidget(angles, order, kind, **kwargs)


def plot_gimbal_lock_demo(order="xyz", kind="euler", angles=(0.6, 0.5, 0.3), delta=np.radians(40.0)):
    """Two rows of gimbals: off lock and at lock, each as base, first angle + delta, third + delta.

    At lock the second and third columns show the same body pose (the first
    and third sliders do the same thing) while off lock they differ. Each
    column title gives ``max |R - R_base|`` and the last column
    ``max |R(a + delta) - R(c + delta)|`` computed by :mod:`animlib.rotations`.

    Parameters
    ----------
    order : str, optional
        Axis order, one of :data:`animlib.rotations.AXIS_ORDERS`.
    kind : {"euler", "fixed"}, optional
        Euler angles (local axes) or fixed angles (global axes).
    angles : array_like, shape (3,), optional
        Base triple in rad; its middle angle is replaced by the lock value in the second row
        (pi/2 for an order like "xyz", 0 for one like "zxz").
    delta : float, optional
        The change added to the first or to the third angle, in rad.

    Returns
    -------
    matplotlib.figure.Figure
        A 2 x 3 grid of gimbals: top off lock, bottom at lock; columns base, first angle +
        delta, third angle + delta, titled with the differences.

    Raises
    ------
    ValueError
        If ``angles`` does not have shape (3,) or is not finite, ``order`` is not an axis order
        or ``kind`` is neither "euler" nor "fixed".
    TypeError
        If ``angles`` is not numeric.

    See Also
    --------
    animlib.rotations.matrix_from_euler_angles : the matrices compared.
    animlib.rotations.gimbal_lock_distance : the distance to lock.
    course/03_rotations.ipynb : the chapter notebook.
    """
    angles = check_array(angles, "angles", shape=(3,))
    matrix = _matrix_function(_check_kind(kind))
    fig = new_figure((9.0, 6.2), 80)
    lock_value = 0.0 if order[0] == order[2] else np.pi / 2
    for row, middle in enumerate([angles[1], lock_value]):
        base = np.array([angles[0], middle, angles[2]])
        first = base + [delta, 0.0, 0.0]
        third = base + [0.0, 0.0, delta]
        gap = np.abs(matrix(first, order) - matrix(third, order)).max()
        titles = [f"b = {np.degrees(middle):.0f}°", f"a + {np.degrees(delta):.0f}°",
                  f"c + {np.degrees(delta):.0f}°\nmax|R(a+δ) − R(c+δ)| = {gap:.1e}"]
        for col, triple in enumerate([base, first, third]):
            ax = new_axes_3d(fig, 2, 3, 3 * row + col + 1, limit=1.05)
            view = draw_gimbal(ax, triple, order, kind, show_world_frame=False)
            ax.get_legend().remove()
            view.status.set_fontsize(8)
            ax.set_title(titles[col], fontsize=9)
    fig.suptitle(f"{kind.capitalize()} angles {order}: top off lock, bottom at lock", fontsize=11)
    return fig


# --------------------------------------------------------------------------
# errata and interpolation
# --------------------------------------------------------------------------

def plot_quat_from_matrix_error(methods, axis=(0.3, -0.5, 0.8), distances=None):
    """Error of matrix -> quaternion conversions as the rotation angle approaches 180°.

    Parameters
    ----------
    methods : dict of str -> callable
        Each callable maps rotation matrices (n, 3, 3) to quaternions (n, 4).
    axis : array_like, shape (3,)
        Rotation axis of the test rotations.
    distances : array_like, optional
        Values of ``pi - theta`` (rad), default ``logspace(-12, 0)`` and 0.

    Returns
    -------
    Figure
        Log-log plot of the geodesic error (rad) of each method against
        ``pi - theta``; non-finite results (0/0 at exactly 180°) are marked.

    Raises
    ------
    ValueError
        If ``distances`` is not a finite 1-D array, or ``axis`` is not a finite non-zero vector
        of shape (3,).

    See Also
    --------
    animlib.rotations.quat_from_matrix : the robust conversion compared.
    animlib.rotations.rotation_angle : the error measured.
    course/03_rotations.ipynb : the chapter notebook.
    """
    if distances is None:
        distances = np.concatenate([np.logspace(0, -12, 49), [0.0]])
    distances = check_array(distances, "distances", shape=(None,))
    theta = np.pi - distances
    truth = rot.quat_from_axis_angle(axis, theta)
    matrices = rot.matrix_from_quat(truth)
    fig = new_figure((6.4, 3.8), 100)
    ax = fig.add_subplot()
    floor = 1e-17
    x = np.where(distances > 0, distances, 1e-13)
    for name, method in methods.items():
        with np.errstate(all="ignore"):
            q = np.asarray(method(matrices), dtype=float)
        finite = np.all(np.isfinite(q), axis=-1) & (np.sum(q * q, axis=-1) > 0)
        error = np.full(len(theta), np.nan)
        if np.any(finite):
            error[finite] = rot.rotation_angle(truth[finite], q[finite])
        (line,) = ax.loglog(x[finite], np.maximum(error[finite], floor), "o-", ms=3, label=name)
        if not np.all(finite):
            ax.loglog(x[~finite], np.full((~finite).sum(), 1.0), "x", ms=10, mew=2,
                      color=line.get_color(), label=f"{name}: NaN/inf")
    ax.set_xlabel("π − θ  (rad; leftmost point: exactly 180°)")
    ax.set_ylabel("error of the rotation (rad)")
    ax.set_title("matrix → quaternion near 180°")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _default_interpolators():
    return {
        "slerp": rot.slerp,
        "nlerp": rot.nlerp,
        "lerp (not normalised)": rot.lerp,
    }


def plot_interpolation_comparison(q0, q1, methods=None, n_samples=201):
    """Angle from ``q0``, angular speed and norm over ``t`` for quaternion interpolators.

    Parameters
    ----------
    q0, q1 : array_like, shape (4,)
        Start and end rotations (scalar-first).
    methods : dict of str -> callable, optional
        ``method(q0, q1, t) -> (n, 4)``; default slerp, nlerp and lerp.
    n_samples : int, optional
        Samples of t in [0, 1].

    Returns
    -------
    Figure
        Three panels: the angle of the (normalised) result from ``q0`` in
        degrees, its angular speed ``dθ/dt`` in degrees per unit ``t`` (slerp is
        constant) and ``|q(t)|`` (only lerp leaves the unit sphere).

    Raises
    ------
    ValueError
        If ``q0`` or ``q1`` is not a finite non-zero quaternion of shape (4,).

    See Also
    --------
    animlib.rotations.slerp : the constant-speed interpolator.
    animlib.rotations.nlerp : normalised linear interpolation.
    course/03_rotations.ipynb : the chapter notebook.
    """
    q0 = rot.quat_normalize(rot.check_quat(q0, "q0"))
    q1 = rot.quat_normalize(rot.check_quat(q1, "q1"))
    methods = _default_interpolators() if methods is None else methods
    t = np.linspace(0.0, 1.0, n_samples)
    fig = new_figure((10.0, 3.3), 90)
    axes = fig.subplots(1, 3)
    total = np.degrees(float(rot.rotation_angle(q0, q1)))
    for name, method in methods.items():
        q = np.asarray(method(q0, q1, t), dtype=float)
        angle = np.degrees(rot.rotation_angle(q0, q))
        speed = np.degrees(rot.rotation_angle(q[:-1], q[1:])) / np.diff(t)
        axes[0].plot(t, angle, label=name)
        axes[1].plot(0.5 * (t[:-1] + t[1:]), speed, label=name)
        axes[2].plot(t, np.linalg.norm(q, axis=-1), label=name)
    axes[0].plot([0, 1], [0, total], "k:", lw=1, label="uniform")
    axes[0].set(xlabel="t", ylabel="angle from q0 (°)", title="angle over t")
    axes[1].set(xlabel="t", ylabel="dθ/dt (° per unit t)", title="angular speed")
    axes[2].set(xlabel="t", ylabel="|q(t)|", title="norm")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return fig


def _piecewise_slerp(keyframes, times, t_query):
    seg = np.clip(np.searchsorted(times, t_query, side="right") - 1, 0, len(times) - 2)
    h = (t_query - times[seg]) / (times[seg + 1] - times[seg])
    return rot.slerp(keyframes[seg], keyframes[seg + 1], h)


def plot_spline_comparison(keyframes, times=None, n_samples=241):
    """Piecewise slerp vs the C1 squad spline through keyframes.

    Left: the path of the body's nose (its x axis) on the unit sphere.
    Right: angular speed over time; piecewise slerp jumps at every inner key,
    :func:`animlib.rotations.quat_spline` does not.

    Parameters
    ----------
    keyframes : array_like, shape (k, 4)
        Key orientations as quaternions (w, x, y, z) (normalised here).
    times : array_like, shape (k,), optional
        Increasing key times (0, 1, ..., k - 1 if None).
    n_samples : int, optional
        Samples of each curve between the first and the last key.

    Returns
    -------
    matplotlib.figure.Figure
        Left, the nose direction R e_x on the unit sphere for both curves with the keys; right,
        angular speed (degrees per unit t) against t, keys as grey lines.

    Raises
    ------
    ValueError
        If ``keyframes`` does not have shape (k, 4), ``times`` does not match, or a value is not
        finite.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    animlib.rotations.quat_spline : the squad spline.
    animlib.rotations.slerp : the piecewise curve.
    course/03_rotations.ipynb : the chapter notebook.
    """
    keyframes = rot.quat_normalize(rot.check_quat(keyframes, "keyframes"))
    times = np.arange(len(keyframes), dtype=float) if times is None else check_array(times, "times")
    t = np.linspace(times[0], times[-1], n_samples)
    curves = {"piecewise slerp": _piecewise_slerp(keyframes, times, t),
              "squad (quat_spline)": rot.quat_spline(keyframes, times, t)}
    fig = new_figure((9.0, 4.0), 90)
    ax3 = new_axes_3d(fig, 1, 2, 1, limit=1.0)
    ax2 = fig.add_subplot(1, 2, 2)
    draw_frame(ax3, length=1.1, linewidth=0.8, alpha=0.4)
    sphere = np.stack([circle_points(97, plane) for plane in [(0, 1), (1, 2), (0, 2)]])
    for circle in sphere:
        ax3.plot(*circle.T, color="0.85", linewidth=0.6)
    for (name, q), style in zip(curves.items(), ["-", "--"]):
        nose = rot.quat_rotate(q, [1.0, 0.0, 0.0])
        ax3.plot(*nose.T, style, linewidth=2, label=name)
        speed = np.degrees(rot.rotation_angle(q[:-1], q[1:])) / np.diff(t)
        ax2.plot(0.5 * (t[:-1] + t[1:]), speed, style, label=name)
    keys_nose = rot.quat_rotate(keyframes, [1.0, 0.0, 0.0])
    ax3.scatter(*keys_nose.T, color="k", s=25, depthshade=False, label="keyframes")
    for time in times:
        ax2.axvline(time, color="0.7", linewidth=0.8)
    ax3.legend(fontsize=7, loc="lower left")
    ax3.set_title("nose direction R e_x")
    ax2.set(xlabel="t", ylabel="angular speed (° per unit t)", title="angular speed")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    return fig


def animate_orientations(quats, *, keyframes=None, interval=60, figsize=(3.6, 3.6), dpi=80,
                         title=None):
    """Animate the airplane through a sequence of orientations.

    Parameters
    ----------
    quats : array_like, shape (n_frames, 4)
        Orientation of each frame (scalar-first).
    keyframes : array_like, shape (k, 4), optional
        Drawn as faint bodies and marked nose directions.
    interval : int
        Milliseconds between frames.
    figsize : tuple of float, optional
        Figure size in inches.
    dpi : float, optional
        Resolution of the frames.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        The nose leaves a trail on the unit sphere. Show it with
        ``HTML(anim.to_jshtml())``.

    Raises
    ------
    ValueError
        If ``quats`` does not have shape (n_frames, 4) or ``keyframes`` shape (..., 4), or a
        quaternion is not finite or zero.

    See Also
    --------
    animlib.rotations.slerp : orientations to animate.
    animate_slerp : the slerp case.
    course/03_rotations.ipynb : the chapter notebook.
    """
    quats = rot.quat_normalize(rot.check_quat(quats, "quats"))
    if quats.ndim != 2:
        raise ValueError(f"Expected `quats` to have shape (n_frames, 4), got {quats.shape}")
    matrices = rot.matrix_from_quat(quats)
    fig = new_figure(figsize, dpi)
    ax = new_axes_3d(fig, limit=0.95)
    draw_frame(ax, length=1.0, linewidth=0.8, alpha=0.4)
    nose = rot.quat_rotate(quats, [BODY_SCALE, 0.0, 0.0])
    if keyframes is not None:
        keyframes = rot.quat_normalize(rot.check_quat(keyframes, "keyframes"))
        for key in rot.matrix_from_quat(keyframes.reshape(-1, 4)):
            draw_body(ax, key, alpha=0.15, edgecolor="0.6")
        ax.scatter(*rot.quat_rotate(keyframes, [BODY_SCALE, 0, 0]).reshape(-1, 3).T,
                   color="k", s=20, depthshade=False)
    body = draw_body(ax, matrices[0])
    (trail,) = ax.plot(*nose[:1].T, color="#e15759", linewidth=2)
    label = ax.text2D(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)
    if title:
        ax.set_title(title, fontsize=10)

    def frame(i):
        body.set_verts(_body_triangles(matrices[i]))
        trail.set_data_3d(*nose[: i + 1].T)
        label.set_text(f"frame {i + 1}/{len(quats)}")
        return body, trail, label

    return animation.FuncAnimation(fig, frame, frames=len(quats), interval=interval, blit=False)


def animate_slerp(q0, q1, n_frames=24, shortest_path=True, **kwargs):
    """Animate the airplane along ``slerp(q0, q1, t)`` for ``t`` in [0, 1].

    The nose moves along a great circle at constant angular speed. Extra
    keyword arguments go to :func:`animate_orientations`.

    Parameters
    ----------
    q0, q1 : array_like, shape (4,)
        Start and end orientation, unit quaternions (w, x, y, z).
    n_frames : int, optional
        Number of frames (>= 2), at evenly spaced t.
    shortest_path : bool, optional
        Flip ``q1`` to the hemisphere of ``q0`` first (the short way round).
    **kwargs
        Passed to :func:`animate_orientations` (``title`` defaults to "slerp").

    Returns
    -------
    matplotlib.animation.FuncAnimation
        ``n_frames`` frames of the airplane, both keys drawn. Show it with ``to_jshtml()``.

    Raises
    ------
    ValueError
        If ``q0`` or ``q1`` is not a finite quaternion of shape (4,), or ``n_frames`` < 2.
    TypeError
        If ``n_frames`` is not an integer.

    See Also
    --------
    animlib.rotations.slerp : the orientations animated.
    course/03_rotations.ipynb : the chapter notebook.

    Examples
    --------
    >>> anim = animate_slerp(rot.QUAT_IDENTITY, rot.quat_from_axis_angle([0, 0, 1], 2.0), 3)
    >>> anim.to_jshtml().count("data:image/png")
    3
    """
    n_frames = check_scalar(n_frames, "n_frames", low=2, integer=True)
    t = np.linspace(0.0, 1.0, n_frames)
    quats = rot.slerp(q0, q1, t, shortest_path=shortest_path)
    kwargs.setdefault("title", "slerp")
    return animate_orientations(quats, keyframes=np.stack([np.asarray(q0, float),
                                                           np.asarray(q1, float)]), **kwargs)


# --------------------------------------------------------------------------
# pictures of the conventions (course/00_conventions.ipynb)
# --------------------------------------------------------------------------

def _arc(ax, axis, start, angle, radius=1.0, center=(0.0, 0.0, 0.0), n=40, **style):
    """Draw the arc traced by rotating ``start`` about ``axis`` by [0, angle]; return its points."""
    t = np.linspace(0.0, angle, n)
    points = rot.quat_rotate(rot.quat_from_axis_angle(axis, t), np.asarray(start, float) * radius)
    points = points + np.asarray(center, float)
    ax.plot(*points.T, **style)
    tip, before = points[-1], points[-3]
    ax.quiver(*before, *(tip - before), color=style.get("color", "k"), arrow_length_ratio=2.5,
              linewidth=style.get("linewidth", 1.5))
    return points


def plot_right_handed_frame():
    """The right-handed frame: ``x × y = z``; positive angles turn x towards y about z.

    The arcs show the positive sense of rotation about each axis
    (counter-clockwise when the axis points at the viewer).

    Returns
    -------
    matplotlib.figure.Figure
        One 3D axes with the x, y, z axes (red, green, blue) and an arc per axis in the positive
        sense of rotation.

    See Also
    --------
    animlib.rotations.matrix_from_axis_angle : positive angles follow these arcs.
    course/00_conventions.ipynb : the conventions page that shows it.
    """
    fig = new_figure((4.6, 4.4), 100)
    ax = new_axes_3d(fig, limit=1.0)
    draw_frame(ax, length=1.0, linewidth=2.5)
    for k, name in enumerate("xyz"):
        axis = np.eye(3)[k]
        start = np.eye(3)[(k + 1) % 3]
        _arc(ax, axis, start, np.radians(80.0), radius=0.35, center=0.7 * axis,
             color=AXIS_COLORS[name], linewidth=1.5)
    for set_limits in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        set_limits(-0.15, 1.05)
    ax.set_title("right-handed: x × y = z\narcs: positive rotation about each axis", fontsize=10)
    return fig


def plot_active_rotation(axis=(0.0, 0.0, 1.0), angle=np.radians(100.0), point=(0.9, 0.0, 0.5)):
    """An active rotation: the point moves, ``p' = R p``, the frame stays.

    Draws ``p``, ``p' = R p`` with ``R = matrix_from_axis_angle(axis, angle)``,
    the arc between them and the rotation axis.

    Parameters
    ----------
    axis : array_like, shape (3,), optional
        Rotation axis (normalised here, non-zero).
    angle : float, optional
        Rotation angle, in rad.
    point : array_like, shape (3,), optional
        The point p that is rotated.

    Returns
    -------
    matplotlib.figure.Figure
        One 3D axes with p, p' = R p, the arc between them and the dashed axis; the world frame
        does not move.

    Raises
    ------
    ValueError
        If ``point`` or ``axis`` does not have shape (3,) or is not finite, or ``axis`` is zero.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    animlib.rotations.matrix_from_axis_angle : the matrix R.
    course/00_conventions.ipynb : the conventions page that shows it.
    """
    point = check_array(point, "point", shape=(3,))
    R = rot.matrix_from_axis_angle(axis, angle)
    moved = R @ point
    fig = new_figure((4.6, 4.4), 100)
    ax = new_axes_3d(fig, limit=1.0)
    draw_frame(ax, length=0.9, linewidth=1.5, alpha=0.6)
    unit = np.asarray(axis, float) / np.linalg.norm(axis)
    ax.plot(*np.outer([-1.0, 1.0], unit).T, "k--", linewidth=1)
    center = unit * (unit @ point)
    radius_vector = point - center
    r = np.linalg.norm(radius_vector)
    _arc(ax, unit, radius_vector / r, angle, radius=r, center=center, color="0.3", linewidth=1.2)
    for p, name, color in [(point, "p", "0.2"), (moved, "p' = R p", "#e15759")]:
        ax.plot(*np.stack([np.zeros(3), p]).T, color=color, linewidth=1.5)
        ax.scatter(*p, color=color, s=40, depthshade=False)
        ax.text(*(p * 1.12), name, color=color, fontsize=10)
    ax.set_title(f"active rotation by {np.degrees(angle):.0f}° about the dashed axis\n"
                 "the point moves; the frame stays", fontsize=10)
    return fig


def plot_point_set_rotation(matrix, points):
    """A point set ``P`` (n, 3) before and after ``P @ R.T``, one point also as ``R @ p``.

    Parameters
    ----------
    matrix : array_like, shape (3, 3)
        Rotation matrix R.
    points : array_like, shape (n, 3)
        The point set P, n >= 1.

    Returns
    -------
    matplotlib.figure.Figure
        One 3D axes with P, ``P @ R.T`` and ``R @ P[0]`` circled, titled with
        ``|(P @ R.T)[0] - R @ P[0]|``.

    Raises
    ------
    ValueError
        If ``matrix`` is not a rotation matrix of shape (3, 3) or ``points`` does not have shape
        (n, 3) or is not finite.

    See Also
    --------
    animlib.rotations.check_rotation_matrix : the test R must pass.
    course/00_conventions.ipynb : the conventions page that shows it.
    """
    R = rot.check_rotation_matrix(matrix, name="matrix")
    points = check_array(points, "points", shape=(None, 3))
    rotated = points @ R.T
    single = R @ points[0]
    fig = new_figure((4.6, 4.4), 100)
    ax = new_axes_3d(fig, limit=1.1)
    draw_frame(ax, length=1.0, linewidth=1.0, alpha=0.5)
    ax.plot(*points.T, "o-", color="0.6", ms=3, label="P")
    ax.plot(*rotated.T, "o-", color="#4e79a7", ms=3, label="P @ R.T")
    ax.scatter(*single, s=120, facecolors="none", edgecolors="#e15759", linewidths=2,
               depthshade=False, label="R @ P[0]")
    ax.legend(loc="lower left", fontsize=8)
    gap = np.abs(rotated[0] - single).max()
    ax.set_title(f"rows of P @ R.T are R p\n|(P @ R.T)[0] − R @ P[0]| = {gap:.0e}", fontsize=10)
    return fig


def plot_fixed_vs_euler(angles=(np.radians(60.0), np.radians(40.0), np.radians(70.0)), order="xyz"):
    """The same angle triple as fixed angles (global axes) and as Euler angles (local axes).

    Row 1 applies the three rotations about the world axes, row 2 about the
    body's current axes; the dashed black line is the axis of each step. The
    final poses differ; Euler ``order`` equals fixed ``order[::-1]`` with the
    angles reversed.

    Parameters
    ----------
    angles : array_like, shape (3,), optional
        The angle triple in rad, in the order the rotations are applied.
    order : str, optional
        Axis order, one of :data:`animlib.rotations.AXIS_ORDERS`.

    Returns
    -------
    matplotlib.figure.Figure
        Two rows of four 3D panels (start and after each rotation): fixed angles about the world
        axes, then Euler angles about the body's axes; the axis of each step is dashed.

    Raises
    ------
    ValueError
        If ``angles`` does not have shape (3,) or is not finite, or ``order`` is not an axis
        order.
    TypeError
        If ``angles`` is not numeric.

    See Also
    --------
    animlib.rotations.matrix_from_fixed_angles : the first row.
    animlib.rotations.matrix_from_euler_angles : the second row.
    course/00_conventions.ipynb : the conventions page that shows it.
    course/03_rotations.ipynb : the chapter notebook.
    """
    angles = check_array(angles, "angles", shape=(3,))
    fig = new_figure((10.0, 5.4), 80)
    keep = np.tril(np.ones((4, 3)), -1)  # no rotation, first, first two, all three
    rows = [("fixed (global axes)", rot.matrix_from_fixed_angles),
            ("Euler (local axes)", rot.matrix_from_euler_angles)]
    for row, (name, function) in enumerate(rows):
        frames = function(keep * angles, order)
        for col in range(4):
            ax = new_axes_3d(fig, 2, 4, 4 * row + col + 1, limit=1.0)
            draw_frame(ax, length=1.0, linewidth=0.7, alpha=0.35)
            draw_frame(ax, frames[col], length=0.8, linewidth=2.2, labels=None)
            draw_body(ax, frames[col], scale=0.55)
            if col == 0:
                ax.set_title(f"{name}\nstart", fontsize=9)
                continue
            letter = order[col - 1]
            axis = np.eye(3)[_AXIS_INDEX[letter]]
            if function is rot.matrix_from_euler_angles:
                axis = frames[col - 1] @ axis
            ax.plot(*np.outer([-1.0, 1.0], axis).T, "k--", linewidth=1.2)
            where = "global" if row == 0 else "local"
            ax.set_title(f"{np.degrees(angles[col - 1]):.0f}° about {where} {letter}", fontsize=9)
    fig.suptitle(f"the same triple, order {order}: fixed vs Euler angles", fontsize=11)
    return fig


def plot_double_cover(q):
    """``q`` and ``-q`` are one rotation: same body, opposite 4-vectors, two slerp paths.

    Left: the body rotated by ``matrix_from_quat(q)`` and (dashed outline) by
    ``matrix_from_quat(-q)``. Middle: the components of both. Right: the angle
    from the identity along ``slerp(1, q)`` and ``slerp(1, -q)`` with
    ``shortest_path=False``: the same end pose reached the short and the long way.

    Parameters
    ----------
    q : array_like, shape (4,)
        A quaternion (w, x, y, z) (normalised here).

    Returns
    -------
    matplotlib.figure.Figure
        Three panels: the body rotated by R(q) with R(-q) as a dashed outline, the components of
        q and -q as bars, and the angle turned along slerp(1, q) and slerp(1, -q) (degrees)
        against t.

    Raises
    ------
    ValueError
        If ``q`` does not have shape (4,), is not finite or is zero.

    See Also
    --------
    animlib.rotations.matrix_from_quat : R(q) = R(-q).
    animlib.rotations.slerp : the two paths.
    course/00_conventions.ipynb : the conventions page that shows it.
    """
    q = rot.quat_normalize(rot.check_quat(q))
    fig = new_figure((10.5, 3.6), 90)
    ax3 = new_axes_3d(fig, 1, 3, 1, limit=0.8)
    draw_frame(ax3, length=0.8, linewidth=0.8, alpha=0.4)
    draw_body(ax3, rot.matrix_from_quat(q))
    overlay = draw_body(ax3, rot.matrix_from_quat(-q), alpha=0.0, edgecolor="#e15759")
    overlay.set_linestyle("--")
    gap = np.abs(rot.matrix_from_quat(q) - rot.matrix_from_quat(-q)).max()
    ax3.set_title(f"R(q) and R(−q)\nmax difference {gap:.0e}", fontsize=9)
    ax = fig.add_subplot(1, 3, 2)
    index = np.arange(4)
    ax.bar(index - 0.2, q, 0.4, label="q")
    ax.bar(index + 0.2, -q, 0.4, label="−q")
    ax.set_xticks(index, ["w", "x", "y", "z"])
    ax.axhline(0, color="k", linewidth=0.6)
    ax.legend(fontsize=8)
    ax.set_title("components (w, x, y, z)", fontsize=9)
    ax = fig.add_subplot(1, 3, 3)
    t = np.linspace(0.0, 1.0, 101)
    for target, name in [(q, "q"), (-q, "−q")]:
        path = rot.slerp(rot.QUAT_IDENTITY, target, t, shortest_path=False)
        step = np.degrees(rot.rotation_angle(path[:-1], path[1:]))
        ax.plot(t, np.concatenate([[0.0], np.cumsum(step)]), label=f"slerp(1, {name})")
    ax.set(xlabel="t", ylabel="angle turned so far (°)")
    ax.set_title("same end pose, short and long way", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_scalar_order(q):
    """One array, two readings: scalar-first ``(w, x, y, z)`` (animlib) vs SciPy's scalar-last.

    Left: the four numbers with both labellings. Middle: the body rotated by
    ``animlib.rotations.matrix_from_quat(q)`` (equal to SciPy's
    ``Rotation.from_quat(q, scalar_first=True)``). Right: the pose SciPy gives
    when the same array is passed without ``scalar_first=True``.

    Parameters
    ----------
    q : array_like, shape (4,)
        A quaternion read as scalar-first (w, x, y, z) (normalised here).

    Returns
    -------
    matplotlib.figure.Figure
        Three panels: the four numbers with both labellings, the body rotated by
        ``matrix_from_quat(q)``, and the different pose SciPy's scalar-last default gives; the
        title is the gap between animlib and SciPy with ``scalar_first=True``.

    Raises
    ------
    ValueError
        If ``q`` does not have shape (4,), is not finite or is zero.

    See Also
    --------
    animlib.rotations.matrix_from_quat : the scalar-first reading.
    scipy.spatial.transform.Rotation.from_quat : the SciPy reading.
    course/00_conventions.ipynb : the conventions page that shows it.
    """
    from scipy.spatial.transform import Rotation

    q = rot.quat_normalize(rot.check_quat(q))
    right = rot.matrix_from_quat(q)
    scipy_first = Rotation.from_quat(q, scalar_first=True).as_matrix()
    wrong = Rotation.from_quat(q).as_matrix()
    fig = new_figure((10.5, 3.6), 90)
    ax = fig.add_subplot(1, 3, 1)
    ax.bar(np.arange(4), q, color=["0.4", *AXIS_COLORS.values()])
    ax.set_xticks(np.arange(4), ["w | x", "x | y", "y | z", "z | w"])
    ax.set_xlabel("animlib reads | SciPy's default reads")
    ax.set_title("q = (" + ", ".join(f"{c:.3g}" for c in np.round(q, 3) + 0.0) + ")", fontsize=9)
    for col, (matrix, title) in enumerate(
            [(right, "matrix_from_quat(q)\n= Rotation.from_quat(q, scalar_first=True)"),
             (wrong, "Rotation.from_quat(q)\n(scalar-last: a different rotation)")]):
        ax3 = new_axes_3d(fig, 1, 3, col + 2, limit=0.8)
        draw_frame(ax3, length=0.8, linewidth=0.8, alpha=0.4)
        draw_body(ax3, matrix)
        ax3.set_title(title, fontsize=8)
    fig.suptitle(f"max |animlib − SciPy(scalar_first=True)| = "
                 f"{np.abs(right - scipy_first).max():.0e}", fontsize=9)
    return fig


def plot_batch_orientations(matrices, titles=None):
    """Small multiples of a batch of rotation matrices of shape (rows, cols, 3, 3).

    One library call on a ``(rows, cols, 3)`` batch gives a ``(rows, cols, 3, 3)``
    batch: leading dimensions are the batch, trailing ones the components.

    Parameters
    ----------
    matrices : array_like, shape (rows, cols, 3, 3)
        A batch of rotation matrices.
    titles : sequence of sequence of str, optional
        ``titles[i][j]`` above panel (i, j).

    Returns
    -------
    matplotlib.figure.Figure
        A rows x cols grid of 3D panels, the airplane rotated by each matrix.

    Raises
    ------
    ValueError
        If ``matrices`` are not rotation matrices or do not have shape (rows, cols, 3, 3).

    See Also
    --------
    animlib.rotations.matrix_from_euler_angles : a batch call that makes them.
    course/00_conventions.ipynb : the conventions page that shows it.
    """
    matrices = rot.check_rotation_matrix(matrices, name="matrices")
    if matrices.ndim != 4:
        raise ValueError(f"Expected `matrices` to have shape (rows, cols, 3, 3), got {matrices.shape}")
    rows, cols = matrices.shape[:2]
    fig = new_figure((1.9 * cols, 1.9 * rows + 0.3), 80)
    for i in range(rows):
        for j in range(cols):
            ax = new_axes_3d(fig, rows, cols, i * cols + j + 1, limit=0.75)
            draw_body(ax, matrices[i, j], scale=0.7)
            if titles is not None:
                ax.set_title(titles[i][j], fontsize=8)
    return fig


def plot_angle_units():
    """Radians in the code, degrees only on labels: the unit circle labelled both ways.

    Returns
    -------
    matplotlib.figure.Figure
        The unit circle with ticks every pi/6 labelled in radians and in degrees, and an arrow
        at 1 rad.

    See Also
    --------
    numpy.radians : degrees to radians, for slider values.
    course/00_conventions.ipynb : the conventions page that shows it.
    """
    fig = new_figure((4.4, 4.4), 100)
    ax = fig.add_subplot()
    phi = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(np.cos(phi), np.sin(phi), color="0.5")
    names = ["0", "π/6", "π/3", "π/2", "2π/3", "5π/6", "π", "7π/6", "4π/3", "3π/2", "5π/3", "11π/6"]
    for k, name in enumerate(names):
        a = k * np.pi / 6
        ax.plot([0.93 * np.cos(a), np.cos(a)], [0.93 * np.sin(a), np.sin(a)], color="k")
        ax.text(1.2 * np.cos(a), 1.2 * np.sin(a), f"{name}\n{np.degrees(a):.0f}°",
                ha="center", va="center", fontsize=8)
    ax.annotate("", xy=(np.cos(1.0), np.sin(1.0)), xytext=(0, 0),
                arrowprops={"arrowstyle": "->", "color": "#e15759", "lw": 2})
    ax.text(0.2, 0.05, "1 rad ≈ 57.3°", color="#e15759", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(-1.45, 1.45)
    ax.set_ylim(-1.45, 1.45)
    ax.set_axis_off()
    ax.set_title("code: radians (top) · labels: degrees (bottom)", fontsize=10)
    return fig
