"""Whole runs of the bogie on the turnout: static equilibrium, kinematic oscillation, steady curving, failures.

References: the static wheel load from the masses (axle load 20 t, paper Section 7); Klingel's kinematic wavelength
2 pi sqrt(r0 b0 / lambda) with lambda the equivalent conicity from the contact tables (Klingel 1883; e.g. Knothe &
Stichel, Rail Vehicle Dynamics, 2017, Sec. 6.2); the centrifugal force m v^2 / R of the carried mass on the 760 m
curve.
"""
import numpy as np
import pytest

exudyn = pytest.importorskip("exudyn")

from contact.conicity import equivalent_conicity_from_delta_r  # noqa: E402
from contact.route_tables import route_tables  # noqa: E402
from models.results import SimulationResult  # noqa: E402
from models.run import run  # noqa: E402
from models.scenario import ContactParameters, Scenario  # noqa: E402
from models.track import RigidTrack  # noqa: E402
from models.vehicle import BogieParameters  # noqa: E402
from models.wheel_rail import WheelRailContact  # noqa: E402
from turnout_fe.layout import TurnoutLayout  # noqa: E402

G = 9.81
WHEEL_LOAD = BogieParameters().axle_load * G / 2  # 98.1 kN: the carried mass (2 axle loads) on 4 wheels


@pytest.mark.parametrize("track, start", [("rigid", -30.0), ("modal", -2.8)])
def test_static_equilibrium_on_tangent_track(track, start):
    """Every wheel carries a quarter of (bogie + car body) within 0.5 %; lateral forces near zero.

    The modal run starts on the FE model's tangent section in front of the toe (wheels at -1.5 and -4.1 m) in the
    static state of the track, with 40 modes.
    """
    sc = Scenario(track=track, n_modes=40, start_x=start, end_x=start + 0.5, record_every=20)
    r = run(sc)
    assert r.complete, r.message
    late = r.time > 0.5 * r.time[-1]
    fz = r.vertical_force[late]
    np.testing.assert_allclose(fz, WHEEL_LOAD, rtol=0.005)
    # Each wheelset is in lateral equilibrium; each wheel's lateral force stays below the lateral component of its
    # normal force at the 1:40 contact angle (W sin(gamma) = 2.4 kN), which spin creep partly balances.
    assert np.abs(r.lateral_force[late].sum(axis=-1)).max() < 1e-3 * WHEEL_LOAD
    assert np.abs(r.lateral_force[late]).max() < WHEEL_LOAD * np.sin(0.025)


@pytest.mark.slow  # a long run (1–3 min on 2 cores): with the physics runs in .ci/run
def test_kinematic_oscillation_has_klingel_wavelength():
    """A free wheelset released with 2 mm lateral offset on rigid tangent track (in front of the turnout)."""
    from exudyn.itemInterface import LoadForceVector, MarkerNodePosition, NodeRigidBodyRotVecLG, ObjectRigidBody
    from models.coupling import add_coupling_element, explicit_settings, solve_explicit
    from models.vehicle import add_rigid_body_sensors, read_rigid_body_history

    layout = TurnoutLayout()
    tables = route_tables("main")
    law = WheelRailContact(layout, tables, RigidTrack(("main_right", "div_left", "main_left", "nose_main",
                                                       "check_main")), ContactParameters())
    p = BogieParameters()
    v, y0, x0 = 10.0, 0.002, -220.0
    look = tables.lookup(np.array([x0]), np.array([y0]))
    delta = WHEEL_LOAD / ContactParameters().k_hertz
    SC = exudyn.SystemContainer()
    mbs = SC.AddSystem()
    node = mbs.AddNode(NodeRigidBodyRotVecLG(
        referenceCoordinates=[x0, y0, p.wheel_radius + float(look.z[0]) - delta, 0, 0, 0],
        initialCoordinates=[0, 0, 0, float(look.roll[0]), 0, 0],
        initialVelocities=[v, 0, 0, 0, v / p.wheel_radius, 0]))
    mbs.AddObject(ObjectRigidBody(nodeNumber=node, mass=p.wheelset_mass,
                                         inertia=list(p.wheelset_inertia) + [0, 0, 0]))
    mbs.AddLoad(LoadForceVector(markerNumber=mbs.AddMarker(MarkerNodePosition(nodeNumber=node)),
                                loadVector=[0, 0, -2 * WHEEL_LOAD]))
    add_coupling_element(mbs, law, [node])
    sensors = add_rigid_body_sensors(mbs, [node])
    mbs.Assemble()
    h, distance = 2e-4, 26.0
    solve_explicit(mbs, explicit_settings(h, round(distance / v / h) * h, record_period=5 * h))
    hist = read_rigid_body_history(mbs, sensors)
    x, y = hist.position[:, 0, 0], hist.position[:, 0, 1]
    crossings = x[1:][np.diff(np.sign(y)) != 0]
    assert crossings.size >= 3, "the wheelset did not oscillate"
    wavelength = 2 * np.mean(np.diff(crossings[:3]))
    amplitude = np.abs(y).max()
    # conicity from the same contact tables (rolling radii of the rigid contact) at the observed amplitude
    iy = np.abs(tables.y) <= 0.02
    s0 = 0
    r_left = tables.rolling_radius[s0, iy, 0, :]
    r_right = tables.rolling_radius[s0, iy, 1, :]
    gap_l = np.where(tables.present[s0, iy, 0], tables.gap[s0, iy, 0], np.inf)
    gap_r = np.where(tables.present[s0, iy, 1], tables.gap[s0, iy, 1], np.inf)
    rows = np.arange(int(iy.sum()))
    delta_r = r_left[rows, gap_l.argmin(1)] - r_right[rows, gap_r.argmin(1)]
    lam = equivalent_conicity_from_delta_r(tables.y[iy], delta_r, amplitude)
    y_l = tables.y_contact[s0, iy, 0][rows, gap_l.argmin(1)]
    b0 = float(np.mean(y_l[np.abs(tables.y[iy]) < 1e-9]))
    klingel = 2 * np.pi * np.sqrt(p.wheel_radius * b0 / lam)
    assert wavelength == pytest.approx(klingel, rel=0.10)


@pytest.mark.slow  # a long run (1–3 min on 2 cores): with the physics runs in .ci/run
def test_steady_curving_balances_centrifugal_force():
    """On the 760 m curve of the diverging route the lateral contact forces carry m v^2 / R of the 40 t."""
    sc = Scenario(track="rigid", start_x=19.0, end_x=41.0, record_every=20, time_step=1e-4)
    r = run(sc)
    assert r.complete, r.message
    x = r.position.mean(axis=1)
    steady = (x > 30.0) & (x < 40.0)
    total = r.lateral_force[steady].sum(axis=(1, 2)).mean()
    mass = 2 * BogieParameters().axle_load
    expected = mass * sc.speed**2 / 760.0  # inwards, +y: the curve turns left
    assert total == pytest.approx(expected, rel=0.05)


def test_result_file_round_trip_and_status(tmp_path):
    sc = Scenario(track="rigid", start_x=-30.0, end_x=-29.8, record_every=10)
    r = run(sc)
    path = r.save(tmp_path / "r.npz")
    back = SimulationResult.load(path)
    assert back.complete and back.status == "completed"
    np.testing.assert_array_equal(back.vertical_force, r.vertical_force)
    assert back.scenario["speed"] == pytest.approx(sc.speed)


def test_track_state_is_recorded_only_on_request(tmp_path):
    """record_track_state adds q (n, M) and the wheelset poses, leaves the contact outputs as they were, and
    survives the file; without it the file has no such arrays."""
    sc = Scenario(n_modes=20, start_x=2.0, end_x=2.3, record_every=10)
    plain, rec = run(sc), run(sc.replace(record_track_state=True))
    assert not plain.has_track_state and plain.wheelset_position is None
    with np.load(plain.save(tmp_path / "plain.npz")) as data:
        assert "modal_coordinates" not in data.files
    n = rec.time.size
    assert rec.modal_coordinates.shape == (n, 20)
    assert rec.wheelset_position.shape == (n, 2, 3) and rec.wheelset_rotation.shape == (n, 2, 3, 3)
    np.testing.assert_array_equal(rec.vertical_force, plain.vertical_force)
    np.testing.assert_allclose(rec.wheelset_position[:, :, 0], rec.position, atol=1e-12)
    # the per-slot contact forces (track axes) sum, with the check rail's, to each wheel's recorded totals
    assert rec.contact_force.shape == rec.normal_force.shape + (3,) and plain.contact_force is None
    for c, total in ((1, rec.lateral_force), (2, rec.vertical_force)):
        np.testing.assert_allclose(np.nansum(rec.contact_force[..., c], axis=-1) + rec.check_rail_force[..., c],
                                   total, rtol=1e-12, atol=1e-9)
    assert np.all(np.isnan(rec.contact_force[np.isnan(rec.normal_force)]))
    # rotation matrices of wheelsets rolling forward: orthonormal, axle (body y) horizontal and to the left
    R = rec.wheelset_rotation
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)
    assert np.all(R[:, :, 1, 1] > 0.999)
    back = SimulationResult.load(rec.save(tmp_path / "rec.npz"))
    np.testing.assert_array_equal(back.modal_coordinates, rec.modal_coordinates)
    np.testing.assert_array_equal(back.wheelset_rotation, rec.wheelset_rotation)
    np.testing.assert_array_equal(back.contact_force, rec.contact_force)
    with pytest.raises(ValueError, match="modal_coordinates must have shape"):
        type(rec)(**{**{k: getattr(rec, k) for k in rec.__dataclass_fields__},
                     "modal_coordinates": rec.modal_coordinates[1:]})


def test_hold_track_records_the_state_at_the_recorded_time():
    """FOH: the recorded q at t is the state the hold commits for t at the start of the next step (its own
    modal_state() is still at t - h when the results are recorded), and it agrees with the Exudyn-integrated q."""
    from models.track import HoldTrack

    committed = {}
    original = HoldTrack.begin_step

    def begin_step(self, t_end):
        original(self, t_end)
        committed[round(self.t_k / self.h)] = self.modal_state()[0]

    sc = Scenario(n_modes=20, solver="foh", start_x=2.0, end_x=2.5, record_every=10, record_track_state=True)
    HoldTrack.begin_step = begin_step
    try:
        r = run(sc)
    finally:
        HoldTrack.begin_step = original
    steps = np.round(r.time / sc.step).astype(int)
    checked = [(j, k) for j, k in enumerate(steps) if k > 0 and k in committed]
    assert len(checked) >= 14
    for j, k in checked:
        np.testing.assert_allclose(r.modal_coordinates[j], committed[k], rtol=0,
                                   atol=1e-12 * np.abs(committed[k]).max())
    # the two integrations agree within 3 % of max |q| (measured) while q changes by about its own size
    exu_q = run(sc.replace(solver="exudyn")).modal_coordinates
    scale = np.abs(exu_q).max()
    assert np.abs(exu_q - exu_q[0]).max() > 0.5 * scale
    assert np.abs(r.modal_coordinates - exu_q).max() < 0.04 * scale


def test_wheelset_outside_the_tables_is_flagged_not_extrapolated():
    """A wheelset 25 mm off the centre line lies beyond the tables (+-20 mm): a clear error, no run."""
    with pytest.raises(ValueError, match="derailed.*outside the contact table"):
        run(Scenario(track="rigid", start_x=-30.0, end_x=-29.0, initial_lateral_offset=0.025))


def test_derailment_during_a_run_stops_it_and_marks_the_result():
    """The guard turns a wheelset leaving the tables into status 'derailed' with time and position."""
    from models.run import _Guard

    layout = TurnoutLayout()
    tables = route_tables("diverging")
    law = WheelRailContact(layout, tables, RigidTrack(("div_left", "main_right", "div_right", "nose_main",
                                                       "nose_div", "check_div")), ContactParameters())
    guard = _Guard(law, 0, 2)
    pos = np.array([[-10.0, 0.03, 0.46], [-12.56, 0.03, 0.46]])
    rot = np.zeros((2, 3))
    vel = np.tile([16.0, 0.0, 0.0], (2, 1))
    omg = np.tile([0.0, 16.0 / 0.46, 0.0], (2, 1))
    forces, torques, loads = guard(0.1, pos, rot, vel, omg, np.zeros(0), np.zeros(0))
    assert guard.failure[0] == "derailed" and "X = -10.000 m" in guard.failure[1]
    assert np.all(forces == 0) and np.all(torques == 0)


@pytest.mark.parametrize("bad", [dict(speed=0.0), dict(speed=-1.0), dict(route="siding"),
                                 dict(direction="sideways"), dict(track="floating"), dict(n_modes=0),
                                 dict(solver="foh", track="rigid"), dict(time_step=0.0),
                                 dict(track="rigid", record_track_state=True), dict(record_track_state="yes")])
def test_bad_scenarios_raise(bad):
    with pytest.raises(ValueError):
        Scenario(**bad)


def test_scenario_file_sets_record_track_state(tmp_path):
    from models.scenario import load_scenario

    path = tmp_path / "s.toml"
    path.write_text("track = 'modal'\nn_modes = 50\nrecord_track_state = true\n")
    assert load_scenario(path) == Scenario(n_modes=50, record_track_state=True)
    path.write_text("record_track_state = 1\n")
    with pytest.raises(ValueError, match="record_track_state must be true or false"):
        load_scenario(path)


def test_more_modes_than_the_model_has_raise():
    with pytest.raises(ValueError, match="smaller than the number of dofs"):
        run(Scenario(n_modes=10**6, start_x=-30.0, end_x=-29.9))


def test_nan_state_is_flagged_as_instability():
    from models.run import _Guard

    law = WheelRailContact(TurnoutLayout(), route_tables("diverging"),
                           RigidTrack(("div_left", "main_right", "div_right", "nose_main", "nose_div", "check_div")),
                           ContactParameters())
    guard = _Guard(law, 0, 2)
    pos = np.array([[-10.0, np.nan, 0.46], [-12.56, 0.0, 0.46]])
    guard(0.2, pos, np.zeros((2, 3)), np.tile([16.0, 0, 0], (2, 1)), np.zeros((2, 3)), np.zeros(0), np.zeros(0))
    assert guard.failure[0] == "unstable" and "t = 0.20000 s" in guard.failure[1]


def test_interrupted_run_keeps_what_it_computed(tmp_path):
    """Ctrl-C (SIGINT) during the solve: the run stops at the next step, keeps its results, marked incomplete."""
    import os
    import signal

    import models.run as run_module

    sc = Scenario(track="rigid", start_x=-30.0, end_x=-28.0, record_every=5)
    original = run_module._Recorder.add
    calls = {"n": 0}

    def add(self, t, out):
        calls["n"] += 1
        if calls["n"] == 20:
            os.kill(os.getpid(), signal.SIGINT)
        original(self, t, out)

    run_module._Recorder.add = add
    try:
        r = run_module.run(sc)
    finally:
        run_module._Recorder.add = original
    assert r.status == "interrupted" and not r.complete
    assert 0.0 < r.time[-1] < 0.5 * sc.duration
    back = type(r).load(r.save(tmp_path / "partial.npz"))
    assert back.status == "interrupted" and not back.complete
