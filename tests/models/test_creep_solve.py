"""The creep solve against a hold track's velocity compliance (models.wheel_rail.WheelRailContact._creep_with_rail_yield).

Reference: the fixed point it must reach, s = s_free + C f(s) (creepages s of all points, rail velocity compliance
C along the contact planes, FASTSIM forces f), solved independently by scipy.optimize.root (MINPACK's hybrid Powell
method) on contact.fastsim, the checked public FASTSIM. The strongly coupled, partly sliding case is the switch
panel's with 500 modes: loop gains of order 1 to 7 and creep forces near saturation, where steps on the linear
law's slope alone left forces up to 27 N off after 8 FASTSIM calls.
"""
import numpy as np
import pytest
from scipy.optimize import root

from contact import fastsim
from contact.kalker import kalker_kernel
from contact.route_tables import route_tables
from models.scenario import ContactParameters
from models.track import RigidTrack
from models.wheel_rail import CREEP_TOLERANCE, WheelRailContact
from turnout_fe.layout import TurnoutLayout

LINES = ("div_left", "main_right", "div_right", "nose_main", "nose_div", "check_div")


@pytest.fixture(scope="module")
def law():
    return WheelRailContact(TurnoutLayout(), route_tables("diverging"), RigidTrack(LINES), ContactParameters())


def _problem(gain, creepage, seed=3):
    """Three loaded points (tread and flange of the left wheel, tread of the right one) on rails whose 20
    modes give the points' own loop gains C K of about ``gain``; creepages of size ``creepage``."""
    rng = np.random.default_rng(seed)
    n, m = 3, 20
    gamma = np.array([0.03, 1.05, 0.03])  # contact angles [rad]: tread, flange, tread
    sigma = np.array([1.0, 1.0, -1.0])
    n_y, n_z = -sigma * np.sin(gamma), np.cos(gamma)
    rows = rng.normal(size=(n, 3, m))
    rows[1] = 0.8 * rows[0] + 0.2 * rows[1]  # tread and flange of one wheel, centimetres apart on one rail
    a, b = np.array([6.5e-3, 3.0e-3, 6.0e-3]), np.array([4.5e-3, 5.0e-3, 4.8e-3])
    N = np.array([55e3, 40e3, 60e3])
    C11, C22, C23, _ = kalker_kernel(a / b, 0.28)
    V = np.full(n, 16.67)
    turn_p = np.exp(1j * np.array([0.02, 0.02, 0.02]))
    tp = np.ones(n)
    xi = creepage * np.array([1.0, -2.0, 0.5])
    eta = creepage * np.array([0.5, 3.0, -1.0])
    phi = np.array([0.3, -1.9, -0.3])  # [1/m]
    # scale the modal velocity compliance so that the tread point's own loop gain is `gain`
    shear = 8.0e10 * a[0] * b[0]
    c_v = np.full(m, 1.0)
    own = shear * C22[0] * np.sum((rows[0, 1] * n_z[0] - rows[0, 2] * n_y[0]) ** 2 * c_v) / V[0]
    c_v *= gain / own
    return rows, turn_p, tp, n_y, n_z, V, xi, eta, phi, a, b, N, C11, C22, C23, c_v


def _reference(law, args):
    """Fixed point s = s_free + C f(s) by scipy's root finder on the public FASTSIM."""
    rows, turn_p, tp, n_y, n_z, V, xi, eta, phi, a, b, N, C11, C22, C23, c_v = args
    c = law.contact
    e_x = np.stack([tp * turn_p.real, tp * turn_p.imag, 0 * tp], axis=1)
    e_y = np.stack([-tp * n_z * turn_p.imag, tp * n_z * turn_p.real, -tp * n_y], axis=1)
    r = np.concatenate([np.einsum("nim,ni->nm", rows, e_x), np.einsum("nim,ni->nm", rows, e_y)])
    C = (r * c_v) @ r.T / np.concatenate([V, V])[:, None]
    s_free = np.concatenate([xi, eta])
    n = V.size

    def forces(s):
        out = fastsim(a, b, N, s[:n], s[n:], phi, mu=c.mu, G=c.shear_modulus, nu=c.poisson_ratio,
                      n_grid=c.fastsim_grid)
        return np.concatenate([out.F_x, out.F_y])

    def residual(s):
        return s - s_free - C @ forces(s)

    sol = root(residual, s_free, method="hybr", options={"xtol": 1e-13})
    # creepage residual 1e-12: below 1e-4 N of force at the contacts' creep stiffness G a b C_ij (< 1e8 N)
    assert np.abs(residual(sol.x)).max() < 1e-12, sol.message
    return forces(sol.x), sol.x


@pytest.mark.parametrize("gain, creepage", [(0.5, 2e-4), (2.0, 1e-3), (7.0, 3e-3)])
def test_creep_forces_reach_the_coupled_fixed_point(law, gain, creepage):
    args = _problem(gain, creepage)
    f_ref, s_ref = _reference(law, args)
    law.creep_unconverged = law.creep_iterations = law.creep_solves = 0
    Fx, Fy, _, xi, eta = law._creep_with_rail_yield(*args)
    assert law.creep_unconverged == 0  # converged within CREEP_MAX_ITERATIONS FASTSIM calls
    # within twice the tolerance: the stop bounds the next step's change by the linear law's slope
    np.testing.assert_allclose(np.concatenate([Fx, Fy]), f_ref, rtol=0, atol=2 * CREEP_TOLERANCE)
    # the problem is not trivial: the rail's yield changes the forces by far more than the tolerance
    free = fastsim(*args[9:12], args[6], args[7], args[8], mu=law.contact.mu, G=law.contact.shear_modulus,
                   nu=law.contact.poisson_ratio, n_grid=law.contact.fastsim_grid)
    assert np.abs(np.concatenate([free.F_x, free.F_y]) - f_ref).max() > 100 * CREEP_TOLERANCE
