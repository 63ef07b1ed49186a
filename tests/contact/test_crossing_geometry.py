"""Crossing-panel design rules checked on the layout and on the diverging route's contact tables.

References: TSI INF (Regulation (EU) No 1299/2014, 4.2.8.6, 1435 mm gauge): fixed nose protection (check gauge)
>= 1392 mm, free wheel passage at the crossing nose <= 1356 mm, flangeways >= 38 mm; data sheet section 2:
flangeways 40–46 mm (wing rail) and 41–44 mm (check rail), back to back 1360 mm; EN 13715: S1002 flange
thickness 32.5 mm. The check rail exists to keep the flange of the wheel on the nose side off the nose
(paper Section 6), so it must hold the wheelset before that flange reaches the nose's gauge face.
"""
import numpy as np
import pytest

from contact.profiles import rail_60e1
from contact.route_tables import FLANGE_ZONE, route_tables
from turnout_fe.layout import TurnoutLayout

LAYOUT = TurnoutLayout()
BACK_TO_BACK = 1.360  # [m] data sheet section 2
S1002_FLANGE_THICKNESS = 0.0325  # [m] EN 13715
#: Contact angle above which a contact is on the flange flank [rad] (the S1002 flank is at about 70 deg).
FLANK_ANGLE = np.radians(60.0)
#: A tabulated point closer than this is in contact in the rigid state [m].
IN_CONTACT_GAP = 5e-5


def _wing_flangeway_at_gauge_line(layout):
    """Wing-rail flangeway at the gauge line (14 mm below the top) of the inclined 60E1 [m]."""
    half_head_at_gauge_line = -rail_60e1(1 / 40).gauge_point(0.014)
    return layout.wing_centre_separation - 2 * half_head_at_gauge_line


def test_check_gauge_and_free_wheel_passage_meet_tsi():
    d = LAYOUT.design
    assert LAYOUT.check_gauge == pytest.approx(d.gauge - d.check_flangeway, abs=1e-12)
    assert LAYOUT.check_gauge >= 1.392
    # larger than the wheelset's flange back to flange face distance: the check rail guides before the nose does
    assert LAYOUT.check_gauge > BACK_TO_BACK + S1002_FLANGE_THICKNESS
    wing = _wing_flangeway_at_gauge_line(LAYOUT)
    assert 0.040 <= wing <= 0.046 and 0.041 <= d.check_flangeway <= 0.044
    assert LAYOUT.check_gauge - wing <= 1.356


def test_check_rail_flares_open_to_the_tsi_entry_free_wheel_passage():
    d = LAYOUT.design
    c0, c1 = LAYOUT.check_rail_span
    ends = LAYOUT.check_rail_face(np.array([c0, c1]))
    assert d.gauge / 2 + ends == pytest.approx(d.gauge - d.check_entry_flangeway, abs=1e-12)
    assert np.all(d.gauge / 2 + ends <= 1.380)
    working = LAYOUT.check_rail_face(np.array([c0 + d.check_flare_length, LAYOUT.x_nose_tip,
                                               c1 - d.check_flare_length]))
    assert working == pytest.approx(LAYOUT.check_face_offset, abs=1e-12)
    # the working length covers the throat, from in front of the knuckle to behind the nose tip
    assert c0 + d.check_flare_length < LAYOUT.x_knuckle_main and c1 - d.check_flare_length > LAYOUT.x_nose_tip


def test_check_rail_faces_lie_at_the_check_flangeway_from_the_gauge_lines():
    d = LAYOUT.design
    x = LAYOUT.x_nose_tip
    face_main = LAYOUT.rail_line("check_main").y_at(x) - d.check_rail_width / 2
    assert face_main == pytest.approx(-(d.gauge / 2 - d.check_flangeway), abs=1e-12)
    # diverging route: the face at the same normal distance from the curved route centre line
    y_c, heading = LAYOUT.diverging_centre(x)
    face_div = (LAYOUT.rail_line("check_div").y_at(x) - y_c) * np.cos(heading) + d.check_rail_width / 2
    assert face_div == pytest.approx(d.gauge / 2 - d.check_flangeway, abs=2e-5)


@pytest.fixture(scope="module")
def tables():
    return route_tables("diverging")


def _working_stations(tables):
    """Stations on the check rail's working length (between its flares)."""
    c0, c1 = LAYOUT.check_rail_span
    flare = LAYOUT.design.check_flare_length
    st = tables.stations
    return np.flatnonzero((st >= c0 + flare - 1e-6) & (st <= c1 - flare + 1e-6))


def _nose_flange_y(tables, i):
    """Largest (least negative) y at which the right wheel's flange flank touches the nose at station i, or NaN."""
    slots = [s for s, n in enumerate(tables.slot_lines[1]) if n.startswith("nose")]
    hit = np.zeros(tables.y.size, bool)
    for s in slots:
        hit |= (tables.present[i, :, 1, s] & (tables.gap[i, :, 1, s] < IN_CONTACT_GAP)
                & (tables.contact_angle[i, :, 1, s] > FLANK_ANGLE) & (tables.y_wheel[i, :, 1, s] < FLANGE_ZONE))
    return tables.y[hit].max() if hit.any() else np.nan


def test_check_rail_engages_before_the_flange_reaches_the_nose(tables):
    """Over the whole check rail the left flange back meets the check rail at a smaller |y| than the right flange
    meets the nose, with a margin of at least 2 mm; the engagement is where the flange back (back_to_back / 2
    from the wheelset centre) reaches the check face, within the wheelset's roll on its conical treads."""
    rows = _working_stations(tables)
    assert rows.size > 10
    n_nose = 0
    for i in rows:
        engaged = tables.solved[i] & (tables.flange_back_y[i, :, 0] >= 0) & (
            tables.flange_back_y[i, :, 0] <= tables.check_face[i, 0])
        y_check = tables.y[engaged].max()
        assert y_check == pytest.approx(LAYOUT.check_face_offset - BACK_TO_BACK / 2, abs=0.6e-3)
        y_nose = _nose_flange_y(tables, i)
        if np.isfinite(y_nose):
            n_nose += 1
            assert y_check - y_nose > 2e-3, f"X = {tables.stations[i]:.3f} m"
    assert n_nose >= 4  # the nose meets the flange from 0.25 m behind its tip to the end of the working length


def test_wheel_transfers_to_the_nose_at_full_height_and_20_to_40_mm_wide(tables):
    """Facing move: the wing rail carries the wheel until the nose is 20–40 mm wide, and the nose is at the running
    level where it takes the wheel (no landing on the rising nose); the wheel stays within a few mm of its level."""
    right = np.array(tables.slot_lines[1])
    wing = right == "div_right"
    nose = np.char.startswith(right, "nose")
    st = tables.stations
    cross = np.flatnonzero((st > LAYOUT.x_knuckle_main) & (st < LAYOUT.x_wing_end))
    for y in (-0.003, 0.0, 0.003):
        look = tables.lookup(st[cross], np.full(cross.size, y))
        gap = np.where(look.present[:, 1], look.gap[:, 1], np.inf)
        on_nose = gap[:, nose].min(axis=1) < gap[:, wing].min(axis=1)
        x_t = st[cross][np.argmax(on_nose)]
        assert on_nose.any() and np.all(on_nose[np.argmax(on_nose):])
        assert 0.020 <= float(LAYOUT.nose_top_width(x_t)) <= 0.040
        assert x_t - LAYOUT.x_nose_tip >= LAYOUT.design.nose_rise_length
        # right wheel centre height: wheelset height less roll times half the contact-point spacing (0.75 m)
        z_right = look.z - 0.75 * look.roll
        assert np.ptp(z_right) < 2.5e-3
