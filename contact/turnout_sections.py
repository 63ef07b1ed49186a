"""Rail cross-sections along the routes of the turnout, from the layout of :mod:`turnout_fe.layout`.

At a station X of a route, each wheel meets the rail lines that :meth:`TurnoutLayout.route_rails` names (one or two:
stock rail and switch blade, wing rail and crossing nose). Each rail line becomes a :class:`RailPlacement` in the
wheel's side frame (lateral distance from the route centre line, positive towards that side's field side):

* the route's own running rail (a plain rail, a closure rail, a switch blade or a crossing nose) lies at
  ``rail_centre_offset`` from the route centre line; a switch blade's head is planed on its field side to the
  blade head width and lowered by the blade drop (:func:`turnout_fe.layout.blade_head_width`,
  :func:`~turnout_fe.layout.blade_head_drop`); the crossing nose is the running rail's head cut on its field side
  to the nose top width (the distance between the two nose gauge lines) and lowered by the nose drop;
* a rail of the other route (the stock rail beside a blade, a wing rail beside the nose) is a full rail head at its
  own distance from the route centre line, which the layout gives.

The planed blade and the cut nose are the 60E1 head contour cut by a vertical face: a simplification of the real
machined shapes, which no public drawing available to us defines.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contact.geometry import RailPlacement, TrackSection
from contact.profiles import Profile, rail_60e1
from turnout_fe.layout import ROUTE_WING_RAIL, TurnoutLayout, blade_head_drop, blade_head_width, nose_head_drop

SIDES = ("left", "right")
#: Depth of the vertical cut face below the head top [m]: deeper than any contact on the head.
_CUT_DEPTH = 0.030
#: Narrowest head that is still modelled as a running surface [m]; a thinner blade or nose tip is left out.
MIN_HEAD_WIDTH = 0.004


@dataclass(frozen=True)
class RailAtStation:
    """One rail under one wheel at a station: the rail line and how its head is placed and shaped.

    Attributes
    ----------
    line : str
        Rail-line name of the layout.
    lateral_offset : float
        Distance of the profile origin (rail centre line, top of rail) from the route centre line [m].
    height : float
        Height of the head top relative to the running rails [m] (<= 0 for a lowered blade or nose).
    head_width : float or None
        Width of the head from its gauge side [m] for a planed blade or cut nose, None for a full head.
    """

    line: str
    lateral_offset: float
    height: float
    head_width: float | None


def cut_head(rail: Profile, width_from_gauge: float) -> Profile:
    """Rail head cut on its field side by a vertical face `width_from_gauge` [m] from its gauge-side edge."""
    y0 = float(rail.y.min())
    y_cut = y0 + width_from_gauge
    if y_cut >= rail.y.max():
        return rail
    keep = rail.y < y_cut
    z_cut = float(np.interp(y_cut, rail.y, rail.z))
    face = np.linspace(z_cut, z_cut - _CUT_DEPTH, 31)[1:]
    return Profile(f"{rail.name} cut {width_from_gauge * 1e3:.1f} mm", np.concatenate([rail.y[keep], [y_cut] * face.size]),
                   np.concatenate([rail.z[keep], face]), "rail")


class TurnoutSections:
    """Rail sections of both routes of a turnout layout.

    Parameters
    ----------
    layout : TurnoutLayout
    inclination : float
        Rail inclination of all rails as a slope [-] (1/40, as the plain track; our layout keeps it through the
        turnout).
    rail_profile : Profile, optional
        Upright plain-rail profile (rail axis vertical, origin on the axis at the top of the rail), tilted by
        `inclination` (:meth:`Profile.inclined`); default the built-in 60E1 (:func:`rail_60e1`).

    Attributes
    ----------
    rail : Profile
        The plain-rail profile as laid (inclined).
    """

    def __init__(self, layout: TurnoutLayout | None = None, inclination: float = 1.0 / 40.0,
                 rail_profile: Profile | None = None) -> None:
        self.layout = layout if layout is not None else TurnoutLayout()
        self.inclination = float(inclination)
        if rail_profile is None:
            self.rail = rail_60e1(inclination)
        elif not isinstance(rail_profile, Profile) or rail_profile.kind != "rail":
            raise ValueError(f"rail_profile must be a Profile of kind 'rail', got {rail_profile!r}")
        else:
            self.rail = rail_profile.inclined(inclination) if inclination else rail_profile
        # The layout puts rail centre lines 0.75 m from the route centre (paper Fig. 6); the inclined rail needs
        # its origin a few mm further out for the gauge to be exactly 1435 mm, so every rail is moved by that.
        d = self.layout.design
        self._gauge_shift = d.gauge / 2 - self.rail.gauge_point(0.014) - d.rail_centre_offset

    def rails_at(self, route: str, side: str, x: float) -> tuple[RailAtStation, ...]:
        """The rails under the `side` wheel of `route` at station `x` [m], in the layout's order."""
        lay = self.layout
        d = lay.design
        y_centre, heading = lay.route_centre(route, x)
        sign = 1.0 if side == "left" else -1.0
        out = []
        for name in lay.route_rails(route, side, x):
            line = lay.rail_line(name)
            y_line = float(line.y_at(x))
            offset = sign * (y_line - float(y_centre)) * np.cos(float(heading))
            e = int(np.clip(np.searchsorted(line.x, x, side="right") - 1, 0, line.n_nodes - 2))
            kind = line.kind[e]
            own_rail = abs(offset - d.rail_centre_offset) < 1e-3 or kind == "nose"
            if kind == "blade" and own_rail:
                width = float(blade_head_width(x - lay.x_toe, d))
                out.append(RailAtStation(name, d.rail_centre_offset, -float(blade_head_drop(x - lay.x_toe, d)),
                                         width))
            elif kind == "nose":
                width = float(lay.nose_top_width(x))
                out.append(RailAtStation(name, d.rail_centre_offset, -float(nose_head_drop(x - lay.x_nose_tip, d)),
                                         width if width < d.rail_head_width else None))
            elif (side, name) == ROUTE_WING_RAIL[route]:
                out.append(RailAtStation(name, offset, float(lay.wing_rail_lift(x)), None))
            else:
                out.append(RailAtStation(name, offset, 0.0, None))
        return tuple(out)

    def placement(self, rail: RailAtStation) -> RailPlacement:
        """The contact profile of one rail placed in its wheel's side frame (lateral offset and height in [m])."""
        profile = self.rail if rail.head_width is None else cut_head(self.rail, rail.head_width)
        return RailPlacement(profile, rail.lateral_offset + self._gauge_shift, rail.height)

    def track_section(self, route: str, x: float) -> tuple[TrackSection, dict[str, tuple[str, ...]]]:
        """The track cross-section at station `x` [m] of `route`, and the rail-line name of each placement."""
        placements: dict[str, list[RailPlacement]] = {}
        names: dict[str, tuple[str, ...]] = {}
        for side in SIDES:
            rails = [r for r in self.rails_at(route, side, x) if r.head_width is None or r.head_width >= MIN_HEAD_WIDTH]
            placements[side] = [self.placement(r) for r in rails]
            names[side] = tuple(r.line for r in rails)
        return TrackSection(tuple(placements["left"]), tuple(placements["right"])), names
