"""Rigid wheelset-track contact geometry and look-up tables.

Frames and signs
----------------
Track frame: ``x`` along the track, ``y_t`` lateral positive to the **left**,
``z`` up, origin on the track centre line at the top-of-rail level.  Wheel
index 0 is the left wheel, index 1 the right wheel.

Side frame of wheel ``k``: ``y = sigma_k * y_t`` (``sigma = +1`` left, ``-1``
right) is the lateral distance from the track centre line, positive towards
that side's field side; ``z`` up.  Rail profiles are placed in their side frame
by :class:`RailPlacement` (their profile ``y`` also points to the field side).
Per-contact lateral positions and contact angles are given in the side frame,
so left and right are treated alike and a symmetric track gives identical
numbers on both sides at ``y = 0``.

Wheelset: lateral displacement ``y`` of the wheelset centre (positive to the
left, so for ``y > 0`` the left wheel moves towards its flange contact), roll
angle ``phi`` about ``x`` (positive lifts the left wheel) and vertical
position ``z`` of the axle centre relative to the nominal height ``r0`` above
the top-of-rail level.  The taping line of each wheel lies at
``back_to_back/2 + flange_back_offset`` from the wheelset centre.

Contact angle ``gamma``: inclination of the common tangent in the side frame,
positive when the rail surface rises towards the field side (flange contact
about +70 degrees for S1002).  The normal force on the wheel then points
towards the track centre and up: ``(-sin gamma, cos gamma)`` in the side frame.

Method
------
Wheelset yaw ``psi`` (about ``z``, positive turning the wheelset's leading
side towards the left, applied before the roll: ``R = R_z(psi) R_x(phi)``) is
an option of :func:`contact_table`; by default ``psi = 0`` and the contact
problem is solved in the cross-section plane through the axle.  The rails are
prismatic along ``x``, so their surface normals have no ``x`` component and a
wheel point can only touch them where the wheel's normal has none either.  On
the body of revolution, with the point at profile coordinate ``y_w`` and at
angle ``theta`` about the axle (``theta = 0`` straight below it, positive
ahead), this condition fixes ``theta`` for each ``y_w``::

    cos(psi) sin(theta) - sin(psi_s) sin(a) cos(theta) = -sin(psi_s) cos(a) t

(side-frame yaw ``psi_s = sigma psi``, roll ``a = sigma phi``, wheel slope
``t = dr/dy_w`` of the radius ``r = r0 + z_w``).  These points form the
contact locus or trace line of Wang (1984) [1]_, also the "contact locus"
of [2]_ and the contact-point search of [3]_; projected on the rail's
cross-section plane they are the wheel profile a yawed wheel presents to the
rail, and the plane contact problem below is solved with them unchanged:
exact for rigid profiles, because at a minimum of the vertical gap over
``(y_w, theta)`` and at a closest point pair the common normal is in that
plane.  At ``psi = 0`` the locus is ``theta = 0`` and the tables are those of
the axle plane bit for bit.  The point leads the axle by
``x_c = r sin(theta) / cos(psi)`` (see :class:`ContactTable`); on a cone
whose radius falls towards the field side with slope ``tan(gamma)``, at zero
roll, ``x_c = sigma r tan(gamma) tan(psi) / cos(psi)`` exactly, while lateral
positions, rolling radii and contact angles change at second order in
``psi``.  Wheel-profile points steeper than about ``90 deg - psi`` have no
such point and cannot touch a rail.  Not covered by the yaw option: the
change of the Hertz curvatures ``A``, ``B`` below (those of the profiles at
the contact point; second order in ``psi``), and the lead of a check-rail
contact on the flange back (``flange_back_y`` stays the rim's lowest point).

For each lateral displacement the roll angle and the vertical position follow
from the rigid constraint that the minimum vertical gap is zero on both sides
(regula falsi, Illinois variant, on the difference of the two minimum gaps,
which increases monotonically with roll).  The gap is evaluated between
wheel points sampled every 0.1 mm along the wheel contour and the visible
surface of each rail (:meth:`contact.profiles.Profile.envelope`, 5 um grid),
with parabolic refinement of the discrete minimum.

Contact points are then all local minima of the vertical gap along the wheel
over each rail that are deeper than 0.1 um relative to their surroundings
(topographic prominence; shallower ripples belong to one conformal contact).
Each is refined on the splines of both profiles to the pair of points with
parallel tangents and the distance vector along the rail normal, which gives
the undeformed normal gap, and kept if that gap does not exceed
``gap_threshold`` (default 0.1 mm, about the Hertzian approach of a 10 t wheel
on the rail crown, so that points that come into contact under load are
tabulated).  Minima at the lateral end of a rail profile or of the wheel
profile are not counted as contact points, except the rigid contact itself:
if it lies there (the wheel rests on a profile end, e.g. a truncated nose) it
is listed with the tangent of the end point and ``edge_contact`` is set.

Curvatures for Hertz (half sums of the principal relative curvatures):
``A = cos(gamma_w) / (2 r)`` in the rolling direction, from the wheel rolling
radius ``r`` and the contact angle ``gamma_w`` relative to the wheel axis
(straight rails), and ``B = (k_w + k_r) / 2`` in the lateral direction from
the signed profile curvatures (convex positive).  ``B <= 0`` marks conformal
(non-Hertzian) contact, e.g. a flange root on a gauge corner.

References
----------
.. [1] K. Wang, "The track of wheel contact points and the calculation of
   wheel/rail geometric contact parameters", Journal of Southwest Jiaotong
   University 19(1), 89-99, 1984 (the trace-line method).
.. [2] E. A. H. Vollebregt, "Detailed wheel/rail geometry processing using
   the planar contact approach", Vehicle System Dynamics 60(4), 1253-1291,
   2022, doi:10.1080/00423114.2020.1853180 (contact locus approach).
.. [3] A. A. Shabana, K. E. Zaazaa, H. Sugiyama, Railroad Vehicle Dynamics:
   A Computational Approach, CRC Press, 2008 (wheel as a surface of
   revolution, yaw-roll-spin orientation of the wheelset).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy.signal import find_peaks

from contact.profiles import Profile

DEFAULT_Y_GRID = np.round(np.linspace(-0.020, 0.020, 401), 12)
DEFAULT_Y_GRID.setflags(write=False)
DEFAULT_GAP_THRESHOLD = 1.0e-4
#: Largest yaw angle of a contact table [rad]; wheelsets in track and turnouts stay below a few tens of mrad.
MAX_YAW = 0.2
_WHEEL_SPACING = 1.0e-4
_RAIL_SPACING = 5.0e-6
_MIN_PROMINENCE = 1.0e-7
_SIDES = (1.0, -1.0)
_SIDE_NAMES = ("left", "right")
# Vertical gaps exceed normal gaps by 1/cos(gamma); 5x covers gamma < 78 deg.
_VERTICAL_GAP_FACTOR = 5.0
#: Steps of the continuation of a contact point from its rigid state to the nominal one (:func:`nominal_geometry`).
NOMINAL_STEPS = 8


class OutOfTableRange(ValueError):
    """Lateral displacement outside a contact table, or without a solution.

    Raised instead of extrapolating: beyond the tabulated range the wheelset
    is in a state the table does not describe (risk of flange climbing or
    derailment).
    """


def _positive(name, value):
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive length in metres, got {value!r}")


def _check_yaw(yaw):
    if not (np.isscalar(yaw) and np.isfinite(yaw) and abs(yaw) <= MAX_YAW):
        raise ValueError(f"yaw must be an angle in radians within +-{MAX_YAW}, got {yaw!r}")


@dataclass(frozen=True, eq=False)
class Wheelset:
    """Rigid wheelset geometry.

    Parameters
    ----------
    left, right : Profile
        Wheel profiles (``kind="wheel"``), each in its own side frame
        (``y`` towards the field side, origin at the taping line).
    back_to_back : float
        Distance between the flange backs (inner faces) [m].
    rolling_radius : float
        Nominal rolling radius at the taping line ``r0`` [m].
    flange_back_offset : float
        Lateral distance from the flange back to the taping line [m]
        (70 mm for EN 13715 profiles).
    """

    left: Profile
    right: Profile
    back_to_back: float = 1.360
    rolling_radius: float = 0.46
    flange_back_offset: float = 0.070

    def __post_init__(self):
        for side, prof in (("left", self.left), ("right", self.right)):
            if not isinstance(prof, Profile) or prof.kind != "wheel":
                raise ValueError(f"{side} wheel must be a Profile of kind 'wheel', got {prof!r}")
        _positive("back_to_back", self.back_to_back)
        _positive("rolling_radius", self.rolling_radius)
        _positive("flange_back_offset", self.flange_back_offset)

    @classmethod
    def symmetric(cls, profile, **kwargs):
        """Wheelset with the same profile on both wheels."""
        return cls(profile, profile, **kwargs)

    @property
    def profiles(self):
        """``(left, right)`` wheel profiles."""
        return self.left, self.right

    @property
    def taping_line_offset(self):
        """Lateral distance of each taping line from the wheelset centre [m]."""
        return 0.5 * self.back_to_back + self.flange_back_offset


@dataclass(frozen=True, eq=False)
class RailPlacement:
    """A rail profile placed in its side frame.

    Parameters
    ----------
    profile : Profile
        Rail profile (``kind="rail"``), ``y`` towards the field side.
    lateral_offset : float
        Distance of the profile origin from the track centre line [m].
    height : float
        Height of the profile origin above the top-of-rail level [m]
        (negative for a lowered rail).
    """

    profile: Profile
    lateral_offset: float
    height: float = 0.0

    def __post_init__(self):
        if not isinstance(self.profile, Profile) or self.profile.kind != "rail":
            raise ValueError(f"rail placement needs a Profile of kind 'rail', got {self.profile!r}")
        _positive("lateral_offset", self.lateral_offset)
        if not np.isfinite(self.height):
            raise ValueError(f"height must be a finite length in metres, got {self.height!r}")


def lateral_offset_for_gauge(rail, gauge=1.435, gauge_depth=0.014):
    """Lateral offset that puts a rail's gauge point at half the gauge.

    Parameters
    ----------
    rail : Profile
        Rail profile in track orientation (inclined as laid).
    gauge : float
        Track gauge [m].
    gauge_depth : float
        Depth of the gauge measuring line below the top of the rail [m].

    Returns
    -------
    float
        Distance of the rail profile origin from the track centre line [m].
    """
    _positive("gauge", gauge)
    return 0.5 * gauge - rail.gauge_point(gauge_depth)


@dataclass(frozen=True, eq=False)
class TrackSection:
    """Cross-section of the track: one or more rails on each side.

    Parameters
    ----------
    left, right : tuple of RailPlacement
        Rails under the left and the right wheel (e.g. stock rail and switch
        blade, or wing rail and crossing nose), each in its side frame.
    """

    left: tuple
    right: tuple

    def __post_init__(self):
        for side in _SIDE_NAMES:
            rails = tuple(getattr(self, side))
            if not rails or not all(isinstance(r, RailPlacement) for r in rails):
                raise ValueError(f"{side} side needs at least one RailPlacement, got {getattr(self, side)!r}")
            object.__setattr__(self, side, rails)

    @classmethod
    def plain(cls, rail, gauge=1.435, gauge_depth=0.014):
        """Plain track: the same rail on both sides, set to ``gauge``.

        Parameters
        ----------
        rail : Profile
            Rail profile as laid (already inclined).
        gauge : float
            Track gauge [m], measured ``gauge_depth`` below the top of rail.
        gauge_depth : float
            [m]
        """
        placement = RailPlacement(rail, lateral_offset_for_gauge(rail, gauge, gauge_depth))
        return cls((placement,), (placement,))

    @property
    def sides(self):
        """``(left, right)`` tuples of rail placements."""
        return self.left, self.right


_POINT_FIELDS = ("y_wheel", "y_rail", "y_contact", "z_contact", "rolling_radius", "contact_angle", "gap", "A", "B",
                 "x_contact")


@dataclass(frozen=True, eq=False)
class _ContactGeometry:
    """The fields of :class:`ContactState`, which :class:`ContactTable` holds over its grid of ``y``."""

    y: float | np.ndarray
    roll: float | np.ndarray
    z: float | np.ndarray
    flange_back_y: np.ndarray
    flange_back_z: np.ndarray
    edge_contact: np.ndarray
    rail_index: np.ndarray
    y_wheel: np.ndarray
    y_rail: np.ndarray
    y_contact: np.ndarray
    z_contact: np.ndarray
    rolling_radius: np.ndarray
    contact_angle: np.ndarray
    gap: np.ndarray
    A: np.ndarray
    B: np.ndarray
    x_contact: np.ndarray

    @property
    def present(self):
        """Boolean mask of existing contact points, of the shape of ``rail_index``."""
        return self.rail_index >= 0


@dataclass(frozen=True, eq=False)
class ContactState(_ContactGeometry):
    """Contact geometry at one lateral displacement (see :class:`ContactTable`).

    Scalars ``y``, ``roll``, ``z``; arrays of shape (2,) ``flange_back_y``,
    ``flange_back_z``, ``edge_contact``; arrays of shape (2, n_points) for the
    contact points, NaN (``rail_index`` -1) where absent.
    """


@dataclass(frozen=True, eq=False)
class ContactTable(_ContactGeometry):
    """Contact geometry of a wheelset on a track section over a grid of ``y``.

    Attributes
    ----------
    y : ndarray, shape (n_y,)
        Lateral wheelset displacements [m], strictly increasing.
    solved : ndarray of bool, shape (n_y,)
        Whether the rigid contact constraint could be satisfied (False when a
        wheel finds no rail under it).
    roll, z : ndarray, shape (n_y,)
        Roll angle [rad] and vertical wheelset position [m].
    flange_back_y, flange_back_z : ndarray, shape (n_y, 2)
        Side-frame position of the flange-back face of each wheel [m]: its
        distance from the track centre line and the height at which it is
        given (the lower end of the vertical face, the wheel profile's
        innermost point).  The face is tilted by the roll angle.  A check
        rail face at distance ``y_r,back`` from the centre line is penetrated
        by ``y_r,back - flange_back_y``.
    edge_contact : ndarray of bool, shape (n_y, 2)
        The rigid contact of that wheel lies on the end of a profile.
    rail_index : ndarray of int, shape (n_y, 2, n_points)
        Index of the rail (within its side of the track section) of each
        contact point; -1 where there is none.
    y_wheel, y_rail : ndarray, shape (n_y, 2, n_points)
        Lateral position of the contact point in the wheel and the rail
        profile frames [m].
    y_contact, z_contact : ndarray, shape (n_y, 2, n_points)
        Contact point on the rail in the side frame [m].
    rolling_radius : ndarray, shape (n_y, 2, n_points)
        Distance of the wheel contact point from the wheel axis [m].
    contact_angle : ndarray, shape (n_y, 2, n_points)
        [rad], side frame (see the module notes).
    gap : ndarray, shape (n_y, 2, n_points)
        Undeformed normal gap [m] (zero at the rigid contact point).
    A, B : ndarray, shape (n_y, 2, n_points)
        Half sums of the principal relative curvatures in the rolling and
        lateral directions [1/m].
    x_contact : ndarray, shape (n_y, 2, n_points)
        Lead of the contact point [m]: its distance in ``x`` ahead of the
        axle's plan view at the contact point's lateral position (zero at
        zero yaw).  Relative to the wheelset centre the point lies at
        ``x_contact - tan(yaw) (sigma y_contact - y)`` in ``x``.
    gap_threshold : float
        Largest gap of a tabulated contact point [m].
    wheel_names, rail_names : tuple of str
        Profile names (left, right) and ``"<side>[<index>]: <name>"`` labels.
    yaw : float
        Wheelset yaw angle of the table [rad] (see the module notes).

    Notes
    -----
    Contact points keep their slot along ``y`` as long as they exist
    (matched between neighbouring grid values by rail and nearest wheel
    position, within 2 mm), so slots can be interpolated; a new point takes
    a slot that was empty at the previous grid value.  Absent points are NaN
    with rail index -1.
    """

    solved: np.ndarray
    gap_threshold: float
    wheel_names: tuple
    rail_names: tuple
    yaw: float = 0.0

    def __post_init__(self):
        y = np.asarray(self.y, dtype=float)
        if y.ndim != 1 or y.size < 2 or not np.all(np.isfinite(y)) or np.any(np.diff(y) <= 0):
            raise ValueError("contact table y must be a 1-D, finite, strictly increasing array of at least 2 values")
        n = y.size
        shapes = {"solved": (n,), "roll": (n,), "z": (n,), "flange_back_y": (n, 2), "flange_back_z": (n, 2),
                  "edge_contact": (n, 2)}
        rail_index = np.asarray(self.rail_index)
        if rail_index.ndim != 3 or rail_index.shape[:2] != (n, 2):
            raise ValueError(f"rail_index must have shape ({n}, 2, n_points), got {rail_index.shape}")
        for name in _POINT_FIELDS:
            shapes[name] = rail_index.shape
        for name, shape in shapes.items():
            value = np.asarray(getattr(self, name))
            if value.shape != shape:
                raise ValueError(f"contact table field {name!r} must have shape {shape}, got {value.shape}")
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value = value.copy()
                value.setflags(write=False)
                object.__setattr__(self, f.name, value)
        if not (np.isfinite(self.gap_threshold) and self.gap_threshold >= 0):
            raise ValueError(f"gap_threshold must be a non-negative length in metres, got {self.gap_threshold!r}")
        _check_yaw(self.yaw)

    @property
    def n_points(self):
        """Number of contact-point slots per wheel."""
        return self.rail_index.shape[2]

    def in_range(self, y):
        """Whether ``y`` [m] lies inside the tabulated range."""
        return bool(np.isfinite(y) and self.y[0] <= y <= self.y[-1])

    def interpolate(self, y):
        """Contact geometry at ``y`` by linear interpolation.

        A contact point present at both neighbouring grid values is
        interpolated linearly; one present at only one neighbour is taken
        from the nearer neighbour if it exists there, and is absent
        otherwise.

        Parameters
        ----------
        y : float
            Lateral wheelset displacement [m].

        Returns
        -------
        ContactState

        Raises
        ------
        OutOfTableRange
            If ``y`` is outside the table or next to a grid value without a
            contact solution (risk of derailment); never extrapolates.
        """
        y = float(y)
        if not self.in_range(y):
            raise OutOfTableRange(
                f"lateral displacement {y * 1e3:.3f} mm outside the contact table range "
                f"[{self.y[0] * 1e3:.3f}, {self.y[-1] * 1e3:.3f}] mm: risk of flange climbing or derailment"
            )
        i = int(np.clip(np.searchsorted(self.y, y, side="right") - 1, 0, self.y.size - 2))
        t = (y - self.y[i]) / (self.y[i + 1] - self.y[i])
        needed = [i] if t == 0.0 else ([i + 1] if t == 1.0 else [i, i + 1])
        if not all(self.solved[k] for k in needed):
            raise OutOfTableRange(
                f"no rigid contact solution next to y = {y * 1e3:.3f} mm (a wheel without rail): risk of derailment"
            )
        if t in (0.0, 1.0):
            k = i if t == 0.0 else i + 1
            return ContactState(y, float(self.roll[k]), float(self.z[k]), self.flange_back_y[k].copy(),
                                self.flange_back_z[k].copy(), self.edge_contact[k].copy(),
                                self.rail_index[k].copy(),
                                **{name: getattr(self, name)[k].copy() for name in _POINT_FIELDS})
        j = i + 1
        near = i if t < 0.5 else j
        lerp = lambda a: (1.0 - t) * a[i] + t * a[j]  # noqa: E731
        both = self.present[i] & self.present[j]
        keep_near = ~both & self.present[near]
        points = {}
        for name in _POINT_FIELDS:
            arr = getattr(self, name)
            points[name] = np.where(both, lerp(arr), np.where(keep_near, arr[near], np.nan))
        rail_index = np.where(both | keep_near, self.rail_index[near], -1)
        return ContactState(y, float(lerp(self.roll)), float(lerp(self.z)), lerp(self.flange_back_y),
                            lerp(self.flange_back_z), self.edge_contact[near].copy(), rail_index, **points)

    def save(self, path):
        """Write the table to ``path`` (``.npz``); see :func:`contact.io.save_contact_table`."""
        from contact.io import save_contact_table

        save_contact_table(self, path)

    @classmethod
    def load(cls, path):
        """Read a table written by :meth:`save`."""
        from contact.io import load_contact_table

        return load_contact_table(path)


# --------------------------------------------------------------------------
# Numerical core
# --------------------------------------------------------------------------

class _WheelSide:
    """Wheel samples of one side in wheelset coordinates (outward Y, axle-up Z)."""

    def __init__(self, wheelset, k, yaw=0.0):
        self.sigma = _SIDES[k]
        self.profile = wheelset.profiles[k]
        self.r0 = wheelset.rolling_radius
        self.b = wheelset.taping_line_offset
        self.cos_yaw = np.cos(yaw)
        self.sin_yaw = np.sin(self.sigma * yaw)
        self.u, yw, zw = self.profile.sample(_WHEEL_SPACING)
        self.Yo = self.b + yw
        self.Zb = -(self.r0 + zw)
        self.slope = _slope(*self.profile.evaluate(self.u, 1))
        inner = int(np.argmin(self.profile.y))
        self.back_Yo = 0.5 * wheelset.back_to_back
        self.back_Zb = -(self.r0 + self.profile.z[inner])

    def trace(self, slope, a):
        """``sin, cos`` of the trace-line angle theta (module notes) at wheel slopes ``slope``, roll ``a``."""
        if self.sin_yaw == 0.0:
            return 0.0, 1.0
        c, s = np.cos(a), np.sin(a)
        arg = -self.sin_yaw * c * slope / np.hypot(self.cos_yaw, self.sin_yaw * s)
        # |arg| > 1 on faces steeper than ~90 deg - psi (no locus point): clipping puts them at theta = 90 deg,
        # level with the axle, far from any rail.
        theta = np.arctan2(self.sin_yaw * s, self.cos_yaw) + np.arcsin(np.clip(arg, -1.0, 1.0))
        return np.sin(theta), np.cos(theta)

    def place(self, Yo, Zb, sin_t, cos_t, y, a, z):
        """Side-frame position of wheel points ``(Yo, Zb)`` at trace angle theta, roll ``a`` = sigma phi."""
        c, s = np.cos(a), np.sin(a)
        # Factor order keeps zero yaw (cos 1, sin 0) bit-identical to the axle-plane formula.
        Y = self.sigma * y + self.cos_yaw * Yo * c - self.cos_yaw * Zb * cos_t * s - self.sin_yaw * Zb * sin_t
        Z = z + self.r0 + Yo * s + Zb * cos_t * c
        return Y, Z

    def points(self, y, roll, z):
        """Wheel sample points (trace line) in the side frame, shape (n, n_w) each."""
        a = self.sigma * roll[:, None]
        return self.place(self.Yo, self.Zb, *self.trace(self.slope, a), y[:, None], a, z[:, None])

    def flange_back(self, y, roll, z):
        # The lowest point of the flange-back rim (theta = 0), also under yaw.
        return self.place(self.back_Yo, self.back_Zb, 0.0, 1.0, y, self.sigma * roll, z)


def _slope(y1, z1):
    """Wheel slope dr/dy_w from contour derivatives; infinite on vertical faces."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return z1 / y1


class _RailGrid:
    """Visible surface of one placed rail on a uniform lateral grid (side frame)."""

    def __init__(self, placement):
        self.placement = placement
        self.profile = placement.profile
        grid, z, s = self.profile.envelope(_RAIL_SPACING)
        self.y0 = placement.lateral_offset + grid[0]
        self.n = grid.size
        self.z = placement.height + z
        self.s = s

    def height(self, Y):
        """Rail surface height at side-frame ``Y``; NaN outside the rail."""
        t = (Y - self.y0) / _RAIL_SPACING
        inside = (t >= 0.0) & (t <= self.n - 1)
        i = np.clip(np.floor(t).astype(np.int64), 0, self.n - 2)
        f = t - i
        z = self.z[i] + f * (self.z[i + 1] - self.z[i])
        return np.where(inside, z, np.nan)

    def parameter(self, Y):
        """Rail curve parameter of the visible point nearest to ``Y``."""
        i = np.clip(np.rint((Y - self.y0) / _RAIL_SPACING).astype(np.int64), 0, self.n - 1)
        return self.s[i]


def _gaps(side, rails, y, roll, z):
    """Vertical gaps (n_rails, n, n_w) with NaN where the rail is absent."""
    Y, Z = side.points(y, roll, z)
    return np.stack([Z - rail.height(Y) for rail in rails])


def _refined_minimum(g):
    """Minimum over the last axis with parabolic refinement; NaN-aware."""
    filled = np.where(np.isnan(g), np.inf, g)
    k = np.argmin(filled, axis=-1)
    m = np.take_along_axis(filled, k[..., None], axis=-1)[..., 0]
    n = g.shape[-1]
    km = np.clip(k - 1, 0, n - 1)
    kp = np.clip(k + 1, 0, n - 1)
    gm = np.take_along_axis(filled, km[..., None], axis=-1)[..., 0]
    gp = np.take_along_axis(filled, kp[..., None], axis=-1)[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        curv = gm - 2.0 * m + gp
        refined = m - (gp - gm) ** 2 / (8.0 * curv)
    ok = (k > 0) & (k < n - 1) & np.isfinite(gm) & np.isfinite(gp) & (curv > 0)
    return np.where(ok, refined, np.where(np.isfinite(m), m, np.nan))


def _side_minimum(side, rails, y, roll, z):
    g = _gaps(side, rails, y, roll, z)
    return _refined_minimum(np.fmin.reduce(g, axis=0))


def _solve_roll(sides, rails, y, slope):
    """Roll angles that make the minimum gaps of both sides equal."""
    zero = np.zeros_like(y)

    def f(phi, idx):
        m_left = _side_minimum(sides[0], rails[0], y[idx], phi, zero[idx])
        m_right = _side_minimum(sides[1], rails[1], y[idx], phi, zero[idx])
        return m_left - m_right

    all_idx = np.arange(y.size)
    phi_a = np.zeros_like(y)
    f_a = f(phi_a, all_idx)
    solvable = np.isfinite(f_a)
    step = np.where(solvable, -f_a / slope, 0.0)
    phi_b = phi_a + step
    f_b = np.where(solvable, f(phi_b, all_idx), np.nan)
    # Walk outwards until the root is bracketed; f grows with roll.
    for k in range(12):
        same = solvable & np.isfinite(f_b) & (np.sign(f_a) == np.sign(f_b)) & (f_a != 0)
        if not same.any():
            break
        idx = np.flatnonzero(same)
        phi_a[idx], f_a[idx] = phi_b[idx], f_b[idx]
        phi_b[idx] = phi_b[idx] + step[idx] * 2.0 ** (k + 1)
        f_b[idx] = f(phi_b[idx], idx)
    solvable &= np.isfinite(f_b) & ((np.sign(f_a) != np.sign(f_b)) | (f_a == 0) | (f_b == 0))
    phi = np.where(f_a == 0, phi_a, phi_b)
    active = solvable & (f_a != 0) & (f_b != 0)
    for _ in range(200):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        a, fa, b, fb = phi_a[idx], f_a[idx], phi_b[idx], f_b[idx]
        c = b - fb * (b - a) / (fb - fa)
        fc = f(c, idx)
        flip = np.sign(fc) != np.sign(fb)
        phi_a[idx] = np.where(flip, b, a)
        f_a[idx] = np.where(flip, fb, 0.5 * fa)
        phi_b[idx], f_b[idx] = c, fc
        phi[idx] = c
        done = (np.abs(fc) < 1e-13) | (np.abs(c - np.where(flip, b, a)) < 1e-13) | ~np.isfinite(fc)
        active[idx[done]] = False
    return phi, solvable


def _fill_edges(g):
    """Replace NaN ends of each row by the nearest valid value."""
    valid = ~np.isnan(g)
    n = g.shape[-1]
    ar = np.arange(n)
    left = np.maximum.accumulate(np.where(valid, ar, -1), axis=-1)
    right = np.flip(np.minimum.accumulate(np.flip(np.where(valid, ar, n), axis=-1), axis=-1), axis=-1)
    idx = np.where(left >= 0, left, right)
    idx = np.clip(idx, 0, n - 1)
    return np.take_along_axis(g, idx, axis=-1), valid


def _gap_minima(filled, rows, limit):
    """Local minima (row, wheel sample) of the gaps `filled` (n, n_w) in the given rows, at most `limit` [m]."""
    out_r, out_w = [], []
    for r in rows:
        peaks, _ = find_peaks(-filled[r], prominence=_MIN_PROMINENCE)
        peaks = peaks[filled[r, peaks] <= limit]
        out_r.extend([r] * peaks.size)
        out_w.extend(peaks.tolist())
    return np.array(out_r, dtype=int), np.array(out_w, dtype=int)


def _wheel_eval(side, u, y, roll, z):
    """Trace-line point of the wheel, tangents along the contour in the side frame and ``sin(theta)``.

    The first derivative is taken at fixed theta.  At a trace point every
    surface tangent projects perpendicular to the in-plane normal, so this
    has the direction of the projected trace line (only its length differs,
    which the Newton step tolerates); the second derivative leaves out the
    yaw terms, second order in psi, as it only enters Newton's Jacobian.
    """
    prof = side.profile
    yw, zw = prof.evaluate(u)
    yw1, zw1 = prof.evaluate(u, 1)
    yw2, zw2 = prof.evaluate(u, 2)
    a = side.sigma * roll
    c, s = np.cos(a), np.sin(a)
    Yo, Zb = side.b + yw, -(side.r0 + zw)
    sin_t, cos_t = side.trace(_slope(yw1, zw1), a)
    W = np.stack(side.place(Yo, Zb, sin_t, cos_t, y, a, z))
    W1 = np.stack([side.cos_yaw * yw1 * c + side.cos_yaw * zw1 * cos_t * s + side.sin_yaw * zw1 * sin_t,
                   yw1 * s - zw1 * cos_t * c])
    W2 = np.stack([yw2 * c + zw2 * s, yw2 * s - zw2 * c])
    return W, W1, W2, sin_t


def _rail_eval(rail, s):
    prof = rail.profile
    yr, zr = prof.evaluate(s)
    R = np.stack([rail.placement.lateral_offset + yr, rail.placement.height + zr])
    return R, np.stack(prof.evaluate(s, 1)), np.stack(prof.evaluate(s, 2))


def _refine(side, rail, u0, s0, y, roll, z):
    """Closest point pairs from initial guesses (Newton on two conditions); returns u, s and whether each pair
    converged within 2 mm of its guess (where not, u, s are the guesses).

    Conditions: wheel and rail tangents parallel, and the distance vector
    normal to the rail.  Unlike the two stationarity conditions of the
    distance, these stay regular at touching (zero gap) as long as the
    profiles are not conformal.
    """
    u, s = u0.copy(), s0.copy()
    lw, lr = side.profile.length, rail.profile.length
    converged = np.zeros(u.size, dtype=bool)
    for _ in range(30):
        W, W1, W2, _ = _wheel_eval(side, u, y, roll, z)
        R, R1, R2 = _rail_eval(rail, s)
        D = W - R
        F1 = W1[0] * R1[1] - W1[1] * R1[0]
        F2 = D[0] * R1[0] + D[1] * R1[1]
        J11 = W2[0] * R1[1] - W2[1] * R1[0]
        J12 = W1[0] * R2[1] - W1[1] * R2[0]
        J21 = W1[0] * R1[0] + W1[1] * R1[1]
        J22 = -(R1[0] ** 2 + R1[1] ** 2) + D[0] * R2[0] + D[1] * R2[1]
        det = J11 * J22 - J12 * J21
        with np.errstate(divide="ignore", invalid="ignore"):
            du = (-F1 * J22 + F2 * J12) / det
            ds = (-F2 * J11 + F1 * J21) / det
        bad = ~(np.isfinite(du) & np.isfinite(ds))
        du = np.clip(np.where(bad, 0.0, du), -5e-4, 5e-4)
        ds = np.clip(np.where(bad, 0.0, ds), -5e-4, 5e-4)
        u = np.clip(u + du, 0.0, lw)
        s = np.clip(s + ds, 0.0, lr)
        converged = (np.abs(du) < 1e-12) & (np.abs(ds) < 1e-12) & ~bad
        if converged.all():
            break
    ok = converged & (np.abs(u - u0) < 2e-3) & (u > 0) & (u < lw) & (s > 0) & (s < lr)
    return np.where(ok, u, u0), np.where(ok, s, s0), ok


def _contact_properties(side, rail, u, s, y, roll, z):
    """Geometric quantities of contact point pairs (arrays over candidates)."""
    W, _, _, sin_t = _wheel_eval(side, u, y, roll, z)
    R, R1, _ = _rail_eval(rail, s)
    norm_r = np.hypot(R1[0], R1[1])
    normal = np.stack([-R1[1], R1[0]]) / norm_r
    yw, zw = side.profile.evaluate(u)
    yw1, zw1 = side.profile.evaluate(u, 1)
    radius = side.r0 + zw
    cos_w = np.abs(yw1) / np.hypot(yw1, zw1)
    return {
        "y_wheel": yw,
        "y_rail": rail.profile.evaluate(s)[0],
        "y_contact": R[0],
        "z_contact": R[1],
        "rolling_radius": radius,
        "contact_angle": np.arctan2(R1[1], R1[0]),
        "gap": (W[0] - R[0]) * normal[0] + (W[1] - R[1]) * normal[1],
        "A": 0.5 * cos_w / radius,
        "B": 0.5 * (side.profile.curvature(u) + rail.profile.curvature(s)),
        "x_contact": radius * sin_t / side.cos_yaw,
        "u": u,
    }


def contact_table(wheelset, track_section, y_grid=DEFAULT_Y_GRID, *, gap_threshold=DEFAULT_GAP_THRESHOLD, yaw=0.0):
    """Tabulate the rigid contact geometry over lateral displacements.

    Parameters
    ----------
    wheelset : Wheelset
    track_section : TrackSection
    y_grid : array_like, shape (n_y,)
        Strictly increasing lateral wheelset displacements [m] (default
        -20 mm to +20 mm in steps of 0.1 mm).
    gap_threshold : float
        Largest undeformed normal gap of a tabulated contact point [m].
    yaw : float
        Wheelset yaw angle psi [rad], at most :data:`MAX_YAW` in magnitude
        (default 0: the axle-plane tables).

    Returns
    -------
    ContactTable

    Notes
    -----
    See the module notes for frames, method (yaw: trace line of [1]_) and
    approximations.

    References
    ----------
    .. [1] K. Wang, "The track of wheel contact points and the calculation of
       wheel/rail geometric contact parameters", Journal of Southwest Jiaotong
       University 19(1), 89-99, 1984.
    """
    if not isinstance(wheelset, Wheelset):
        raise ValueError(f"wheelset must be a Wheelset, got {type(wheelset).__name__}")
    if not isinstance(track_section, TrackSection):
        raise ValueError(f"track_section must be a TrackSection, got {type(track_section).__name__}")
    y = np.asarray(y_grid, dtype=float)
    if y.ndim != 1 or y.size < 2 or not np.all(np.isfinite(y)) or np.any(np.diff(y) <= 0):
        raise ValueError("y_grid must be a 1-D, finite, strictly increasing array of at least 2 values [m]")
    if not (np.isfinite(gap_threshold) and gap_threshold >= 0):
        raise ValueError(f"gap_threshold must be a non-negative length in metres, got {gap_threshold!r}")
    _check_yaw(yaw)

    sides = [_WheelSide(wheelset, k, yaw) for k in range(2)]
    rails = [[_RailGrid(p) for p in placements] for placements in track_section.sides]
    roll, solved = _solve_roll(sides, rails, y, slope=2.0 * wheelset.taping_line_offset)
    roll = np.where(solved, roll, np.nan)
    n = y.size
    z = np.full(n, np.nan)
    idx = np.flatnonzero(solved)
    m_left = _side_minimum(sides[0], rails[0], y[idx], roll[idx], np.zeros(idx.size))
    m_right = _side_minimum(sides[1], rails[1], y[idx], roll[idx], np.zeros(idx.size))
    z[idx] = -0.5 * (m_left + m_right)

    edge = np.zeros((n, 2), dtype=bool)
    back_y = np.full((n, 2), np.nan)
    back_z = np.full((n, 2), np.nan)
    found = []  # per side: list of dicts of candidate arrays
    for k, side in enumerate(sides):
        back_y[idx, k], back_z[idx, k] = side.flange_back(y[idx], roll[idx], z[idx])
        g = _gaps(side, rails[k], y[idx], roll[idx], z[idx])
        filled, valid = _fill_edges(g)
        g_valid = np.where(valid, g, np.inf)
        rail_min = g_valid.min(axis=-1)
        best_rail = np.argmin(rail_min, axis=0)
        best_w = np.argmin(g_valid[best_rail, np.arange(idx.size)], axis=-1)
        first = np.argmax(valid, axis=-1)
        last = g.shape[-1] - 1 - np.argmax(valid[..., ::-1], axis=-1)
        rows = np.arange(idx.size)
        edge[idx, k] = (best_w == first[best_rail, rows]) | (best_w == last[best_rail, rows])
        limit = _VERTICAL_GAP_FACTOR * gap_threshold + 1e-9
        cand_row, cand_rail, cand_w = [], [], []
        for j in range(len(rails[k])):
            r, w = _gap_minima(filled[j], np.flatnonzero(rail_min[j] <= limit), limit)
            cand_row.extend(r.tolist())
            cand_rail.extend([j] * r.size)
            cand_w.extend(w.tolist())
        # The rigid contact itself is always a candidate (it may sit on an
        # edge, where it is no interior minimum).
        cand_row.extend(rows.tolist())
        cand_rail.extend(best_rail.tolist())
        cand_w.extend(best_w.tolist())
        cand_row = np.array(cand_row, dtype=int)
        cand_rail = np.array(cand_rail, dtype=int)
        cand_w = np.array(cand_w, dtype=int)
        result = []
        for j, rail in enumerate(rails[k]):
            sel = np.flatnonzero(cand_rail == j)
            if sel.size == 0:
                continue
            r = cand_row[sel]
            yy, rr, zz = y[idx][r], roll[idx][r], z[idx][r]
            w = cand_w[sel]
            u0 = side.u[w]
            a = side.sigma * rr
            Y0, _ = side.place(side.Yo[w], side.Zb[w], *side.trace(side.slope[w], a), yy, a, zz)
            s0 = rail.parameter(Y0)
            u, s, _ = _refine(side, rail, u0, s0, yy, rr, zz)
            props = _contact_properties(side, rail, u, s, yy, rr, zz)
            props["row"] = idx[r]
            props["rail"] = np.full(sel.size, j)
            result.append(props)
        found.append({key: np.concatenate([p[key] for p in result]) for key in result[0]} if result else None)

    return _assemble(y, solved, roll, z, back_y, back_z, edge, found, gap_threshold, wheelset, track_section, yaw)


def _assemble(y, solved, roll, z, back_y, back_z, edge, found, gap_threshold, wheelset, track_section, yaw):
    """Deduplicate, filter and arrange contact points into tracked slots."""
    n = y.size
    per_row = [[[] for _ in range(2)] for _ in range(n)]
    for k in range(2):
        cand = found[k]
        if cand is None:
            continue
        order = np.lexsort((cand["gap"], cand["u"], cand["rail"], cand["row"]))
        for key in cand:
            cand[key] = cand[key][order]
        min_gap = np.full(n, np.inf)
        np.minimum.at(min_gap, cand["row"], cand["gap"])
        for i in range(cand["row"].size):
            row = cand["row"][i]
            primary = cand["gap"][i] <= min_gap[row]
            if cand["gap"][i] > gap_threshold and not primary:
                continue
            points = per_row[row][k]
            duplicate = False
            for p in points:
                if p["rail"] == cand["rail"][i] and abs(p["u"] - cand["u"][i]) < 1e-5:
                    duplicate = True
                    if cand["gap"][i] < p["gap"]:
                        p.update({key: cand[key][i] for key in cand})
                    break
            if not duplicate:
                points.append({key: cand[key][i] for key in cand})

    # Track slots along y: a point continues the slot of the previous grid
    # value that has the same rail and the nearest wheel position; new points
    # only take slots that were empty at the previous grid value.
    slots = []
    previous = [dict(), dict()]
    assignment = [[{} for _ in range(2)] for _ in range(n)]
    for row in range(n):
        for k in range(2):
            points = sorted(per_row[row][k], key=lambda p: p["gap"])
            current = {}
            for p in points:
                best, best_d = None, 2e-3
                for slot, q in previous[k].items():
                    if slot in current or q["rail"] != p["rail"]:
                        continue
                    d = abs(q["y_wheel"] - p["y_wheel"])
                    if d < best_d:
                        best, best_d = slot, d
                if best is None:
                    free = [s for s in range(len(slots)) if s not in previous[k] and s not in current]
                    if free:
                        best = free[0]
                    else:
                        slots.append(len(slots))
                        best = slots[-1]
                current[best] = p
            assignment[row][k] = current
            previous[k] = current
    n_points = max(len(slots), 1)
    rail_index = np.full((n, 2, n_points), -1, dtype=np.int64)
    arrays = {name: np.full((n, 2, n_points), np.nan) for name in _POINT_FIELDS}
    for row in range(n):
        for k in range(2):
            for slot, p in assignment[row][k].items():
                rail_index[row, k, slot] = p["rail"]
                for name in _POINT_FIELDS:
                    arrays[name][row, k, slot] = p[name]
    rail_names = tuple(
        f"{_SIDE_NAMES[k]}[{j}]: {placement.profile.name}"
        for k, placements in enumerate(track_section.sides)
        for j, placement in enumerate(placements)
    )
    return ContactTable(
        y=y, solved=solved, roll=roll, z=z, flange_back_y=back_y, flange_back_z=back_z, edge_contact=edge,
        rail_index=rail_index, **arrays, gap_threshold=float(gap_threshold),
        wheel_names=(wheelset.left.name, wheelset.right.name), rail_names=rail_names, yaw=float(yaw),
    )


def rigid_motion_closure(contact_angle, y_contact, z_contact, sigma, y, roll, z, rolling_radius):
    """Closure [m] of a wheel point's normal gap as the wheelset moves from nominal height and zero roll to the
    state (y, roll, z): the gap there is the nominal gap minus this, to first order.

    A height change dz and a roll change dphi move the wheel point rigidly by (0, -dphi r_z, dz + dphi arm) in track
    axes (arm: its lateral distance from the wheelset centre, r_z < 0 its height above the axle centre), which
    closes the gap along the contact normal n = (0, -sigma sin gamma, cos gamma) by that motion's component along
    n: z n_z + phi (arm n_z - r_z n_y). The lateral part -dphi r_z matters at a flange (sin gamma ~ 0.9): 1 mrad
    of roll moves a flange point 0.48 mm sideways. All lengths in m, angles in rad; sigma = +1 (left wheel) or -1
    (right).
    """
    n_y = -sigma * np.sin(contact_angle)
    n_z = np.cos(contact_angle)
    arm = sigma * y_contact - y
    r_z = z_contact - (rolling_radius + z)
    return z * n_z + roll * (arm * n_z - r_z * n_y)


#: Fields of :func:`nominal_geometry`: the point's geometry where it was followed to, and its nominal gap.
NOMINAL_FIELDS = ("y_wheel", "y_rail", "y_contact", "z_contact", "rolling_radius", "contact_angle", "A", "B",
                  "x_contact", "gap_nominal")


def nominal_geometry(wheelset, track_section, table):
    """Each contact point of `table` followed to the wheelset's nominal height and zero roll: its geometry there and
    its normal gap there, the nominal gap [m].

    The rigid state of a table row (height z, roll phi) brings its first point into contact, and it can lie mm
    from the nominal state: a flange on a low switch blade lifts the wheelset by up to 5 mm. A first-order
    extrapolation of the gap over that distance (:func:`rigid_motion_closure`) misses the point's slide along
    the profiles, which is large where they nearly conform: on the curved blade the rigid state touches the flange
    tip at 58 deg while at the nominal state the 70 deg flank overlaps the blade, and the extrapolated gap is
    2.5 times the overlap (-2.81 against -1.12 mm). So each point is followed instead from its rigid state to the
    nominal one in :data:`NOMINAL_STEPS` equal steps of (phi, z), its closest-point pair re-solved at each step
    from the previous one. Where the pair is lost on the way (it reaches a conforming arc or a profile end), the
    geometry is that of the last state it was found in and the gap is extrapolated from there.

    Parameters
    ----------
    wheelset : Wheelset
    track_section : TrackSection
        The section `table` was computed on.
    table : ContactTable
        From :func:`contact_table` (any yaw).

    Returns
    -------
    dict of ndarray (n_y, 2, n_points)
        The fields :data:`NOMINAL_FIELDS` (as in :class:`ContactTable`, SI units), NaN where a point is absent.
    """
    out = {name: np.full(table.rail_index.shape, np.nan) for name in NOMINAL_FIELDS}
    r0 = wheelset.rolling_radius
    for k in range(2):
        side = _WheelSide(wheelset, k, table.yaw)
        # wheel-profile lateral coordinate -> curve parameter (the contour runs monotonically in y)
        y_w = side.Yo - side.b
        order = np.argsort(y_w)
        for j, placement in enumerate(track_section.sides[k]):
            row, q = np.nonzero(table.rail_index[:, k, :] == j)
            if row.size == 0:
                continue
            rail = _RailGrid(placement)
            y = table.y[row]
            phi, z = table.roll[row], table.z[row]
            u = np.interp(table.y_wheel[row, k, q], y_w[order], side.u[order])
            s = rail.parameter(table.y_contact[row, k, q])
            u, s, found = _refine(side, rail, u, s, y, phi, z)
            last = np.ones(row.size)  # fraction of the rigid state at which each point was last found
            for t in np.linspace(1.0, 0.0, NOMINAL_STEPS + 1)[1:]:
                follow = np.flatnonzero(found)
                if follow.size == 0:
                    break
                un, sn, ok = _refine(side, rail, u[follow], s[follow], y[follow], t * phi[follow], t * z[follow])
                moved = follow[ok]
                u[moved], s[moved], last[moved] = un[ok], sn[ok], t
                found[follow[~ok]] = False
            point = {name: getattr(table, name)[row, k, q] for name in _POINT_FIELDS}
            moved = last < 1.0
            if moved.any():
                props = _contact_properties(side, rail, u[moved], s[moved], y[moved], last[moved] * phi[moved],
                                            last[moved] * z[moved])
                for name in _POINT_FIELDS:
                    point[name][moved] = props[name]
            phi_l, z_l = last * phi, last * z
            point["gap_nominal"] = point["gap"] - rigid_motion_closure(point["contact_angle"], point["y_contact"],
                                                                       point["z_contact"], side.sigma, y, phi_l,
                                                                       z_l, r0)
            for name in NOMINAL_FIELDS:
                out[name][row, k, q] = point[name]
    return out


def nominal_points(wheelset, track_section, y_grid, *, gap_threshold=DEFAULT_GAP_THRESHOLD, yaw=0.0):
    """Contact points of the wheelset at nominal height and zero roll: per wheel and rail, the local minima of the
    signed gap between the placed profiles (where they overlap, the deepest points of each overlap).

    The points of :func:`contact_table` are those of the rigid state, which can lie mm from the nominal state (see
    :func:`nominal_geometry`); a point the loaded wheel presses near the nominal state need not be one of them. On a
    curved switch blade, with the flange against the blade, the rigid state rides on the 70 deg flank while at the
    nominal state the flange root overlaps the blade by 0.6 mm.

    Parameters
    ----------
    wheelset, track_section, y_grid, yaw
        As for :func:`contact_table`.
    gap_threshold : float
        Largest nominal gap of a returned point [m].

    Returns
    -------
    dict of 1-D arrays over the points found
        ``row`` (index into `y_grid`), ``side`` (0 left, 1 right), ``rail`` (index into the side's rails) and the
        contact properties of :class:`ContactTable`'s points at the nominal state (``gap`` is then the nominal gap).
    """
    y = np.asarray(y_grid, dtype=float)
    _check_yaw(yaw)
    zero = np.zeros(y.size)
    limit = _VERTICAL_GAP_FACTOR * gap_threshold + 1e-9
    out = []
    for k in range(2):
        side = _WheelSide(wheelset, k, yaw)
        for j, placement in enumerate(track_section.sides[k]):
            rail = _RailGrid(placement)
            g = _gaps(side, [rail], y, zero, zero)[0]
            filled, valid = _fill_edges(g)
            rows, w = _gap_minima(filled, np.flatnonzero(np.any(valid & (g <= limit), axis=-1)), limit)
            if rows.size == 0:
                continue
            yy, z0 = y[rows], np.zeros(rows.size)
            Y0, _ = side.place(side.Yo[w], side.Zb[w], *side.trace(side.slope[w], 0.0), yy, 0.0, z0)
            u, s, ok = _refine(side, rail, side.u[w], rail.parameter(Y0), yy, z0, z0)
            props = _contact_properties(side, rail, u[ok], s[ok], yy[ok], z0[ok], z0[ok])
            keep = props["gap"] <= gap_threshold
            props = {name: v[keep] for name, v in props.items()}
            props.update(row=rows[ok][keep], side=np.full(int(keep.sum()), k), rail=np.full(int(keep.sum()), j))
            out.append(props)
    if not out:
        return {name: np.empty(0) for name in _POINT_FIELDS + ("row", "side", "rail", "u")}
    return {name: np.concatenate([p[name] for p in out]) for name in out[0]}
