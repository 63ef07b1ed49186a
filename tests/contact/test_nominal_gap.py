"""Nominal gaps of the route tables (contact.geometry.nominal_geometry) against the profiles themselves.

In the switch panel the rigid contact jumps from the stock-rail tread to the blade's flange contact within 0.1 mm of
lateral displacement, and the rigid state's height and roll jump with it (by mm and mrad). The contact law measures
every point from the wheelset's nominal state instead, so the tabulated nominal gap must be the gap of the point with
the wheelset at zero height and roll, whichever state the table row was solved in. Reference: the vertical gap
between the placed profiles at that state (contact.geometry's wheel samples and rail grid).
"""
import numpy as np
import pytest

from contact.route_tables import route_tables

X_SWITCH = 4.5  # [m] a station of the switch panel where the blade is 5.75 mm low and 38 mm wide
RIGHT = 1


@pytest.fixture(scope="module")
def tables():
    return route_tables("diverging")


def _slot(tables, line, flange):
    """Tread slot of `line`, or with `flange` its flank slot (these flange contacts lie at 68-70 deg)."""
    return [j for j, n in enumerate(tables.slot_lines[RIGHT]) if n == line][2 if flange else 0]


@pytest.mark.parametrize("y, line, flange, offset", [(-9.0e-3, "main_right", False, 3.0e-3),
                                                     (-8.0e-3, "div_right", True, 1.0e-4)])
def test_nominal_gap_is_the_gap_at_nominal_height_and_roll(tables, y, line, flange, offset,
                                                           normal_gap_from_profiles):
    """At y = -9 mm the rigid state rides on the blade (tread lifted ~4 mm); at -8 mm on the stock rail (flange
    0.3 mm off the blade, wheelset 0.26 mm below nominal). Either way the nominal gap is the profiles' gap at
    z = 0, roll = 0, within 10 um; the rigid-state gap differs from it by more than `offset` [m]."""
    i = int(np.argmin(np.abs(tables.stations - X_SWITCH)))
    j = int(np.argmin(np.abs(tables.y - y)))
    s = _slot(tables, line, flange)
    assert tables.present[i, j, RIGHT, s]
    reference = normal_gap_from_profiles(X_SWITCH, tables.y[j], 0.0, 0.0, line, flange)
    assert tables.gap_nominal[i, j, RIGHT, s] == pytest.approx(reference, abs=1.0e-5)
    assert abs(tables.gap[i, j, RIGHT, s] - reference) > offset


def test_tread_point_stays_tabulated_and_smooth_where_the_flange_takes_the_rigid_contact(tables):
    """From y = -7 to -10 mm the rigid contact moves from the stock rail's tread to the blade and the tread's rigid
    gap changes by up to 0.9 mm per 0.1 mm step; the tread point (which the loaded wheel still presses) stays in the
    table with a nominal gap that changes by under 30 um per step (a nearly flat tread; what remains is the second-order
    error of measuring from rigid states lifted by up to 2 mm)."""
    i = int(np.argmin(np.abs(tables.stations - X_SWITCH)))
    rows = (tables.y >= -10.0e-3 - 1e-9) & (tables.y <= -7.0e-3 + 1e-9)
    s = _slot(tables, "main_right", False)
    assert tables.present[i, rows, RIGHT, s].all()
    assert np.ptp(tables.gap[i, rows, RIGHT, s]) > 5.0e-3
    assert np.max(np.abs(np.diff(tables.gap_nominal[i, rows, RIGHT, s]))) < 3.0e-5


@pytest.mark.parametrize("y", [-7.5e-3, -7.0e-3, -6.8e-3])
def test_flank_overlap_on_the_curved_blade_is_the_profiles_overlap_at_nominal_height_and_roll(tables, y):
    """At X = 6.0 m the rigid state lifts the wheelset by 4-5.6 mm onto the blade's gauge corner, against the
    flange tip (58-63 deg); at the nominal state the 70 deg flank overlaps the blade. The tabulated flank point
    must be that overlap: its nominal gap, and its contact angle, are those of the deepest point of the placed
    profiles' flank zone at z = 0, roll = 0. Reference: contact.geometry's wheel samples against the rail's 5 um
    surface grid; depth along the normal = vertical depth x cos(the wheel's slope angle there), to 3 % (the
    overlap is under 2 mm against radii of 13 mm and more). A first-order extrapolation from the rigid state gave
    2.5 times the depth (-2.81 against -1.12 mm at y = -7.5 mm)."""
    from contact.geometry import Wheelset, _RailGrid, _WheelSide
    from contact.profiles import s1002_wheel
    from contact.route_tables import FLANGE_FLANK
    from contact.turnout_sections import TurnoutSections

    i = int(np.argmin(np.abs(tables.stations - 6.0)))
    j = int(np.argmin(np.abs(tables.y - y)))
    section, names = TurnoutSections().track_section("diverging", float(tables.stations[i]))
    side = _WheelSide(Wheelset.symmetric(s1002_wheel()), RIGHT)
    rail = _RailGrid(section.right[names["right"].index("div_right")])
    Y, Z = (a[0] for a in side.points(np.array([tables.y[j]]), np.array([0.0]), np.array([0.0])))
    flank = side.Yo - side.b < FLANGE_FLANK
    vertical = np.where(flank, Z - rail.height(Y), np.inf)
    deepest = int(np.nanargmin(vertical))
    angle = np.arctan(np.abs(side.slope[deepest]))
    s = _slot(tables, "div_right", True)
    assert tables.present[i, j, RIGHT, s] and vertical[deepest] < -1.0e-3
    assert tables.gap_nominal[i, j, RIGHT, s] == pytest.approx(vertical[deepest] * np.cos(angle), rel=0.03)
    assert tables.contact_angle[i, j, RIGHT, s] == pytest.approx(angle, abs=np.radians(1.0))
