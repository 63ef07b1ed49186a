"""Check-rail contact of the contact law (models.wheel_rail) on a yawed wheelset: the friction against the sliding
velocity of the flange back's contact point, written independently here (v + omega x r by numpy.cross in track
axes), and the normal force from the overlap of the face with the flange back's plane plus the approach of its
nearest point; r from the wheelset centre to that point, at the lead of contact.flange_back's table (tested
against a brute-force search in tests/contact/test_flange_back.py) for the face's top edge 10 mm below the
running surface, d = r0 + 10 mm below the back face's axle point plus the wheelset's height and the roll's lift."""
import numpy as np
import pytest

from models.coupling import rotation_matrices
from models.wheel_rail import flange_back_table

X = 46.275  # [m] middle of the diverging route's check rail (check_div, on the left side)
Y = -4.0e-3  # [m] wheelset 4 mm to the right: the left flange back overlaps the check rail's face
V = 16.0  # [m/s]


@pytest.mark.parametrize("travel", [1.0, -1.0])
@pytest.mark.parametrize("yaw", [3e-3, -3e-3])
def test_check_rail_friction_opposes_the_sliding_of_the_lead_point(diverging_law, yaw, travel):
    layout, tables, law = diverging_law
    y_c, heading = layout.route_centre("diverging", np.array([X]))
    h = heading[0]
    look = tables.lookup(np.array([X]), np.array([Y]))
    t = np.array([np.cos(h), np.sin(h), 0.0])
    z_w = float(look.z[0])
    position = np.array([[X, y_c[0] + Y / np.cos(h), law.r0 + z_w]])
    R = rotation_matrices(float(look.roll[0]) * t[None, :]) @ rotation_matrices(np.array([[0.0, 0.0, h + yaw]]))
    omega = (np.array([0.0, travel * V / law.r0, 0.0]) @ R[0].T)
    law.evaluate(position, R, travel * V * t[None, :], omega[None, :], np.zeros(0), np.zeros(0), keep=True)
    force = law.last.check_force_track[0, 0]  # left wheel, track axes
    assert force[1] > 0  # the check rail pushes the left wheel to the left
    # independent kinematics in track axes
    turn = np.array([[np.cos(h), np.sin(h), 0.0], [-np.sin(h), np.cos(h), 0.0], [0.0, 0.0, 1.0]])  # global to track
    w = turn @ omega
    r_y = float(look.flange_back_y[0, 0]) - Y  # the left back face's axle point, from the wheelset centre
    axle = turn @ R[0][:, 1]
    # roll and yaw of the axle in the track frame (look.roll and yaw but for terms of third order)
    roll, yaw_w = np.arctan2(axle[2], axle[1]), np.arctan2(-axle[0], axle[1])
    d = 0.010 + law.r0 + z_w + roll * r_y
    x_lead, approach = flange_back_table(law.r0)(np.array([d]), np.array([yaw_w]), np.array([1.0]))
    assert np.sign(x_lead[0]) == -np.sign(yaw)  # the rear of the left wheel swings towards its check rail
    r = np.array([x_lead[0], r_y, -(0.010 + law.r0 + z_w)])
    v_slip = travel * V * np.array([1.0, 0.0, 0.0]) + np.cross(w, r)
    slip_face, friction = v_slip[[0, 2]], force[[0, 2]]
    assert friction @ slip_face < 0
    np.testing.assert_allclose(friction / np.linalg.norm(friction), -slip_face / np.linalg.norm(slip_face),
                               rtol=0, atol=1e-12)
    assert np.linalg.norm(friction) == pytest.approx(law.contact.check_rail.mu_back * force[1], rel=1e-12)
    # Eq. 29-30 on a rigid track: the face's overlap with the back face's plane, plus the approach
    overlap = float(look.check_face[0, 0]) - float(look.flange_back_y[0, 0]) + approach[0]
    assert force[1] == pytest.approx(law.contact.check_rail.k_back * overlap, rel=1e-9)
