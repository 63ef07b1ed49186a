"""Wheel and rail cross-section profiles.

Coordinate conventions (all lengths in metres)
----------------------------------------------
Both kinds of profile are plane curves ``(y, z)`` in a frame attached to one
side of the track:

* ``y`` is lateral and positive towards the **field side** (away from the
  track centre line), for the left and for the right side alike.
* ``z`` is positive **towards the mating body**.

Rail profile (``kind="rail"``)
    Origin on the rail centre line (point p_r of Kassa & Nielsen, Fig. 6) at
    the level of the top of the rail; ``z`` points up, so the running surface
    has ``z <= 0``.  For an inclined rail the origin is the point where the
    tilted rail axis meets the head and ``z = 0`` is the level of the highest
    point of the tilted head (the level from which the gauge depth of 14 mm is
    measured).

Wheel profile (``kind="wheel"``)
    Origin at the taping-line point (the nominal rolling circle, 70 mm from the
    flange back for EN 13715 profiles); ``z`` is the radius offset
    ``r(y) - r0``, i.e. it also points towards the rail.  The flange is at
    negative ``y`` and the flange back of S1002 at ``y = -0.070``.

With ``z`` towards the mating body for both kinds, the signed profile
curvature is defined the same way for both: positive where the body is convex
(bulges towards the mating body), e.g. ``+1/0.3`` on the crown of a 60E1 rail.

Representation
--------------
A :class:`Profile` stores ordered points and is evaluated as a parametric
interpolating cubic spline ``y(s), z(s)`` in the cumulative chord length ``s``
(not-a-knot end conditions).  The generators sample the analytic definitions
(EN 13715 polynomials and arcs; EN 13674-1 arcs and lines) exactly at a
spacing of 0.05 mm, so inside each segment of a definition the spline
reproduces position, slope and curvature to O(h^2).  At the junctions of the
definitions, where two arcs of different radius meet with a common tangent
and the curvature jumps, the C2 spline blends the jump over about two sample
spacings (0.1 mm).  Profiles read from files are interpolated the same way
through the file points.

References
----------
.. [1] EN 13715:2006+A1:2010, Railway applications - Wheelsets and bogies -
   Wheels - Tread profile (S1002, earlier UIC 510-2).  Section A-H
   coefficients and bounds as published in the standard and reproduced in
   public code (the DLR ``s1002`` routine by H. Netter); they reproduce the
   Manchester-benchmark S1002 file to 0.0005 mm.
.. [2] EN 13674-1:2011, Railway applications - Track - Rail - Part 1: Vignole
   railway rails 46 kg/m and above; profile 60E1: head radii R300, R80, R13,
   R300 zone 20.456 mm and R80 zone out to 52.053 mm wide, 1:20 head flanks,
   head underside 1:2.75 through the axis 51 mm below the top, R3 fillet
   (dimensions as encoded in the public EN 13674 profile library
   rohrbecka/EN13674).
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

MIN_PROFILE_POINTS = 4
PROFILE_KINDS = ("wheel", "rail")
# Sampling of the analytic definitions [m]; see the module notes.
DEFINITION_SPACING = 5.0e-5
# A contour that turns back by more than this angle between two consecutive
# segments is taken as unordered data, not as a corner of a real profile.
_MAX_TURN_ANGLE = np.deg2rad(120.0)


def find_contour_defect(y, z):
    """Locate the first defect that makes ``(y, z)`` unusable as a profile.

    Parameters
    ----------
    y, z : array_like, shape (n,)
        Ordered contour points [m].

    Returns
    -------
    defect : tuple of (int, str) or None
        ``(index, reason)`` of the first offending point, or ``None`` when the
        contour is usable: at least :data:`MIN_PROFILE_POINTS` finite points,
        no repeated consecutive points, no reversal of direction (a turn of
        more than 120 degrees between consecutive segments) and no
        self-intersection or overlap of non-adjacent segments.
    """
    y = np.asarray(y, dtype=float)
    z = np.asarray(z, dtype=float)
    if y.ndim != 1 or z.shape != y.shape:
        return 0, f"expected two 1-D arrays of equal length, got shapes {y.shape} and {z.shape}"
    bad = np.flatnonzero(~(np.isfinite(y) & np.isfinite(z)))
    if bad.size:
        return int(bad[0]), "coordinate is not finite"
    if y.size < MIN_PROFILE_POINTS:
        return max(y.size - 1, 0), f"too few points: {y.size} (at least {MIN_PROFILE_POINTS} required)"
    dy = np.diff(y)
    dz = np.diff(z)
    seg = np.hypot(dy, dz)
    extent = max(np.ptp(y), np.ptp(z))
    tiny = 1e-12 * max(extent, 1e-300)
    rep = np.flatnonzero(seg <= tiny)
    if rep.size:
        return int(rep[0] + 1), "point repeats its predecessor"
    cos_turn = (dy[:-1] * dy[1:] + dz[:-1] * dz[1:]) / (seg[:-1] * seg[1:])
    rev = np.flatnonzero(cos_turn < np.cos(_MAX_TURN_ANGLE))
    if rev.size:
        return int(rev[0] + 1), "contour reverses direction (points out of order?)"
    crossing = _first_self_intersection(y, z)
    if crossing is not None:
        return crossing, "contour intersects or overlaps itself"
    return None


def _first_self_intersection(y, z):
    """Index of the later segment start of the first crossing pair, or None."""
    ya, yb = y[:-1], y[1:]
    za, zb = z[:-1], z[1:]
    lo = np.minimum(ya, yb)
    hi = np.maximum(ya, yb)
    order = np.argsort(lo, kind="stable")
    lo_s = lo[order]
    # Candidate pairs are segments whose lateral extents overlap; a sweep over
    # the sorted lower bounds keeps this near-linear for profile-like data.
    end = np.searchsorted(lo_s, hi[order], side="right")
    counts = end - np.arange(order.size) - 1
    if counts.sum() == 0:
        return None
    first = np.repeat(np.arange(order.size), counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    second = first + 1 + offsets
    i = order[first]
    j = order[second]
    keep = np.abs(i - j) > 1
    i, j = i[keep], j[keep]
    if i.size == 0:
        return None
    p = np.stack([ya[i], za[i]], axis=-1)
    q = np.stack([yb[i], zb[i]], axis=-1)
    r = np.stack([ya[j], za[j]], axis=-1)
    t = np.stack([yb[j], zb[j]], axis=-1)
    scale = np.maximum(np.hypot(*(q - p).T), np.hypot(*(t - r).T))
    eps = 1e-12 * scale**2

    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    o1, o2 = orient(p, q, r), orient(p, q, t)
    o3, o4 = orient(r, t, p), orient(r, t, q)
    proper = (o1 * o2 < -eps**2) & (o3 * o4 < -eps**2)
    collinear = (np.abs(o1) <= eps) & (np.abs(o2) <= eps)
    d = q - p
    dd = np.einsum("ij,ij->i", d, d)
    t_r = np.einsum("ij,ij->i", r - p, d) / dd
    t_t = np.einsum("ij,ij->i", t - p, d) / dd
    overlap = collinear & (np.minimum(np.maximum(t_r, t_t), 1.0) - np.maximum(np.minimum(t_r, t_t), 0.0) > 1e-9)
    hit = proper | overlap
    if not hit.any():
        return None
    later = np.maximum(i[hit], j[hit])
    return int(later.min() + 1)


@dataclass(frozen=True, eq=False)
class Profile:
    """A wheel or rail cross-section profile as an ordered plane curve.

    Parameters
    ----------
    name : str
        Label used in messages and plots.
    y : array_like, shape (n,)
        Lateral coordinates [m], positive towards the field side.
    z : array_like, shape (n,)
        Coordinates towards the mating body [m]: height for a rail, radius
        offset for a wheel (see the module notes).
    kind : {"rail", "wheel"}
        Which body the profile bounds.

    Notes
    -----
    The points must be ordered along the contour.  They are stored so that
    the last point lies at larger ``y`` than the first (the order is reversed
    otherwise).  Vertical and undercut stretches are allowed; reversals and
    self-intersections are rejected (:func:`find_contour_defect`).
    Instances are immutable; transformations return new profiles.
    """

    name: str
    y: np.ndarray
    z: np.ndarray
    kind: str = "rail"
    _s: np.ndarray = field(init=False, repr=False)
    _spline_y: CubicSpline = field(init=False, repr=False)
    _spline_z: CubicSpline = field(init=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"profile name must be a non-empty string, got {self.name!r}")
        if self.kind not in PROFILE_KINDS:
            raise ValueError(f"profile {self.name!r}: kind must be one of {PROFILE_KINDS}, got {self.kind!r}")
        y = np.array(self.y, dtype=float)
        z = np.array(self.z, dtype=float)
        defect = find_contour_defect(y, z)
        if defect is not None:
            index, reason = defect
            raise ValueError(f"profile {self.name!r}: point {index}: {reason}")
        if y[-1] < y[0]:
            y = y[::-1].copy()
            z = z[::-1].copy()
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))])
        for arr in (y, z, s):
            arr.setflags(write=False)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "_s", s)
        object.__setattr__(self, "_spline_y", CubicSpline(s, y, bc_type="not-a-knot"))
        object.__setattr__(self, "_spline_z", CubicSpline(s, z, bc_type="not-a-knot"))

    @property
    def arc_length(self):
        """Cumulative chord length of the stored points [m], shape (n,)."""
        return self._s

    @property
    def length(self):
        """Total length of the contour [m]."""
        return float(self._s[-1])

    def _checked(self, s):
        s = np.asarray(s, dtype=float)
        tol = 1e-12 + 1e-12 * self.length
        if np.any(s < -tol) or np.any(s > self.length + tol) or not np.all(np.isfinite(s)):
            raise ValueError(
                f"profile {self.name!r}: curve parameter outside [0, {self.length:.6g}] m "
                f"(got range [{np.nanmin(s):.6g}, {np.nanmax(s):.6g}])"
            )
        return np.clip(s, 0.0, self.length)

    def evaluate(self, s, derivative=0):
        """Position or its derivatives along the contour.

        Parameters
        ----------
        s : array_like
            Curve parameter (chord length from the first point) [m], within
            ``[0, length]``.
        derivative : {0, 1, 2}
            Order of the derivative with respect to ``s``.

        Returns
        -------
        y, z : ndarray
            Coordinates [m] (or derivatives [-], [1/m]) with the shape of ``s``.
        """
        if derivative not in (0, 1, 2):
            raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")
        s = self._checked(s)
        return self._spline_y(s, derivative), self._spline_z(s, derivative)

    def curvature(self, s):
        """Signed curvature [1/m], positive where the body is convex.

        Parameters
        ----------
        s : array_like
            Curve parameter [m].
        """
        s = self._checked(s)
        y1, z1 = self._spline_y(s, 1), self._spline_z(s, 1)
        y2, z2 = self._spline_y(s, 2), self._spline_z(s, 2)
        # The body lies to the right of the direction of travel (towards -z
        # when moving to +y), so convexity is a clockwise turn.
        return (y2 * z1 - z2 * y1) / np.hypot(y1, z1) ** 3

    def sample(self, spacing):
        """Points at (nearly) uniform spacing along the contour.

        Parameters
        ----------
        spacing : float
            Target spacing [m]; the actual spacing divides the length evenly.

        Returns
        -------
        s, y, z : ndarray, shape (m,)
        """
        if not (np.isfinite(spacing) and spacing > 0):
            raise ValueError(f"spacing must be a positive length in metres, got {spacing!r}")
        n = max(int(np.ceil(self.length / spacing)) + 1, 2)
        s = np.linspace(0.0, self.length, n)
        return s, self._spline_y(s), self._spline_z(s)

    def envelope(self, spacing=5.0e-6):
        """Visible surface ``z(y)`` seen from the mating body, on a uniform grid.

        For every lateral position the largest ``z`` of the contour is taken,
        so undercut or hidden stretches drop out.

        Parameters
        ----------
        spacing : float
            Grid spacing in ``y`` [m].

        Returns
        -------
        y : ndarray, shape (m,)
            Uniform grid from the smallest to (about) the largest ``y`` [m].
        z : ndarray, shape (m,)
            Visible surface coordinate at ``y`` [m].
        s : ndarray, shape (m,)
            Curve parameter of the visible point [m].
        """
        if not (np.isfinite(spacing) and spacing > 0):
            raise ValueError(f"spacing must be a positive length in metres, got {spacing!r}")
        s_d, y_d, z_d = self.sample(0.5 * spacing)
        y0 = y_d.min()
        n = int(np.floor((y_d.max() - y0) / spacing)) + 1
        grid = y0 + spacing * np.arange(n)
        ya, yb = y_d[:-1], y_d[1:]
        lo = np.ceil((np.minimum(ya, yb) - y0) / spacing - 1e-9).astype(int)
        hi = np.floor((np.maximum(ya, yb) - y0) / spacing + 1e-9).astype(int)
        hi = np.minimum(hi, n - 1)
        counts = np.maximum(hi - lo + 1, 0)
        seg = np.repeat(np.arange(ya.size), counts)
        idx = lo[seg] + (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts))
        dy = yb[seg] - ya[seg]
        flat = np.abs(dy) < 1e-15
        t = np.where(flat, 1.0, (grid[idx] - ya[seg]) / np.where(flat, 1.0, dy))
        t = np.clip(t, 0.0, 1.0)
        zi = z_d[seg] + t * (z_d[seg + 1] - z_d[seg])
        si = s_d[seg] + t * (s_d[seg + 1] - s_d[seg])
        order = np.lexsort((zi, idx))
        last = np.flatnonzero(np.diff(idx[order], append=n + 1) != 0)
        z_env = np.full(n, -np.inf)
        s_env = np.zeros(n)
        z_env[idx[order][last]] = zi[order][last]
        s_env[idx[order][last]] = si[order][last]
        if not np.all(np.isfinite(z_env)):
            raise ValueError(f"profile {self.name!r}: envelope has lateral holes (spacing {spacing} m too fine?)")
        return grid, z_env, s_env

    def highest_point(self):
        """Curve parameter and coordinates of the point of largest ``z``.

        Returns
        -------
        s, y, z : float
        """
        s, _, z = self.sample(1.0e-5)
        k = int(np.argmax(z))
        sk = s[k]
        # Newton on dz/ds = 0 removes the sampling error of the maximum.
        for _ in range(8):
            d1 = self._spline_z(sk, 1)
            d2 = self._spline_z(sk, 2)
            if d2 >= 0:
                break
            sk = float(np.clip(sk - d1 / d2, max(s[k] - 1e-5, 0.0), min(s[k] + 1e-5, self.length)))
        return float(sk), float(self._spline_y(sk)), float(self._spline_z(sk))

    def mirrored(self):
        """Profile mirrored about ``y = 0``."""
        return Profile(f"{self.name} (mirrored)", -self.y, self.z, self.kind)

    def translated(self, dy=0.0, dz=0.0):
        """Profile shifted by ``dy``, ``dz`` [m]."""
        if not (np.isfinite(dy) and np.isfinite(dz)):
            raise ValueError(f"shifts must be finite lengths in metres, got dy={dy!r}, dz={dz!r}")
        return Profile(self.name, self.y + dy, self.z + dz, self.kind)

    def inclined(self, inclination):
        """Rail profile tilted by a rail inclination, top towards the gauge side.

        Parameters
        ----------
        inclination : float
            Rail inclination as a slope, e.g. ``1/40``; ``0`` leaves the
            profile upright.  The profile is rotated by ``atan(inclination)``
            about its origin so that the rail axis leans towards the track
            centre (``-y``), then shifted vertically so that its highest point
            lies at ``z = 0``.

        Returns
        -------
        Profile
        """
        if self.kind != "rail":
            raise ValueError(f"profile {self.name!r}: only rail profiles can be inclined (kind is {self.kind!r})")
        if not (np.isfinite(inclination) and 0.0 <= inclination <= 0.2):
            raise ValueError(f"inclination must be a slope between 0 and 0.2 (e.g. 1/40), got {inclination!r}")
        theta = np.arctan(inclination)
        c, s = np.cos(theta), np.sin(theta)
        y = c * self.y - s * self.z
        z = s * self.y + c * self.z
        tilted = Profile(self.name, y, z, "rail")
        return tilted.translated(0.0, -tilted.highest_point()[2])

    def gauge_point(self, depth=0.014):
        """Lateral position of the gauge point of a rail profile.

        Parameters
        ----------
        depth : float
            Depth of the gauge measuring line below the highest point of the
            profile [m] (14 mm by EN 13848-1).

        Returns
        -------
        float
            Smallest ``y`` [m] at which the contour crosses the line
            ``z = z_top - depth``, i.e. the gauge-side point (``y`` points to
            the field side).
        """
        if self.kind != "rail":
            raise ValueError(f"profile {self.name!r}: gauge point is defined for rails only (kind is {self.kind!r})")
        if not (np.isfinite(depth) and depth > 0):
            raise ValueError(f"gauge depth must be a positive length in metres, got {depth!r}")
        s, y, z = self.sample(1.0e-5)
        level = self.highest_point()[2] - depth
        above = z >= level
        cross = np.flatnonzero(above[1:] != above[:-1])
        if cross.size == 0:
            raise ValueError(
                f"profile {self.name!r}: contour does not reach {depth * 1e3:.1f} mm below its top; "
                "cannot locate the gauge point"
            )
        t = (level - z[cross]) / (z[cross + 1] - z[cross])
        s_cross = s[cross] + t * (s[cross + 1] - s[cross])
        # Refine each crossing on the spline itself.
        for _ in range(6):
            s_cross = s_cross - (self._spline_z(s_cross) - level) / self._spline_z(s_cross, 1)
        return float(np.min(self._spline_y(s_cross)))


def profile_digest(profile):
    """SHA-256 (hex) of a profile's points: the bytes of its y then z coordinates [m] as float64.

    Identifies the profile's shape independently of its name, e.g. for caches and results' provenance.
    """
    data = np.concatenate([np.asarray(profile.y, float), np.asarray(profile.z, float)])
    return hashlib.sha256(np.ascontiguousarray(data).tobytes()).hexdigest()


# --------------------------------------------------------------------------
# Analytic definitions
# --------------------------------------------------------------------------

def _arc_points(centre, radius, t0, t1, spacing):
    """Points of a circular arc from angle t0 to t1 (mm in, mm out)."""
    n = max(int(np.ceil(abs(t1 - t0) * radius / spacing)), 1) + 1
    t = np.linspace(t0, t1, n)
    return centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)


def _graph_points(f, df, a, b, spacing):
    """Points of the graph z = f(y) on [a, b] at uniform arc length (mm)."""
    fine = np.linspace(a, b, max(int(np.ceil(20 * (b - a) / spacing)), 2) + 1)
    ds = np.sqrt(1.0 + df(fine) ** 2)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (ds[1:] + ds[:-1]) * np.diff(fine))])
    n = max(int(np.ceil(s[-1] / spacing)), 1) + 1
    y = np.interp(np.linspace(0.0, s[-1], n), s, fine)
    y[0], y[-1] = a, b
    return y, f(y)


def _join(pieces):
    """Concatenate point runs whose end and start coincide (to < 1e-6 mm)."""
    ys, zs = [pieces[0][0]], [pieces[0][1]]
    for y, z in pieces[1:]:
        ys.append(y[1:])
        zs.append(z[1:])
    return np.concatenate(ys), np.concatenate(zs)


# S1002 (EN 13715): section boundaries in the profile's own lateral
# coordinate S [mm] (S = y, positive towards the field side, 0 at the taping
# line) and the section formulas F(S) = radius offset [mm].
_S1002_BOUNDS = {
    "H": (-70.0, -62.764705882),
    "G": (-62.764705882, -49.662510381),
    "F": (-49.662510381, -39.764473993),
    "E": (-39.764473993, -38.426669071),
    "D": (-38.426669071, -35.0),
    "C": (-35.0, -26.0),
    "B": (-26.0, 32.15796),
    "A": (32.15796, 60.0),
}
# Arcs F(S) = A + sign * sqrt(R^2 - (S + C)^2): centre (-C, A), radius R.
_S1002_ARCS = {
    "H": (-49.5, 9.519259302, 20.5, +1),
    "G": (-55.0, 16.0, 12.0, +1),
    "F": (-58.558326413, 8.834924130, 20.0, +1),
    "D": (-26.210665, 16.446, 13.0, -1),
}
# Polynomials in increasing powers of S.
_S1002_POLY = {
    "E": (-93.576667419, -2.747477419),
    "C": (-4.320221063e3, -1.038384026e3, -1.065501873e2, -6.051367875, -2.054332446e-1,
          -4.169739389e-3, -4.687195829e-5, -2.252755540e-7),
    "B": (0.0, -3.358537058e-2, 1.565681624e-3, -2.810427944e-5, 5.844240864e-8,
          -1.562379023e-8, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13),
    "A": (1.364323640, -0.066666667),
}


def s1002_section_value(section, S, derivative=0):
    """Radius offset of one S1002 section, straight from EN 13715.

    Parameters
    ----------
    section : {"A", "B", "C", "D", "E", "F", "G", "H"}
        Section of the definition.
    S : array_like
        Lateral coordinate [mm] (profile frame, field side positive).
    derivative : {0, 1, 2}
        Order of the derivative with respect to ``S``.

    Returns
    -------
    ndarray
        ``F(S)`` [mm] or its derivative [-], [1/mm].
    """
    S = np.asarray(S, dtype=float)
    if section in _S1002_ARCS:
        cy, cz, r, sign = _S1002_ARCS[section]
        u = S - cy
        root = np.sqrt(np.maximum(r * r - u * u, 0.0))
        if derivative == 0:
            return cz + sign * root
        if derivative == 1:
            return -sign * u / root
        if derivative == 2:
            return -sign * r * r / root**3
    elif section in _S1002_POLY:
        coeffs = np.polynomial.Polynomial(_S1002_POLY[section])
        if derivative in (0, 1, 2):
            return coeffs.deriv(derivative)(S) if derivative else coeffs(S)
    else:
        raise ValueError(f"S1002 section must be one of {tuple(_S1002_BOUNDS)}, got {section!r}")
    raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")


def s1002_wheel(flange_back=True, *, spacing=DEFINITION_SPACING):
    """S1002 wheel profile from its EN 13715 piecewise definition.

    Parameters
    ----------
    flange_back : bool
        Include section H (the R20.5 arc that ends, with a vertical tangent,
        at the flange back ``y = -0.070``).  Without it the profile starts at
        the top of the flange-back side of the flange tip (``y = -0.0628``).
    spacing : float
        Sampling distance of the definition [m].

    Returns
    -------
    Profile
        ``kind="wheel"``, ``y`` from -0.070 (or -0.0628) to 0.060 m, ``z`` the
        radius offset from the taping line (rolling radius ``r0 + z``).
    """
    if not (np.isfinite(spacing) and 0 < spacing <= 1e-3):
        raise ValueError(f"spacing must be a length in metres in (0, 1e-3], got {spacing!r}")
    h = spacing * 1e3
    pieces = []
    for name in ("H", "G", "F", "E", "D", "C", "B", "A"):
        if name == "H" and not flange_back:
            continue
        a, b = _S1002_BOUNDS[name]
        if name in _S1002_ARCS:
            cy, cz, r, sign = _S1002_ARCS[name]
            t0 = np.arctan2(s1002_section_value(name, a) - cz, a - cy)
            t1 = np.arctan2(s1002_section_value(name, b) - cz, b - cy)
            pieces.append(_arc_points((cy, cz), r, t0, t1, h))
        else:
            pieces.append(_graph_points(lambda S, n=name: s1002_section_value(n, S),
                                        lambda S, n=name: s1002_section_value(n, S, 1), a, b, h))
    S, F = _join(pieces)
    return Profile("S1002", S * 1e-3, F * 1e-3, "wheel")


# 60E1 head (EN 13674-1), upright, mm, y to the field side, z up, origin at
# the crown.
_R_CROWN, _R_SHOULDER, _R_CORNER = 300.0, 80.0, 13.0
_Y_CROWN_END, _Y_SHOULDER_END = 20.456 / 2.0, 52.053 / 2.0
_FLANK_SLOPE = 20.0            # flank: 1 lateral in 20 vertical
_UNDERSIDE_SLOPE = 2.75        # head underside: 1 vertical in 2.75 lateral
_UNDERSIDE_AXIS_DEPTH = 51.0   # where the underside line meets the rail axis
_R_HEAD_FILLET = 3.0


def _rail_60e1_field_half(h):
    """Upright 60E1 head from the crown to the end of the field-side flank (mm)."""
    c1 = np.array([0.0, -_R_CROWN])
    p1 = np.array([_Y_CROWN_END, -_R_CROWN + np.sqrt(_R_CROWN**2 - _Y_CROWN_END**2)])
    c2 = c1 + (p1 - c1) * (_R_CROWN - _R_SHOULDER) / _R_CROWN
    p2 = np.array([_Y_SHOULDER_END, c2[1] + np.sqrt(_R_SHOULDER**2 - (_Y_SHOULDER_END - c2[0]) ** 2)])
    c3 = c2 + (p2 - c2) * (_R_SHOULDER - _R_CORNER) / _R_SHOULDER
    normal_flank = np.array([_FLANK_SLOPE, 1.0]) / np.hypot(_FLANK_SLOPE, 1.0)
    p3 = c3 + _R_CORNER * normal_flank
    d_flank = np.array([1.0, -_FLANK_SLOPE]) / np.hypot(_FLANK_SLOPE, 1.0)
    # Corner of the flank with the head underside, then the start of the R3
    # fillet, where the contact-relevant surface ends.
    y_corner = (p3[1] + _FLANK_SLOPE * p3[0] + _UNDERSIDE_AXIS_DEPTH) / (_FLANK_SLOPE + 1.0 / _UNDERSIDE_SLOPE)
    corner = np.array([y_corner, -_UNDERSIDE_AXIS_DEPTH + y_corner / _UNDERSIDE_SLOPE])
    d_under = np.array([-_UNDERSIDE_SLOPE, -1.0]) / np.hypot(_UNDERSIDE_SLOPE, 1.0)
    turn = np.arccos(np.clip(d_flank @ d_under, -1.0, 1.0))
    p4 = corner - _R_HEAD_FILLET * np.tan(0.5 * turn) * d_flank

    ang = lambda p, c: np.arctan2(p[1] - c[1], p[0] - c[0])  # noqa: E731
    pieces = [
        _arc_points(c1, _R_CROWN, np.pi / 2, ang(p1, c1), h),
        _arc_points(c2, _R_SHOULDER, ang(p1, c2), ang(p2, c2), h),
        _arc_points(c3, _R_CORNER, ang(p2, c3), ang(p3, c3), h),
    ]
    n = max(int(np.ceil(np.hypot(*(p4 - p3)) / h)), 1) + 1
    t = np.linspace(0.0, 1.0, n)
    pieces.append((p3[0] + t * (p4[0] - p3[0]), p3[1] + t * (p4[1] - p3[1])))
    return _join(pieces)


def rail_60e1(inclination=1.0 / 40.0, *, spacing=DEFINITION_SPACING):
    """60E1 (UIC60) rail head from its EN 13674-1 arcs and lines.

    The contour runs over the head from the lower end of the gauge-side flank
    to the lower end of the field-side flank: R300 crown (20.456 mm wide), R80
    shoulders (out to 52.053 mm total width), R13 corners, 1:20 flanks down to
    the start of the R3 fillet with the head underside (about 35.3 mm below
    the crown; head width 72.0 mm at the top of the flanks).

    Parameters
    ----------
    inclination : float
        Rail inclination (slope), e.g. ``1/20``, ``1/30``, ``1/40``, or ``0``
        for an upright rail.  See :meth:`Profile.inclined`.
    spacing : float
        Sampling distance of the definition [m].

    Returns
    -------
    Profile
        ``kind="rail"``; origin on the rail axis at the top-of-rail level.
    """
    if not (np.isfinite(spacing) and 0 < spacing <= 1e-3):
        raise ValueError(f"spacing must be a length in metres in (0, 1e-3], got {spacing!r}")
    y_half, z_half = _rail_60e1_field_half(spacing * 1e3)
    y = np.concatenate([-y_half[::-1], y_half[1:]]) * 1e-3
    z = np.concatenate([z_half[::-1], z_half[1:]]) * 1e-3
    upright = Profile("60E1", y, z, "rail")
    if inclination == 0:
        return upright
    tilted = upright.inclined(inclination)
    return Profile(f"60E1 1:{1.0 / inclination:.4g}", tilted.y, tilted.z, "rail")
