r"""Keyframing: easing, Hermite / Catmull-Rom / Kochanek-Bartels / Bézier interpolation (chapter 2).

The review sheet's chapter 2 lists the twelve principles of animation; several
of them have an exact computational meaning, and this module gives each one:

* pose-to-pose action (关键动作法) = interpolating keyframes (关键帧):
  :func:`hermite`, :func:`catmull_rom`, :func:`kochanek_bartels` (TCB),
  :func:`bezier`, and rotation keys through squad (:func:`rotation_keys`,
  which uses :func:`animlib.rotations.quat_spline`);
* slow in and slow out (慢入慢出) = easing curves (:data:`EASINGS`,
  :func:`ease`) and their spacing charts (:func:`spacing`);
* timing = how many frames a motion takes (:func:`sample_frames`), and
  constant speed along a path by arc-length reparametrisation
  (:func:`arc_length_reparametrize`);
* squash and stretch (挤压和伸展) that keeps the volume:
  :func:`squash_stretch` (``s_x s_y s_z = 1``) and :func:`ball_deformation`;
* follow-through and overlapping action (跟随动作与重叠动作): a
  spring-damper chain that lags a driven root (:func:`follow_through`);
* depth of field (景深), a derived principle: the thin-lens blur of what is
  out of focus (:func:`circle_of_confusion`).

Conventions: times in seconds, strictly increasing; ``values`` have shape
``(K, ...)`` (one key per row, any trailing shape); a spline returned by
:func:`catmull_rom` etc. is a callable ``spline(t)`` that maps query times of
shape ``(...)`` to ``(..., *values.shape[1:])`` and raises for times outside
``[times[0], times[-1]]``. Quaternions are scalar-first ``(w, x, y, z)``.
The chapter notebook is ``course/02_principles.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array, check_scalar, check_time_step

__all__ = [
    "EASINGS",
    "ease",
    "ease_linear",
    "ease_in",
    "ease_out",
    "ease_in_out",
    "smoothstep",
    "ease_sine",
    "spacing",
    "hermite_basis",
    "hermite",
    "Spline",
    "hermite_spline",
    "catmull_rom",
    "kochanek_bartels",
    "interpolate",
    "bezier",
    "rotation_keys",
    "arc_length_table",
    "arc_length_reparametrize",
    "sample_frames",
    "squash_stretch",
    "stretch_from_speed",
    "ball_deformation",
    "bouncing_ball",
    "follow_through",
    "circle_of_confusion",
]


# --------------------------------------------------------------------------
# easing (slow in / slow out)
# --------------------------------------------------------------------------

def _check_u(u, name="u"):
    u = check_array(u, name)
    if u.size and (u.min() < 0.0 or u.max() > 1.0):
        raise ValueError(f"Expected `{name}` in [0, 1], got values in [{u.min():g}, {u.max():g}]")
    return u


def _check_power(power):
    return check_scalar(power, "power", low=1.0)


def ease_linear(u):
    r"""No easing: constant speed, :math:`e(u) = u`.

    .. math::

        e(u) = u

    Parameters
    ----------
    u : array_like, shape (...)
        Normalised time in ``[0, 1]``.

    Returns
    -------
    numpy.ndarray, shape (...)
        Normalised progress in ``[0, 1]``.

    Raises
    ------
    ValueError
        If ``u`` leaves ``[0, 1]`` or is not finite.
    TypeError
        If ``u`` is not numeric.

    See Also
    --------
    ease : any easing by name.
    spacing : the spacing chart of an easing.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> float(ease_linear(0.25))
    0.25
    """
    return _check_u(u).copy()


def ease_in(u, power=2.0):
    r"""Slow in at the start (慢入): :math:`e(u) = u^p`, zero start speed for ``p > 1``.

    .. math::

        e(u) = u^p, \qquad e'(0) = 0 \ (p > 1)

    Parameters
    ----------
    u : array_like, shape (...)
        Normalised time in ``[0, 1]``.
    power : float, optional
        Exponent ``p >= 1`` (2 = quadratic, 3 = cubic).

    Returns
    -------
    numpy.ndarray, shape (...)
        Normalised progress :math:`e(u)` in ``[0, 1]``.

    Raises
    ------
    ValueError
        If ``u`` leaves ``[0, 1]`` or ``power < 1``.

    See Also
    --------
    ease_out : the mirror image.
    ease : any easing by name.
    spacing : the spacing chart of an easing.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> float(ease_in(0.5))
    0.25
    """
    u = _check_u(u)
    return u ** _check_power(power)


def ease_out(u, power=2.0):
    r"""Slow out at the end (慢出): :math:`e(u) = 1 - (1 - u)^p`, zero end speed.

    .. math::

        e(u) = 1 - (1 - u)^p, \qquad e'(1) = 0 \ (p > 1)

    Parameters
    ----------
    u : array_like, shape (...)
        Normalised time in ``[0, 1]`` (dimensionless).
    power : float, optional
        Exponent ``p >= 1`` (2 = quadratic, 3 = cubic).

    Returns
    -------
    numpy.ndarray, shape (...)
        Normalised progress in ``[0, 1]``.

    Raises
    ------
    ValueError
        If ``u`` leaves ``[0, 1]``, is not finite, or ``power < 1``.
    TypeError
        If ``u`` is not numeric or ``power`` not a real number.

    See Also
    --------
    ease_in : the mirror image.
    ease : any easing by name.
    spacing : the spacing chart of an easing.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> float(ease_out(0.5))
    0.75
    """
    u = _check_u(u)
    return 1.0 - (1.0 - u) ** _check_power(power)


def ease_in_out(u, power=2.0):
    r"""Slow in and slow out: ease in on the first half, ease out on the second.

    .. math::

        e(u) = \tfrac12 (2u)^p \ (u < \tfrac12), \qquad
        e(u) = 1 - \tfrac12 (2 - 2u)^p \ (u \ge \tfrac12).

    Speed is zero at both ends and largest, :math:`p`, at ``u = 1/2``.

    Parameters
    ----------
    u : array_like, shape (...)
        Normalised time in ``[0, 1]`` (dimensionless).
    power : float, optional
        Exponent ``p >= 1`` (2 = quadratic, 3 = cubic).

    Returns
    -------
    numpy.ndarray, shape (...)
        Normalised progress in ``[0, 1]``.

    Raises
    ------
    ValueError
        If ``u`` leaves ``[0, 1]``, is not finite, or ``power < 1``.
    TypeError
        If ``u`` is not numeric or ``power`` not a real number.

    See Also
    --------
    ease_in, ease_out : the two halves.
    smoothstep, ease_sine : other slow-in/slow-out curves.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> [float(x) for x in ease_in_out([0.0, 0.25, 0.5, 1.0])]
    [0.0, 0.125, 0.5, 1.0]
    """
    u = _check_u(u)
    p = _check_power(power)
    return np.where(u < 0.5, 0.5 * (2.0 * u) ** p, 1.0 - 0.5 * (2.0 - 2.0 * u) ** p)


def smoothstep(u):
    r"""The cubic Hermite ease :math:`e(u) = 3u^2 - 2u^3` (zero speed at both ends).

    .. math::

        e(u) = 3u^2 - 2u^3, \qquad e'(0) = e'(1) = 0

    Parameters
    ----------
    u : array_like, shape (...)
        Normalised time in ``[0, 1]`` (dimensionless).

    Returns
    -------
    numpy.ndarray, shape (...)
        Normalised progress in ``[0, 1]``.

    Raises
    ------
    ValueError
        If ``u`` leaves ``[0, 1]`` or is not finite.
    TypeError
        If ``u`` is not numeric.

    See Also
    --------
    hermite_basis : smoothstep is :math:`h_{01}`.
    ease_in_out, ease_sine : other slow-in/slow-out curves.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> float(smoothstep(0.5))
    0.5
    """
    u = _check_u(u)
    return u * u * (3.0 - 2.0 * u)


def ease_sine(u):
    r"""Sinusoidal slow in / slow out, :math:`e(u) = (1 - \cos \pi u) / 2`.

    .. math::

        e(u) = \tfrac12 (1 - \cos \pi u)

    Parameters
    ----------
    u : array_like, shape (...)
        Normalised time in ``[0, 1]`` (dimensionless).

    Returns
    -------
    numpy.ndarray, shape (...)
        Normalised progress in ``[0, 1]``.

    Raises
    ------
    ValueError
        If ``u`` leaves ``[0, 1]`` or is not finite.
    TypeError
        If ``u`` is not numeric.

    See Also
    --------
    smoothstep, ease_in_out : other slow-in/slow-out curves.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> round(float(ease_sine(0.5)), 12)
    0.5
    """
    u = _check_u(u)
    return 0.5 * (1.0 - np.cos(np.pi * u))


#: The easing curves by name (each maps ``[0, 1]`` onto ``[0, 1]`` with ``e(0)=0``, ``e(1)=1``).
EASINGS = {
    "linear": ease_linear,
    "in": ease_in,
    "out": ease_out,
    "in_out": ease_in_out,
    "smoothstep": smoothstep,
    "sine": ease_sine,
}


def ease(name, u):
    """Evaluate the easing curve called ``name`` (a key of :data:`EASINGS`) at ``u``.

    Parameters
    ----------
    name : str
        A key of :data:`EASINGS` (``"linear"``, ``"in"``, ``"out"``, ...).
    u : array_like, shape (...)
        Normalised time in ``[0, 1]`` (dimensionless).

    Returns
    -------
    numpy.ndarray, shape (...)
        Normalised progress in ``[0, 1]``.

    Raises
    ------
    ValueError
        If ``name`` is not a known easing.

    See Also
    --------
    spacing : the spacing chart of an easing.
    ease_in, ease_out, ease_in_out : the curves themselves.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> float(ease("smoothstep", 0.25))
    0.15625
    """
    if name not in EASINGS:
        raise ValueError(f"Expected `name` to be one of {sorted(EASINGS)}, got {name!r}")
    return EASINGS[name](u)


def spacing(name, n_frames):
    """The spacing chart of an easing: normalised positions of ``n_frames`` evenly timed frames.

    Animators draw the positions of the in-betweens along a bar (the spacing
    chart, 间距表): close together where the motion is slow (slow in / slow
    out), far apart where it is fast.

    Parameters
    ----------
    name : str
        A key of :data:`EASINGS`.
    n_frames : int
        Number of frames, >= 2 (first and last are the keys).

    Returns
    -------
    numpy.ndarray, shape (n_frames,)
        Positions in ``[0, 1]``, from 0 to 1.

    Raises
    ------
    ValueError
        If ``name`` is not a key of :data:`EASINGS` or ``n_frames < 2``.
    TypeError
        If ``n_frames`` is not an integer.

    See Also
    --------
    ease : the easing it samples.
    sample_frames : frames of a motion along a curve.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> [float(x) for x in spacing("in", 3)]
    [0.0, 0.25, 1.0]
    """
    n = check_scalar(n_frames, "n_frames", low=2, integer=True)
    return ease(name, np.linspace(0.0, 1.0, n))


# --------------------------------------------------------------------------
# Hermite segments and splines through keys
# --------------------------------------------------------------------------

def hermite_basis(u):
    r"""The four cubic Hermite basis functions at ``u`` in ``[0, 1]``.

    .. math::

        h_{00} = 2u^3 - 3u^2 + 1,\quad h_{10} = u^3 - 2u^2 + u,\quad
        h_{01} = -2u^3 + 3u^2,\quad h_{11} = u^3 - u^2 .

    Parameters
    ----------
    u : array_like, shape (...)
        Normalised time in ``[0, 1]`` (dimensionless).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``(h00, h10, h01, h11)``: weights of ``p0, m0, p1, m1``.

    Raises
    ------
    ValueError
        If ``u`` leaves ``[0, 1]`` or is not finite.
    TypeError
        If ``u`` is not numeric.

    See Also
    --------
    hermite : one segment built on this basis.
    hermite_spline : a curve of segments.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> hermite_basis(0.0).tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    u = _check_u(u)
    u2, u3 = u * u, u * u * u
    return np.stack([2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2], axis=-1)


def hermite(p0, p1, m0, m1, u):
    r"""One cubic Hermite segment from ``p0`` to ``p1`` with end tangents ``m0``, ``m1``.

    .. math:: p(u) = h_{00}(u) p_0 + h_{10}(u) m_0 + h_{01}(u) p_1 + h_{11}(u) m_1

    The tangents are derivatives with respect to ``u`` (per unit of ``u``).

    Parameters
    ----------
    p0, p1, m0, m1 : array_like, shape (d,)
        End points and end tangents.
    u : array_like, shape (...)
        Parameters in ``[0, 1]``.

    Returns
    -------
    numpy.ndarray, shape (..., d)
        Points :math:`p(u)` on the segment.

    Raises
    ------
    ValueError
        If ``p0`` is not ``(d,)``, ``p1``, ``m0`` or ``m1`` not ``(d,)`` as well,
        ``u`` leaves ``[0, 1]`` or a value is not finite.
    TypeError
        If an input is not numeric.

    See Also
    --------
    hermite_basis : the weights.
    hermite_spline : many segments through keys.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> hermite([0.0], [1.0], [0.0], [0.0], 0.5).tolist()
    [0.5]
    """
    p0 = check_array(p0, "p0", (None,))
    d = p0.shape[0]
    p1 = check_array(p1, "p1", (d,))
    m0 = check_array(m0, "m0", (d,))
    m1 = check_array(m1, "m1", (d,))
    h = hermite_basis(u)
    return h[..., 0:1] * p0 + h[..., 1:2] * m0 + h[..., 2:3] * p1 + h[..., 3:4] * m1


def _check_keys(times, values):
    times = check_array(times, "times", (None,))
    if times.shape[0] < 2:
        raise ValueError(f"Expected `times` to hold at least 2 keys, got {times.shape[0]}")
    dt = np.diff(times)
    if not np.all(dt > 0):
        i = int(np.argmax(~(dt > 0)))
        raise ValueError(
            f"Expected `times` to be strictly increasing, got times[{i}] = {times[i]:g} "
            f"and times[{i + 1}] = {times[i + 1]:g}")
    values = check_array(values, "values")
    if values.ndim < 1 or values.shape[0] != times.shape[0]:
        raise ValueError(
            f"Expected `values` to have shape ({times.shape[0]}, ...) (one row per key), "
            f"got {values.shape}")
    return times, values


class Spline:
    """A piecewise cubic Hermite curve through keys; call it with query times.

    Built by :func:`hermite_spline`, :func:`catmull_rom` and
    :func:`kochanek_bartels`; not meant to be constructed directly.

    Attributes
    ----------
    times : numpy.ndarray, shape (K,)
        Key times (s).
    values : numpy.ndarray, shape (K, ...)
        Key values.
    out_tangents, in_tangents : numpy.ndarray, shape (K, ...)
        Tangents (per second) leaving and arriving at each key; equal where the
        curve is C1.

    See Also
    --------
    hermite_spline, catmull_rom, kochanek_bartels : the constructors.
    interpolate : evaluate in one call.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).
    """

    def __init__(self, times, values, out_tangents, in_tangents):
        self.times = times
        self.values = values
        self.out_tangents = out_tangents
        self.in_tangents = in_tangents
        # the same cubics as SciPy piecewise polynomials, in powers of (t - t_i): evaluated in C
        from scipy.interpolate import PPoly

        trail = (slice(None),) + (None,) * (values.ndim - 1)
        dt = np.diff(times)[trail]
        p0, p1 = values[:-1], values[1:]
        m0, m1 = out_tangents[:-1] * dt, in_tangents[1:] * dt        # per unit of u
        coefficients = np.stack([(2 * p0 - 2 * p1 + m0 + m1) / dt ** 3,
                                 (-3 * p0 + 3 * p1 - 2 * m0 - m1) / dt ** 2,
                                 m0 / dt, p0])
        self._poly = PPoly(coefficients, times, extrapolate=False)
        self._velocity = self._poly.derivative()

    def _check_t(self, t):
        t = check_array(t, "t")
        t0, t1 = self.times[0], self.times[-1]
        if t.size and (t.min() < t0 or t.max() > t1):
            raise ValueError(
                f"Expected `t` in [{t0:g}, {t1:g}], got values in [{t.min():g}, {t.max():g}]")
        return t

    def _segments(self, t):
        t = self._check_t(t)
        k = self.times.shape[0]
        seg = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, k - 2)
        dt = self.times[seg + 1] - self.times[seg]
        u = np.clip((t - self.times[seg]) / dt, 0.0, 1.0)
        return seg, dt, u

    def __call__(self, t):
        """Values at times ``t`` (shape ``(...)``) -> ``(..., *values.shape[1:])``."""
        return self._poly(self._check_t(t))

    def derivative(self, t):
        """Velocities d(value)/dt (per second) at times ``t``: ``(..., *values.shape[1:])``.

        At an interior key the derivative of the segment that starts there (the
        last key: of the last segment).
        """
        return self._velocity(self._check_t(t))

    def __repr__(self):
        return f"Spline(keys={self.times.shape[0]}, value_shape={self.values.shape[1:]})"


def hermite_spline(times, values, tangents, in_tangents=None):
    r"""Piecewise cubic Hermite interpolation through keys with given tangents.

    On ``[t_i, t_{i+1}]``, with :math:`\Delta_i = t_{i+1} - t_i` and
    :math:`u = (t - t_i)/\Delta_i`:

    .. math:: p(t) = h_{00} p_i + h_{10} \Delta_i m_i^{out} + h_{01} p_{i+1} + h_{11} \Delta_i m_{i+1}^{in}

    Parameters
    ----------
    times : array_like, shape (K,)
        Strictly increasing key times (s), ``K >= 2``.
    values : array_like, shape (K, ...)
        Key values.
    tangents : array_like, shape (K, ...)
        Tangents d(value)/dt (per second) leaving each key.
    in_tangents : array_like, shape (K, ...), optional
        Tangents arriving at each key (default: ``tangents``, a C1 curve).

    Returns
    -------
    Spline
        ``spline(t)`` for ``t`` of shape ``(...)`` returns ``(..., *values.shape[1:])``.

    Raises
    ------
    ValueError
        If ``times`` is not strictly increasing, shapes disagree or a value is not finite.

    See Also
    --------
    catmull_rom, kochanek_bartels : tangents chosen from the keys.
    hermite : one segment.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> s = hermite_spline([0.0, 1.0], [[0.0], [1.0]], [[1.0], [1.0]])
    >>> s([0.0, 0.5, 1.0]).ravel().tolist()
    [0.0, 0.5, 1.0]
    """
    times, values = _check_keys(times, values)
    tangents = check_array(tangents, "tangents", values.shape)
    in_tangents = tangents if in_tangents is None else check_array(in_tangents, "in_tangents", values.shape)
    return Spline(times, values, tangents, in_tangents)


def _check_tcb(value, name, k):
    array = check_array(value, name)
    if array.ndim > 1 or (array.ndim == 1 and array.shape[0] != k):
        raise ValueError(f"Expected `{name}` to be a scalar or have shape ({k},), got {array.shape}")
    if array.size and (array.min() < -1.0 or array.max() > 1.0):
        raise ValueError(f"Expected `{name}` in [-1, 1], got values in [{array.min():g}, {array.max():g}]")
    return np.broadcast_to(array, (k,))


def kochanek_bartels(times, values, tension=0.0, continuity=0.0, bias=0.0):
    r"""Kochanek-Bartels (TCB) spline through keyframes (Kochanek & Bartels 1984).

    With the slopes :math:`s_{i-1} = (p_i - p_{i-1})/\Delta_{i-1}` and
    :math:`s_i = (p_{i+1} - p_i)/\Delta_i` around key ``i`` and the weights
    :math:`w_- = \Delta_{i-1}/(\Delta_{i-1}+\Delta_i)`,
    :math:`w_+ = \Delta_i/(\Delta_{i-1}+\Delta_i)`, the tangents leaving
    (out) and arriving at (in) key ``i`` are

    .. math::

        m_i^{out} &= (1-T)\,[(1+B)(1+C)\, w_- s_{i-1} + (1-B)(1-C)\, w_+ s_i], \\
        m_i^{in}  &= (1-T)\,[(1+B)(1-C)\, w_- s_{i-1} + (1-B)(1+C)\, w_+ s_i],

    which for uniform keys is the classic
    :math:`\tfrac{(1-T)(1+B)(1\pm C)}{2}(p_i - p_{i-1}) + \tfrac{(1-T)(1-B)(1\mp C)}{2}(p_{i+1} - p_i)`
    per frame interval. Tension ``T`` shortens the tangents (``T = 1``:
    linear-looking corners), bias ``B`` leans them towards the previous
    (``B > 0``) or next key, continuity ``C != 0`` makes the in and out
    tangents differ (a corner: the curve is then only C0 at the key). With
    ``T = C = B = 0`` it is exactly :func:`catmull_rom`. The end keys use the
    one-sided slope times ``(1 - T)``.

    Parameters
    ----------
    times : array_like, shape (K,)
        Strictly increasing key times (s), ``K >= 2``.
    values : array_like, shape (K, ...)
        Key values (positions, angles, any trailing shape).
    tension, continuity, bias : float or array_like of shape (K,), optional
        Per key, each in ``[-1, 1]`` (default 0).

    Returns
    -------
    Spline
        ``spline(t)``, ``t`` of shape ``(...)`` in ``[times[0], times[-1]]``
        -> ``(..., *values.shape[1:])``; through every key; C1 when
        ``continuity == 0``.

    Raises
    ------
    ValueError
        If ``times`` is not strictly increasing, a value is NaN or infinite,
        shapes disagree, or a TCB parameter is outside ``[-1, 1]``.

    See Also
    --------
    catmull_rom, hermite_spline
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> s = kochanek_bartels([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]], tension=1.0)
    >>> s([0.0, 1.0, 2.0]).ravel().tolist()
    [0.0, 1.0, 0.0]
    >>> float(s.out_tangents[1, 0])  # T = 1: flat tangent at the peak
    0.0
    """
    times, values = _check_keys(times, values)
    k = times.shape[0]
    tension = _check_tcb(tension, "tension", k)
    continuity = _check_tcb(continuity, "continuity", k)
    bias = _check_tcb(bias, "bias", k)
    trail = (slice(None),) + (None,) * (values.ndim - 1)
    dt = np.diff(times)
    slopes = np.diff(values, axis=0) / dt[trail]                  # (K-1, ...)
    out_t = np.empty_like(values)
    in_t = np.empty_like(values)
    one_minus_t = (1.0 - tension)[trail]
    out_t[0] = in_t[0] = one_minus_t[0] * slopes[0]
    out_t[-1] = in_t[-1] = one_minus_t[-1] * slopes[-1]
    if k > 2:
        w_minus = (dt[:-1] / (dt[:-1] + dt[1:]))[trail]
        w_plus = (dt[1:] / (dt[:-1] + dt[1:]))[trail]
        c, b = continuity[1:-1][trail], bias[1:-1][trail]
        left, right = w_minus * slopes[:-1], w_plus * slopes[1:]
        out_t[1:-1] = one_minus_t[1:-1] * ((1 + b) * (1 + c) * left + (1 - b) * (1 - c) * right)
        in_t[1:-1] = one_minus_t[1:-1] * ((1 + b) * (1 - c) * left + (1 - b) * (1 + c) * right)
    return Spline(times, values, out_t, in_t)


def catmull_rom(times, values):
    r"""Catmull-Rom spline through keyframes: C1, tangents from the neighbouring keys.

    .. math:: m_i = \frac{p_{i+1} - p_{i-1}}{t_{i+1} - t_{i-1}}

    at interior keys (the non-uniform form: for uniform keys the classic
    :math:`(p_{i+1} - p_{i-1})/2` per frame interval), the one-sided slope at
    the two end keys; each segment is a cubic Hermite curve.

    Parameters
    ----------
    times : array_like, shape (K,)
        Strictly increasing key times (s), ``K >= 2``.
    values : array_like, shape (K, ...)
        Key values.

    Returns
    -------
    Spline
        ``spline(t)``, ``t`` of shape ``(...)`` -> ``(..., *values.shape[1:])``.

    Raises
    ------
    ValueError
        If ``times`` is not strictly increasing, a value is NaN or infinite or
        shapes disagree.

    See Also
    --------
    kochanek_bartels : the same with tension, continuity and bias.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> s = catmull_rom([0.0, 1.0, 3.0], [0.0, 1.0, 3.0])
    >>> [round(float(x), 12) for x in s([0.5, 2.0])]  # keys on a line: the line itself
    [0.5, 2.0]
    """
    return kochanek_bartels(times, values)


def interpolate(times, values, t, method="catmull_rom"):
    """Evaluate a spline through keys at query times in one call: ``method(times, values)(t)``.

    Parameters
    ----------
    times : array_like, shape (K,)
        Strictly increasing key times (s).
    values : array_like, shape (K, ...)
        Key values.
    t : array_like, shape (...)
        Query times in ``[times[0], times[-1]]``.
    method : {"catmull_rom", "linear"}, optional
        Catmull-Rom (C1) or piecewise-linear interpolation.

    Returns
    -------
    numpy.ndarray, shape (..., *values.shape[1:])
        The interpolated values at ``t``.

    Raises
    ------
    ValueError
        As :func:`catmull_rom`, or for an unknown ``method``.

    See Also
    --------
    catmull_rom : the default spline.
    rotation_keys : the same for orientations.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> interpolate([0.0, 1.0, 2.0], [[0.0], [1.0], [4.0]], [0.5], method="linear").tolist()
    [[0.5]]
    """
    if method == "catmull_rom":
        return catmull_rom(times, values)(t)
    if method == "linear":
        spline = catmull_rom(times, values)
        seg, _, u = spline._segments(t)
        trail = spline.values.shape[1:]
        uu = u[(Ellipsis,) + (None,) * len(trail)]
        return (1.0 - uu) * spline.values[seg] + uu * spline.values[seg + 1]
    raise ValueError(f"Expected `method` to be 'catmull_rom' or 'linear', got {method!r}")


def bezier(control_points, u):
    r"""Bézier curve by de Casteljau's algorithm.

    .. math:: B(u) = \sum_{i=0}^{n} \binom{n}{i} u^i (1-u)^{n-i} P_i

    evaluated by repeated linear interpolation (numerically stable).

    Parameters
    ----------
    control_points : array_like, shape (n + 1, ...)
        Control points ``P_0..P_n``, ``n >= 1``.
    u : array_like, shape (...)
        Parameters in ``[0, 1]``.

    Returns
    -------
    numpy.ndarray, shape (..., *control_points.shape[1:])
        Points :math:`B(u)` on the curve.

    Raises
    ------
    ValueError
        If ``control_points`` has fewer than 2 points, ``u`` leaves ``[0, 1]`` or
        a value is not finite.
    TypeError
        If an input is not numeric.

    See Also
    --------
    hermite : the Hermite form of a cubic.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> bezier([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]], 0.5).tolist()
    [1.0, 1.0]
    """
    points = check_array(control_points, "control_points")
    if points.ndim < 1 or points.shape[0] < 2:
        raise ValueError(f"Expected `control_points` to have shape (n + 1, ...) with n >= 1, got {points.shape}")
    u = _check_u(u)
    trail = points.shape[1:]
    uu = u[(Ellipsis,) + (None,) * len(trail)]
    level = [np.broadcast_to(p, u.shape + trail) for p in points]
    # de Casteljau: n rounds of lerp; a loop over the polynomial degree, not over data
    while len(level) > 1:
        level = [(1.0 - uu) * a + uu * b for a, b in zip(level[:-1], level[1:])]
    return np.array(level[0])


def rotation_keys(times, quats):
    """Interpolate rotation keyframes with squad (C1), through :func:`animlib.rotations.quat_spline`.

    Parameters
    ----------
    times : array_like, shape (K,)
        Strictly increasing key times (s).
    quats : array_like, shape (K, 4)
        Key orientations as quaternions ``(w, x, y, z)``.

    Returns
    -------
    callable
        ``f(t)`` for ``t`` of shape ``(...)`` -> unit quaternions ``(..., 4)``.

    Raises
    ------
    ValueError
        As :func:`animlib.rotations.quat_spline` (bad shapes, times not increasing).

    See Also
    --------
    animlib.rotations.quat_spline : the squad spline evaluated.
    animlib.rotations.slerp : the C0 alternative.
    interpolate : positions.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> from animlib.rotations import quat_from_axis_angle
    >>> keys = quat_from_axis_angle([0.0, 0.0, 1.0], [0.0, 1.0, 2.0])
    >>> f = rotation_keys([0.0, 1.0, 2.0], keys)
    >>> bool(np.allclose(f(1.0), keys[1]))
    True
    """
    from animlib.rotations import quat_spline

    times, _ = _check_keys(times, check_array(quats, "quats", (None, 4)))
    quats = check_array(quats, "quats", (times.shape[0], 4))
    quat_spline(quats, times, times[:1])  # validate now, not at the first call

    def evaluate(t):
        return quat_spline(quats, times, t)

    return evaluate


# --------------------------------------------------------------------------
# timing and arc length
# --------------------------------------------------------------------------

def arc_length_table(curve, t_start, t_end, n_samples=2049):
    """Cumulative arc length of ``curve`` on ``[t_start, t_end]`` (chord sums on a fine grid).

    Parameters
    ----------
    curve : callable
        ``curve(t)`` with ``t`` of shape ``(n,)`` returns points ``(n, d)``.
    t_start, t_end : float
        Parameter range, ``t_start < t_end``.
    n_samples : int, optional
        Grid size (>= 2). The chord sum underestimates the length by
        ``O(n_samples^-2)`` for a smooth curve.

    Returns
    -------
    params : numpy.ndarray, shape (n_samples,)
        The grid of parameters from ``t_start`` to ``t_end``.
    lengths : numpy.ndarray, shape (n_samples,)
        Arc length from ``t_start`` to each parameter (``lengths[0] = 0``).

    Raises
    ------
    ValueError
        If ``t_end <= t_start``, ``n_samples < 2`` or ``curve(t)`` does not
        return ``(n_samples, d)`` finite points.
    TypeError
        If ``curve`` is not callable or a bound is not a real number.

    See Also
    --------
    arc_length_reparametrize : constant-speed traversal built on the table.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> t, s = arc_length_table(lambda t: np.stack([t, 0 * t], -1), 0.0, 2.0, 5)
    >>> float(s[-1])
    2.0
    """
    t_start = check_scalar(t_start, "t_start")
    t_end = check_scalar(t_end, "t_end")
    if not t_end > t_start:
        raise ValueError(f"Expected `t_end` > `t_start`, got {t_end:g} <= {t_start:g}")
    n = check_scalar(n_samples, "n_samples", low=2, integer=True)
    if not callable(curve):
        raise TypeError(f"Expected `curve` to be callable, got {type(curve).__name__}")
    params = np.linspace(t_start, t_end, n)
    points = check_array(curve(params), "curve(t)")
    if points.ndim != 2 or points.shape[0] != n:
        raise ValueError(f"Expected `curve(t)` to return shape ({n}, d), got {points.shape}")
    chords = np.linalg.norm(np.diff(points, axis=0), axis=-1)
    return params, np.concatenate([[0.0], np.cumsum(chords)])


def arc_length_reparametrize(curve, t_start, t_end, n_samples=2049):
    r"""Reparametrise a curve by arc length so that it is traversed at constant speed.

    .. math::

        s(t) = \int_{t_0}^{t} \lVert c'(\tau)\rVert\, d\tau, \qquad
        g(\sigma) = c\bigl(s^{-1}(\sigma L)\bigr), \quad L = s(t_1)

    With :math:`s(t) = \int_{t_0}^{t} \|c'(\tau)\|\, d\tau` and total length
    :math:`L`, returns :math:`g(\sigma) = c(s^{-1}(\sigma L))` for
    :math:`\sigma \in [0, 1]`; ``s^{-1}`` is the piecewise-linear inverse of
    :func:`arc_length_table`. Equal steps of ``sigma`` then cover equal
    lengths of path (up to ``O(n_samples^-2)`` relative error for a smooth,
    regular curve), which is what an animator wants for "constant speed along
    the path" after placing keys unevenly.

    Parameters
    ----------
    curve : callable
        ``curve(t)``: ``(n,)`` -> ``(n, d)`` (e.g. a :class:`Spline` of ``(K, d)`` keys).
    t_start, t_end : float
        Parameter range.
    n_samples : int, optional
        Grid size of the length table.

    Returns
    -------
    reparametrized : callable
        ``g(sigma)``, ``sigma`` of shape ``(...)`` in ``[0, 1]`` -> points ``(..., d)``;
        ``g.length`` is the total length and ``g.param(sigma)`` the original parameter.

    Raises
    ------
    ValueError
        As `arc_length_table`, or if the curve has zero length; ``g(sigma)``
        raises ValueError for ``sigma`` outside ``[0, 1]``.
    TypeError
        If ``curve`` is not callable.

    See Also
    --------
    arc_length_table : the length table.
    sample_frames : timing along the reparametrised curve.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> g = arc_length_reparametrize(lambda t: np.stack([t ** 2, 0 * t], -1), 0.0, 1.0)
    >>> [round(float(x), 3) for x in g([0.0, 0.5, 1.0])[:, 0]]
    [0.0, 0.5, 1.0]
    """
    params, lengths = arc_length_table(curve, t_start, t_end, n_samples)
    total = float(lengths[-1])
    if not total > 0.0:
        raise ValueError("Expected `curve` to have a positive length on [t_start, t_end], got 0")

    def param(sigma):
        sigma = _check_u(sigma, "sigma")
        return np.interp(sigma * total, lengths, params)

    def reparametrized(sigma):
        t = param(sigma)
        flat = np.asarray(curve(t.reshape(-1)))
        return flat.reshape(t.shape + flat.shape[1:])

    reparametrized.length = total
    reparametrized.param = param
    return reparametrized


def sample_frames(curve, duration, fps, easing="linear"):
    """Timing: the frames of one motion of ``duration`` seconds shot at ``fps`` frames per second.

    The same path with more frames is slower on screen; ``easing`` spaces the
    frames (slow in / slow out).

    Parameters
    ----------
    curve : callable
        ``curve(u)`` for ``u`` of shape ``(n,)`` in ``[0, 1]`` -> ``(n, ...)``.
    duration : float
        Seconds (> 0).
    fps : float
        Frames per second (> 0).
    easing : str, optional
        A key of :data:`EASINGS`.

    Returns
    -------
    times : numpy.ndarray, shape (n_frames,)
        Frame times (s), ``n_frames = floor(duration * fps) + 1``.
    frames : numpy.ndarray, shape (n_frames, ...)
        ``curve(e(u))`` at every frame, ``e`` the easing.

    Raises
    ------
    ValueError
        If ``duration`` or ``fps`` is not positive, or ``easing`` is not a key
        of :data:`EASINGS`.
    TypeError
        If ``curve`` is not callable or ``duration`` or ``fps`` is not a real
        number.

    See Also
    --------
    spacing : the spacing chart alone.
    arc_length_reparametrize : constant speed along a path.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> times, frames = sample_frames(lambda u: u[:, None], 1.0, 4)
    >>> frames.ravel().tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    if not callable(curve):
        raise TypeError(f"Expected `curve` to be callable, got {type(curve).__name__}")
    if not isinstance(easing, str) or easing not in EASINGS:
        raise ValueError(f"Expected `easing` to be one of {sorted(EASINGS)}, got {easing!r}")
    duration = check_time_step(duration, "duration")
    fps = check_time_step(fps, "fps")
    n = int(np.floor(duration * fps + 1e-9)) + 1
    times = np.arange(n) / fps
    frames = np.asarray(curve(ease(easing, np.clip(times / duration, 0.0, 1.0))))
    return times, frames


# --------------------------------------------------------------------------
# squash and stretch
# --------------------------------------------------------------------------

def squash_stretch(direction, stretch):
    r"""Volume-keeping squash-and-stretch scale matrix along ``direction``.

    With the unit direction :math:`d`, stretch :math:`s` along it and
    :math:`1/\sqrt{s}` across it:

    .. math:: S = s\, d d^T + s^{-1/2} (I - d d^T), \qquad \det S = s \cdot (s^{-1/2})^2 = 1,

    i.e. the sheet's rule that squash and stretch keeps the volume
    (体积不变), :math:`s_x s_y s_z = 1` in the frame of ``d``. ``s > 1``
    stretches, ``s < 1`` squashes.

    Parameters
    ----------
    direction : array_like, shape (..., 3)
        Non-zero directions (normalised here).
    stretch : array_like, shape (...)
        Positive stretch factors; broadcast against the batch of ``direction``.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Symmetric matrices with determinant 1; a point set ``P`` (n, 3) deforms as ``P @ S.T``.

    Raises
    ------
    ValueError
        If ``direction`` has the wrong shape or a zero vector, or a stretch is not positive.

    See Also
    --------
    ball_deformation
    course/02_principles.ipynb : squash and stretch on a bouncing ball.

    Examples
    --------
    >>> S = squash_stretch([0.0, 0.0, 1.0], 4.0)
    >>> np.diag(S).tolist()
    [0.5, 0.5, 4.0]
    >>> round(float(np.linalg.det(S)), 12)
    1.0
    """
    direction = check_array(direction, "direction", (Ellipsis, 3))
    stretch = check_array(stretch, "stretch")
    if stretch.size and not np.all(stretch > 0):
        raise ValueError(f"Expected `stretch` > 0, got minimum {stretch.min():g}")
    norm = np.linalg.norm(direction, axis=-1, keepdims=True)
    if norm.size and not np.all(norm > 0):
        raise ValueError("Expected `direction` to be non-zero vectors, got a zero vector")
    d = direction / norm
    s = stretch[..., None, None]
    outer = d[..., :, None] * d[..., None, :]
    return s * outer + (np.eye(3) - outer) / np.sqrt(s)


def stretch_from_speed(speed, gain=0.05, max_stretch=2.0):
    """Stretch factor growing with speed, ``s = min(1 + gain * speed, max_stretch)``.

    .. math::

        s = \\min(1 + \\text{gain}\\cdot v,\\ s_{max})

    Parameters
    ----------
    speed : array_like, shape (...)
        Speeds (m/s, >= 0).
    gain : float, optional
        Stretch per m/s (>= 0).
    max_stretch : float, optional
        Upper bound (>= 1).

    Returns
    -------
    numpy.ndarray, shape (...)
        Stretch factors :math:`s \\in [1, \\text{max\\_stretch}]` (dimensionless).

    Raises
    ------
    ValueError
        If ``speed`` is negative or not finite, ``gain < 0`` or
        ``max_stretch < 1``.
    TypeError
        If an input is not numeric.

    See Also
    --------
    squash_stretch : the volume-keeping matrix of a stretch.
    ball_deformation : stretch of a bouncing ball.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> stretch_from_speed([0.0, 10.0, 100.0], 0.05, 2.0).tolist()
    [1.0, 1.5, 2.0]
    """
    speed = check_array(speed, "speed")
    if speed.size and speed.min() < 0:
        raise ValueError(f"Expected `speed` >= 0, got minimum {speed.min():g}")
    gain = check_scalar(gain, "gain", low=0.0)
    max_stretch = check_scalar(max_stretch, "max_stretch", low=1.0)
    return np.minimum(1.0 + gain * speed, max_stretch)


def bouncing_ball(times, drop_height, restitution=0.8, gravity=9.81, radius=0.0):
    r"""Height and vertical velocity of a ball dropped from rest and bouncing on ``z = radius``.

    .. math::

        z(t) = h - \tfrac12 g t^2 \ (t < t_0 = \sqrt{2h/g}), \qquad
        v_k = e^k v_0,\ v_0 = \sqrt{2 g h}, \qquad T_k = 2 v_k / g

    Exact piecewise parabolas: free fall :math:`z = h - g t^2/2` until contact
    at speed :math:`v_0 = \sqrt{2 g h}`, then bounces of launch speeds
    :math:`e^k v_0` each lasting :math:`2 e^k v_0 / g` (a geometric series:
    the ball comes to rest at :math:`t_\infty = t_0 (1 + 2e/(1-e))`).

    Parameters
    ----------
    times : array_like, shape (...)
        Times (s, >= 0).
    drop_height : float
        Height of the ball's centre above its resting height (m, > 0).
    restitution : float, optional
        Coefficient of restitution ``e`` in ``[0, 1)``.
    gravity : float, optional
        ``g`` (m/s², > 0).
    radius : float, optional
        The centre's resting height (m, >= 0).

    Returns
    -------
    height : numpy.ndarray, shape (...)
        Centre height ``z`` (m).
    velocity : numpy.ndarray, shape (...)
        Vertical velocity (m/s).

    Raises
    ------
    ValueError
        If ``times`` is negative or not finite, ``drop_height <= 0``,
        ``restitution`` outside ``[0, 1)``, ``gravity <= 0`` or ``radius < 0``.
    TypeError
        If an input is not numeric.

    See Also
    --------
    ball_deformation : squash and stretch of the ball.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> z, v = bouncing_ball([0.0], 1.0)
    >>> z.tolist(), v.tolist()
    ([1.0], [0.0])
    """
    t = check_array(times, "times")
    if t.size and t.min() < 0:
        raise ValueError(f"Expected `times` >= 0, got minimum {t.min():g}")
    h = check_scalar(drop_height, "drop_height", low=0.0, low_inclusive=False)
    e = check_scalar(restitution, "restitution", low=0.0, high=1.0, high_inclusive=False)
    g = check_scalar(gravity, "gravity", low=0.0, low_inclusive=False)
    r = check_scalar(radius, "radius", low=0.0)
    v0 = np.sqrt(2 * g * h)
    t0 = v0 / g
    falling = t < t0
    # bounce k (k >= 1) starts at t0 + 2 v0/g * (e + ... + e^{k-1}) = t0 + 2 t0 e (1 - e^{k-1})/(1 - e)
    tau = np.maximum(t - t0, 0.0)
    if e > 0:
        x = 1.0 - tau * (1.0 - e) / (2.0 * t0 * e)       # = e^{k-1} at the start of bounce k
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.where(x > 0, np.floor(np.log(np.where(x > 0, x, 1.0)) / np.log(e) + 1e-12), np.inf)
        k = np.maximum(k, 0.0)
        start = 2.0 * t0 * e * (1.0 - e ** k) / (1.0 - e)
        vk = v0 * e ** (k + 1)
        s = tau - start
        z_b = np.where(np.isfinite(k), vk * s - 0.5 * g * s * s, 0.0)
        v_b = np.where(np.isfinite(k), vk - g * s, 0.0)
    else:
        z_b = np.zeros_like(tau)
        v_b = np.zeros_like(tau)
    z = np.where(falling, h - 0.5 * g * t * t, np.maximum(z_b, 0.0)) + r
    v = np.where(falling, -g * t, v_b)
    return z, v


def ball_deformation(heights, velocities, radius, gain=0.05, max_stretch=2.0, ground=0.0):
    r"""Squash-and-stretch matrices of a bouncing ball: stretch along the velocity, squash on contact.

    In flight the ball stretches along its velocity by
    :func:`stretch_from_speed`; when its centre is lower than ``radius``
    above the ground it squashes vertically by :math:`s = (z - g)/r` so that
    its bottom stays on the ground. Every matrix has determinant 1 (volume kept).

    Parameters
    ----------
    heights : array_like, shape (n,)
        Centre heights z (m).
    velocities : array_like, shape (n, 3)
        Velocities (m/s).
    radius : float
        Ball radius (m, > 0).
    gain, max_stretch : float, optional
        As :func:`stretch_from_speed`.
    ground : float, optional
        Ground height (m).

    Returns
    -------
    numpy.ndarray, shape (n, 3, 3)
        Volume-keeping scale matrices (determinant 1), one per frame.

    Raises
    ------
    ValueError
        If ``heights`` is not ``(n,)``, ``velocities`` not ``(n, 3)``,
        ``radius <= 0``, a value is not finite, or ``gain``/``max_stretch``
        fail as in `stretch_from_speed`.
    TypeError
        If an input is not numeric.

    See Also
    --------
    bouncing_ball : the heights and velocities to deform.
    squash_stretch, stretch_from_speed : the pieces.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> S = ball_deformation([0.5], [[0.0, 0.0, 0.0]], 1.0)
    >>> np.diag(S[0]).round(6).tolist()
    [1.414214, 1.414214, 0.5]
    """
    heights = check_array(heights, "heights", (None,))
    n = heights.shape[0]
    velocities = check_array(velocities, "velocities", (n, 3))
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    ground = check_scalar(ground, "ground")
    speed = np.linalg.norm(velocities, axis=-1)
    stretch = stretch_from_speed(speed, gain, max_stretch)
    direction = np.where(speed[:, None] > 1e-12, velocities, np.array([0.0, 0.0, 1.0]))
    contact = heights - ground < radius
    squash = np.clip((heights - ground) / radius, 0.05, 1.0)
    direction = np.where(contact[:, None], np.array([0.0, 0.0, 1.0]), direction)
    stretch = np.where(contact, squash, stretch)
    return squash_stretch(direction, stretch)


# --------------------------------------------------------------------------
# follow-through and overlapping action
# --------------------------------------------------------------------------

def follow_through(root, dt, n_nodes=5, stiffness=200.0, damping=8.0, offset=None):
    r"""A spring-damper chain dragged by a driven root: follow-through and overlapping action.

    Node 0 is the root, moved as given; node ``i`` is pulled towards node
    ``i - 1`` plus a rest ``offset`` by a damped spring (unit mass):

    .. math::

        \ddot x_i = k\,(x_{i-1} + o - x_i) - c\,(\dot x_i - \dot x_{i-1}),

    integrated with symplectic Euler (the loop runs over time steps, which are
    sequential; the nodes of one step are updated together from the previous
    node positions). Each node lags its parent, so when the root stops the
    tip carries on and settles (动者恒动: what moves keeps moving).
    A chain node couples to two neighbours, so its stiffest mode has
    :math:`\omega^2 \le 4k`; symplectic Euler needs :math:`\omega\, dt < 2`,
    hence the check ``dt * sqrt(k) < 1`` below.
    Each node is a resonator driven by its parent only (no reaction on the
    parent), so with light damping (``c`` well below ``2 sqrt(k)``) the swing
    grows from node to node; ``c`` around ``sqrt(k)`` gives a lively but
    settling tail.

    Parameters
    ----------
    root : array_like, shape (T, d)
        Root positions at each step (m).
    dt : float
        Time step (s).
    n_nodes : int, optional
        Nodes including the root (>= 2).
    stiffness, damping : float, optional
        ``k`` (1/s²) and ``c`` (1/s), both > 0.
    offset : array_like, shape (d,), optional
        Rest offset of each node from its parent (default zero).

    Returns
    -------
    numpy.ndarray, shape (T, n_nodes, d)
        Node positions; ``[:, 0]`` is ``root``.

    Raises
    ------
    ValueError
        For bad shapes or parameters, or ``dt * sqrt(stiffness) >= 1`` (unstable).

    See Also
    --------
    animlib.integrators.symplectic_euler_step : the integrator used, for particles.
    animlib.integrators.critical_time_step : the stability limit of a spring.
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> root = np.zeros((50, 1))
    >>> float(np.abs(follow_through(root, 0.01, 3)).max())
    0.0
    """
    root = check_array(root, "root", (None, None))
    steps, dim = root.shape
    dt = check_time_step(dt)
    n = check_scalar(n_nodes, "n_nodes", low=2, integer=True)
    k = check_scalar(stiffness, "stiffness", low=0.0, low_inclusive=False)
    c = check_scalar(damping, "damping", low=0.0, low_inclusive=False)
    if dt * np.sqrt(k) >= 1.0:
        raise ValueError(
            f"Expected `dt` * sqrt(`stiffness`) < 1 for a stable chain, got {dt * np.sqrt(k):g}")
    offset = np.zeros(dim) if offset is None else check_array(offset, "offset", (dim,))
    x = root[0] + offset * np.arange(n)[:, None]
    v = np.zeros((n, dim))
    out = np.empty((steps, n, dim))
    out[0] = x
    for step in range(1, steps):
        v[0] = (root[step] - x[0]) / dt
        x_new0 = root[step]
        acc = k * (x[:-1] + offset - x[1:]) - c * (v[1:] - v[:-1])
        v[1:] = v[1:] + dt * acc
        x = np.concatenate([x_new0[None], x[1:] + dt * v[1:]])
        out[step] = x
    return out


# --------------------------------------------------------------------------
# depth of field
# --------------------------------------------------------------------------

def circle_of_confusion(distance, focus_distance, focal_length=0.05, f_number=2.8):
    r"""Blur-circle diameter of a thin lens: how far out of focus a point at ``distance`` is.

    A lens of focal length :math:`f` and aperture diameter :math:`A = f/N`
    focused at :math:`s` images a point at distance :math:`d` as a disc of diameter

    .. math:: c = A\, \frac{f}{s - f}\, \frac{\lvert d - s\rvert}{d}

    on the sensor (zero at the focus distance). A smaller ``f_number`` (wider
    aperture) gives a shallower depth of field: staging with the lens.

    Parameters
    ----------
    distance : array_like, shape (...)
        Object distances (m, > 0).
    focus_distance : float
        The distance in focus (m, > ``focal_length``).
    focal_length : float, optional
        Metres (> 0), e.g. 0.05 for a 50 mm lens.
    f_number : float, optional
        ``N = f / A`` (> 0).

    Returns
    -------
    numpy.ndarray, shape (...)
        Blur diameters on the sensor (m).

    Raises
    ------
    ValueError
        If ``distance`` is not positive and finite, ``focal_length <= 0``,
        ``focus_distance <= focal_length`` or ``f_number <= 0``.
    TypeError
        If an input is not numeric.

    See Also
    --------
    course/02_principles.ipynb : keyframes and the principles of animation (sheet chapter 2).

    Examples
    --------
    >>> float(circle_of_confusion(2.0, 2.0))
    0.0
    >>> round(float(circle_of_confusion(1e12, 2.0, 0.05, 2.0) * 1e3), 4)   # at infinity: f^2 / (N (s - f)), mm
    0.641
    """
    distance = check_array(distance, "distance")
    if distance.size and distance.min() <= 0:
        raise ValueError(f"Expected `distance` > 0, got minimum {distance.min():g}")
    focal_length = check_scalar(focal_length, "focal_length", low=0.0, low_inclusive=False)
    focus_distance = check_scalar(focus_distance, "focus_distance", low=focal_length, low_inclusive=False)
    f_number = check_scalar(f_number, "f_number", low=0.0, low_inclusive=False)
    aperture = focal_length / f_number
    return aperture * focal_length / (focus_distance - focal_length) * np.abs(distance - focus_distance) / distance
