"""Contact-geometry tables along a route of the turnout and their fast look-up (paper Section 4).

At each of a set of stations X along the route, the rigid contact geometry of the wheelset on the local rail
sections (:mod:`contact.turnout_sections`) is tabulated over the lateral wheelset displacement y
(:func:`contact.geometry.contact_table`). The tables are re-slotted so that every contact point keeps a fixed slot
along the whole route: slot ``3 r + p`` of a wheel is its contact point on the tread (``p = 0``), the flange root
(``p = 1``, see :data:`FLANGE_ZONE`) or the flange flank (``p = 2``, see :data:`FLANGE_FLANK`) on the ``r``-th rail
line the route meets on that side (:attr:`RouteContactTables.slot_lines`). The points are those of the rigid contact
state, followed to the nominal state (:func:`contact.geometry.nominal_geometry`), and those found at the nominal
state (:func:`contact.geometry.nominal_points`), with their geometry there. A point is tabulated where its nominal
gap (its gap with the wheelset at nominal height and zero roll) is at most :data:`ROUTE_GAP_THRESHOLD`, whatever its
gap in the rigid state (``gap``, the rigid state's).

Look-up interpolates linearly between stations and in y, as the paper does. A point that exists at only some of the
four neighbouring table entries is interpolated over those and counts with the share of the weight they carry
(``share``; the contact law scales the point's contact stiffness by it). So a point that enters or leaves the table,
or a contact that jumps between two points (a flange root and flank across a conforming arc, a wing rail and a
nose), changes the contact force continuously over one table cell instead of at its middle.

Outside the span of the stations the track is plain (tangent or curved) and the nearest station is used; outside the y range :class:`OutOfTableRange` is raised,
never extrapolated.

Wheelset yaw is optional (``yaw_grid`` of :func:`build_route_tables`): by default the tables are those of the axle
plane (yaw neglected, :mod:`contact.geometry`), and with a yaw grid every array gets a leading yaw axis, the lead
of the contact points ``x_contact`` is tabulated as well, and the look-up is also linear in yaw.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
from functools import cached_property
from pathlib import Path
from typing import NamedTuple

import numpy as np

from contact.geometry import (OutOfTableRange, Wheelset, contact_table, nominal_geometry,
                              nominal_points, rigid_motion_closure)
from contact.hertz import hertz_contact
from contact.profiles import Profile, s1002_wheel
from contact.turnout_sections import SIDES, TurnoutSections
from turnout_fe.cache import cache_key, default_cache_dir, read_cached, write_atomic

#: Fields of the rigid contact points, as :class:`contact.geometry.ContactTable` gives them.
GEOMETRY_FIELDS = ("y_wheel", "y_rail", "y_contact", "z_contact", "rolling_radius", "contact_angle", "gap", "A", "B")
POINT_FIELDS = GEOMETRY_FIELDS + ("gap_nominal", "a1", "b1", "C_H")
#: Ratio bounds of the relative curvatures passed to Hertz: B/A in [1/30, 30] keeps the ellipse within Kalker's
#: table (a/b from 0.1 to 10). Conformal contacts (B <= 0, e.g. a flange root on a gauge corner) are not Hertzian;
#: they are treated as the flattest Hertzian contact allowed.
CURVATURE_RATIO_LIMIT = 30.0
POINTS_PER_RAIL = 3
#: Wheel-profile lateral coordinate [m] that separates the tread (sub-slot 0) from the flange root (sub-slot 1):
#: -26 mm from the taping line, where the S1002 tread polynomial (section B) meets the flange root (section C).
FLANGE_ZONE = -0.026
#: Wheel-profile lateral coordinate [m] that separates the flange root (sub-slot 1) from the flange flank and tip
#: (sub-slot 2): the middle of S1002's 13 mm root arc (-35.0 to -38.3 mm). That arc conforms to the rails' 13 mm
#: gauge corners, so no rigid contact point lies on it: the contact jumps across it between the root (up to about
#: 35 deg) and the 70 deg flank, at a lateral position that moves along a curved blade. With both in one slot the
#: look-up interpolated between the two branches (a 50 deg point with a nominal gap 0.5 mm off) wherever its four
#: entries straddled the jump; in separate slots each point keeps its own geometry.
FLANGE_FLANK = -0.0365
#: Nominal gap [m] by which a point found at the nominal state (:func:`contact.geometry.nominal_points`) must lie
#: deeper than the rigid-state point of its slot to replace it (the two differ by up to ~1 um where they are one).
NOMINAL_MARGIN = 1.0e-5
#: Smallest share of the interpolation weight that makes a point present in a look-up.
SHARE_FLOOR = 1.0e-6
#: Version of the tables' file format (the cache key follows the code by itself, :data:`TABLE_BUILDER`).
TABLE_VERSION = "9"
#: Modules whose code builds the cached tables (their project imports are followed): the key's build version.
TABLE_BUILDER = ("contact.route_tables",)
#: Elastic constants [Pa], [-] of the Hertz constants that tables are built with (:meth:`RouteContactTables.with_material`
#: gives those of other constants exactly).
TABLE_YOUNG_MODULUS = 2.1e11
TABLE_POISSON_RATIO = 0.3
#: Wheelset of the default tables: the nominal rolling radius [m] and flange-back spacing [m] of
#: :class:`contact.geometry.Wheelset`'s defaults, those of the paper's bogie.
DEFAULT_WHEEL_RADIUS = Wheelset.rolling_radius
DEFAULT_BACK_TO_BACK = Wheelset.back_to_back
#: Largest nominal gap (:func:`contact.geometry.nominal_geometry`) of a tabulated point [m]: wider than the
#: rigid-table default because rails of one side (stock rail and blade, wing rail and nose) deflect differently
#: and can close gaps of this size.
ROUTE_GAP_THRESHOLD = 2.0e-3
#: Largest rigid-state gap of a candidate point [m]. Where a flange takes the wheel from the tread (two-point
#: contact), the rigid state lifts the wheel onto the flange by up to ~3 mm per mm of y, and the tread point, which
#: the loaded wheel still presses, then has rigid gaps of several mm; it must stay tabulated so that it neither
#: drops out of the look-up nor is interpolated over fewer stations than the wheelset's height and roll.
CANDIDATE_GAP = 0.020


def default_stations(sections: TurnoutSections, route: str) -> np.ndarray:
    """Stations [m]: dense where the rail sections change (blade planing, crossing nose), sparse elsewhere.

    Spacing 0.25 m over the blade's planing and rise and over the crossing from the knuckle to the end of the
    wing rails (0.0625 m from 0.25 m in front of the nose tip to 0.75 m behind the nose's full height), 1.5 m
    over the rest of the switch panel, about 3 m in the closure panel, plus the model ends.
    """
    lay = sections.layout
    d = lay.design
    x0, x1 = float(lay.grid_x[0]), float(lay.grid_x[-1])
    transfer_end = lay.x_toe + max(d.planing_length, d.blade_rise_length) + 0.5
    crossing_start = min(lay.x_knuckle_main, lay.x_nose_tip) - 1.0
    # Rail lines start and end on these stations: bracket each by 10 mm so that the look-up, which takes a point
    # from the nearer stations, switches rails within 10 mm of where the layout does.
    c0, c1 = lay.check_rail_span
    edges = np.array([lay.x_toe, lay.x_nose_tip, lay.x_nose_split, lay.x_wing_end, c0, c1,
                      c0 + d.check_flare_length, c1 - d.check_flare_length])
    pieces = [
        np.concatenate([edges - 0.01, edges + 0.01]),
        [x0, lay.x_toe - 0.5],
        np.arange(lay.x_toe, transfer_end, 0.25),
        np.linspace(transfer_end, lay.x_heel, max(int(np.ceil((lay.x_heel - transfer_end) / 1.5)), 1) + 1),
        np.linspace(lay.x_heel, crossing_start, max(int(np.ceil((crossing_start - lay.x_heel) / 3.0)), 1) + 1),
        np.arange(crossing_start, lay.x_wing_end + 0.5, 0.25),
        # the nose rises within d.nose_rise_length and takes the wheel just behind: resolve the wheel's path there
        np.arange(lay.x_nose_tip - 0.25, lay.x_nose_tip + d.nose_rise_length + 0.75, 0.0625),
        [x1],
    ]
    x = np.unique(np.round(np.concatenate([np.asarray(p, dtype=float) for p in pieces]), 6))
    return x[(x >= x0) & (x <= x1)]


def _bracket(nodes: np.ndarray, steps: np.ndarray, v: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Interval i of each v among increasing nodes (the first or last for v outside) and the linear weights
    (1 - t, t) of its ends, written to out (2, n); steps = np.diff(nodes). Returns i."""
    i = nodes[1:-1].searchsorted(v, side="right")
    np.divide(v - nodes[i], steps[i], out=out[1])
    np.subtract(1.0, out[1], out=out[0])
    return i


@dataclass(frozen=True, eq=False)
class RouteContactTables:
    """Contact geometry along a route: arrays over (station, y, wheel, slot).

    Attributes
    ----------
    route : str
    stations : ndarray (n_st,)
        X of the tabulated sections [m], increasing.
    y : ndarray (n_y,)
        Lateral wheelset displacements relative to the route centre line [m], increasing.
    slot_lines : tuple of two tuples of str
        Rail-line name of each slot, (left slots, right slots); both padded to the same length with "".
    solved : ndarray of bool (n_st, n_y)
    roll, z : ndarray (n_st, n_y)
        Wheelset roll [rad] and height above its nominal position [m] in the rigid contact state.
    flange_back_y : ndarray (n_st, n_y, 2)
        Side-frame distance of each flange back from the route centre line [m].
    check_face : ndarray (n_st, 2)
        Side-frame distance of the guiding face of a check rail from the route centre line [m], NaN where none.
    check_line : tuple of str
        Check-rail line name per side ("" where the route has none on that side).
    present : ndarray of bool (n_st, n_y, 2, n_slots)
    y_wheel, y_rail, y_contact, z_contact, rolling_radius, contact_angle, gap, A, B : ndarray (n_st, n_y, 2, n_slots)
        As in :class:`contact.geometry.ContactTable` (side frame, SI units), NaN where absent.
    gap_nominal : ndarray (n_st, n_y, 2, n_slots)
        Normal gap of the point with the wheelset at its nominal height and zero roll [m], the point followed from
        the rigid state to the nominal one (:func:`contact.geometry.nominal_geometry`); the contact law's reference,
        NaN where absent.
    a1, b1 : ndarray (n_st, n_y, 2, n_slots)
        Hertz semi-axes under a unit normal force [m N^-1/3]: a = a1 N^(1/3) (rolling direction), b = b1 N^(1/3).
    C_H : ndarray (n_st, n_y, 2, n_slots)
        Hertz constant [N/m^1.5] (F_n = C_H delta^1.5), from A and B bounded by :data:`CURVATURE_RATIO_LIMIT`.
    yaw : ndarray (n_yaw,) or None
        Wheelset yaw angles [rad], increasing; None for axle-plane tables. When given, all arrays above except
        ``stations``, ``y`` and ``check_face`` have a leading yaw axis: (n_yaw, n_st, ...).
    x_contact : ndarray (n_yaw, n_st, n_y, 2, n_slots) or None
        Lead of the contact points [m] (:class:`contact.geometry.ContactTable`); None without a yaw grid, where
        it is zero.
    wheel_radius : float
        Nominal rolling radius r0 of the tabulated wheels [m].
    back_to_back : float
        Flange-back spacing of the tabulated wheelset [m].
    young_modulus, poisson_ratio : float
        Elastic constants [Pa], [-] of wheel and rail that a1, b1 and C_H are for (built with
        :data:`TABLE_YOUNG_MODULUS`, :data:`TABLE_POISSON_RATIO`); :meth:`with_material` gives the tables of other
        constants.
    """

    route: str
    stations: np.ndarray
    y: np.ndarray
    slot_lines: tuple
    solved: np.ndarray
    roll: np.ndarray
    z: np.ndarray
    flange_back_y: np.ndarray
    check_face: np.ndarray
    check_line: tuple
    present: np.ndarray
    y_wheel: np.ndarray
    y_rail: np.ndarray
    y_contact: np.ndarray
    z_contact: np.ndarray
    rolling_radius: np.ndarray
    contact_angle: np.ndarray
    gap: np.ndarray
    A: np.ndarray
    B: np.ndarray
    gap_nominal: np.ndarray
    a1: np.ndarray
    b1: np.ndarray
    C_H: np.ndarray
    wheel_radius: float
    back_to_back: float
    yaw: np.ndarray | None = None
    x_contact: np.ndarray | None = None
    young_modulus: float = TABLE_YOUNG_MODULUS
    poisson_ratio: float = TABLE_POISSON_RATIO

    def with_material(self, young_modulus: float, poisson_ratio: float) -> "RouteContactTables":
        """These tables with the Hertz constants a1, b1, C_H of other elastic constants [Pa], [-].

        Exact, not an approximation: the geometry, and so the curvatures A, B and the ellipse's shape, do not
        depend on the elastic constants, and a1, b1, C_H are recomputed from the stored A, B with the new ones
        (:func:`hertz_unit_constants`). For wheel and rail of one steel they scale with
        E* = E / (2 (1 - nu^2)) as C_H ~ E* and a1, b1 ~ E*^(-1/3). The result records the constants it holds.
        """
        if (young_modulus, poisson_ratio) == (self.young_modulus, self.poisson_ratio):
            return self
        a1, b1, C_H = hertz_unit_constants(self.A, self.B, young_modulus, poisson_ratio)
        return replace(self, a1=a1, b1=b1, C_H=C_H, young_modulus=float(young_modulus),
                       poisson_ratio=float(poisson_ratio))

    def __post_init__(self):
        for name in ("wheel_radius", "back_to_back"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"RouteContactTables.{name} must be a positive length [m], got {getattr(self, name)!r}")
        grid = (() if self.yaw is None else (np.size(self.yaw),)) + (np.size(self.stations), np.size(self.y))
        n_slots = len(self.slot_lines[0]) if self.slot_lines else 0
        expected = {"solved": grid, "roll": grid, "z": grid, "flange_back_y": grid + (2,),
                    "check_face": (np.size(self.stations), 2), "present": grid + (2, n_slots)}
        expected.update({name: grid + (2, n_slots) for name in self._fields})
        for name, shape in expected.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"RouteContactTables.{name} has shape {np.shape(getattr(self, name))}, expected "
                                 f"{shape} for {grid[-2]} stations, {grid[-1]} y and {n_slots} slots per wheel")
        if (self.yaw is None) != (self.x_contact is None):
            raise ValueError("route tables need both yaw and x_contact, or neither")
        if self.yaw is not None:
            yaw = np.asarray(self.yaw, dtype=float)
            if yaw.ndim != 1 or yaw.size < 2 or not np.all(np.isfinite(yaw)) or np.any(np.diff(yaw) <= 0):
                raise ValueError("yaw grid must be a 1-D, finite, strictly increasing array of at least 2 angles [rad]")
            if self.solved.shape[0] != yaw.size:
                raise ValueError(f"route tables with {yaw.size} yaw angles need a leading yaw axis of that length, "
                                 f"got solved of shape {self.solved.shape}")

    @cached_property
    def n_slots(self) -> int:
        return int(self.present.shape[-1])

    def check_wheelset(self, wheel_radius: float, back_to_back: float = DEFAULT_BACK_TO_BACK) -> None:
        """Raise ValueError unless these tables are of wheels of nominal rolling radius `wheel_radius` [m] on a
        wheelset of flange-back spacing `back_to_back` [m] (to 1 nm: both are parameters, not results)."""
        for name, given in (("wheel_radius", wheel_radius), ("back_to_back", back_to_back)):
            if not abs(getattr(self, name) - given) <= 1.0e-9:
                raise ValueError(f"the contact tables are of {name} = {getattr(self, name)!r} m, the run's is "
                                 f"{given!r} m: build them with route_tables(..., {name}={given!r})")

    @property
    def _fields(self) -> tuple:
        return POINT_FIELDS if self.yaw is None else POINT_FIELDS + ("x_contact",)

    def lookup(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray | None = None) -> "ContactLookup":
        """Interpolated geometry for wheelsets at stations x [m], lateral displacements y [m] and yaw angles [rad].

        Point fields are NaN where a point is absent; ``share`` is the share of the interpolation weight that the
        table entries holding a point carry (1 where all four hold it, 0 where none).

        Parameters
        ----------
        x, y : array_like (n,)
        yaw : array_like (n,), optional
            Required by tables with a yaw grid, where it is interpolated linearly; axle-plane tables take none
            and give zero leads.

        Raises
        ------
        OutOfTableRange
            If a y or a yaw lies outside the table or next to an unsolved entry (risk of derailment).
        ValueError
            If yaw is given to axle-plane tables or missing for tables with a yaw grid.
        """
        p = self.lookup_packed(x, y, yaw)
        values = np.where(p.present[:, None], p.values, np.nan)
        points = {name: values[:, f] for f, name in enumerate(self._fields)}
        if self.yaw is None:
            points["x_contact"] = np.where(p.present, 0.0, np.nan)
        return ContactLookup(roll=p.roll, z=p.z, flange_back_y=p.flange_back_y, check_face=p.check_face,
                             present=p.present, share=np.where(p.present, p.share, 0.0), **points)

    def lookup_packed(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray | None = None) -> "PackedLookup":
        """As :meth:`lookup` (same arguments and errors), with the point fields in one array: the time-loop form,
        one gather for all fields."""
        if (yaw is None) != (self.yaw is None):
            raise ValueError("these route tables have a yaw grid: pass yaw" if yaw is None else
                             "these route tables are axle-plane tables (no yaw grid): yaw cannot be looked up")
        x = np.atleast_1d(np.asarray(x, dtype=float))
        y = np.atleast_1d(np.asarray(y, dtype=float))
        # min/max propagate NaN and the comparisons are False for it: one test covers range and finiteness
        if not (y.min() >= self.y[0] and y.max() <= self.y[-1]):
            bad = y[~(np.isfinite(y) & (y >= self.y[0]) & (y <= self.y[-1]))][0]
            raise OutOfTableRange(f"lateral wheelset displacement {bad * 1e3:.3f} mm outside the contact table "
                                  f"[{self.y[0] * 1e3:.1f}, {self.y[-1] * 1e3:.1f}] mm: risk of flange climbing "
                                  f"or derailment")
        # (np.minimum/np.maximum rather than np.clip: a quarter of the call cost, and this runs every stage)
        st = self.stations
        xs = np.minimum(np.maximum(x, st[0]), st[-1])
        n = x.size
        # t[a] = (1 - t_a, t_a): the linear weights along the station, y (and yaw) axes
        t = np.empty((2 if self.yaw is None else 3, 2, n))
        i = _bracket(st, self._station_steps, xs, t[0])
        j = _bracket(self.y, self._y_steps, y, t[1])
        # the four corners (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1), as rows of the flattened table
        row = i * self.y.size + j
        w = (t[1][:, np.newaxis] * t[0][np.newaxis]).reshape(4, n)
        if self.yaw is None:
            corner = row + self._corner_offsets
        else:
            yaw = np.atleast_1d(np.asarray(yaw, dtype=float))
            if not (yaw.min() >= self.yaw[0] and yaw.max() <= self.yaw[-1]):
                bad = yaw[~(np.isfinite(yaw) & (yaw >= self.yaw[0]) & (yaw <= self.yaw[-1]))][0]
                raise OutOfTableRange(f"wheelset yaw {bad * 1e3:.3f} mrad outside the contact table "
                                      f"[{self.yaw[0] * 1e3:.1f}, {self.yaw[-1] * 1e3:.1f}] mrad")
            k = _bracket(self.yaw, self._yaw_steps, yaw, t[2])
            # the same four corners at the yaw angles k and k + 1
            corner = (row + k * self.y.size * st.size) + self._yaw_offsets
            w = (t[2][:, np.newaxis] * w[np.newaxis]).reshape(8, n)
        acc = np.einsum("cn,cnk->nk", w, self._rows.take(corner, axis=0))
        if acc[:, 0].min() < 1.0 - 1e-12:  # an unsolved corner carries weight
            k = int(np.flatnonzero(acc[:, 0] < 1.0 - 1e-12)[0])
            raise OutOfTableRange(f"no rigid contact solution next to X = {x[k]:.3f} m, y = {y[k] * 1e3:.3f} mm: "
                                  f"risk of derailment")
        n_s = self.n_slots
        n_p = 2 * n_s
        # The check face varies along the flares: it is interpolated like a point field, over the stations that
        # have a check rail, and present where they carry at least half of the weight: between two such
        # stations it is the linear interpolation, at the rail's ends the nearer station's (the stations
        # bracket them 10 mm either side).
        face_weight = acc[:, 5:7]
        check_face = np.where(face_weight >= 0.5, acc[:, 7:9] / np.maximum(face_weight, 0.5), np.nan)
        weight = acc[:, 9:9 + n_p]
        present = weight > SHARE_FLOOR
        # (absent points may hold anything: dividing them by the floor spares a select)
        values = acc[:, 9 + n_p:].reshape(n, -1, n_p) / np.maximum(weight, SHARE_FLOOR)[:, None]
        return PackedLookup(roll=acc[:, 1], z=acc[:, 2], flange_back_y=acc[:, 3:5], check_face=check_face,
                            present=present.reshape(n, 2, n_s), values=values.reshape(n, -1, 2, n_s),
                            share=np.minimum(weight, 1.0).reshape(n, 2, n_s))

    @cached_property
    def _station_steps(self) -> np.ndarray:
        return np.diff(self.stations)

    @cached_property
    def _y_steps(self) -> np.ndarray:
        return np.diff(self.y)

    @cached_property
    def _yaw_steps(self) -> np.ndarray:
        return np.diff(self.yaw)

    @cached_property
    def _corner_offsets(self) -> np.ndarray:
        """Rows of the corners (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1) from row (i, j) of :attr:`_rows`."""
        n_y = self.y.size
        return np.array([0, n_y, 1, n_y + 1])[:, np.newaxis]

    @cached_property
    def _yaw_offsets(self) -> np.ndarray:
        """Rows of the four corners at yaw angles k and k + 1 from those at k (8, 1)."""
        return np.concatenate([self._corner_offsets, self._corner_offsets + self.stations.size * self.y.size])

    @cached_property
    def _rows(self) -> np.ndarray:
        """:attr:`_packed` with one row per table entry ([yaw,] station, y), for gathers by a flat index."""
        return self._packed.reshape(-1, self._packed.shape[-1])

    @cached_property
    def _packed(self) -> np.ndarray:
        """All look-up data in one array ([n_yaw,] n_st, n_y, K), so that a look-up is four gathers (eight with
        yaw) and one weighted sum.

        Columns: solved, roll, z, flange-back y (2), check-rail presence (2 sides) and presence x check face (2),
        presence (2 n_slots), then presence x value of each point field (n_fields x 2 n_slots). Absent and
        unsolved entries hold zeros; presence weights undo that.
        """
        grid = self.solved.shape
        p = self.present.reshape(*grid, -1).astype(float)
        ok = self.solved.astype(float)
        face = np.broadcast_to(self.check_face[:, np.newaxis], grid + (2,))  # per station, the same at every y
        cols = [ok[..., None], np.where(self.solved, self.roll, 0.0)[..., None],
                np.where(self.solved, self.z, 0.0)[..., None],
                np.where(self.solved[..., None], self.flange_back_y, 0.0),
                np.isfinite(face).astype(float), np.where(np.isfinite(face), face, 0.0), p]
        for name in self._fields:
            v = getattr(self, name).reshape(*grid, -1)
            cols.append(np.where(p > 0, v, 0.0))
        return np.concatenate(cols, axis=-1)

    @property
    def _format(self) -> str:
        # Tables with a yaw grid get their own format name so that readers without yaw refuse them; axle-plane
        # files are unchanged.
        return f"route-contact-tables-{TABLE_VERSION}" + ("" if self.yaw is None else "-yaw")

    def save(self, path: Path | str) -> None:
        """Write the tables to an ``.npz`` file."""
        arrays = {f.name: np.asarray(getattr(self, f.name)) for f in fields(self) if getattr(self, f.name) is not None}
        np.savez(Path(path), format=np.array(self._format), **arrays)

    @classmethod
    def load(cls, path: Path | str) -> RouteContactTables:
        """Read tables written by :meth:`save`."""
        path = Path(path)
        plain = f"route-contact-tables-{TABLE_VERSION}"
        with np.load(path, allow_pickle=False) as data:
            version = str(data["format"]) if "format" in data.files else None
            if version not in (plain, plain + "-yaw"):
                raise ValueError(f"{path}: not a route contact-table file of version {TABLE_VERSION}")
            optional = () if version == plain + "-yaw" else ("yaw", "x_contact")
            values = {f.name: data[f.name] for f in fields(cls) if f.name not in optional}
        for name in ("young_modulus", "poisson_ratio", "wheel_radius", "back_to_back"):
            values[name] = float(values[name])
        values["route"] = str(values["route"])
        values["slot_lines"] = tuple(tuple(str(s) for s in row) for row in values["slot_lines"])
        values["check_line"] = tuple(str(s) for s in values["check_line"])
        return cls(**values)


class PackedLookup(NamedTuple):
    """Interpolated contact geometry of n wheelsets with the point fields packed (see :meth:`RouteContactTables.lookup_packed`).

    Arrays: roll [rad], z [m] (n,); flange_back_y, check_face [m] (n, 2); present, share (n, 2, n_slots);
    values (n, n_fields, 2, n_slots), field f being ``POINT_FIELDS[f]`` in SI units, followed by ``x_contact``
    for tables with a yaw grid. Values and shares of absent points are meaningless (not NaN, not 0): select them
    with ``present``.
    """

    roll: np.ndarray
    z: np.ndarray
    flange_back_y: np.ndarray
    check_face: np.ndarray
    present: np.ndarray
    values: np.ndarray
    share: np.ndarray


@dataclass(frozen=True)
class ContactLookup:
    """Interpolated contact geometry of n wheelsets (see :class:`RouteContactTables` for the fields).

    Arrays: roll, z (n,); flange_back_y, check_face (n, 2); present, share and the point fields (n, 2, n_slots),
    among them the lead ``x_contact`` [m] (zero from axle-plane tables).
    """

    roll: np.ndarray
    z: np.ndarray
    flange_back_y: np.ndarray
    check_face: np.ndarray
    present: np.ndarray
    share: np.ndarray
    y_wheel: np.ndarray
    y_rail: np.ndarray
    y_contact: np.ndarray
    z_contact: np.ndarray
    rolling_radius: np.ndarray
    contact_angle: np.ndarray
    gap: np.ndarray
    A: np.ndarray
    B: np.ndarray
    gap_nominal: np.ndarray
    a1: np.ndarray
    b1: np.ndarray
    C_H: np.ndarray
    x_contact: np.ndarray


def hertz_unit_constants(A: np.ndarray, B: np.ndarray, young_modulus: float = TABLE_YOUNG_MODULUS,
                         poisson_ratio: float = TABLE_POISSON_RATIO) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit-load semi-axes a1, b1 [m N^-1/3] and C_H [N/m^1.5] for curvatures A, B [1/m] (NaN where absent)."""
    ok = np.isfinite(A) & np.isfinite(B) & (A > 0)
    a1, b1, ch = (np.full(np.shape(A), np.nan) for _ in range(3))
    if np.any(ok):
        Ao = A[ok]
        Bo = np.clip(B[ok], Ao / CURVATURE_RATIO_LIMIT, Ao * CURVATURE_RATIO_LIMIT)
        unit = hertz_contact(Ao, Bo, 1.0, E=young_modulus, nu=poisson_ratio)
        a1[ok], b1[ok], ch[ok] = unit.a, unit.b, unit.C_H
    return a1, b1, ch


def build_route_tables(sections: TurnoutSections, route: str, wheelset: Wheelset | None = None,
                       stations: np.ndarray | None = None, y_grid: np.ndarray | None = None,
                       yaw_grid: np.ndarray | None = None) -> RouteContactTables:
    """Tabulate the contact geometry along `route` (default: S1002 wheelset, the stations of
    :func:`default_stations`, y from -20 to +20 mm in 0.1 mm steps, axle-plane tables).

    With `yaw_grid` (increasing wheelset yaw angles [rad], at least two) the tables are computed for each yaw and
    stacked along a leading yaw axis (:class:`RouteContactTables`), at the cost of one axle-plane table per angle.
    """
    wheelset = wheelset if wheelset is not None else Wheelset.symmetric(s1002_wheel())
    stations = default_stations(sections, route) if stations is None else np.asarray(stations, dtype=float)
    y = np.round(np.linspace(-0.020, 0.020, 401), 12) if y_grid is None else np.asarray(y_grid, dtype=float)
    if yaw_grid is not None:
        yaw_grid = np.asarray(yaw_grid, dtype=float)
        if (yaw_grid.ndim != 1 or yaw_grid.size < 2 or not np.all(np.isfinite(yaw_grid))
                or np.any(np.diff(yaw_grid) <= 0)):
            raise ValueError("yaw_grid must be a 1-D, finite, strictly increasing array of at least 2 angles [rad]")
    lay = sections.layout
    slot_lines = []
    for side in SIDES:
        names: list[str] = []
        for x in stations:
            for n in lay.route_rails(route, side, float(x)):
                if n not in names:
                    names.append(n)
        slot_lines.append(tuple(n for n in names for _ in range(POINTS_PER_RAIL)))
    n_slots = max(len(s) for s in slot_lines)
    slot_lines = tuple(s + ("",) * (n_slots - len(s)) for s in slot_lines)
    check_face = np.full((stations.size, 2), np.nan)
    check_line = ["", ""]
    for s, x in enumerate(stations):
        check = lay.route_check_rail(route, float(x))
        if check is not None:
            line = lay.rail_line(check)
            yc, head = lay.route_centre(route, float(x))
            lateral = (float(line.y_at(x)) - float(yc)) * np.cos(float(head))
            k = 0 if lateral > 0 else 1
            check_face[s, k] = abs(lateral) + lay.design.check_rail_width / 2
            check_line[k] = check
    if yaw_grid is None:
        out = _tabulate(sections, route, wheelset, stations, y, slot_lines, 0.0)
        del out["x_contact"]
    else:
        per_yaw = [_tabulate(sections, route, wheelset, stations, y, slot_lines, float(psi)) for psi in yaw_grid]
        out = {name: np.stack([t[name] for t in per_yaw]) for name in per_yaw[0]}
        out["yaw"] = yaw_grid
    out["a1"], out["b1"], out["C_H"] = hertz_unit_constants(out["A"], out["B"])
    return RouteContactTables(route, stations, y, slot_lines, check_face=check_face, check_line=tuple(check_line),
                              wheel_radius=wheelset.rolling_radius, back_to_back=wheelset.back_to_back, **out)


def _tabulate(sections: TurnoutSections, route: str, wheelset: Wheelset, stations: np.ndarray, y: np.ndarray,
              slot_lines: tuple, yaw: float) -> dict:
    """Geometry arrays of one yaw angle over (station, y), contact points re-slotted onto `slot_lines`."""
    n_st, n_y = stations.size, y.size
    shape = (n_st, n_y, 2, len(slot_lines[0]))
    names = GEOMETRY_FIELDS + ("gap_nominal", "x_contact")
    out = {name: np.full(shape, np.nan) for name in names}
    out["present"] = np.zeros(shape, bool)
    out["solved"] = np.zeros((n_st, n_y), bool)
    out["roll"] = np.full((n_st, n_y), np.nan)
    out["z"] = np.full((n_st, n_y), np.nan)
    out["flange_back_y"] = np.full((n_st, n_y, 2), np.nan)
    r0 = wheelset.rolling_radius
    for s, x in enumerate(stations):
        section, rails = sections.track_section(route, float(x))
        table = contact_table(wheelset, section, y, gap_threshold=CANDIDATE_GAP, yaw=yaw)
        followed = nominal_geometry(wheelset, section, table)
        out["solved"][s], out["roll"][s], out["z"][s] = table.solved, table.roll, table.z
        out["flange_back_y"][s] = table.flange_back_y
        for k, side in enumerate(SIDES):
            for r, line in enumerate(rails[side]):
                base = slot_lines[k].index(line)
                for q in range(table.n_points):
                    rows = np.flatnonzero(table.rail_index[:, k, q] == r)
                    fields = {name: followed[name][rows, k, q] for name in names if name not in ("gap", "gap_nominal")}
                    fields["gap"] = table.gap[rows, k, q]
                    _place(out, s, k, base, rows, followed["gap_nominal"][rows, k, q], fields)
        # Points the loaded wheel presses near the nominal state that the rigid state does not touch (a flange
        # root under a flank contact); their rigid-state gap is the nominal one carried back to first order. Where
        # a rigid-state point holds the slot they are mostly that same point, found again: it keeps the slot
        # unless the nominal one lies deeper by more than NOMINAL_MARGIN.
        nominal = nominal_points(wheelset, section, y, gap_threshold=ROUTE_GAP_THRESHOLD, yaw=yaw)
        rows = nominal["row"]
        solved = table.solved[rows]
        sigma = np.where(nominal["side"] == 0, 1.0, -1.0)
        g_n = nominal["gap"]
        lift = rigid_motion_closure(nominal["contact_angle"], nominal["y_contact"], nominal["z_contact"], sigma,
                                    y[rows], table.roll[rows], table.z[rows], r0)
        for k, side in enumerate(SIDES):
            for r, line in enumerate(rails[side]):
                sel = np.flatnonzero((nominal["side"] == k) & (nominal["rail"] == r) & solved)
                fields = {name: nominal[name][sel] for name in names if name != "gap_nominal"}
                fields["gap"] = g_n[sel] + lift[sel]
                _place(out, s, k, slot_lines[k].index(line), rows[sel], g_n[sel], fields, NOMINAL_MARGIN)
    return out


def _place(out: dict, s: int, k: int, base: int, rows: np.ndarray, g0: np.ndarray, fields: dict,
           margin: float = 0.0) -> None:
    """Enter contact points of one rail (table rows `rows` of station s, wheel k, nominal gaps g0 [m], geometry
    `fields`) into the rail's tread, root or flank slot (from slot `base`) by their wheel coordinate, where their
    nominal gap is at most :data:`ROUTE_GAP_THRESHOLD`. Two points of one rail in one slot keep the one with the
    smaller nominal gap; a point already there stays unless the new one's is smaller by more than `margin` [m]."""
    keep = g0 <= ROUTE_GAP_THRESHOLD
    rows, g0, fields = rows[keep], g0[keep], {name: v[keep] for name, v in fields.items()}
    y_w = fields["y_wheel"]
    sub = base + (y_w < FLANGE_ZONE).astype(int) + (y_w < FLANGE_FLANK).astype(int)
    # the smallest gap of each (row, slot) first, then drop the rest of that key
    order = np.lexsort((g0, sub, rows))
    first = np.ones(order.size, bool)
    first[1:] = (np.diff(rows[order]) != 0) | (np.diff(sub[order]) != 0)
    pick = order[first]
    rows, sub = rows[pick], sub[pick]
    better = ~out["present"][s, rows, k, sub] | (g0[pick] < out["gap_nominal"][s, rows, k, sub] - margin)
    rows, sub, pick = rows[better], sub[better], pick[better]
    out["present"][s, rows, k, sub] = True
    out["gap_nominal"][s, rows, k, sub] = g0[pick]
    for name, v in fields.items():
        out[name][s, rows, k, sub] = v[pick]


def _profile_content(profile: Profile) -> dict:
    """A profile as the cache key holds it: its kind and points [m], not its name (a file's or reader's label
    that does not shape the tables)."""
    return {"kind": profile.kind, "y": profile.y, "z": profile.z}


def route_tables(route: str, sections: TurnoutSections | None = None, cache_dir: Path | str | None = None,
                 use_cache: bool = True, *, wheel_radius: float = DEFAULT_WHEEL_RADIUS,
                 back_to_back: float = DEFAULT_BACK_TO_BACK, stations: np.ndarray | None = None,
                 y_grid: np.ndarray | None = None, yaw_grid: np.ndarray | None = None,
                 wheel_profile: Profile | None = None) -> RouteContactTables:
    """Route tables of a wheelset (default S1002 wheels) on the default (or given) turnout sections, from the
    on-disk cache when there.

    Parameters
    ----------
    route : {"diverging", "main"}
    sections : TurnoutSections, optional
        Rail sections (default: the built-in layout with 60E1 rails at 1:40); their rail profile may be one read
        from a file (:class:`TurnoutSections`).
    cache_dir : path, optional
        Folder of the cache (default :func:`turnout_fe.cache.default_cache_dir`). Files are keyed by every input
        below, the sections' design, inclination and rail profile, the wheel profile, the elastic constants of
        the build and a hash of the code that builds them (:func:`turnout_fe.cache.cache_key`); the profiles by
        their sampled coordinates, not their names, so that a renamed file reuses its tables and an edited one
        does not. A damaged file is deleted with a warning and the tables rebuilt.
    use_cache : bool
        Read and write the cache.
    wheel_radius : float
        Nominal rolling radius of the wheels [m] (the vehicle's, e.g. ``BogieParameters.wheel_radius``).
    back_to_back : float
        Flange-back spacing of the wheelset [m].
    stations, y_grid, yaw_grid : ndarray, optional
        As in :func:`build_route_tables` (default stations: :func:`default_stations`).
    wheel_profile : Profile, optional
        Profile of every wheel (``kind="wheel"``, e.g. read by :mod:`contact.io`); default S1002
        (:func:`contact.profiles.s1002_wheel`).
    """
    sections = sections if sections is not None else TurnoutSections()
    stations = default_stations(sections, route) if stations is None else np.asarray(stations, dtype=float)
    wheel = wheel_profile if wheel_profile is not None else s1002_wheel()
    wheelset = Wheelset.symmetric(wheel, back_to_back=back_to_back, rolling_radius=wheel_radius)
    inputs = {"route": route, "design": sections.layout.design, "inclination": sections.inclination,
              "rail": _profile_content(sections.rail),
              "wheelset": {"left": _profile_content(wheelset.left), "right": _profile_content(wheelset.right),
                           "back_to_back": wheelset.back_to_back, "rolling_radius": wheelset.rolling_radius,
                           "flange_back_offset": wheelset.flange_back_offset},
              "stations": stations,
              "y_grid": None if y_grid is None else np.asarray(y_grid, dtype=float),
              "yaw_grid": None if yaw_grid is None else np.asarray(yaw_grid, dtype=float),
              "young_modulus": TABLE_YOUNG_MODULUS, "poisson_ratio": TABLE_POISSON_RATIO}
    key = cache_key("route-contact-tables", inputs, TABLE_BUILDER)
    path = (Path(cache_dir) if cache_dir is not None else default_cache_dir()) / f"contact_{route}_{key}.npz"
    if use_cache:
        tables = read_cached(path, RouteContactTables.load)
        if tables is not None:
            return tables
    tables = build_route_tables(sections, route, wheelset, stations, y_grid, yaw_grid)
    if use_cache:
        write_atomic(path, tables.save)
    return tables


__all__ = ["OutOfTableRange", "RouteContactTables", "ContactLookup", "PackedLookup", "POINT_FIELDS",
           "GEOMETRY_FIELDS", "build_route_tables", "route_tables", "default_stations"]
