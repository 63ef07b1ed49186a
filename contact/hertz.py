"""Hertz theory of the normal wheel-rail contact (Kassa & Nielsen 2009, Eq. 26).

Two bodies of the same linear-elastic material touch at a point; near that point
the gap between them is ``h(x, y) = A x**2 + B y**2``, where ``x`` is the rolling
direction, ``y`` the lateral direction and ``A``, ``B`` [1/m] are the half sums of
the principal relative curvatures in those directions. Under a normal force ``N``
the contact area is an ellipse with semi-axes ``a`` (along ``x``) and ``b`` (along
``y``), the pressure is semi-ellipsoidal with peak ``p0`` and the bodies approach
each other by ``delta``. Since ``delta`` grows as ``N**(2/3)`` the law can be
written ``N = C_H * delta**1.5`` with a constant ``C_H`` that depends on the
geometry only; the simulator tabulates ``C_H`` along the turnout.

References
----------
.. [1] K. L. Johnson, *Contact Mechanics*, Cambridge University Press, 1985,
       Section 4.2.
.. [2] S. P. Timoshenko, J. N. Goodier, *Theory of Elasticity*, 2nd ed.,
       McGraw-Hill, 1951 (pressure between two bodies in contact, general
       case; table of the coefficients m and n).
.. [3] B. C. Carlson, "Numerical computation of real or complex elliptic
       integrals", Numer. Algorithms 10 (1995) 13-26.
.. [4] E. G. Kassa, J. C. O. Nielsen, "Dynamic train-turnout interaction in an
       extended frequency range using a detailed model of track dynamics",
       J. Sound Vib. 320 (2009) 893-914, Eq. (26) and Section 7.
"""
from typing import NamedTuple

import numpy as np
from scipy.special import ellipkm1, elliprd

__all__ = [
    "HertzContact",
    "hertz_contact",
    "hertz_stiffness",
    "linearised_hertz_stiffness",
    "normal_force_hertz",
    "normal_force_hertz_kernel",
    "normal_force_linear",
    "normal_force_linear_kernel",
]

#: Iterations allowed for the axis-ratio equation; the Illinois iteration
#: below converges in far fewer (see :func:`_axis_ratio`).
_MAX_ITERATIONS = 60
#: Residual of ln(curvature ratio) accepted, in units of the rounding error of
#: its evaluation, which grows with |ln r| [-].
_TOLERANCE_ULPS = 8.0


class HertzContact(NamedTuple):
    """Hertz solution for an elliptic contact.

    Attributes
    ----------
    a : float or ndarray
        Semi-axis of the contact ellipse in the rolling direction x [m].
    b : float or ndarray
        Semi-axis of the contact ellipse in the lateral direction y [m].
    delta : float or ndarray
        Approach of distant points of the two bodies (normal deformation) [m].
    p0 : float or ndarray
        Peak contact pressure, ``3 N / (2 pi a b)`` [Pa].
    C_H : float or ndarray
        Hertz constant in ``N = C_H * delta**1.5`` [N/m^1.5].
    """

    a: np.ndarray
    b: np.ndarray
    delta: np.ndarray
    p0: np.ndarray
    C_H: np.ndarray


def _contact_modulus(E, nu):
    """Return E* = E / (2 (1 - nu**2)) for two bodies of one material [Pa]."""
    E = float(E)
    nu = float(nu)
    if not (np.isfinite(E) and E > 0.0):
        raise ValueError(f"Young's modulus E must be finite and > 0 Pa, got {E!r}")
    if not (np.isfinite(nu) and -1.0 < nu <= 0.5):
        raise ValueError(f"Poisson's ratio nu must lie in (-1, 0.5], got {nu!r}")
    return E / (2.0 * (1.0 - nu * nu))


def _curvatures(A, B):
    """Validate and broadcast the curvature sums A, B [1/m]."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    try:
        A, B = np.broadcast_arrays(A, B)
    except ValueError as err:
        raise ValueError(
            f"A and B must broadcast to one shape, got shapes {A.shape} and {B.shape}"
        ) from err
    for name, value in (("A", A), ("B", B)):
        if not np.all(np.isfinite(value) & (value > 0.0)):
            raise ValueError(
                f"curvature sum {name} must be finite and > 0 1/m everywhere, "
                f"got min {np.min(value)!r}"
            )
    return A, B


def _log_curvature_ratio(log_g):
    """ln(B_min/B_max) of the ellipse whose axis ratio is g = b_min/a_maj = exp(log_g).

    The Hertz relation B_max/B_min = ((a/b)**2 E - K) / (K - E) (Johnson
    1985, Sec. 4.2) is rewritten with D = (K - E)/m = R_D(0, 1 - m, 1)/3
    (Carlson's symmetric integral) as B_min/B_max = g**2 D / (K - D). Forming K - E from ellipk and
    ellipe would cancel digits as the ellipse becomes circular (m -> 0); R_D
    gives D without that cancellation. Likewise ``ellipkm1(p) = ellipk(1 - p)``
    takes p = 1 - m = g**2 directly, which keeps K accurate for slender
    ellipses where 1 - g**2 would round.
    """
    g2 = np.exp(2.0 * log_g)
    K = ellipkm1(g2)
    D = elliprd(0.0, g2, 1.0) / 3.0
    return 2.0 * log_g + np.log(D) - np.log(K - D)


def _axis_ratio(curvature_ratio):
    """Solve for the axis ratio g = b_min/a_maj in (0, 1] of a Hertz ellipse.

    Parameters
    ----------
    curvature_ratio : ndarray
        B_min/B_max in (0, 1] [-].

    Returns
    -------
    ndarray
        g with |ln g - ln g_exact| below about 1e-15.

    Notes
    -----
    For every ellipse g**2 <= B_min/B_max <= g, so ln g is bracketed by
    [ln r, ln(r)/2]. In logarithms the equation is almost linear (slope between
    1 and 2), so regula falsi with the Illinois modification converges
    superlinearly and the bracket keeps it safe.
    """
    log_r = np.log(curvature_ratio)
    tolerance = _TOLERANCE_ULPS * np.finfo(float).eps * (1.0 + np.abs(log_r))
    lo = log_r.copy()
    hi = 0.5 * log_r
    f_lo = _log_curvature_ratio(lo) - log_r
    f_hi = _log_curvature_ratio(hi) - log_r
    # The circular case (r = 1) starts with a zero-width bracket at ln g = 0.
    log_g = np.where(np.abs(f_lo) <= np.abs(f_hi), lo, hi)
    side = np.zeros(log_r.shape, dtype=int)
    for _ in range(_MAX_ITERATIONS):
        span = f_hi - f_lo
        open_ = (span > 0.0) & (hi - lo > tolerance)
        if not np.any(open_):
            break
        safe_span = np.where(open_, span, 1.0)
        trial = np.where(open_, hi - f_hi * (hi - lo) / safe_span, log_g)
        f_trial = _log_curvature_ratio(trial) - log_r
        log_g = trial
        done = np.abs(f_trial) <= tolerance
        above = (f_trial > 0.0) & open_ & ~done
        below = (f_trial < 0.0) & open_ & ~done
        # Illinois step: halve the stale end's residual when the same end is
        # kept twice, so that regula falsi does not stall on a convex function.
        f_lo = np.where(above & (side == 1), 0.5 * f_lo, f_lo)
        f_hi = np.where(below & (side == -1), 0.5 * f_hi, f_hi)
        hi = np.where(above, trial, hi)
        f_hi = np.where(above, f_trial, f_hi)
        lo = np.where(below, trial, lo)
        f_lo = np.where(below, f_trial, f_lo)
        side = np.where(above, 1, np.where(below, -1, side))
        lo = np.where(done, trial, lo)
        hi = np.where(done, trial, hi)
        f_lo = np.where(done, 0.0, f_lo)
        f_hi = np.where(done, 0.0, f_hi)
    return np.exp(log_g)


def _unit_load_solution(A, B, E_star):
    """Semi-axes, approach and peak pressure at N = 1 N for validated A, B.

    Returns a_x, b_y [m/N^(1/3)], delta [m/N^(2/3)] and p0 [Pa/N^(1/3)].
    """
    curv_min = np.minimum(A, B)
    curv_max = np.maximum(A, B)
    g = _axis_ratio(curv_min / curv_max)
    K = ellipkm1(g * g)
    D = elliprd(0.0, g * g, 1.0) / 3.0
    # Johnson (1985, Sec. 4.2) with (K - E)/e**2 = D: the major semi-axis lies
    # along the direction of the smaller curvature.
    a_major = np.cbrt(3.0 * D / (2.0 * np.pi * E_star * curv_min))
    b_minor = g * a_major
    p0 = 3.0 / (2.0 * np.pi * a_major * b_minor)
    delta = p0 * b_minor * K / E_star
    rolling_is_major = A <= B
    a_x = np.where(rolling_is_major, a_major, b_minor)
    b_y = np.where(rolling_is_major, b_minor, a_major)
    return a_x, b_y, delta, p0


def hertz_contact(A, B, normal_force, E=2.1e11, nu=0.3):
    """Solve the Hertz problem for two bodies of one elastic material.

    Parameters
    ----------
    A : float or array_like
        Half sum of the principal relative curvatures in the rolling
        direction x [1/m], > 0.
    B : float or array_like
        Half sum of the principal relative curvatures in the lateral
        direction y [1/m], > 0. ``A`` and ``B`` may be in either order; ``A == B``
        (circular contact) is allowed.
    normal_force : float or array_like
        Normal force N [N], >= 0. Broadcast against ``A`` and ``B``.
    E : float, optional
        Young's modulus of both bodies [Pa]. Default 210 GPa.
    nu : float, optional
        Poisson's ratio of both bodies [-], in (-1, 0.5]. Default 0.3.

    Returns
    -------
    HertzContact
        Semi-axes ``a`` (x) and ``b`` (y) [m], approach ``delta`` [m], peak
        pressure ``p0`` [Pa] and ``C_H`` [N/m^1.5]; arrays of the broadcast
        shape, or scalars for scalar input.

    Raises
    ------
    ValueError
        If A <= 0, B <= 0, N < 0, any input is not finite, E <= 0 or nu is
        outside (-1, 0.5].

    Notes
    -----
    With E* = E/(2(1 - nu**2)), g = b_min/a_maj and m = e**2 = 1 - g**2 the
    axis ratio solves B_max/B_min = (E(m)/g**2 - K(m)) / (K(m) - E(m)), and
    (Johnson 1985, Sec. 4.2; data sheet Section 6)

    .. math::

        a_{maj}^3 = \\frac{3 N (K - E)}{2 \\pi E^* e^2 B_{min}}, \\quad
        b_{min} = g\\, a_{maj}, \\quad
        p_0 = \\frac{3 N}{2 \\pi a b}, \\quad
        \\delta = \\frac{p_0 b_{min} K}{E^*}.

    ``K(m)`` and ``E(m)`` are the complete elliptic integrals with parameter
    m = e**2 (scipy's convention, not the modulus e). K is evaluated as
    ``ellipkm1(1 - m)`` and K - E as m R_D(0, 1 - m, 1)/3 (``elliprd``), which
    keep full precision for slender and for nearly circular ellipses alike.
    For A == B the result reduces to a = b = (3 N R / (4 E*))**(1/3) with
    R = 1/(2A) and delta = a**2/R.

    Examples
    --------
    Wheel of radius 0.46 m on a rail head of radius 0.30 m, 98.1 kN:

    >>> c = hertz_contact(1 / (2 * 0.46), 1 / (2 * 0.30), 98.1e3)
    >>> print(f"a = {c.a * 1e3:.2f} mm, b = {c.b * 1e3:.2f} mm")
    a = 7.12 mm, b = 5.35 mm
    """
    E_star = _contact_modulus(E, nu)
    A, B = _curvatures(A, B)
    N = np.asarray(normal_force, dtype=float)
    if not np.all(np.isfinite(N) & (N >= 0.0)):
        raise ValueError(
            f"normal_force must be finite and >= 0 N everywhere, got min {np.min(N)!r}"
        )
    try:
        A, B, N = np.broadcast_arrays(A, B, N)
    except ValueError as err:
        raise ValueError(
            f"normal_force of shape {N.shape} does not broadcast against A, B of "
            f"shape {A.shape}"
        ) from err
    a1, b1, delta1, p01 = _unit_load_solution(A, B, E_star)
    cube_root_N = np.cbrt(N)
    result = HertzContact(
        a=a1 * cube_root_N,
        b=b1 * cube_root_N,
        delta=delta1 * cube_root_N**2,
        p0=p01 * cube_root_N,
        C_H=delta1**-1.5,
    )
    return HertzContact(*(np.asarray(value)[()] for value in result))


def hertz_stiffness(A, B, E=2.1e11, nu=0.3):
    """Hertz constant C_H in N = C_H * delta**1.5, independent of the load.

    Parameters
    ----------
    A, B : float or array_like
        Half sums of the principal relative curvatures in the rolling and the
        lateral direction [1/m], > 0, broadcast together.
    E : float, optional
        Young's modulus of both bodies [Pa]. Default 210 GPa.
    nu : float, optional
        Poisson's ratio of both bodies [-], in (-1, 0.5]. Default 0.3.

    Returns
    -------
    float or ndarray
        C_H [N/m^1.5], of the broadcast shape of ``A`` and ``B``.

    Raises
    ------
    ValueError
        For non-positive or non-finite curvatures, or invalid E, nu.

    Notes
    -----
    Since delta is proportional to N**(2/3), C_H = delta(N = 1 N)**(-3/2); see
    :func:`hertz_contact` for delta.
    """
    E_star = _contact_modulus(E, nu)
    A, B = _curvatures(A, B)
    delta1 = _unit_load_solution(A, B, E_star)[2]
    return np.asarray(delta1**-1.5)[()]


def _check_positive(value, name, unit):
    """Raise ValueError unless the array `value` [`unit`] is finite and > 0 throughout."""
    if not np.all(np.isfinite(value) & (value > 0.0)):
        raise ValueError(f"{name} must be finite and > 0 {unit}, got min {np.min(value)!r}")


def _law_inputs(delta, stiffness, name, unit):
    """`delta` [m] and the `stiffness` [`unit`] called `name` of a unilateral contact law as float arrays, checked."""
    delta = np.asarray(delta, dtype=float)
    stiffness = np.asarray(stiffness, dtype=float)
    if not np.all(np.isfinite(delta)):
        raise ValueError("delta must be finite [m]; got nan or inf")
    _check_positive(stiffness, name, unit)
    return delta, stiffness


def normal_force_hertz(delta, C_H):
    """Unilateral Hertz law, Eq. (26): N = C_H * delta**1.5 for delta >= 0, else 0.

    Parameters
    ----------
    delta : float or array_like
        Normal deformation (approach) [m]; negative values mean separation.
    C_H : float or array_like
        Hertz constant [N/m^1.5], > 0, broadcast against ``delta``.

    Returns
    -------
    float or ndarray
        Normal force [N], >= 0.

    Raises
    ------
    ValueError
        If delta is not finite or C_H is not finite and > 0.
    """
    delta, C_H = _law_inputs(delta, C_H, "C_H", "N/m^1.5")
    return np.asarray(normal_force_hertz_kernel(delta, C_H))[()]


def normal_force_hertz_kernel(delta, C_H):
    """:func:`normal_force_hertz` without input checks (arrays that broadcast), the time-loop entry [N]."""
    compression = np.maximum(delta, 0.0)
    return C_H * compression * np.sqrt(compression)


def normal_force_linear(delta, k_H=1e9):
    """Linearised unilateral contact spring, N = k_H * delta for delta >= 0, else 0.

    Kassa & Nielsen (2009, Section 7) use k_H = 1 GN/m.

    Parameters
    ----------
    delta : float or array_like
        Normal deformation [m]; negative values mean separation.
    k_H : float or array_like, optional
        Contact stiffness [N/m], > 0. Default 1e9.

    Returns
    -------
    float or ndarray
        Normal force [N], >= 0.

    Raises
    ------
    ValueError
        If delta is not finite or k_H is not finite and > 0.
    """
    delta, k_H = _law_inputs(delta, k_H, "k_H", "N/m")
    return np.asarray(normal_force_linear_kernel(delta, k_H))[()]


def normal_force_linear_kernel(delta, k_H):
    """:func:`normal_force_linear` without input checks (arrays that broadcast), the time-loop entry [N]."""
    return k_H * np.maximum(delta, 0.0)


def linearised_hertz_stiffness(C_H, normal_force):
    """Tangent stiffness dN/d(delta) of the Hertz law at a static load.

    Parameters
    ----------
    C_H : float or array_like
        Hertz constant [N/m^1.5], > 0.
    normal_force : float or array_like
        Static normal force N0 [N], >= 0.

    Returns
    -------
    float or ndarray
        k = 1.5 C_H**(2/3) N0**(1/3) [N/m].

    Raises
    ------
    ValueError
        If C_H is not finite and > 0 or N0 is not finite and >= 0.
    """
    C_H = np.asarray(C_H, dtype=float)
    N = np.asarray(normal_force, dtype=float)
    _check_positive(C_H, "C_H", "N/m^1.5")
    if not np.all(np.isfinite(N) & (N >= 0.0)):
        raise ValueError(f"normal_force must be finite and >= 0 N, got min {np.min(N)!r}")
    return np.asarray(1.5 * np.cbrt(C_H * C_H * N))[()]
