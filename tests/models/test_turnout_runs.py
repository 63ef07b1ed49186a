"""Runs over the turnout: contact transfers in the switch and crossing panels, and the track solvers compared.

References: the paper (Section 7.1) reports two-point contact on stock rail and switch blade between 3.5 and 7.5 m
and the wheel's transfer from the wing rail to the nose in the crossing panel with an impact; the exact hold
integrators (FOH, SOH) and the Exudyn-integrated modal equations solve the same equations, so where the response
is smooth (the closure panel, on the 760 m curve) they must agree.
"""
import json

import numpy as np
import pytest

exudyn = pytest.importorskip("exudyn")

from models.run import run  # noqa: E402
from models.scenario import Scenario  # noqa: E402
from turnout_fe.layout import TurnoutLayout  # noqa: E402

LAYOUT = TurnoutLayout()
STATIC = 98.1e3  # [N] wheel load of a 20 t axle


def _slot_force(result, wheelset, wheel, prefix):
    lines = result.slot_lines[wheel]
    idx = [i for i, n in enumerate(lines) if n.startswith(prefix)]
    return np.nan_to_num(result.normal_force[:, wheelset, wheel][:, idx]).sum(axis=1)


def _check_transfers(result):
    x = result.position[:, 0]
    stock = _slot_force(result, 0, 1, "main_right")
    blade = _slot_force(result, 0, 1, "div_right")
    switch = (x > LAYOUT.x_toe) & (x < LAYOUT.x_heel)
    both = switch & (stock > 1e3) & (blade > 1e3)
    assert both.any(), "no two-point contact on stock rail and blade in the switch panel"
    # The paper: between 3.5 and 7.5 m. Here it starts where the straight-running wheelset's flange meets the
    # curved blade (X = 3.8 m) and lasts while the tread still reaches the stock rail beside the blade: measured
    # 3.83-9.23 m with 500 modes (at 9.2 m the head centre lines are 56 mm apart); by 12 m they are 95 mm apart,
    # 23 mm between the heads, and the blade carries the wheel alone.
    assert 2.0 < x[both].min() < 5.0 and x[both].max() < 12.0
    assert np.all(stock[switch & (x > 12.0)] < 1e3)
    # crossing: the wing rail (div_right) hands the wheel over to the nose behind the nose tip, with an impact
    cross = (x > LAYOUT.x_knuckle_main) & (x < LAYOUT.x_wing_end + 1.0)
    nose = _slot_force(result, 0, 1, "nose")
    wing = _slot_force(result, 0, 1, "div_right")
    on_nose = cross & (nose > wing)
    assert on_nose.any()
    assert LAYOUT.x_nose_tip <= x[on_nose].min() < LAYOUT.x_wing_end
    closure = (x > 25.0) & (x < 40.0)
    peak = result.vertical_force[cross, 0, 1].max()
    assert peak > 1.5 * STATIC and peak > 1.3 * result.vertical_force[closure, 0, 1].max()


@pytest.mark.slow
def test_default_run_with_10_modes_shows_both_transfers():
    result = run(Scenario(n_modes=10))
    assert result.complete, result.message
    _check_transfers(result)


@pytest.mark.slow
def test_default_run_with_500_modes_shows_both_transfers():
    """FOH: the Exudyn-integrated modes need a smaller step than 2e-4 s with 500 modes (README, solvers)."""
    result = run(Scenario(n_modes=500, solver="foh"))
    assert result.complete, result.message
    _check_transfers(result)


@pytest.fixture(scope="module")
def closure_runs():
    """The three track solvers on 6 m of the closure panel (steady curving on the 760 m curve), 100 modes."""
    return {solver: run(Scenario(solver=solver, n_modes=100, start_x=22.0, end_x=28.0)) for solver in
            ("exudyn", "foh", "soh")}


@pytest.mark.parametrize("solver", ["foh", "soh"])
def test_hold_solvers_agree_with_exudyn_modal_integration(closure_runs, solver):
    ref, other = closure_runs["exudyn"], closure_runs[solver]
    assert ref.complete and other.complete
    for name in ("vertical_force", "lateral_force"):
        a, b = getattr(other, name), getattr(ref, name)
        rms = np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2))
        assert rms < 0.02, f"{name}: {solver} differs from the Exudyn-integrated modes by {100 * rms:.2f} % RMS"
    stats = json.loads(other.statistics)
    assert 1.0 <= stats["newton_iterations_per_solve"] < 5.0


@pytest.mark.slow
def test_three_track_models_agree_in_the_closure_panel():
    """Paper 7.2: in the closure panel GENSYS' simple track and the FE model agree.

    Rigid, modal (10 modes) and simplified (seven dofs per wheelset, fitted to the FE model) tracks: the mean
    vertical and lateral force on every wheel agree within 10 %, and the bogie's lateral forces carry the
    centrifugal force of the 40 t it carries (m v^2 / R on the 760 m curve) within 5 %.
    """
    means = {}
    lateral = {}
    for track in ("rigid", "modal", "simplified"):
        r = run(Scenario(track=track, n_modes=10, start_x=20.0, end_x=40.0))
        assert r.complete, r.message
        x = r.position.mean(axis=1)
        steady = (x > 30.0) & (x < 40.0)
        means[track] = r.vertical_force[steady].mean(axis=0)
        lateral[track] = r.lateral_force[steady].mean(axis=0)
        total = r.lateral_force[steady].sum(axis=(1, 2)).mean()
        assert total == pytest.approx(40e3 * (60 / 3.6) ** 2 / 760.0, rel=0.05), track
    for track in ("modal", "simplified"):
        np.testing.assert_allclose(means[track], means["rigid"], rtol=0.10, err_msg=track)
        np.testing.assert_allclose(lateral[track], lateral["rigid"], rtol=0.10, err_msg=track)


@pytest.mark.parametrize("route, direction, start, end, track", [("main", "facing", -2.0, 10.0, "rigid"),
                                                                 ("diverging", "trailing", 52.0, 42.0, "modal")])
def test_other_routes_and_directions_run(route, direction, start, end, track):
    """The main route through the switch panel (rigid track), and the diverging route backwards through the
    crossing (100 modes, FOH). On rigid track the trailing crossing passage is not a usable test: without track
    damping the undamped 1 GN/m contacts keep the nose-to-wing-rail impacts ringing, and whether the wheelset ends
    up flange-climbing depends on round-off (measured: the start on straight track placed with and without the
    per-wheelset rigid contact seat, states equal to round-off, one run completes and the other derails)."""
    modal = dict(n_modes=100, solver="foh") if track == "modal" else dict(n_modes=None)
    r = run(Scenario(route=route, direction=direction, track=track, start_x=start, end_x=end, **modal))
    assert r.complete, r.message
    x = r.position[:, 0]
    assert (x[-1] - x[0]) * (end - start) > 0  # it went the way it was sent
    # on average every wheelset carries its axle load (its wheels' vertical forces sum to 2 x 98.1 kN)
    np.testing.assert_allclose(r.vertical_force.sum(axis=2).mean(axis=0), 2 * STATIC, rtol=0.03)


def test_two_point_contact_in_the_switch_panel_keeps_the_wheels_loaded():
    """Paper Section 7.1 and Fig. 2: with the flange on the rising blade and the tread on the stock rail (two-point
    contact) the vertical wheel forces stay near the static load plus modest dynamics. From the first flange contact
    (X = 3.8 m, where the straight-running wheelset is 9.5 mm off the curving route) to 5.5 m both wheels of the
    leading wheelset stay within 0.5-1.6 x static; when the deformation was measured from the interpolated rigid
    state they chattered between 0 and 640 kN here."""
    result = run(Scenario(track="modal", n_modes=100, start_x=-6.0, end_x=6.0))
    assert result.complete, result.message
    x = result.position[:, 0]
    panel = (x > 3.0) & (x < 5.5)
    fz = result.vertical_force[panel, 0]
    assert fz.min() > 0.5 * STATIC and fz.max() < 1.6 * STATIC
    both = (_slot_force(result, 0, 1, "main_right") > 1e3) & (_slot_force(result, 0, 1, "div_right") > 1e3)
    assert both[(x > 4.0) & (x < 5.5)].mean() > 0.9


@pytest.mark.slow
def test_simplified_track_carries_the_wheels_past_the_end_of_the_two_point_contact():
    """The simplified track widens the gauge under the leading wheelset's flange force by about 1.2 mm (both
    rails on their lateral pads). Looked up at the wheelset's displacement from the mean rail line, the right wheel
    sat 0.6 mm too far out on the blade, up its flank (66 deg instead of 24 deg at the root); the tread on the
    stock rail then carried it until the stock rail left the wheel's field edge at X = 9.25 m, the load fell from
    101 to 0 kN and the wheelset derailed at 15.6 m. Each wheel looked up on its own rail: from X = 8.5 m to the
    end of the switch panel both leading wheels stay within 0.8-1.25 x static (measured 0.94-1.06)."""
    result = run(Scenario(track="simplified", start_x=-6.0, end_x=11.0, record_every=10))
    assert result.complete, result.message
    x = result.position[:, 0]
    fz = result.vertical_force[(x > 8.5) & (x < 12.0), 0]
    assert fz.min() > 0.8 * STATIC and fz.max() < 1.25 * STATIC


def _mean_axle_load_error(result):
    """Relative deviation (per wheelset) of the mean of its two wheels' vertical forces from the axle load 2 W."""
    return result.vertical_force.sum(axis=2).mean(axis=0) / (2 * STATIC) - 1.0


def test_main_route_on_the_modal_track_runs_straight_and_carries_the_load():
    """The main route from the tangent track across the switch toe into the switch panel (leading wheelset from
    X = -1.7 to 4.3 m, where the main route runs straight on the stock rails), 20 modes, FOH.

    By Newton the mean vertical contact force of the bogie over the run is its weight plus the change of its
    vertical momentum over the duration (0.36 s): a deviation of 1e-3 of the axle load (196 N) would need the
    6.2 t of frame and wheelsets to change their vertical speed by 11 mm/s, far more than the rails' sub-millimetre
    deflection under the moving load gives (measured 1.8e-5 and 2.5e-5). On straight track nothing steers the bogie:
    each wheel's lateral force stays below the lateral share of its load at the 1:40 rail inclination,
    W sin(1/40) = 2.45 kN (measured 0.86 kN), and the bogie's lateral forces cancel on average (the mean of their
    sum is the change of its lateral momentum over the duration; measured 69 N, bound 1e-3 of its load)."""
    r = run(Scenario(route="main", n_modes=20, solver="foh", start_x=-3.0, end_x=3.0, record_every=10))
    assert r.complete, r.message
    x = r.position[:, 0]
    assert x[0] < LAYOUT.x_toe < 4.0 < x[-1]
    assert np.all(r.vertical_force > 0.5 * STATIC)  # measured 97.3-98.8 kN
    np.testing.assert_allclose(_mean_axle_load_error(r), 0.0, atol=1e-3)
    assert np.abs(r.lateral_force).max() < STATIC * np.sin(np.arctan(1 / 40))
    assert abs(r.lateral_force.sum(axis=(1, 2)).mean()) < 1e-3 * 2 * 2 * STATIC


def test_trailing_move_on_the_rigid_track_carries_the_load():
    """The main route backwards through the switch blades on rigid track (bogie centre from X = 8 to 2 m): the
    wheels stay on the rails (vertical forces positive, measured 36-207 kN) and carry the axle load on average.

    Without track damping each wheelset rings on its 1 GN/m contact springs (the dynamic load is measured at up to
    +-110 kN, a vertical speed of about +-0.06 m/s for the 1813 kg wheelset at 167 Hz); by Newton the mean of its
    wheel loads differs from the axle load by the change of its vertical momentum over the 0.36 s, up to about
    3e-3 of the axle load, hence the tolerance 5e-3 (measured 1.3e-4 and 6.0e-4)."""
    r = run(Scenario(route="main", direction="trailing", track="rigid", n_modes=None, start_x=8.0, end_x=2.0,
                     record_every=10))
    assert r.complete, r.message
    x = r.position[:, 0]
    assert x[-1] < x[0] - 5.9  # it went back the 6 m it was sent
    assert np.all(r.vertical_force > 0.0)
    np.testing.assert_allclose(_mean_axle_load_error(r), 0.0, atol=5e-3)
