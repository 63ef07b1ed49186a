"""Track loads (turnout_fe.track_loads): equilibrium, beam-on-elastic-foundation theory, bearer free body, modal state.

References are exact static FE solutions (K x = Gᵀ w by scipy's spsolve, the load at a rail point through the
transpose of turnout_fe.mapping.rail_point_matrix), the Winkler/Zimmermann beam on elastic foundation with the
support stiffness derived here from the model's parameters, an independent plane Timoshenko beam on discrete seat
springs written in this file, and the bearers' own element stiffness. Gravity is not among the model's loads, so
every balance below is of the wheel loads alone: the dead weight of rails and bearers is not modelled and adds to
the ballast forces of a real track.
"""
import numpy as np
import pytest
import scipy.sparse.linalg as sla

from turnout_fe.assembly import TrackParameters, build_model, winkler_foundation_batch
from turnout_fe.elements import beam_frame, element_transformation, timoshenko_beam_local_batch
from turnout_fe.mapping import rail_point_matrix
from turnout_fe.modal import build_modal_model
from turnout_fe.track_loads import (RailLoads, envelope, rail_load_vectors, track_load_history,
                                   track_load_recovery)

P = 100e3  #: static vertical wheel load [N]
#: Plain-track stations: on sleeper 5 (X = -3.0 m) and midway to the next (X = -2.7 m, a rail node).
X_SLEEPER, X_MIDSPAN = -3.0, -2.7
#: Modes of the modal test (200: the 500-mode set of the current model was not in the shared cache when written).
N_MODES = 200


def static_state(model, line, x, load):
    """Exact static FE state under a force/moment `load` (6,) at the rail axis at station x of `line`."""
    G = rail_point_matrix(model, line, x)
    return sla.spsolve(model.stiffness.tocsc(), G.T @ np.asarray(load, float))


@pytest.fixture(scope="module")
def recovery(default_model):
    return track_load_recovery(default_model)


@pytest.mark.parametrize("line", ["main_right", "div_left"])
def test_static_wheel_load_balances_railpads_ballast_and_clamps(default_model, recovery, line):
    # 100 kN down and 30 kN lateral (+Y) at the rail axis, above sleeper 5, 3 m (5 bays) from the clamped ends
    load = np.array([0.0, 30e3, -P, 0.0, 0.0, 0.0])
    x = static_state(default_model, line, X_SLEEPER, load)
    pads = recovery.railpad_forces(x=x)
    ballast = recovery.ballast_forces(x=x)
    clamps = recovery.clamp_reactions(x=x)
    on = recovery.seats.line == line
    at = recovery.clamp_line == line
    # The model clamps the rail ends at X = -6 m; 3 m from the load they hold the rail down by about 1 % of P
    # (measured -0.983 %), so the pads of the loaded rail carry 1.0098 P and the balance needs the clamps.
    clamp_share = clamps[at, 2].sum() / P
    assert -0.02 < clamp_share < -0.002
    # vertical: the pads' compression plus the clamps' upward reaction carry the load
    assert abs((pads[on, 2].sum() + clamps[at, 2].sum()) / P - 1.0) < 1e-6
    assert abs((ballast[:, 2].sum() + clamps[:, 2].sum()) / P - 1.0) < 1e-6
    # lateral (+Y, the rail's left): the rail pushes the sleepers with the load plus the clamps' push on the rail;
    # the X constraint does not act in Y. The seat frames (rows: tangent, left normal, Z) take the pad forces back
    # to global axes: div_left curves from X = 0 on, where its seat frames turn by up to the crossing angle.
    pads_global = np.einsum("si,sij->sj", pads * np.array([1.0, 1.0, -1.0]), recovery.seats.frame)
    assert abs((pads_global[on, 1].sum() - clamps[at, 1].sum()) / 30e3 - 1.0) < 1e-6
    assert abs((ballast[:, 1].sum() - clamps[:, 1].sum()) / 30e3 - 1.0) < 1e-6
    # mean pressure from the documented bearing area: 2.6 m plain sleeper x 0.30 m bearer width
    k = int(np.argmin(np.abs(recovery.sleeper_x - X_SLEEPER)))
    assert recovery.ballast_pressure(x=x)[k] == pytest.approx(ballast[k, 2] / (2.6 * 0.30), rel=1e-12)


#: A bogie standing on four 100 kN wheels (wheelbase 2 x 1.28 m, models.vehicle.BogieParameters.semi_wheelbase):
#: (rail line, X [m]) of each wheel. "plain": centred on the front tangent track (X = -6..0 m, two rails), 1.72 m
#: from the clamped rail ends; "crossing": the diverging route's leading wheelset on the nose 0.55 m behind its tip
#: and the trailing one on the diverging nose leg behind the wing rail's end, left wheels on the outer rail.
BOGIES = {
    "plain": (("div_left", -4.28), ("main_right", -4.28), ("div_left", -1.72), ("main_right", -1.72)),
    "crossing": (("div_left", 47.42), ("nose_main", 47.42), ("div_left", 49.98), ("nose_div", 49.98)),
}
#: Modes of the bogie's modal state: a few hundred, as a run's (up to 260 Hz).
BOGIE_MODES = 500


def bogie_load(model, case):
    """Generalised loads (n_dofs,) of the standing bogie `case` of :data:`BOGIES`: P down at each wheel's rail axis."""
    return sum(rail_point_matrix(model, line, x).T @ np.array([0.0, 0.0, -P, 0.0, 0.0, 0.0])
               for line, x in BOGIES[case])


@pytest.mark.parametrize("case", sorted(BOGIES))
def test_standing_bogie_balances_on_railpads_and_ballast(default_model, recovery, case):
    # full static FE solution under the four wheel loads
    x = sla.spsolve(default_model.stiffness.tocsc(), bogie_load(default_model, case))
    pads = recovery.railpad_forces(x=x)[:, 2].sum()
    ballast = recovery.ballast_forces(x=x)[:, 2].sum()
    clamps = recovery.clamp_reactions(x=x)[:, 2].sum()
    # Exact with the clamps of the rail ends; without them the pads and the ballast carry the wheel loads to within
    # 1 %: measured +0.59 % on plain track (the clamps 1.72 m from the trailing wheelset hold the rails down by
    # 0.59 % of the load; with the bogie 0.6 m nearer them they push up by 7.3 %), +0.81 % at the crossing (the
    # clamps 2.8 m behind the trailing wheelset). Gravity is not modelled: no dead weight in the ballast forces.
    assert abs((pads + clamps) / (4 * P) - 1.0) < 1e-9
    assert abs((ballast + clamps) / (4 * P) - 1.0) < 1e-9
    assert abs(pads / (4 * P) - 1.0) < 0.01
    assert abs(ballast / (4 * P) - 1.0) < 0.01


def test_standing_bogie_modal_state_balances_with_the_static_correction():
    modal = build_modal_model(BOGIE_MODES)
    model = modal.model
    rec = track_load_recovery(modal)
    cases = sorted(BOGIES)  # one sample per case
    wheels = [(i, line, x) for i, case in enumerate(cases) for line, x in BOGIES[case]]
    loads = RailLoads(len(cases), np.array([w[0] for w in wheels]), np.array([w[1] for w in wheels]),
                      np.array([w[2] for w in wheels]), np.zeros((len(wheels), 3)),
                      np.tile([0.0, 0.0, -P], (len(wheels), 1)))
    f = rail_load_vectors(model, loads)
    for i, case in enumerate(cases):
        assert np.allclose(f[:, [i]].toarray()[:, 0], bogie_load(model, case), rtol=0, atol=1e-9 * P)
    q = np.asarray(f.T @ modal.shapes) / modal.omega**2  # static modal states, Ω² q = Φᵀ f
    exact = sla.spsolve(model.stiffness.tocsc(), f.tocsc()).toarray().T  # (2, n_dofs)
    raw = track_load_history(rec, q)
    corrected = track_load_history(rec, q, loads, chunk=1)  # one sample per block: the envelopes are merged
    assert not raw.static_correction and corrected.static_correction
    # With the static correction (mode-acceleration form) a static modal state is the full FE solution, so the
    # balances of test_standing_bogie_balances_on_railpads_and_ballast hold (+0.59 %, +0.81 %); to round-off here.
    assert np.allclose(corrected.railpad, rec.railpad_forces(x=exact), rtol=0, atol=1e-9 * P)
    assert np.allclose(corrected.ballast, rec.ballast_forces(x=exact), rtol=0, atol=1e-9 * P)
    assert np.allclose(corrected.sleeper_moment, rec.sleeper_moments(x=exact), rtol=0, atol=1e-9 * P)
    for i in range(len(cases)):
        assert abs(corrected.railpad[i, :, 2].sum() / (4 * P) - 1.0) < 0.01
        assert abs(corrected.ballast[i, :, 2].sum() / (4 * P) - 1.0) < 0.01
    for line in ("main_right", "nose_main"):
        env = corrected.rail_moment[line]
        full = np.stack([rec.rail_section_forces(line, x=exact[i]).moment_vertical for i in range(len(cases))])
        assert np.allclose(env.maximum, full.max(axis=0), rtol=0, atol=1e-6 * P)
        assert np.allclose(env.minimum, full.min(axis=0), rtol=0, atol=1e-6 * P)
        nodes = np.arange(env.x.size)
        assert np.allclose(full[env.sample_of_maximum, nodes], env.maximum, rtol=0, atol=1e-6 * P)
        assert np.allclose(full[env.sample_of_minimum, nodes], env.minimum, rtol=0, atol=1e-6 * P)
    # Without it the 500 modes (up to 260 Hz) miss most of the rails' compression of their pads: the rail on its
    # pads moves in modes above 500 Hz. Measured (pads' sum, ballast's sum against the wheel loads): plain track
    # -83.1 %, +8.0 %; crossing -68.4 %, +6.8 % (2000 modes, up to 1220 Hz: -1.4 %, +0.6 % and -0.4 %, +0.8 %).
    # Measured bounds of the truncation, not a requirement:
    pads = raw.railpad[:, :, 2].sum(axis=1) / (4 * P) - 1.0
    ballast = raw.ballast[:, :, 2].sum(axis=1) / (4 * P) - 1.0
    assert np.all((pads > -0.90) & (pads < -0.60)), pads
    assert np.all((ballast > 0.0) & (ballast < 0.10)), ballast


def winkler_support(model, line="main_right", x=X_SLEEPER):
    """Seat stiffness k_seat [N/m], sleeper spacing a [m] and β [1/m] of the Winkler/Zimmermann beam equivalent to
    the model's plain track at station x of `line`, derived from the model's parameters.

    A rail seat is the pad (k_p [N/m]) in series with the bearer on the ballast. The bearer is rigid
    (``TrackParameters.rigid_sleepers``), of length L, on a Winkler bed of k_w per metre of its length [N/m²]; a
    force F on it at eccentricity e from its centre sinks it uniformly by F / (k_w L) and rolls it by
    F e / (k_w L³ / 12), so the seat goes down by F (1 + 12 e²/L²) / (k_w L):

        k_b = k_w L / (1 + 12 e² / L²),        k_seat = 1 / (1/k_p + 1/k_b),        k = k_seat / a,

    and β = (k / 4EI)^(1/4) with EI of the rail's vertical bending. For the plain 2.6 m bearer and the rail at
    e = 0.75 m, k_b = 0.9993 k_w L/2: the usual half-sleeper rule. (The other seat then rises by about as much; the
    other rail holds it down, which stiffens the loaded seat a little and which the smeared model leaves out.)
    Default model: k_p = 240 MN/m, k_w = 96.15 MN/m², k_b = 125.1 MN/m, k_seat = 82.2 MN/m, a = 0.6 m,
    k = 137 MN/m² per metre of rail, EI = 6.38 MN m², β = 1.522 1/m.
    """
    t, layout = model.track, model.layout
    k = int(np.argmin(np.abs(layout.sleeper_x - x)))
    lo, hi = layout.sleeper_extent
    L = hi[k] - lo[k]
    e = abs(float(layout.rail_line(line).y_at(x)) - 0.5 * (lo[k] + hi[k]))
    a = float(layout.sleeper_x[k + 1] - layout.sleeper_x[k])
    k_b = t.ballast_stiffness_vertical_per_length * L / (1.0 + 12.0 * e**2 / L**2)
    k_seat = 1.0 / (1.0 / t.pad_stiffness_vertical + 1.0 / k_b)
    sec = model.rail_sections[line]
    EI = float(sec.youngs_modulus[0] * sec.inertia_vertical[0])
    return k_seat, a, (k_seat / a / (4.0 * EI)) ** 0.25


def discrete_beam_on_seats(EI, kGA, k_seat, a, load, over_seat, bays=40, per_bay=2):
    """Moment under the load [N m] (sagging positive) and largest seat force [N] of a plane Timoshenko beam on point
    springs k_seat [N/m] every a [m], 2·bays bays long (long enough to be infinite: e^(-β·bays·a) ~ 1e-16), under
    a vertical load [N] over the middle seat or midway to the next one.

    Independent of turnout_fe: the two-node Timoshenko element of Przemieniecki (Theory of Matrix Structural
    Analysis, 1968, Eq. 5.116), per_bay elements per bay, a dense solve.
    """
    L = a / per_bay
    n = 2 * bays * per_bay + 1
    phi = 12.0 * EI / (kGA * L**2)
    ke = EI / ((1.0 + phi) * L**3) * np.array([[12, 6 * L, -12, 6 * L],
                                               [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
                                               [-12, -6 * L, 12, -6 * L],
                                               [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2]])
    K = np.zeros((2 * n, 2 * n))
    for e in range(n - 1):
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += ke
    seats = np.arange(0, n, per_bay)
    K[2 * seats, 2 * seats] += k_seat
    c = bays * per_bay + (0 if over_seat else per_bay // 2)
    f = np.zeros(2 * n)
    f[2 * c] = -load
    w = np.linalg.solve(K, f)
    # end moment on the element starting at the load node: minus the sagging moment there
    return -(ke @ w[2 * c:2 * c + 4])[1], float(np.max(-k_seat * w[2 * seats]))


def test_rail_seat_force_and_rail_moment_match_beam_on_elastic_foundation(default_model, recovery):
    k_seat, a, beta = winkler_support(default_model)
    # largest railpad force, load above a sleeper: Zimmermann's P β a / 2 = 45.7 kN (measured 47.2 kN, +3.4 %)
    x = static_state(default_model, "main_right", X_SLEEPER, [0, 0, -P, 0, 0, 0])
    pads = recovery.railpad_forces(x=x)[recovery.seats.line == "main_right", 2]
    assert pads.max() == pytest.approx(P * beta * a / 2, rel=0.10)
    over_sleeper = recovery.rail_section_forces("main_right", X_SLEEPER, x=x).moment_vertical[0]
    # load midway between sleepers: M = P / (4β) = 16.4 kN m (measured 16.9 kN m, +2.8 %)
    x = static_state(default_model, "main_right", X_MIDSPAN, [0, 0, -P, 0, 0, 0])
    rs = recovery.rail_section_forces("main_right", x=x)
    i = int(np.argmin(np.abs(rs.x - X_MIDSPAN)))
    assert rs.moment_vertical[i] == pytest.approx(P / (4 * beta), rel=0.10)
    assert rs.moment_vertical.argmax() == i
    # the same node from the element ending there (independent end-force formula): continuity of the moment
    left = recovery.rail_section_forces("main_right", X_MIDSPAN - 1e-9, x=x)
    assert left.element[0] == rs.element[i] - 1
    assert left.moment_vertical[0] == pytest.approx(rs.moment_vertical[i], rel=1e-6)
    # the shear jumps by the load across the node: V = dM/ds is -P/2 to the right, +P/2 to the left (symmetry)
    assert rs.shear_vertical[i] - left.shear_vertical[0] == pytest.approx(-P, rel=1e-6)
    midspan_pad = recovery.railpad_forces(x=x)[recovery.seats.line == "main_right", 2].max()
    # Over a sleeper the moment is 13.0 kN m, 20.9 % below P / (4β): outside the 10 %, and not the pad's
    # rotational restraint (a model with 0.01 m instead of 0.15 m long pads gives -19.9 %). It is the discrete
    # support: the seat's reaction acts right under the load, which the smeared foundation spreads over the bay.
    # The independent Timoshenko beam on discrete seat springs of the same k_seat gives 13.2 kN m over the seat and
    # 17.6 kN m midway (Euler-Bernoulli: 14.0 and 17.8); the FE model is within 4 % of it everywhere (measured:
    # moment over the seat -1.8 %, midway -3.9 %, largest pad force -2.2 % and -2.5 %), the rest being the bearer's
    # coupling to the other rail and the clamped rail ends 3 m away, which the plane beam leaves out.
    assert over_sleeper == pytest.approx(P / (4 * beta), rel=0.25)
    sec = default_model.rail_sections["main_right"]
    EI = float(sec.youngs_modulus[0] * sec.inertia_vertical[0])
    kGA = float(sec.shear_coefficient_vertical[0] * sec.shear_modulus[0] * sec.area[0])
    for fe_moment, fe_pad, over_seat in ((over_sleeper, pads.max(), True), (rs.moment_vertical[i], midspan_pad, False)):
        moment, seat_force = discrete_beam_on_seats(EI, kGA, k_seat, a, P, over_seat)
        assert fe_moment == pytest.approx(moment, rel=0.05)
        assert fe_pad == pytest.approx(seat_force, rel=0.05)


def test_bearer_moment_free_body_matches_elastic_bearer_elements():
    # elastic bearers: the centre node's moment from the bearer's own element stiffness is the free-body value
    model = build_model(track=TrackParameters(rigid_sleepers=False))
    rec = track_load_recovery(model)
    x = static_state(model, "main_right", X_SLEEPER, [0, 0, -P, 0, 0, 0])
    k = int(np.argmin(np.abs(rec.sleeper_x - X_SLEEPER)))
    moments = rec.sleeper_moments(x=x)
    centre = np.flatnonzero((rec.sections.sleeper == k) & (rec.sections.kind == "centre"))[0]
    dm = model.dofs
    nodes = np.flatnonzero((dm.node_owner == "sleeper") & (dm.node_index == k))
    j = int(np.argmin(np.abs(dm.node_xyz[nodes, 1])))  # centre node at Y = 0
    u = dm.transformation @ x
    p1, p2 = dm.node_xyz[nodes[j]], dm.node_xyz[nodes[j + 1]]
    t = model.track
    K, _ = timoshenko_beam_local_batch(np.array([np.linalg.norm(p2 - p1)]), t.bearer)
    # the ballast under the element is a load on it: its end forces are (K_beam + K_foundation) u_e
    Kw = winkler_foundation_batch(p1[None], p2[None], t.bearer, [t.ballast_stiffness_horizontal_per_length,
                                  t.ballast_stiffness_horizontal_per_length, t.ballast_stiffness_vertical_per_length],
                                  [0.0, 0.0, -t.bearer_height / 2])[0]
    ue = np.concatenate([u[6 * nodes[j]:6 * nodes[j] + 6], u[6 * nodes[j + 1]:6 * nodes[j + 1] + 6]])
    lam = element_transformation(beam_frame(p1, p2))
    f = K[0] @ lam @ ue + lam @ Kw @ ue
    # moment at node 1 of the element starting at the centre: m1 about local y, sagging positive
    assert moments[centre] == pytest.approx(f[4], rel=1e-6)


def test_rigid_bearer_moments_match_closed_form(recovery, default_model):
    # rigid bearer on a uniform Winkler bed: the pressure is linear, q(y) = F/L + 12 F e y / L³ (F and e the
    # resultant and eccentricity of the pad loads), and the moment at a section is that of the pad loads and the
    # pressure on the low-Y side; the pad is two load lines at ±0.075 m across the rail (its corner rows)
    x = static_state(default_model, "main_right", X_SLEEPER, [0, 0, -P, 0, 0, 0])
    k = int(np.argmin(np.abs(recovery.sleeper_x - X_SLEEPER)))
    seats = np.flatnonzero(recovery.seats.sleeper == k)
    Fz = recovery.railpad_forces(x=x)[seats, 2]
    ys = recovery.seats.xyz[seats, 1]
    L = 2.6
    F, e = Fz.sum(), (Fz * ys).sum() / Fz.sum()
    c0, c1 = F / L, 12.0 * F * e / L**3

    def closed_form(yc):
        h = L / 2
        # ∫_{-h}^{yc} (c0 + c1 y)(yc - y) dy
        ballast = c0 * (yc + h) ** 2 / 2 + c1 * (yc * (yc**2 - h**2) / 2 - (yc**3 + h**3) / 3)
        pads = sum(fz / 2 * max(yc - (y + s), 0.0) for fz, y in zip(Fz, ys) for s in (-0.075, 0.075))
        return ballast - pads

    sel = np.flatnonzero(recovery.sections.sleeper == k)
    got = recovery.sleeper_moments(x=x)[sel]
    want = np.array([closed_form(y) for y in recovery.sections.y[sel]])
    # measured: seat 5.11 kN m, centre -2.35 kN m, unloaded seat -1.40 kN m; the remainder is the pads' and the
    # ballast's horizontal forces and the bearer's roll coupling, which the closed form leaves out
    assert np.allclose(got, want, rtol=0.02, atol=0.01 * np.abs(want).max())


def test_modal_static_state_recovers_loads_without_static_correction():
    # 200 modes (to 174 Hz), the largest set cached for the current model; the 500-mode set was not in the shared cache
    modal = build_modal_model(N_MODES)
    G = rail_point_matrix(modal.model, "main_right", X_SLEEPER)
    f = G.T @ np.array([0, 0, -P, 0, 0, 0.0])
    x_exact = sla.spsolve(modal.model.stiffness.tocsc(), f)
    errors = {}
    for n in (N_MODES // 2, N_MODES):
        m = modal.truncated(n)
        rec = track_load_recovery(m)
        q = (m.shapes.T @ f) / m.omega**2  # modal static state q = Ψᵀ f / ω²
        pads = rec.railpad_forces(q=q[None, :])[0]
        # the projected operators equal the dof operators applied to x = Φ q
        assert np.allclose(rec.railpad_forces(x=m.shapes @ q), pads, rtol=1e-9, atol=1e-9 * P)
        ballast = rec.ballast_forces(q=q)
        clamps = rec.clamp_reactions(q=q)
        on = rec.seats.line == "main_right"
        exact = rec.railpad_forces(x=x_exact)[on, 2].max()
        errors[n] = ((pads[on, 2].sum() + clamps[rec.clamp_line == "main_right", 2].sum()) / P - 1.0,
                     (ballast[:, 2].sum() + clamps[:, 2].sum()) / P - 1.0, pads[on, 2].max() / exact - 1.0)
    # Without the static correction the modal static state x = Φ Ω⁻² Φᵀ f balances K x = M Φ Φᵀ f, not f: the
    # modes see the load as its mass-weighted projection, spread over rails and the heavy bearers, so part of it
    # reaches the ballast without passing the pads, and the rail's local deflection on the pads (modes above
    # 174 Hz) is missing. Measured (pads of the loaded rail + its clamps, all ballast + clamps, largest pad force
    # against the exact state): 100 modes -79.2 %, +31.8 %, -92.6 %; 200 modes -82.6 %, +9.6 %, -83.2 %. The
    # ballast balance and the largest pad force converge; the pads' sum does not yet (it needs the local modes).
    for n in errors:
        assert all(abs(e) > 0.05 for e in errors[n]), errors
    assert abs(errors[N_MODES][1]) < abs(errors[N_MODES // 2][1]), errors
    assert abs(errors[N_MODES][2]) < abs(errors[N_MODES // 2][2]), errors


def test_envelope_and_histories(default_model, recovery):
    # two samples: the load above sleeper 5 and midway to sleeper 6
    x = np.stack([static_state(default_model, "main_right", X, [0, 0, -P, 0, 0, 0]) for X in (X_SLEEPER, X_MIDSPAN)])
    pads = recovery.railpad_forces(x=x)
    env = envelope(pads[..., 2], recovery.seats.xyz[:, 0])
    assert np.array_equal(env.maximum, np.maximum(pads[0, :, 2], pads[1, :, 2]))
    assert np.array_equal(env.sample_of_minimum, np.argmin(pads[..., 2], axis=0))
    h = recovery.sleeper_histories([5, 6], x=x)
    assert np.allclose(h["railpad"], pads[:, h["seat"]], rtol=1e-12, atol=1e-9)
    assert np.allclose(h["moment"], recovery.sleeper_moments(x=x)[:, h["section"]], rtol=1e-12, atol=1e-9)
    assert np.allclose(h["pressure"], recovery.ballast_pressure(x=x)[:, [5, 6]], rtol=1e-12)
    seat = recovery.seats.index(5, "main_right")
    assert pads[0, seat, 2] > pads[1, seat, 2]  # the sleeper under the load carries more than with the load beside


def test_bad_input(default_model, recovery):
    with pytest.raises(ValueError, match="bearing_width"):
        track_load_recovery(default_model, bearing_width=0.0)
    with pytest.raises(ValueError, match="ModalModel"):
        recovery.railpad_forces(q=np.zeros(10))
    with pytest.raises(ValueError, match="x must be"):
        recovery.ballast_forces(x=np.zeros(5))
    with pytest.raises(ValueError, match="give the state"):
        recovery.clamp_reactions()
    with pytest.raises(ValueError, match="spans"):
        recovery.rail_section_forces("main_left", -3.0, x=np.zeros(default_model.n_dofs))
    with pytest.raises(ValueError, match="no seat"):
        recovery.seats.index(0, "nose_main")
    one = dict(sample=np.array([0]), line=np.array(["main_right"]), x=np.array([-3.0]), offset=np.zeros((1, 3)),
               force=np.array([[0.0, 0.0, -P]]))
    with pytest.raises(ValueError, match="expected shapes"):
        RailLoads(1, **{**one, "force": np.zeros((1, 2))})
    with pytest.raises(ValueError, match="sample indices must be in 0..0"):
        RailLoads(1, **{**one, "sample": np.array([1])})
    with pytest.raises(ValueError, match="force must be finite"):
        RailLoads(1, **{**one, "force": np.array([[0.0, 0.0, np.nan]])})
    with pytest.raises(ValueError, match="spans"):
        rail_load_vectors(default_model, RailLoads(1, **{**one, "x": np.array([-7.0])}))
    with pytest.raises(ValueError, match="built from the run's ModalModel"):
        track_load_history(recovery, np.zeros((1, 10)))
