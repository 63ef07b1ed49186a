"""Normal deformation of the contact law (models.wheel_rail, Eqs. 27-28) for a wheelset rolled about its axle.

A roll of the wheelset about its axle moves a wheel point up by (roll) x (its lateral distance from the centre) and
sideways by -(roll) x (its height above the axle centre, about -0.48 m at a flange). At a flange contact (60-70 deg)
the sideways part dominates the normal approach. Reference: the gap between the placed profiles at the rolled state
(the least distance of contact.geometry's samples), whose change must equal minus the change of the law's
deformation.
"""
import numpy as np
import pytest

from models.coupling import rotation_matrices
from models.scenario import ContactParameters
from models.wheel_rail import WheelRailContact

RIGHT = 1
X = 4.5  # [m] switch panel station: tread on the stock rail, flange 0.3 mm from the blade at y = -8 mm
Y = -8.0e-3


def _deformation(law, layout, z, roll):
    """The law's normal deformations (2, n_slots) [m] of a wheelset at (X, Y) with height z and roll [rad]."""
    y_c, heading = layout.route_centre("diverging", np.array([X]))
    t = np.array([np.cos(heading[0]), np.sin(heading[0]), 0.0])
    # the track frame is turned by the heading: this puts the wheelset at exactly Y from the route centre
    position = np.array([[X, y_c[0] + Y / np.cos(heading[0]), law.r0 + z]])
    R = rotation_matrices(roll * t[None, :]) @ rotation_matrices(np.array([[0.0, 0.0, heading[0]]]))
    V = 16.0
    law.evaluate(position, R, V * t[None, :], np.array([[0.0, V / law.r0, 0.0]]) @ R[0].T, np.zeros(0), np.zeros(0),
                 keep=True)
    return law.last.delta[0]


@pytest.fixture(scope="module")
def setup(diverging_law):
    layout, tables, law = diverging_law
    look = tables.lookup(np.array([X]), np.array([Y]))
    slot = [j for j, n in enumerate(tables.slot_lines[RIGHT]) if n == "div_right"][2]  # the blade's flank slot
    return layout, tables, law, look, slot


def test_rigid_state_gives_minus_the_tabulated_gaps(setup):
    """At the table's rigid state the law's deformations are minus the rigid-state gaps. The points' geometry is
    that of the nominal state (contact.geometry.nominal_geometry), 0.26 mm above this rigid state, and the law is
    affine in the wheelset's height and roll about it, so they agree to second order: within 2 um (0.8 um here,
    for the flank point at 68 deg; a wrong sign or lever arm would be off by tenths of a mm)."""
    layout, tables, law, look, _ = setup
    delta = _deformation(law, layout, float(look.z[0]), float(look.roll[0]))
    present = look.present[0]
    np.testing.assert_allclose(delta[present], -look.gap[0][present], atol=2e-6)


@pytest.mark.parametrize("d_roll", [-0.2e-3, 0.2e-3])
def test_roll_about_the_axle_closes_the_flange_gap_as_the_profiles_do(setup, d_roll,
                                                                       normal_gap_from_profiles):
    """Roll -0.2 mrad lifts the right wheel's flange point by 0.14 mm (opening the gap by 0.14 mm x cos 68 deg =
    0.05 mm) but moves it 0.10 mm towards the blade (closing it by 0.09 mm): net closing ~0.04 mm, which the law
    follows within 2 um (the second-order sliding of the point). Without the sideways part it would open the gap."""
    layout, tables, law, look, slot = setup
    z0, roll0 = float(look.z[0]), float(look.roll[0])
    change = _deformation(law, layout, z0, roll0 + d_roll)[RIGHT, slot] - _deformation(law, layout, z0, roll0)[RIGHT,
                                                                                                               slot]
    reference = (normal_gap_from_profiles(X, Y, roll0, z0, "div_right", True)
                 - normal_gap_from_profiles(X, Y, roll0 + d_roll, z0, "div_right", True))
    assert abs(reference) > 2.0e-5
    assert change == pytest.approx(reference, abs=2.0e-6)


class _ShiftedRail:
    """A track whose rail line ``line`` stands ``d`` [m] to the left (global Y) of its nominal place, every other
    rail at its own: one coordinate q = d moves that line's points sideways."""

    moves = True
    n_coordinates = 1

    def __init__(self, line_names, line):
        self.line_names = tuple(line_names)
        self._line = self.line_names.index(line)

    def point_rows(self, points):
        rows = np.zeros((points.x.size, 3, 1))
        rows[points.line == self._line, 1, 0] = 1.0
        return rows

    def head_displacement(self, points, q, q_t):
        return (self.point_rows(points) @ q)

    def displacement(self, rows, q, q_t):
        return rows @ q, rows @ q_t

    def loads(self, rows, forces):
        return np.einsum("nim,ni->m", rows, forces)


@pytest.mark.parametrize("d", [-1.0e-3, 1.0e-3])
def test_each_rail_is_looked_up_at_the_wheel_displacement_relative_to_it(setup, d):
    """A switch blade deflected sideways by d relative to its stock rail (as under a flange force) moves only the
    blade's contact points: they are the tabulated points at y - d (the wheel's position relative to the blade),
    while the stock rail's stay at y. Reference: the tables' own look-up at those displacements (paper Section 4:
    the geometry is that of the wheel relative to the displaced rail). A mean shift for the side would put both
    rails' points at one displacement."""
    layout, tables, _, _, _ = setup
    names = ("div_left", "main_right", "div_right", "nose_main", "nose_div", "check_div")
    law = WheelRailContact(layout, tables, _ShiftedRail(names, "div_right"), ContactParameters())
    y_c, heading = layout.route_centre("diverging", np.array([X]))
    t = np.array([np.cos(heading[0]), np.sin(heading[0]), 0.0])
    position = np.array([[X, y_c[0] + Y / np.cos(heading[0]), law.r0]])
    R = rotation_matrices(np.array([[0.0, 0.0, heading[0]]]))
    law.evaluate(position, R, 16.0 * t[None, :], np.array([[0.0, 16.0 / law.r0, 0.0]]) @ R[0].T,
                 np.array([d]), np.zeros(1), keep=True)
    got = law.last.y_wheel[0, RIGHT]
    lines = np.array(tables.slot_lines[RIGHT])
    d_track = d * np.cos(heading[0])  # the shift in the track frame's lateral axis
    for line, y_ref in (("main_right", Y), ("div_right", Y - d_track)):
        ref = tables.lookup(np.array([X]), np.array([y_ref])).y_wheel[0, RIGHT]
        slots = (lines == line) & np.isfinite(ref)
        assert slots.any()
        np.testing.assert_allclose(got[slots], ref[slots], atol=1e-9)
    # the blade's points did move: the two look-ups' nominal gaps differ there (by ~ d sin(68 deg))
    moved = tables.lookup(np.array([X]), np.array([Y - d_track])).gap_nominal[0, RIGHT][lines == "div_right"]
    still = tables.lookup(np.array([X]), np.array([Y])).gap_nominal[0, RIGHT][lines == "div_right"]
    assert np.nanmax(np.abs(moved - still)) > 0.5 * abs(d)


def test_contact_force_is_continuous_where_the_blade_contact_jumps_between_flange_root_and_flank(setup):
    """On the curved blade (X = 5.8 m) the rigid contact jumps between the flange root and the 70 deg flank where
    the wheelset runs 6.2-6.7 mm to the right (see tests/contact/test_route_tables.py). The normal forces of a
    wheelset held at nominal height and roll while it moves across that range must still change continuously:
    every point's deformation is affine in y within a table cell, so between samples 2 um apart the right wheel's
    force may change by at most 2 um x (the points' stiffness, 1 GN/m each, x the cells' slopes of the
    deformation, at most ~3), some 10 kN. A point that appears or vanishes at full stiffness in mid-cell jumps by
    its whole force instead: with root and flank in separate slots, each present where its entries carry at least
    half of the weight, the force jumped by 54 kN here (348 kN at X = 5.9 m)."""
    layout, tables, law, _, _ = setup
    forces = []
    for y in np.arange(-6.9e-3, -6.2e-3, 2.0e-6):
        y_c, heading = layout.route_centre("diverging", np.array([5.8]))
        t = np.array([np.cos(heading[0]), np.sin(heading[0]), 0.0])
        position = np.array([[5.8, y_c[0] + y / np.cos(heading[0]), law.r0]])
        R = rotation_matrices(np.array([[0.0, 0.0, heading[0]]]))
        V = 16.0
        law.evaluate(position, R, V * t[None, :], np.array([[0.0, V / law.r0, 0.0]]) @ R[0].T, np.zeros(0),
                     np.zeros(0), keep=True)
        forces.append(np.nansum(law.last.normal_force[0, RIGHT]))
    forces = np.array(forces)
    assert forces.max() > 50.0e3  # the flange is pressed into the blade
    assert np.max(np.abs(np.diff(forces))) < 10.0e3
