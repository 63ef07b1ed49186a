"""Tests of turnout_fe.hold: exact ZOH/FOH/SOH maps of q' = lambda q + beta g(t).

References used below:
* closed-form solutions of the SDOF equation m (x'' + 2 zeta omega x' + omega^2 x) = F(t) for polynomial and
  sinusoidal loads (particular + homogeneous solution, derived in the helpers);
* scipy.linalg.expm of the augmented real system [x, x', load polynomial states] (exact one-step map);
* the Taylor series of phi_1..phi_3 summed in exact rational arithmetic (fractions.Fraction).
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from scipy.linalg import expm

from turnout_fe.foss import FossModalSystem
from turnout_fe.hold import SERIES_RADIUS, HoldPropagator, phi_functions

OMEGA = 2.0 * np.pi * 100.0  # [rad/s]
MASS = 1.0  # [kg]
ZETAS = (0.5, 0.01)
#: Steps [s] with |z| = omega h = 0.063 (series branch of phi) and 1.9 (closed-form branch).
STEPS = (1.0e-4, 3.0e-3)


def sdof(zeta: float) -> FossModalSystem:
    return FossModalSystem(omega0=np.array([OMEGA]), zeta=zeta, modal_mass=MASS)


def polynomial_response(zeta, coeffs, x0, v0, t):
    """Exact x(t), x'(t) of x'' + 2 zeta w x' + w^2 x = (c0 + c1 t + c2 t^2)/m.

    Particular solution x_p = A + B t + C t^2 from matching powers of t:
    w^2 C = c2/m, w^2 B + 4 zeta w C = c1/m, w^2 A + 2 zeta w B + 2 C = c0/m; the homogeneous part
    e^{-zeta w t}(D1 cos wd t + D2 sin wd t) matches x(0) = x0, x'(0) = v0.
    """
    w = OMEGA
    c0, c1, c2 = (np.append(coeffs, [0.0, 0.0, 0.0])[:3]) / MASS
    cc = c2 / w**2
    bb = (c1 - 4.0 * zeta * w * cc) / w**2
    aa = (c0 - 2.0 * zeta * w * bb - 2.0 * cc) / w**2
    wd = w * math.sqrt(1.0 - zeta**2)
    d1 = x0 - aa
    d2 = (v0 - bb + zeta * w * d1) / wd
    decay = np.exp(-zeta * w * t)
    cos, sin = np.cos(wd * t), np.sin(wd * t)
    x = aa + bb * t + cc * t**2 + decay * (d1 * cos + d2 * sin)
    v = bb + 2.0 * cc * t + decay * ((-zeta * w * d1 + wd * d2) * cos + (-zeta * w * d2 - wd * d1) * sin)
    return x, v


def sine_response(zeta, load_omega, t):
    """Exact x(t) of x'' + 2 zeta w x' + w^2 x = sin(W t)/m from rest.

    Particular part Im[X e^{iWt}] with X = 1/(m (w^2 - W^2 + 2 i zeta w W)); homogeneous part cancels it at t = 0.
    """
    w = OMEGA
    amp = 1.0 / (MASS * (w**2 - load_omega**2 + 2j * zeta * w * load_omega))
    xp0, vp0 = amp.imag, (1j * load_omega * amp).imag
    wd = w * math.sqrt(1.0 - zeta**2)
    d1 = -xp0
    d2 = (-vp0 + zeta * w * d1) / wd
    return (amp * np.exp(1j * load_omega * t)).imag + np.exp(-zeta * w * t) * (
        d1 * np.cos(wd * t) + d2 * np.sin(wd * t)
    )


def simulate(system, prop, load, times, x0=0.0, v0=0.0, soh_history=True):
    """March prop over the grid ``times`` with loads sampled from ``load``; returns real x, x' at the grid.

    With ``soh_history`` the first SOH step gets the sample at t_0 - h_0 (the load exists before t_0), otherwise it
    receives g_prev = None and falls back to FOH.
    """
    q = system.complex_state([x0], [v0])
    g = load(times)
    xs, vs = [system.modal_displacement(q)[0]], [system.modal_velocity(q)[0]]
    g_prev = np.array([load(times[0] - (times[1] - times[0]))]) if soh_history else None
    h_prev = None
    for k in range(times.size - 1):
        h = times[k + 1] - times[k]
        q = prop.step(q, g_prev, np.array([g[k]]), np.array([g[k + 1]]), h, h_prev)
        g_prev, h_prev = np.array([g[k]]), h
        xs.append(system.modal_displacement(q)[0])
        vs.append(system.modal_velocity(q)[0])
    return np.array(xs), np.array(vs)


def relative_error(num, ref):
    return np.max(np.abs(num - ref)) / np.max(np.abs(ref))


# --- phi functions -------------------------------------------------------------------------------------------


def exact_phi(z: complex, n_terms: int = 60):
    """phi_1..phi_3 at the binary value z from sum_k z^k/(k+3)! in exact rational arithmetic.

    The truncation after 60 terms is below 3^60/63! ~ 1e-59 for |z| <= 3; the only rounding is the final float().
    """
    zr, zi = Fraction(z.real), Fraction(z.imag)
    term_r, term_i = Fraction(1, 6), Fraction(0)
    sum_r, sum_i = Fraction(0), Fraction(0)
    for k in range(n_terms):
        sum_r += term_r
        sum_i += term_i
        term_r, term_i = (term_r * zr - term_i * zi) / (k + 4), (term_r * zi + term_i * zr) / (k + 4)
    phi3 = (sum_r, sum_i)
    phi2 = (Fraction(1, 2) + zr * phi3[0] - zi * phi3[1], zr * phi3[1] + zi * phi3[0])
    phi1 = (1 + zr * phi2[0] - zi * phi2[1], zr * phi2[1] + zi * phi2[0])
    return [complex(float(p[0]), float(p[1])) for p in (phi1, phi2, phi3)]


# Directions: real axis both ways, imaginary axis and the damped eigenvalue directions of zeta = 0.5 and 0.01.
ANGLES = np.concatenate([np.linspace(0.0, 2.0 * np.pi, 13)[:-1], np.pi - np.arccos([0.5, 0.01])])


@pytest.mark.parametrize("radius", [1e-6, 0.07, 0.5, 0.999, 1.001, 1.5, 3.0])
def test_phi_relative_error_against_exact_series(radius):
    z = radius * np.exp(1j * ANGLES)
    phis = phi_functions(z)
    worst = 0.0
    for i, zi in enumerate(z):
        for phi, ref in zip(phis, exact_phi(complex(zi))):
            worst = max(worst, abs(phi[i] - ref) / abs(ref))
    assert worst <= 1e-14, f"radius {radius}: worst relative error {worst:.2e}"


def test_phi_continuous_across_series_switch():
    """Rings 1e-15 inside and outside |z| = SERIES_RADIUS use different branches and must agree to 1e-14."""
    inner = SERIES_RADIUS * (1.0 - 1e-15) * np.exp(1j * ANGLES)
    outer = SERIES_RADIUS * (1.0 + 1e-15) * np.exp(1j * ANGLES)
    # The test is only meaningful if the two rings straddle the switch after rounding of |z|.
    assert np.all(np.abs(inner) < SERIES_RADIUS) and np.all(np.abs(outer) >= SERIES_RADIUS)
    for p_in, p_out in zip(phi_functions(inner), phi_functions(outer)):
        assert np.max(np.abs(p_in - p_out) / np.abs(p_out)) <= 1e-14


def test_phi_at_zero_and_shape():
    phi1, phi2, phi3 = phi_functions(np.zeros((2, 3)))
    assert phi1.shape == (2, 3)
    np.testing.assert_array_equal(phi1, 1.0)
    np.testing.assert_array_equal(phi2, 0.5)
    np.testing.assert_allclose(phi3, 1.0 / 6.0, rtol=1e-16)


# --- exactness for polynomial loads (SDOF closed forms) ------------------------------------------------------------


@pytest.mark.parametrize("h", STEPS)
@pytest.mark.parametrize("zeta", ZETAS)
@pytest.mark.parametrize("order, coeffs, x0, v0", [
    ("zoh", [2.5e3], 1e-4, -0.2),
    ("foh", [1.0e3, 4.0e4], 2e-4, 0.1),  # the ramp rises by 40 kN over the run
    ("soh", [1.0e3, -2.0e4, 6.0e4], -1e-4, 0.3),
])
def test_hold_exact_for_polynomial_load_of_its_order(order, coeffs, x0, v0, zeta, h):
    """ZOH is exact for a constant load, FOH for a ramp, SOH for a quadratic; `coeffs` [N] are those of the
    powers of t / (the run's duration)."""
    system = sdof(zeta)
    span = 400 * h
    coeffs = [c / span**p for p, c in enumerate(coeffs)]
    times = np.arange(401) * h
    x, v = simulate(system, system.hold_propagator(order), np.polynomial.Polynomial(coeffs), times, x0, v0)
    x_ref, v_ref = polynomial_response(zeta, coeffs, x0, v0, times)
    assert relative_error(x, x_ref) <= 1e-10
    assert relative_error(v, v_ref) <= 1e-10


@pytest.mark.parametrize("zeta", ZETAS)
def test_soh_exact_for_quadratic_load_with_variable_steps(zeta):
    system = sdof(zeta)
    rng = np.random.default_rng(7)
    # Steps between 0.2 and 12 times 2e-4 s: h/h_prev spans about 1/40 .. 40 and |z| = omega h covers both
    # branches of phi (0.025 .. 1.5).
    steps = 2e-4 * rng.uniform(0.2, 12.0, size=300)
    times = np.concatenate([[0.0], np.cumsum(steps)])
    span = times[-1]
    coeffs = np.array([-5.0e2, 3.0e4 / span, -8.0e4 / span**2])
    load = np.polynomial.Polynomial(coeffs)
    x, v = simulate(system, system.hold_propagator("soh"), load, times, soh_history=False)
    # The first step has no earlier sample and falls back to FOH, which is not exact for a quadratic load; from
    # t_1 on every step is SOH, so compare with the exact solution restarted from the computed state at t_1
    # (the load re-expanded about t_1).
    t1 = times[1]
    shifted = [load(t1), load.deriv()(t1), coeffs[2]]
    x_tail, v_tail = polynomial_response(zeta, shifted, x[1], v[1], times[1:] - t1)
    assert relative_error(x[1:], x_tail) <= 1e-10
    assert relative_error(v[1:], v_tail) <= 1e-10
    # The FOH start-up step leaves an error against the exact solution from rest, so the fallback is not SOH.
    x_ref, _ = polynomial_response(zeta, coeffs, 0.0, 0.0, times)
    assert relative_error(x, x_ref) > 1e-9


def test_soh_without_previous_sample_is_foh():
    system = sdof(0.5)
    soh, foh = system.hold_propagator("soh"), system.hold_propagator("foh")
    q = np.array([0.3 - 0.7j])
    args = (np.array([2.0]), np.array([-1.5]), 2e-4)
    np.testing.assert_array_equal(soh.step(q, None, *args), foh.step(q, None, *args))
    # With a previous sample the SOH load response differs from FOH (by a sizeable fraction of it).
    zero = np.zeros(1, dtype=complex)
    soh_load, foh_load = soh.step(zero, np.array([9.0]), *args), foh.step(zero, None, *args)
    assert abs(soh_load[0] - foh_load[0]) > 0.1 * abs(foh_load[0])


# --- convergence orders on a smooth load -------------------------------------------------------------------------


@pytest.mark.parametrize("order, expected", [("zoh", 1.0), ("foh", 2.0), ("soh", 3.0)])
@pytest.mark.parametrize("zeta", ZETAS)
def test_convergence_order_on_sine_load(zeta, order, expected):
    system = sdof(zeta)
    load_omega = 2.0 * np.pi * 70.0
    end = 0.05
    steps, errors = [], []
    for n in (50, 100, 200, 400, 800):
        times = np.linspace(0.0, end, n + 1)
        x, _ = simulate(system, system.hold_propagator(order), lambda t: np.sin(load_omega * t), times,
                        soh_history=False)
        steps.append(end / n)
        errors.append(relative_error(x, sine_response(zeta, load_omega, times)))
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(slope - expected) <= 0.1, f"{order}, zeta={zeta}: slope {slope:.3f}, errors {errors}"


# --- one-step map against expm of the augmented real system ------------------------------------------------------


def expm_one_step(zeta, h, h_prev):
    """Real one-step map from scipy.linalg.expm, in the scaled variables used by ``propagator_one_step``.

    Dimensionless time theta = omega t and states y = [x, x'/w, g/(m w^2), g'/(m w^3), g''/(m w^4)]:
    dy/dtheta = [y1, -y0 - 2 zeta y1 + y2, y3, y4, 0]. The load polynomial g(t_k + s) = g_k + c1 s + c2 s^2 through
    the samples at s = -h_prev, 0, h is found with a Vandermonde solve, g'(t_k) = c1, g''(t_k) = 2 c2.
    Returns the homogeneous 2x2 map and the 2x3 map of the samples (g_prev, g_k, g_next) scaled by 1/(m w^2).
    """
    a = np.zeros((5, 5))
    a[0, 1] = 1.0
    a[1, :3] = [-1.0, -2.0 * zeta, 1.0]
    a[2, 3] = a[3, 4] = 1.0
    phi = expm(a * OMEGA * h)
    nodes = np.array([-h_prev, 0.0, h])
    to_coeffs = np.linalg.solve(np.vander(nodes, 3, increasing=True), np.eye(3))
    to_states = np.diag([1.0, 1.0 / OMEGA, 2.0 / OMEGA**2]) @ to_coeffs
    return phi[:2, :2], phi[:2, 2:] @ to_states


def propagator_one_step(system, weights):
    """The same real maps built from the complex weights: x = 2 Re q, x' = 2 Re(lambda q), scaled as above."""
    lam = system.eigenvalues[0]
    homogeneous = np.empty((2, 2))
    for col, (x0, v0) in enumerate([(1.0, 0.0), (0.0, OMEGA)]):
        q1 = weights.transition * system.complex_state([x0], [v0])
        homogeneous[:, col] = [2.0 * q1.real[0], 2.0 * (lam * q1).real[0] / OMEGA]
    zero = np.zeros(1, dtype=complex)
    samples = [zero if weights.previous is None else weights.previous, weights.current, weights.next]
    load = np.array([[2.0 * w.real[0], 2.0 * (lam * w).real[0] / OMEGA] for w in samples]).T * MASS * OMEGA**2
    return homogeneous, load


@pytest.mark.parametrize("h", STEPS)
@pytest.mark.parametrize("zeta", ZETAS)
@pytest.mark.parametrize("order, step_ratio", [("zoh", 1.0), ("foh", 1.0), ("soh", 1.0), ("soh", 0.3), ("soh", 4.0)])
def test_one_step_map_matches_expm_oracle(zeta, h, order, step_ratio):
    system = sdof(zeta)
    h_prev = h / step_ratio
    weights = system.hold_propagator(order).weights(h, h_prev)
    hom, load = propagator_one_step(system, weights)
    hom_ref, load_ref = expm_one_step(zeta, h, h_prev)
    if order == "zoh":
        load_ref = np.column_stack([np.zeros(2), load_ref @ [1.0, 1.0, 1.0], np.zeros(2)])
    elif order == "foh":
        # The line through g_k and g_{k+1}: same expm columns, with the samples at s = 0 and s = h only.
        a = np.zeros((4, 4))
        a[0, 1], a[1, :3], a[2, 3] = 1.0, [-1.0, -2.0 * zeta, 1.0], 1.0
        phi = expm(a * OMEGA * h)
        slope = np.array([[-1.0, 1.0]]) / (OMEGA * h)
        load_ref = np.column_stack([np.zeros(2), phi[:2, 2:] @ np.vstack([[1.0, 0.0], slope])])
    scale = max(np.max(np.abs(hom_ref)), np.max(np.abs(load_ref)))
    assert np.max(np.abs(hom - hom_ref)) <= 1e-12 * scale
    assert np.max(np.abs(load - load_ref)) <= 1e-12 * scale


# --- API: affine split, vectorisation, cache, validation -----------------------------------------------------------


def multi_mode_propagator(order):
    lam = np.array([-0.5 * 600 + 519.6j, -0.01 * 6000 + 5999.7j, 30j, -2.0 + 0.0j])
    beta = np.array([1 / 1039.2j, 1 / 11999.4j, 0.3 - 0.1j, 1.0])
    return HoldPropagator(lam, beta, order=order)


@pytest.mark.parametrize("order", ["zoh", "foh", "soh"])
def test_affine_step_and_vectorisation(order):
    prop = multi_mode_propagator(order)
    rng = np.random.default_rng(1)
    q = rng.normal(size=4) + 1j * rng.normal(size=4)
    g_prev, g_k, g_next = rng.normal(size=(3, 4))
    h, h_prev = 7e-4, 3e-4
    q_next = prop.step(q, g_prev, g_k, g_next, h, h_prev)
    q_free, w_next = prop.affine_step(q, g_prev, g_k, h, h_prev)
    np.testing.assert_allclose(q_free + w_next * g_next, q_next, rtol=1e-15, atol=1e-300)
    if order == "zoh":
        np.testing.assert_array_equal(w_next, 0.0)
    for n in range(4):
        single = HoldPropagator(prop.eigenvalues[n : n + 1], prop.load_gain[n : n + 1], order=order)
        ref = single.step(q[n : n + 1], g_prev[n : n + 1], g_k[n : n + 1], g_next[n : n + 1], h, h_prev)
        np.testing.assert_allclose(q_next[n], ref[0], rtol=1e-15)
    batch = prop.step(np.tile(q, (3, 1)), g_prev, np.tile(g_k, (3, 1)), g_next, h, h_prev)
    np.testing.assert_array_equal(batch, np.tile(q_next, (3, 1)))


def test_weights_are_cached_and_read_only():
    prop = multi_mode_propagator("soh")
    w = prop.weights(1e-4)
    assert prop.weights(1e-4) is w
    assert prop.weights(1e-4, 1e-4) is not w and prop.weights(2e-4) is not w
    np.testing.assert_array_equal(prop.weights(1e-4, 1e-4).next, w.next)
    with pytest.raises(ValueError):
        w.next[0] = 1.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"eigenvalues": np.ones((2, 2)), "load_gain": 1.0}, "1-D"),
        ({"eigenvalues": [], "load_gain": 1.0}, "1-D"),
        ({"eigenvalues": [-1.0 + 2j, -1.0], "load_gain": [1.0, 2.0, 3.0]}, "load_gain"),
        ({"eigenvalues": [np.nan], "load_gain": 1.0}, "finite"),
        ({"eigenvalues": [-1.0], "load_gain": 1.0, "order": "toh"}, "order"),
    ],
)
def test_constructor_rejects_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        HoldPropagator(**kwargs)


@pytest.mark.parametrize("h, h_prev, match", [(0.0, None, "h"), (-1e-4, None, "h"), (np.inf, None, "h"),
                                              (np.nan, None, "h"), (1e-4, 0.0, "h_prev"), (1e-4, -1.0, "h_prev")])
def test_bad_steps_rejected(h, h_prev, match):
    prop = multi_mode_propagator("soh")
    with pytest.raises(ValueError, match=match):
        prop.weights(h, h_prev)


def test_state_with_wrong_number_of_modes_rejected():
    prop = multi_mode_propagator("foh")
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\)"):
        prop.step(np.zeros(1, dtype=complex), None, np.zeros(4), np.zeros(4), 1e-4)


def test_bad_order_override_rejected():
    with pytest.raises(ValueError, match="order"):
        multi_mode_propagator("foh").weights(1e-4, order="second")
