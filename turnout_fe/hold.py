"""Exact one-step maps of q' = lambda q + beta g(t) with a held load (Kassa & Nielsen 2009, Eqs. (8)-(13)).

The modes are decoupled, so all maps are element-wise over M complex coordinates (one member of each conjugate
pair, see :mod:`turnout_fe.foss`). Over a step h = t_{k+1} - t_k, with z = lambda h and s = t - t_k, Eq. (11) is

    q_{k+1} = e^z q_k + beta * integral_0^h e^{lambda (h - s)} g(t_k + s) ds,

and for a load polynomial g(t_k + s) = c_0 + c_1 (s/h) + c_2 (s/h)^2 the integral is exactly
I_0 c_0 + I_1 c_1 + I_2 c_2 with

    I_0 = h phi_1(z),  I_1 = h phi_2(z),  I_2 = 2 h phi_3(z),
    phi_1 = (e^z - 1)/z,  phi_2 = (e^z - 1 - z)/z^2,  phi_3 = (e^z - 1 - z - z^2/2)/z^3,

because integral_0^h e^{lambda (h - s)} (s/h)^j ds = j! h phi_{j+1}(z). The holds fit the polynomial to samples:

* ZOH: g = g_k on the step:  q_{k+1} = e^z q_k + beta I_0 g_k.  Exact for constant loads.
* FOH: the line through g_k and g_{k+1}:  q_{k+1} = e^z q_k + beta [(I_0 - I_1) g_k + I_1 g_{k+1}].  Exact for
  loads linear in time. This is Eq. (13) with d^2F/dt^2 = 0 and dF_k/dt the forward difference.
* SOH: the quadratic through g_{k-1}, g_k, g_{k+1} at t_{k-1} = t_k - h_prev, t_k, t_{k+1} (steps may differ).
  With r = h/h_prev and D = I_2 - I_1,

      q_{k+1} = e^z q_k + beta [ (I_0 - I_1 - r D) g_k + (I_1 + r/(1+r) D) g_{k+1} + r^2/(1+r) D g_{k-1} ].

  Exact for loads quadratic in time. It is Eq. (13) with dF_k/dt and d^2F_k/dt^2 replaced by the derivatives at
  t_k of that quadratic (for equal steps the central differences (g_{k+1} - g_{k-1})/(2h) and
  (g_{k+1} - 2 g_k + g_{k-1})/h^2). At z -> 0 and equal steps it reduces to the Adams-Moulton rule
  h (5 g_{k+1} + 8 g_k - g_{k-1})/12. Where no previous sample exists (first step, or the caller flags a jump in
  the load by passing ``g_prev=None``) the step falls back to FOH; one FOH step keeps the global error O(h^3).

The paper prints B_hat_{k,2} = (2/dt) A^-3 (e^{A dt} - A^2 dt^2/2 - A dt - I) B; the exact weight of d^2F_k/dt^2
implied by Eq. (12) is A^-3 (e^{A dt} - A^2 dt^2/2 - A dt - I) B = dt^3 phi_3 B (the printed factor 2/dt makes the
term dimensionally inconsistent). The weights here are derived from Eq. (11) directly and checked against the
matrix exponential of the augmented real system in the tests.

Because FOH and SOH weights depend on g_{k+1}, the step is affine in the load at the end of the step:
q_{k+1} = q_free + W_next g_{k+1} (:meth:`HoldPropagator.affine_step`), which an implicit contact solution needs.

State representation: one complex number per mode rather than the equivalent real 2x2 form per mode (x, x').
The flop counts are equal (a complex product is the same four real products as a 2x2 real matrix-vector
product), but the complex FOH update is 5 array operations against 14 for the real form, with half the stored
weights. ``benchmarks/bench_hold.py`` measured, with cached weights, FOH 9 us and SOH 12 us per step at M = 2000
against 16 us for the real 2x2 FOH (the two forms cost about the same at M = 8000, where memory traffic dominates);
a new step size costs about 120 us at M = 2000 for the weights.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: |z| below which phi_1..phi_3 are summed from their Taylor series instead of the closed forms. At |z| = 1 the
#: closed-form recurrence loses at most about 15 eps (3.4e-15) of relative accuracy in phi_3 (measured against
#: 40-digit arithmetic over 720 directions), and the series reaches 1e-17 relative within 17 terms, so both
#: branches stay below 1e-14 at the switch; a smaller radius would let the closed-form cancellation grow as 1/|z|^2.
SERIES_RADIUS = 1.0

#: Bound on the truncation remainder of the phi_3 series [-]; |phi_3(z)| >= 0.13 for |z| <= 1, so a remainder of
#: 1e-18 is below 1e-17 relative.
_SERIES_TOLERANCE = 1.0e-18

#: Hold orders accepted by :class:`HoldPropagator`.
ORDERS = ("zoh", "foh", "soh")

#: Weight sets kept per propagator; a run with a constant step uses two (SOH and its FOH start-up).
_CACHE_SIZE = 16


def _series_terms(radius: float) -> int:
    """Number of terms N of sum_k z^k/(k+3)! with remainder below _SERIES_TOLERANCE for |z| <= radius."""
    n = 1
    # The remainder after N terms is below its first term times 1/(1 - radius/(N + 4)) <= 4/3 for radius <= 1.
    while radius**n / math.factorial(n + 3) * (4.0 / 3.0) > _SERIES_TOLERANCE:
        n += 1
    return n


def phi_functions(z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """phi_1, phi_2, phi_3 of the exponential integrator, to a few eps relative (tested to 1e-14 for |z| <= 3).

    Parameters
    ----------
    z : array_like of complex
        Arguments z = lambda h [-].

    Returns
    -------
    phi1, phi2, phi3 : ndarray of complex, shape of z
        phi_1 = (e^z - 1)/z, phi_2 = (e^z - 1 - z)/z^2, phi_3 = (e^z - 1 - z - z^2/2)/z^3 (1, 1/2, 1/6 at z = 0).

    Notes
    -----
    For |z| < SERIES_RADIUS, phi_3 = sum_k z^k/(k+3)! is summed by Horner's rule (as many terms as the largest |z|
    needs) and phi_2 = 1/2 + z phi_3, phi_1 = 1 + z phi_2 follow without cancellation. Elsewhere
    phi_1 = expm1(z)/z, phi_2 = (phi_1 - 1)/z, phi_3 = (phi_2 - 1/2)/z, whose cancellation error is at most about
    15 eps at |z| = 1 and falls with |z| (near the zeros of phi_j, far outside the range of lambda h used here,
    only the absolute error stays small).
    """
    z = np.asarray(z, dtype=complex)
    phi1 = np.empty_like(z)
    phi2 = np.empty_like(z)
    phi3 = np.empty_like(z)
    small = np.abs(z) < SERIES_RADIUS

    zs = z[small]
    if zs.size:
        n_terms = _series_terms(float(np.max(np.abs(zs))))
        p = np.full_like(zs, 1.0 / math.factorial(n_terms + 2))
        for k in range(n_terms - 2, -1, -1):
            p = 1.0 / math.factorial(k + 3) + zs * p
        phi3[small] = p
        phi2[small] = 0.5 + zs * p
        phi1[small] = 1.0 + zs * phi2[small]

    large = ~small
    zl = z[large]
    if zl.size:
        f1 = np.expm1(zl) / zl
        f2 = (f1 - 1.0) / zl
        phi1[large] = f1
        phi2[large] = f2
        phi3[large] = (f2 - 0.5) / zl
    return phi1, phi2, phi3


@dataclass(frozen=True, eq=False)
class HoldWeights:
    """Weights of one exact hold step, q_{k+1} = E q_k + W_prev g_{k-1} + W_k g_k + W_next g_{k+1}.

    Parameters
    ----------
    order : str
        Hold order the weights belong to ("zoh", "foh" or "soh").
    step : float
        Step h = t_{k+1} - t_k [s].
    previous_step : float or None
        h_prev = t_k - t_{k-1} [s] for SOH, None otherwise.
    transition : ndarray of complex, shape (M,)
        E = exp(lambda h) [-].
    previous : ndarray of complex, shape (M,), or None
        W_prev (SOH only) [s * load_gain units].
    current : ndarray of complex, shape (M,)
        W_k.
    next : ndarray of complex, shape (M,)
        W_next (zero for ZOH): the instantaneous weight, d q_{k+1} / d g_{k+1}.

    Notes
    -----
    The load gain beta is already multiplied in. Arrays are read-only because weight sets are cached and shared.
    """

    order: str
    step: float
    previous_step: float | None
    transition: np.ndarray
    previous: np.ndarray | None
    current: np.ndarray
    next: np.ndarray


def _positive_step(name: str, value) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a finite time step > 0 [s], got {value!r}")
    return value


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


class HoldPropagator:
    """Exact ZOH/FOH/SOH propagator of q' = lambda q + beta g(t), vectorised over modes.

    Parameters
    ----------
    eigenvalues : array_like of complex, shape (M,)
        lambda_n [rad/s]; any finite values (Re lambda > 0 only limited by overflow of exp(lambda h)).
    load_gain : complex or array_like of complex, shape (M,)
        beta_n; 1/a_n for the Foss form, so that g is the real modal load p^(n)T F.
    order : {"zoh", "foh", "soh"}
        Hold of the load within a step (see the module docstring).

    Notes
    -----
    Weight sets are cached per (order, h, h_prev), so a constant step costs the phi evaluation once. The state q and
    the loads g are arrays of shape (..., M) (modes last); loads may be real or complex and must broadcast to the
    shape of q. ``g_prev`` is used only by SOH, ``g_next`` by FOH and SOH.
    """

    def __init__(self, eigenvalues, load_gain, order: str = "foh") -> None:
        lam = np.asarray(eigenvalues, dtype=complex)
        if lam.ndim != 1 or lam.size == 0:
            raise ValueError(f"eigenvalues must be a non-empty 1-D array, got shape {lam.shape}")
        try:
            beta = np.broadcast_to(np.asarray(load_gain, dtype=complex), lam.shape)
        except ValueError as exc:
            raise ValueError(
                f"load_gain must be a scalar or have shape {lam.shape} like eigenvalues, got {np.shape(load_gain)}"
            ) from exc
        if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(beta))):
            raise ValueError("eigenvalues and load_gain must be finite")
        if order not in ORDERS:
            raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
        self._lam = _read_only(lam.copy())
        self._beta = _read_only(np.array(beta))
        self._order = order
        self._cache: dict[tuple, HoldWeights] = {}

    @property
    def eigenvalues(self) -> np.ndarray:
        """lambda_n [rad/s], shape (M,), read-only."""
        return self._lam

    @property
    def load_gain(self) -> np.ndarray:
        """beta_n, shape (M,), read-only."""
        return self._beta

    @property
    def order(self) -> str:
        """Hold order, "zoh", "foh" or "soh"."""
        return self._order

    @property
    def n_modes(self) -> int:
        """Number of modes M."""
        return self._lam.size

    def weights(self, h, h_prev=None, *, order: str | None = None) -> HoldWeights:
        """Weights of one step (cached).

        Parameters
        ----------
        h : float
            Step t_{k+1} - t_k [s], > 0.
        h_prev : float, optional
            Previous step t_k - t_{k-1} [s] for SOH; default h (constant step). Ignored by ZOH and FOH.
        order : {"zoh", "foh", "soh"}, optional
            Override of the propagator's order (SOH uses "foh" for its start-up step).

        Returns
        -------
        HoldWeights
        """
        order = self._order if order is None else order
        key = (order, float(h), None if h_prev is None or order != "soh" else float(h_prev))
        cached = self._cache.get(key)
        if cached is None:
            cached = self._compute(order, h, h_prev)
            if len(self._cache) >= _CACHE_SIZE:
                del self._cache[next(iter(self._cache))]
            self._cache[key] = cached
        return cached

    def _compute(self, order: str, h, h_prev) -> HoldWeights:
        if order not in ORDERS:
            raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
        h = _positive_step("h", h)
        phi1, phi2, phi3 = phi_functions(self._lam * h)
        beta = self._beta
        i0 = h * phi1
        i1 = h * phi2
        previous = None
        previous_step = None
        if order == "zoh":
            current = beta * i0
            nxt = np.zeros_like(current)
        elif order == "foh":
            current = beta * (i0 - i1)
            nxt = beta * i1
        else:
            previous_step = h if h_prev is None else _positive_step("h_prev", h_prev)
            r = h / previous_step
            d = beta * (2.0 * h * phi3 - i1)
            current = beta * (i0 - i1) - r * d
            nxt = beta * i1 + (r / (1.0 + r)) * d
            previous = _read_only(r * r / (1.0 + r) * d)
        return HoldWeights(
            order=order,
            step=h,
            previous_step=previous_step,
            transition=_read_only(np.exp(self._lam * h)),
            previous=previous,
            current=_read_only(current),
            next=_read_only(nxt),
        )

    def _step_weights(self, g_prev, h, h_prev) -> HoldWeights:
        if self._order == "soh" and g_prev is None:
            return self.weights(h, order="foh")
        return self.weights(h, h_prev)

    def affine_step(self, q, g_prev, g_k, h, h_prev=None) -> tuple[np.ndarray, np.ndarray]:
        """Split one step into the part known at t_k and the instantaneous weight of g_{k+1}.

        Parameters
        ----------
        q, g_prev, g_k, h, h_prev
            As in :meth:`step`.

        Returns
        -------
        q_free : ndarray of complex, shape (..., M)
            State at t_{k+1} for g_{k+1} = 0.
        w_next : ndarray of complex, shape (M,), read-only
            Instantaneous weight: q_{k+1} = q_free + w_next * g_{k+1} (zero for ZOH).
        """
        q = np.asarray(q)
        if q.ndim == 0 or q.shape[-1] != self._lam.size:
            raise ValueError(f"q must have shape (..., {self._lam.size}) (modes last), got {q.shape}")
        w = self._step_weights(g_prev, h, h_prev)
        q_free = w.transition * q
        q_free += w.current * np.asarray(g_k)
        if w.previous is not None:
            q_free += w.previous * np.asarray(g_prev)
        return q_free, w.next

    def step(self, q, g_prev, g_k, g_next, h, h_prev=None) -> np.ndarray:
        """Advance the state by one step.

        Parameters
        ----------
        q : array_like of complex, shape (..., M)
            State at t_k.
        g_prev : array_like, shape (..., M), or None
            Load at t_{k-1} (SOH only); None makes a SOH step fall back to FOH (first step, load jump).
        g_k, g_next : array_like, shape (..., M)
            Loads at t_k and t_{k+1} (ZOH ignores g_next, which may then be None).
        h : float
            Step t_{k+1} - t_k [s].
        h_prev : float, optional
            t_k - t_{k-1} [s] for SOH; default h.

        Returns
        -------
        ndarray of complex, shape (..., M)
            State at t_{k+1}.
        """
        q_next, w_next = self.affine_step(q, g_prev, g_k, h, h_prev)
        if self._order != "zoh":
            q_next += w_next * np.asarray(g_next)
        return q_next
