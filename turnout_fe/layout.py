"""Plan layout of the standard turnout UIC60-760-1:15: the one source of truth for positions.

Coordinates (SI, metres): global X along the main route, origin at the start of the diverging curve (the front of
the turnout, paper Section 5); Y to the left; Z up. The turnout is left-handed: the diverging route curves towards
+Y. All sleepers are perpendicular to the main route (a documented simplification: real bearers in the crossing
panel are turned slightly), so every rail line is a single-valued function Y(X) and every rail node sits on one of
the X stations of a common grid (8 elements per sleeper bay, paper Section 2).

Rail lines (left-handed turnout, facing move from low to high X):

======================  =====================================================================================
``main_right``          right stock rail, straight, the whole model (main route right rail)
``div_left``            left stock rail and closure rail, curved with the diverging route (diverging left rail)
``main_left``           straight switch blade, straight closure rail, then the wing rail beside the diverging nose leg
``div_right``           curved switch blade, curved closure rail, then the wing rail beside the main nose leg
``nose_main``           crossing nose, main-route leg, from the nose tip
``nose_div``            crossing nose, diverging-route leg, from where it separates from the main leg
``check_main``          check rail on the gauge side of ``main_right``, opposite the crossing
``check_div``           check rail on the gauge side of ``div_left``, opposite the crossing
======================  =====================================================================================

Numbers that no public drawing available to us fixes are parameters of :class:`TurnoutDesign` with a defensible
default, each explained in its docstring. Derived points (switch toe, heel, theoretical crossing point, nose tip,
end of curve) are computed from the radius, the crossing angle and the gauge.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

RAIL_LINE_NAMES = (
    "main_right",
    "div_left",
    "main_left",
    "div_right",
    "nose_main",
    "nose_div",
    "check_main",
    "check_div",
)

ROUTES = ("diverging", "main")
#: Design parameters for which zero is meaningful (a level wing rail).
_MAY_BE_ZERO = ("wing_lift",)
#: Wing rail of each route (the rail line that carries the route's wheel on the nose side up to the nose) and the
#: side of the route it is on.
ROUTE_WING_RAIL = {"diverging": ("right", "div_right"), "main": ("left", "main_left")}


@dataclass(frozen=True)
class TurnoutDesign:
    """Geometric parameters of the UIC60-760-1:15 turnout and its FE model span (SI units).

    Parameters
    ----------
    radius : float
        Radius of the diverging route's centre line [m] (760 m).
    crossing_tangent : float
        Tangent of the crossing (end) angle [-] (1/15). The circular curve is carried through the crossing and ends
        where its tangent angle reaches atan(crossing_tangent); the diverging route is straight after that.
    gauge : float
        Track gauge [m], measured 14 mm below the top of rail (1.435 m).
    rail_centre_offset : float
        Distance of each running rail's centre line (the paper's point p_r) from the route centre line [m] (0.75 m,
        paper Fig. 6).
    sleeper_spacing : float
        Nominal distance between sleepers [m] (0.6 m). Uniform: the 99-sleeper / ~60 m span of the paper implies
        an average of 0.6 m; we have no drawing of the local variations.
    n_sleepers : int
        Number of sleepers (99, paper Section 2).
    n_front_bays : int
        Tangent sleeper bays in front of the switch toe (10, paper Section 2).
    elements_per_bay : int
        Rail beam elements per sleeper bay (8, paper Section 2).
    sleeper_min_length : float
        Length of a plain-track sleeper [m] (2.6 m).
    sleeper_overhang : float
        Sleeper length beyond the outermost rail centre line at each end [m]. 0.55 m reproduces the 2.6 m sleeper
        of plain track (2 x 0.75 + 2 x 0.55 = 2.6 m); bearers in the turnout are lengthened by the same rule.
    heel_separation : float
        Centre-line separation of switch blade and stock rail at the heel, which ends the switch panel [m]. 0.20 m
        lets the 140 mm blade foot clear the 150 mm stock-rail foot with room for the heel block.
    planing_length : float
        Length over which the blade head is planed, from the toe to the full head [m]. 8.0 m: the blade must be at
        full width where it separates from the stock rail by more than a head width (72 mm at about 10.5 m on a
        760 m curve) and it takes the load from the stock rail well before (the paper's two-point contact ends at
        7.5 m).
    blade_head_width_toe : float
        Head width of the blade at its toe [m] (0.010 m; the toe is a thin tapered edge).
    blade_drop_toe : float
        How far the blade head top lies below the stock-rail top at the toe [m] (0.023 m), rising linearly to zero
        over ``blade_rise_length``.
    blade_rise_length : float
        Length over which the blade head rises to the stock-rail level [m] (6.0 m).
    wing_flangeway : float
        Flangeway between wing rail and nose [m], between the head edges (0.042 m; 40–46 mm is usual, data sheet
        section 2). At the gauge line (14 mm below the top, 35.5 mm from the centre line of the inclined 60E1 head)
        it is 42.9 mm, above the 38 mm minimum flangeway of TSI INF (Regulation (EU) No 1299/2014, 4.2.8.6).
    nose_tip_width : float
        Width between the two nose gauge lines at the actual nose tip [m] (0.012 m). The tip lies behind the
        theoretical crossing point by nose_tip_width divided by the local crossing angle (0.19 m on 1:16.3): real
        noses are blunted and set back so that no wheel meets a knife edge (EN 13232-6 terminology: actual nose
        behind the theoretical crossing point).
    nose_drop_tip : float
        How far the nose top lies below the running level at the nose tip [m] (0.012 m), rising linearly to it
        over ``nose_rise_length``: the narrow tip must not carry a wheel.
    nose_rise_length : float
        Length over which the nose rises to the running level behind its tip [m] (0.25 m, where the nose is 26 mm
        wide). The wheel is to be carried by the wing rail until the nose is 20–40 mm wide, and the nose must be
        at full height before the wheel comes down onto it: a wheel that lands on the rising ramp meets it at its
        slope (nose_drop_tip / nose_rise_length = 48 mrad, about 0.8 m/s at 60 km/h). With the default wing lift
        the route tables give transfer at a nose width of 26–30 mm for |y| <= 4 mm and a wheel path whose slope
        stays within 11 mrad (a 0.4 m rise, as before, lets the wheel land on the ramp at 25–50 mrad).
    wing_lift : float
        How far the wing rails' top rises above the running level in the crossing [m] (0.004 m), linearly from the
        knuckle to the nose tip and held behind it (:meth:`TurnoutLayout.wing_rail_lift`). Behind the knuckle the
        wing rail bends away from the wheel, which then runs on its falling outer tread (S1002) and on the wing
        rail's rounded gauge corner (60E1 R80/R13 radii): on a level wing rail the wheel drops by 4.5 mm before it
        reaches the nose (route contact tables, |y| <= 4 mm), and lands on it. Wing rails are therefore ramped
        above the nose (Indian broad-gauge practice: about 6 mm) so that the wing rail carries the wheel at about
        its level until the nose takes over; 4 mm keeps the wheel within +1.5 mm of its level through the
        crossing. A contact-geometry parameter only: the FE model keeps the 60E1 section.
    nose_split_separation : float
        Centre-line separation at which the diverging nose leg becomes a separate beam [m] (0.09 m: a 72 mm head
        plus a gap); in front of it the nose is one beam (the monoblock tip).
    wing_length_after_tip : float
        Length of the wing rails beyond the nose tip [m] (3.0 m).
    check_flangeway : float
        Flangeway between the running rail's gauge face and the check rail's guiding face, at the gauge line [m]
        (0.041 m; 41–44 mm, data sheet section 2). It fixes the check gauge (fixed nose protection), gauge -
        check_flangeway = 1394 mm, which must be at least 1392 mm (TSI INF, Regulation (EU) No 1299/2014,
        4.2.8.6, for the 1435 mm gauge) and larger than the wheelset's flange back to flange face distance
        (1360 mm back to back + 32.5 mm S1002 flange thickness = 1392.5 mm), so that the check rail holds the
        flange on the nose side off the nose's gauge face. The free wheel passage at the nose, check gauge minus
        the wing flangeway at the gauge line (1351 mm), must not exceed 1356 mm (same clause): it stays below the
        smallest back to back (1357 mm), so no wheelset is pinched between check rail and wing rail.
    check_entry_flangeway : float
        Flangeway at both ends of a check rail, at the gauge line [m] (0.057 m). A check rail that starts at its
        working flangeway meets a wheelset in flange contact on the opposite rail (y about -6 mm on the 760 m
        curve) head-on: 2.8 mm of overlap at 1 GN/m, measured as 2 MN on the flange back. Check rails are
        therefore flared at their ends; the free wheel passage at the check rail entry, from the guiding face to
        the gauge face of the running rail opposite, gauge - check_entry_flangeway = 1378 mm, must not exceed
        1380 mm (TSI INF, Regulation (EU) No 1299/2014, 4.2.8.6, and the ERA terminology entry "free wheel passage
        at check rail/wing rail entry").
    check_flare_length : float
        Length of the linear flare at each end of a check rail, from the entry flangeway to the working one [m]
        (2.4 m, 1:150). The wheelset meets the flare at the lateral speed V x flare slope and is stopped on the
        check-rail contact stiffness: about 0.11 m/s at 60 km/h, i.e. v sqrt(k_back m_wheelset) = 150 kN on a
        1 GN/m contact (a 1.2 m flare gave 290 kN, measured on rigid track).
    check_rail_before_tip, check_rail_after_tip : float
        Extent of the check rails in front of and behind the nose tip [m] (4.8 m and 3.6 m, an 8.4 m check rail).
        Less the flares, the working length runs from 1.4 m in front of the knuckle (the wheel on the nose side
        loses its guidance in the throat) to 1.2 m behind the nose tip (where the nose is 86 mm wide), longer in
        front of the tip, where the wheel is guided while its partner crosses the gap.
    rail_head_width : float
        Head width of the running rails [m] (0.072 m, 60E1).
    check_rail_width : float
        Width of the check rail's guiding head [m] (0.070 m).
    """

    radius: float = 760.0
    crossing_tangent: float = 1.0 / 15.0
    gauge: float = 1.435
    rail_centre_offset: float = 0.75
    sleeper_spacing: float = 0.6
    n_sleepers: int = 99
    n_front_bays: int = 10
    elements_per_bay: int = 8
    sleeper_min_length: float = 2.6
    sleeper_overhang: float = 0.55
    heel_separation: float = 0.20
    planing_length: float = 8.0
    blade_head_width_toe: float = 0.010
    blade_drop_toe: float = 0.023
    blade_rise_length: float = 6.0
    wing_flangeway: float = 0.042
    nose_tip_width: float = 0.012
    nose_drop_tip: float = 0.012
    nose_rise_length: float = 0.25
    wing_lift: float = 0.004
    nose_split_separation: float = 0.09
    wing_length_after_tip: float = 3.0
    check_flangeway: float = 0.041
    check_entry_flangeway: float = 0.057
    check_flare_length: float = 2.4
    check_rail_before_tip: float = 4.8
    check_rail_after_tip: float = 3.6
    rail_head_width: float = 0.072
    check_rail_width: float = 0.070

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if name in _MAY_BE_ZERO:
                if not (value >= 0):
                    raise ValueError(f"TurnoutDesign.{name} must be >= 0, got {value!r}")
            elif not (value > 0):
                raise ValueError(f"TurnoutDesign.{name} must be > 0, got {value!r}")
        for name in ("n_sleepers", "n_front_bays", "elements_per_bay"):
            if int(getattr(self, name)) != getattr(self, name):
                raise ValueError(f"TurnoutDesign.{name} must be an integer, got {getattr(self, name)!r}")
        if self.n_front_bays >= self.n_sleepers - 1:
            raise ValueError(
                f"TurnoutDesign: n_front_bays ({self.n_front_bays}) must be smaller than the number of bays "
                f"({self.n_sleepers - 1})"
            )
        if self.crossing_tangent >= 1.0:
            raise ValueError(f"TurnoutDesign.crossing_tangent must be < 1 (a shallow crossing), got {self.crossing_tangent}")
        if self.check_entry_flangeway < self.check_flangeway:
            raise ValueError(f"TurnoutDesign: check_entry_flangeway ({self.check_entry_flangeway}) must not be "
                             f"smaller than check_flangeway ({self.check_flangeway}): the flare opens the entry")
        if 2 * self.check_flare_length >= self.check_rail_before_tip + self.check_rail_after_tip:
            raise ValueError(f"TurnoutDesign: the two check-rail flares (2 x {self.check_flare_length} m) must be "
                             f"shorter than the check rail "
                             f"({self.check_rail_before_tip + self.check_rail_after_tip} m)")
        if self.gauge / 2 >= self.rail_centre_offset + self.rail_head_width / 2:
            raise ValueError("TurnoutDesign: the gauge line must lie within the rail head (gauge/2 < offset + head/2)")


@dataclass(frozen=True)
class RailLine:
    """One rail line of the layout: nodes on the common X grid, plan position and planing/cross-section state.

    Attributes
    ----------
    name : str
        One of :data:`RAIL_LINE_NAMES`.
    x, y : ndarray, shape (n_nodes,)
        Plan position of the beam-axis nodes [m].
    kind : ndarray of str, shape (n_nodes - 1,)
        Element kind: ``"rail"`` (60E1), ``"blade"``, ``"nose"`` or ``"check"``.
    s_local : ndarray, shape (n_nodes - 1,)
        For blades: distance of the element midpoint from the toe; for the nose: from the nose tip; else 0 [m].
    """

    name: str
    x: np.ndarray
    y: np.ndarray
    kind: np.ndarray
    s_local: np.ndarray

    @property
    def n_nodes(self) -> int:
        return int(self.x.size)

    def y_at(self, x: np.ndarray | float) -> np.ndarray:
        """Plan Y of the line's centre at stations x [m] (linear between nodes); ValueError outside the line."""
        x = np.asarray(x, dtype=float)
        if np.any(x < self.x[0] - 1e-9) or np.any(x > self.x[-1] + 1e-9):
            raise ValueError(
                f"rail line {self.name!r} spans X = {self.x[0]:.3f}..{self.x[-1]:.3f} m; asked for "
                f"{np.min(x):.3f}..{np.max(x):.3f} m"
            )
        return np.interp(x, self.x, self.y)


@dataclass(frozen=True)
class Panel:
    """A panel of the turnout: name and its start and end along X [m]."""

    name: str
    start: float
    end: float


class TurnoutLayout:
    """Plan geometry of the turnout derived from a :class:`TurnoutDesign`.

    Build it with ``TurnoutLayout(TurnoutDesign())``; all derived positions are computed, none typed in.
    """

    def __init__(self, design: TurnoutDesign | None = None) -> None:
        self.design = design if design is not None else TurnoutDesign()

    # ---- route geometry -------------------------------------------------------------------------------------
    @cached_property
    def crossing_angle(self) -> float:
        """End angle of the diverging curve, atan(1/15) [rad]."""
        return float(np.arctan(self.design.crossing_tangent))

    @cached_property
    def x_curve_end(self) -> float:
        """X of the end of the circular curve, R sin(alpha) [m]."""
        return self.design.radius * np.sin(self.crossing_angle)

    @cached_property
    def _crossing_slope(self) -> float:
        """dY/dX of the diverging straight behind the curve, tan(alpha) [-]."""
        return np.tan(self.crossing_angle)

    def diverging_centre(self, x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Centre line of the diverging route: Y [m] and heading angle [rad] at stations x [m]."""
        d = self.design
        x = np.asarray(x, dtype=float)
        # (np.minimum/np.maximum rather than np.clip and np.where: the same values at a fraction of the call cost,
        # and the contact law asks for the centre at every evaluation)
        xc = np.minimum(np.maximum(x, 0.0), self.x_curve_end)
        y_curve = d.radius - np.sqrt(d.radius**2 - xc**2)
        heading = np.arcsin(xc / d.radius)
        y = y_curve + np.maximum(x - self.x_curve_end, 0.0) * self._crossing_slope
        return y, heading

    def diverging_offset_line(self, x: np.ndarray | float, offset: float) -> np.ndarray:
        """Y at stations x of the line parallel to the diverging centre line at normal offset `offset` (+ left) [m].

        Exact parallel of the circle (radius R - offset) and of the straight after it, evaluated at the given X.
        """
        d = self.design
        x = np.asarray(x, dtype=float)
        r = d.radius - offset
        # On the curve the parallel is the circle about (0, R) with radius R - offset.
        x_end_par = r * np.sin(self.crossing_angle)
        xc = np.clip(x, 0.0, x_end_par)
        y = d.radius - np.sqrt(r**2 - xc**2)
        y = np.where(x < 0.0, offset, y)
        return y + np.where(x > x_end_par, (x - x_end_par) * np.tan(self.crossing_angle), 0.0)

    # ---- stations -------------------------------------------------------------------------------------------
    @cached_property
    def sleeper_x(self) -> np.ndarray:
        """X of the sleeper centre lines [m], (n_sleepers,)."""
        d = self.design
        return (np.arange(d.n_sleepers) - d.n_front_bays) * d.sleeper_spacing

    @cached_property
    def grid_x(self) -> np.ndarray:
        """Common X grid of rail nodes: sleeper stations and elements_per_bay - 1 stations between [m]."""
        d = self.design
        n = (d.n_sleepers - 1) * d.elements_per_bay + 1
        return np.linspace(self.sleeper_x[0], self.sleeper_x[-1], n)

    def snap(self, x: float) -> float:
        """The grid station nearest to x [m]."""
        return float(self.grid_x[np.argmin(np.abs(self.grid_x - x))])

    @property
    def length(self) -> float:
        """Span of the model along X, first to last sleeper [m]."""
        return float(self.sleeper_x[-1] - self.sleeper_x[0])

    # ---- derived points -------------------------------------------------------------------------------------
    @property
    def x_toe(self) -> float:
        """Switch toe [m]: where the curved gauge line leaves the straight one, i.e. the start of the curve."""
        return 0.0

    @cached_property
    def x_heel(self) -> float:
        """Switch heel [m]: where the curved blade's centre line is `heel_separation` from the stock rail's."""
        d = self.design
        return self._solve_x(lambda x: self.diverging_offset_line(x, -d.rail_centre_offset) + d.rail_centre_offset
                             - d.heel_separation, 0.0, self.x_curve_end)

    @cached_property
    def x_crossing_point(self) -> float:
        """Theoretical crossing point [m]: the gauge lines of the main left and diverging right rails intersect."""
        d = self.design
        half = d.gauge / 2
        return self._solve_x(lambda x: self.diverging_offset_line(x, -half) - half, 0.0, self.grid_x[-1])

    @cached_property
    def local_crossing_tangent(self) -> float:
        """Tangent of the angle between the crossing gauge lines at the theoretical crossing point [-]."""
        _, heading = self.diverging_centre(self.x_crossing_point)
        return float(np.tan(heading))

    @cached_property
    def x_nose_tip(self) -> float:
        """Actual nose tip [m]: where the two nose gauge lines are `nose_tip_width` apart (snapped to the grid)."""
        d = self.design
        half = d.gauge / 2
        x = self._solve_x(lambda x: self.diverging_offset_line(x, -half) - half - d.nose_tip_width,
                          self.x_crossing_point, self.grid_x[-1])
        return self.snap(x)

    @cached_property
    def x_nose_split(self) -> float:
        """Station where the diverging nose leg becomes a beam of its own (snapped to the grid) [m]."""
        d = self.design
        x = self._solve_x(lambda x: self.diverging_offset_line(x, -d.rail_centre_offset) - d.rail_centre_offset
                          - d.nose_split_separation, self.x_crossing_point, self.grid_x[-1])
        return self.snap(x)

    def nose_top_width(self, x: np.ndarray | float) -> np.ndarray:
        """Width between the two nose gauge lines at stations x [m] (negative in front of the crossing point)."""
        half = self.design.gauge / 2
        return self.diverging_offset_line(x, -half) - half

    @property
    def wing_centre_separation(self) -> float:
        """Centre-line distance of a wing rail from the nose leg it runs beside [m]: head width + flangeway."""
        return self.design.rail_head_width + self.design.wing_flangeway

    @cached_property
    def x_knuckle_main(self) -> float:
        """Where the main-route closure rail bends into its wing rail [m]."""
        d = self.design
        return self._solve_x(lambda x: self.diverging_offset_line(x, -d.rail_centre_offset)
                             + self.wing_centre_separation - d.rail_centre_offset, 0.0, self.grid_x[-1])

    @property
    def x_wing_end(self) -> float:
        """End of both wing rails (snapped) [m]."""
        return self.snap(min(self.x_nose_tip + self.design.wing_length_after_tip, self.grid_x[-1]))

    @property
    def check_rail_span(self) -> tuple[float, float]:
        """Start and end X of the check rails (snapped) [m]."""
        d = self.design
        return self.snap(self.x_nose_tip - d.check_rail_before_tip), self.snap(self.x_nose_tip + d.check_rail_after_tip)

    @property
    def check_face_offset(self) -> float:
        """Distance of a check rail's guiding face from its route's centre line [m]: the gauge line, at gauge/2,
        less the check flangeway."""
        return self.design.gauge / 2 - self.design.check_flangeway

    def check_rail_face(self, x: np.ndarray | float) -> np.ndarray:
        """Distance of a check rail's guiding face from its route's centre line at stations x [m]: the working
        ``check_face_offset``, opened to the entry flangeway over the flare at each end (linear)."""
        d = self.design
        c0, c1 = self.check_rail_span
        x = np.asarray(x, dtype=float)
        into = np.clip(np.minimum(x - c0, c1 - x) / d.check_flare_length, 0.0, 1.0)
        return d.gauge / 2 - d.check_entry_flangeway + (d.check_entry_flangeway - d.check_flangeway) * into

    def check_rail_centre_offset(self, x: np.ndarray | float) -> np.ndarray:
        """Distance between the centre lines of a running rail and its check rail at stations x [m]."""
        d = self.design
        return d.rail_centre_offset - self.check_rail_face(x) + d.check_rail_width / 2

    @property
    def check_gauge(self) -> float:
        """Check gauge (fixed nose protection) [m]: from a check rail's guiding face across the track to the gauge
        face of the nose opposite (see ``TurnoutDesign.check_flangeway``)."""
        return self.check_face_offset + self.design.gauge / 2

    def wing_rail_lift(self, x: np.ndarray | float) -> np.ndarray:
        """Height of the wing rails' top above the running level at stations x [m] (``TurnoutDesign.wing_lift``):
        zero up to the knuckle, rising linearly to the full lift at the nose tip, held behind it."""
        ramp = (np.asarray(x, dtype=float) - self.x_knuckle_main) / (self.x_nose_tip - self.x_knuckle_main)
        return self.design.wing_lift * np.clip(ramp, 0.0, 1.0)

    @cached_property
    def panels(self) -> tuple[Panel, ...]:
        """Front tangent track, switch, closure and crossing panels, in order along X."""
        x_cross_start = self.check_rail_span[0]
        return (
            Panel("front", float(self.grid_x[0]), self.x_toe),
            Panel("switch", self.x_toe, self.x_heel),
            Panel("closure", self.x_heel, x_cross_start),
            Panel("crossing", x_cross_start, float(self.grid_x[-1])),
        )

    def panel(self, name: str) -> Panel:
        """The panel called `name` (front, switch, closure, crossing)."""
        for p in self.panels:
            if p.name == name:
                return p
        raise ValueError(f"unknown panel {name!r}; expected one of {[p.name for p in self.panels]}")

    # ---- rail lines -----------------------------------------------------------------------------------------
    @cached_property
    def rail_lines(self) -> dict[str, RailLine]:
        """All rail lines keyed by name (see the module docstring)."""
        d = self.design
        g = self.grid_x
        off = d.rail_centre_offset
        y_div_right = self.diverging_offset_line(g, -off)
        y_div_left = self.diverging_offset_line(g, off)
        sep = self.wing_centre_separation

        def line(name, mask, y, kind_fn):
            x = g[mask]
            yy = np.asarray(y)[mask] if np.ndim(y) else np.full(x.size, float(y))
            xm = 0.5 * (x[1:] + x[:-1])
            kind, s_loc = kind_fn(xm)
            return RailLine(name, x, yy, kind, s_loc)

        def plain(xm):
            return np.full(xm.size, "rail"), np.zeros(xm.size)

        def blade_then_rail(xm):
            s = xm - self.x_toe
            is_blade = xm < self.x_heel
            return np.where(is_blade, "blade", "rail"), np.where(is_blade, s, 0.0)

        def nose(xm):
            return np.full(xm.size, "nose"), xm - self.x_nose_tip

        def check(xm):
            return np.full(xm.size, "check"), np.zeros(xm.size)

        tol = 1e-9
        all_x = np.ones(g.size, bool)
        from_toe = g >= self.x_toe - tol
        to_wing_end = g <= self.x_wing_end + tol
        c0, c1 = self.check_rail_span
        in_check = (g >= c0 - tol) & (g <= c1 + tol)
        main_left_y = np.maximum(off, y_div_right + sep)
        div_right_y = np.minimum(y_div_right, off - sep)
        lines = (
            line("main_right", all_x, -off, plain),
            line("div_left", all_x, y_div_left, plain),
            line("main_left", from_toe & to_wing_end, main_left_y, blade_then_rail),
            line("div_right", from_toe & to_wing_end, div_right_y, blade_then_rail),
            line("nose_main", g >= self.x_nose_tip - tol, off, nose),
            line("nose_div", g >= self.x_nose_split - tol, y_div_right, nose),
            line("check_main", in_check, -off + self.check_rail_centre_offset(g), check),
            line("check_div", in_check, self.diverging_offset_line(g, off - self.check_rail_centre_offset(g)), check),
        )
        return {ln.name: ln for ln in lines}

    def rail_line(self, name: str) -> RailLine:
        """The rail line called `name`; ValueError naming the valid names otherwise."""
        try:
            return self.rail_lines[name]
        except KeyError:
            raise ValueError(f"unknown rail line {name!r}; expected one of {list(self.rail_lines)}") from None

    @cached_property
    def sleeper_lengths(self) -> np.ndarray:
        """Sleeper lengths [m], (n_sleepers,): span of the running rails plus the overhang, at least the minimum."""
        lo, hi = self.sleeper_extent
        return hi - lo

    @cached_property
    def sleeper_extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest Y of each sleeper [m], each (n_sleepers,)."""
        d = self.design
        xs = self.sleeper_x
        lo = np.full(xs.size, np.inf)
        hi = np.full(xs.size, -np.inf)
        for ln in self.rail_lines.values():
            on = (xs >= ln.x[0] - 1e-9) & (xs <= ln.x[-1] + 1e-9)
            y = np.interp(xs[on], ln.x, ln.y)
            lo[on] = np.minimum(lo[on], y)
            hi[on] = np.maximum(hi[on], y)
        lo = lo - d.sleeper_overhang
        hi = hi + d.sleeper_overhang
        short = hi - lo < d.sleeper_min_length
        mid = 0.5 * (lo + hi)
        lo = np.where(short, mid - d.sleeper_min_length / 2, lo)
        hi = np.where(short, mid + d.sleeper_min_length / 2, hi)
        return lo, hi

    # ---- routes ---------------------------------------------------------------------------------------------
    def route_rails(self, route: str, side: str, x: float) -> tuple[str, ...]:
        """Names of the rail lines under the wheel on `side` ('left'/'right') of `route` at station x [m].

        Running rails only (check rails are given by :meth:`route_check_rail`); more than one name where a wheel
        can touch two rails (stock rail and blade, wing rail and nose).
        """
        if route not in ROUTES:
            raise ValueError(f"unknown route {route!r}; expected one of {ROUTES}")
        if side not in ("left", "right"):
            raise ValueError(f"unknown side {side!r}; expected 'left' or 'right'")
        in_switch = self.x_toe <= x < self.x_heel
        in_crossing = self.x_knuckle_main <= x <= self.x_wing_end
        if route == "diverging":
            if side == "left":
                return ("div_left",)
            if x < self.x_toe:
                return ("main_right",)
            if in_switch:
                return ("main_right", "div_right")
            nose = "nose_div" if x >= self.x_nose_split else "nose_main"
            if x >= self.x_nose_tip and in_crossing:
                return ("div_right", nose)
            return (nose,) if x > self.x_wing_end else ("div_right",)
        if side == "right":
            return ("main_right",)
        if x < self.x_toe:
            return ("div_left",)
        if in_switch:
            return ("div_left", "main_left")
        if x >= self.x_nose_tip and in_crossing:
            return ("main_left", "nose_main")
        return ("nose_main",) if x > self.x_wing_end else ("main_left",)

    def route_check_rail(self, route: str, x: float) -> str | None:
        """Name of the check rail guiding the flange back on `route` at station x [m], or None."""
        if route not in ROUTES:
            raise ValueError(f"unknown route {route!r}; expected one of {ROUTES}")
        c0, c1 = self.check_rail_span
        if not (c0 <= x <= c1):
            return None
        return "check_div" if route == "diverging" else "check_main"

    def route_centre(self, route: str, x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Centre line Y [m] and heading [rad] of `route` at stations x [m]."""
        if route == "diverging":
            return self.diverging_centre(x)
        if route == "main":
            x = np.asarray(x, dtype=float)
            return np.zeros_like(x), np.zeros_like(x)
        raise ValueError(f"unknown route {route!r}; expected one of {ROUTES}")

    def route_curvature(self, route: str, x: np.ndarray | float) -> np.ndarray:
        """Plan curvature of the route centre line at stations x [1/m], positive turning left (+Y)."""
        x = np.asarray(x, dtype=float)
        if route == "diverging":
            return np.where((x >= 0.0) & (x <= self.x_curve_end), 1.0 / self.design.radius, 0.0)
        if route == "main":
            return np.zeros_like(x)
        raise ValueError(f"unknown route {route!r}; expected one of {ROUTES}")

    # ---- helpers --------------------------------------------------------------------------------------------
    @staticmethod
    def _solve_x(f, lo: float, hi: float) -> float:
        """Root of a monotonic f on [lo, hi] by bisection (robust against the kinks of the layout)."""
        from scipy.optimize import brentq

        return float(brentq(f, lo, hi, xtol=1e-10))


def blade_head_width(s: np.ndarray | float, design: TurnoutDesign) -> np.ndarray:
    """Head width of the switch blade at distance s from the toe [m]: linear planing to the full head."""
    s = np.clip(np.asarray(s, dtype=float) / design.planing_length, 0.0, 1.0)
    return design.blade_head_width_toe + (design.rail_head_width - design.blade_head_width_toe) * s


def blade_head_drop(s: np.ndarray | float, design: TurnoutDesign) -> np.ndarray:
    """How far the blade top lies below the stock-rail top at distance s from the toe [m] (>= 0)."""
    s = np.clip(np.asarray(s, dtype=float) / design.blade_rise_length, 0.0, 1.0)
    return design.blade_drop_toe * (1.0 - s)


def nose_head_drop(s: np.ndarray | float, design: TurnoutDesign) -> np.ndarray:
    """How far the nose top lies below the wing-rail top at distance s behind the nose tip [m] (>= 0)."""
    s = np.clip(np.asarray(s, dtype=float) / design.nose_rise_length, 0.0, 1.0)
    return design.nose_drop_tip * (1.0 - s)
