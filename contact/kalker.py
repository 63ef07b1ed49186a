"""Kalker's creepage and spin coefficients of the linear theory of rolling contact.

For an elliptic Hertz contact with semi-axes a (rolling direction x) and b
(lateral direction y), c = sqrt(a b), shear modulus G and creepages xi, eta
[-] and spin phi [1/m], Kalker's linear theory gives the forces on body 1

    F_x = -G c**2 C11 xi
    F_y = -G c**2 C22 eta - G c**3 C23 phi
    M_z =  G c**3 C23 eta - G c**4 C33 phi

with coefficients C_ij that depend on a/b and Poisson's ratio nu only. They
are tabulated in Kalker (1990), Table E.3, for g = a/b and g = b/a from 0.1 to
1 in steps of 0.1 and nu = 0, 0.25, 0.5. That table is reproduced below.
The C11, C22 and C23 columns agree digit for digit with the copy in the
open-source CONTACT code (E. A. H. Vollebregt, eve70a/CONTACT,
``src/m_hertz.f90``, subroutine ``linrol``; the numbers are facts, no code is
taken from it). That copy has no C33 column, so C33 rests on Kalker's table
alone; its value at a/b = 1 (1.21, 1.19, 1.16) matches the project data sheet.

References
----------
.. [1] J. J. Kalker, *Three-dimensional Elastic Bodies in Rolling Contact*,
       Kluwer, 1990, Appendix E, Table E.3.
.. [2] J. J. Kalker, "On the rolling contact of two elastic bodies in the
       presence of dry friction", PhD thesis, Delft, 1967.
"""
from functools import lru_cache
from typing import NamedTuple

import numpy as np

__all__ = ["KalkerCoefficients", "kalker_coefficients", "kalker_kernel"]

#: Poisson's ratios of the table columns [-].
_NU_NODES = (0.0, 0.25, 0.5)

# Rows: g = 0.1, 0.2, ..., 1.0. Columns: nu = 0, 0.25, 0.5.
# Case a <= b, g = a/b.
_C11_A_LE_B = [
    [2.51, 3.31, 4.85], [2.59, 3.37, 4.81], [2.68, 3.44, 4.80], [2.78, 3.53, 4.82],
    [2.88, 3.62, 4.83], [2.98, 3.72, 4.91], [3.09, 3.81, 4.97], [3.19, 3.91, 5.05],
    [3.29, 4.01, 5.12], [3.40, 4.12, 5.20],
]
_C22_A_LE_B = [
    [2.51, 2.52, 2.53], [2.59, 2.63, 2.66], [2.68, 2.75, 2.81], [2.78, 2.88, 2.98],
    [2.88, 3.01, 3.14], [2.98, 3.14, 3.31], [3.09, 3.28, 3.48], [3.19, 3.41, 3.65],
    [3.29, 3.54, 3.82], [3.40, 3.67, 3.98],
]
_C23_A_LE_B = [
    [0.334, 0.473, 0.731], [0.483, 0.603, 0.809], [0.607, 0.715, 0.889],
    [0.720, 0.823, 0.977], [0.827, 0.929, 1.07], [0.930, 1.03, 1.18],
    [1.03, 1.14, 1.29], [1.13, 1.25, 1.40], [1.23, 1.36, 1.51], [1.33, 1.47, 1.63],
]
_C33_A_LE_B = [
    [6.42, 8.28, 11.7], [3.46, 4.27, 5.66], [2.49, 2.96, 3.72], [2.02, 2.32, 2.77],
    [1.74, 1.93, 2.22], [1.56, 1.68, 1.86], [1.43, 1.50, 1.60], [1.34, 1.37, 1.42],
    [1.27, 1.27, 1.27], [1.21, 1.19, 1.16],
]
# Case a >= b, g = b/a; rows g = 0.1, ..., 0.9 (g = 1 is the last row above).
_C11_A_GE_B = [
    [10.7, 11.7, 12.9], [6.96, 7.78, 8.82], [5.57, 6.34, 7.34], [4.84, 5.57, 6.57],
    [4.37, 5.10, 6.11], [4.06, 4.78, 5.80], [3.82, 4.54, 5.58], [3.65, 4.36, 5.42],
    [3.51, 4.22, 5.30],
]
_C22_A_GE_B = [
    [10.7, 12.8, 16.0], [6.96, 8.14, 9.79], [5.57, 6.40, 7.51], [4.84, 5.48, 6.31],
    [4.37, 4.90, 5.56], [4.06, 4.50, 5.04], [3.82, 4.21, 4.67], [3.65, 3.99, 4.39],
    [3.51, 3.81, 4.16],
]
_C23_A_GE_B = [
    [12.2, 14.6, 18.0], [5.72, 6.63, 7.89], [3.79, 4.32, 5.01], [2.88, 3.24, 3.70],
    [2.35, 2.62, 2.96], [2.01, 2.23, 2.50], [1.76, 1.95, 2.18], [1.58, 1.75, 1.94],
    [1.44, 1.59, 1.77],
]
_C33_A_GE_B = [
    [0.795, 0.526, 0.228], [0.828, 0.601, 0.341], [0.868, 0.674, 0.446],
    [0.912, 0.747, 0.549], [0.958, 0.819, 0.650], [1.01, 0.892, 0.751],
    [1.05, 0.965, 0.852], [1.10, 1.04, 0.954], [1.16, 1.11, 1.06],
]

_G_ROWS = np.arange(1, 11) / 10.0
#: Interpolation abscissae ln(a/b) of the 19 distinct table rows, ascending:
#: a/b = 0.1 ... 1.0, then a/b = 1/0.9 ... 1/0.1.
_LOG_AOB_NODES = np.concatenate([np.log(_G_ROWS), -np.log(_G_ROWS[-2::-1])])


#: Exponent p of the quantity C**p that is interpolated parabolically in nu:
#: 1/C for C11, C22, C23 (Kalker's recommendation), C itself for C33, whose
#: inverse is so convex in nu at b/a = 0.1 that the parabola through 1/C
#: would leave the range of the columns by 1.7 %.
_NU_EXPONENT = np.array([-1.0, -1.0, -1.0, 1.0])


def _stack_table():
    """Return C_ij**p at the nodes, shape (3 nu, 4 coefficients, 19 rows)."""
    columns = []
    for low, high in (
        (_C11_A_LE_B, _C11_A_GE_B),
        (_C22_A_LE_B, _C22_A_GE_B),
        (_C23_A_LE_B, _C23_A_GE_B),
        (_C33_A_LE_B, _C33_A_GE_B),
    ):
        rows = np.concatenate([np.asarray(low), np.asarray(high)[::-1]])
        columns.append(rows.T)
    transformed = np.stack(columns, axis=1) ** _NU_EXPONENT[:, np.newaxis]
    transformed.setflags(write=False)
    return transformed


_TRANSFORMED_TABLE = _stack_table()

#: Ranges of validity [-]; a/b is accepted within rounding of the end rows.
_AOB_MIN, _AOB_MAX = 0.1, 10.0
_NU_MIN, _NU_MAX = 0.0, 0.5
_RANGE_RTOL = 1e-12


class KalkerCoefficients(NamedTuple):
    """Kalker's linear-theory coefficients C11, C22, C23 (= -C32), C33 [-]."""

    C11: np.ndarray
    C22: np.ndarray
    C23: np.ndarray
    C33: np.ndarray


def _poisson_weights(nu):
    """Lagrange weights of the parabola through nu = 0, 0.25, 0.5, shape (3, ...)."""
    n0, n1, n2 = _NU_NODES
    return np.stack([
        (nu - n1) * (nu - n2) / ((n0 - n1) * (n0 - n2)),
        (nu - n0) * (nu - n2) / ((n1 - n0) * (n1 - n2)),
        (nu - n0) * (nu - n1) / ((n2 - n0) * (n2 - n1)),
    ])


def _log_table(weights):
    """ln C_ij at the 19 table rows for Poisson weights of shape (3, ...).

    Returns an array of shape (4, 19, ...): step 1 of the interpolation rule
    of :func:`kalker_coefficients`.
    """
    mixed = np.tensordot(_TRANSFORMED_TABLE, weights, axes=([0], [0]))
    exponent = _NU_EXPONENT.reshape((4, 1) + (1,) * (mixed.ndim - 2))
    return np.log(mixed) / exponent


#: The inner table rows: searching them gives the interval of an ln(a/b) within the table directly.
_INNER_LOG_AOB_NODES = _LOG_AOB_NODES[1:-1]


@lru_cache(maxsize=64)
def _segments_at(nu):
    """Per interval between successive table rows, for one Poisson's ratio: ln C_ij at its lower row (rows 0-3),
    their slopes in ln(a/b) (rows 4-7) and the lower row's ln(a/b) (row 8), shape (9, 18); cached because the
    simulator calls with one material throughout, and packed so that a look-up is one gather."""
    table = _log_table(_poisson_weights(np.float64(nu)))
    slopes = np.diff(table, axis=1) / np.diff(_LOG_AOB_NODES)
    segments = np.concatenate([table[:, :-1], slopes, _LOG_AOB_NODES[np.newaxis, :-1]])
    segments.setflags(write=False)
    return segments


def _table_rows(ratio):
    """ln(a/b) clamped to the table, and the interval (lower row) it falls in (step 2 of the rule)."""
    log_ratio = np.minimum(np.maximum(np.log(ratio), _LOG_AOB_NODES[0]), _LOG_AOB_NODES[-1])
    return log_ratio, _INNER_LOG_AOB_NODES.searchsorted(log_ratio, side="right")


def kalker_kernel(a_over_b, nu):
    """C11, C22, C23, C33 stacked, shape (4, ...), for axis ratios a/b of any shape within the table range and one
    Poisson's ratio nu (float), without input checks: the time-loop entry of :func:`kalker_coefficients`."""
    log_ratio, row = _table_rows(a_over_b)
    segment = _segments_at(nu)[:, row]
    return np.exp(segment[:4] + segment[4:8] * (log_ratio - segment[8]))


def kalker_coefficients(a_over_b, nu):
    """Kalker's creepage and spin coefficients for an elliptic contact.

    Parameters
    ----------
    a_over_b : float or array_like
        Ratio of the semi-axis in the rolling direction to the lateral one
        [-], within the table range [0.1, 10].
    nu : float or array_like
        Poisson's ratio [-], within [0, 0.5]. Broadcast against ``a_over_b``.

    Returns
    -------
    KalkerCoefficients
        C11, C22, C23, C33 [-], arrays of the broadcast shape (scalars for
        scalar input).

    Raises
    ------
    ValueError
        If a/b lies outside [0.1, 10] or nu outside [0, 0.5], or any input is
        not finite. The table is never extrapolated.

    Notes
    -----
    Interpolation rule:

    1. In Poisson's ratio, 1/C11, 1/C22 and 1/C23 are interpolated
       parabolically through the three table columns nu = 0, 0.25, 0.5, as
       Kalker (1990, App. E) recommends. For C33 the parabola is laid through
       C33 itself: through 1/C33 it would overshoot the column values by up to
       1.7 % at b/a = 0.1. Both are exact at the columns and stay between the
       neighbouring columns.
    2. In the axis ratio, ln C_ij is interpolated linearly in ln(a/b) between
       the 19 table rows (a/b = 0.1, ..., 1, 1/0.9, ..., 10), i.e. C_ij follows
       a power law of a/b between rows. The coefficients behave like powers
       of the axis ratio towards slender ellipses (e.g. C33 ~ b/a for a << b,
       C23 ~ (a/b)**1.5 for a >> b, Kalker 1990, Table E.3), where a
       straight line in a/b would overshoot between the coarse rows. Between
       two rows the result is monotone and bounded by the row values.

    Examples
    --------
    >>> c = kalker_coefficients(1.0, 0.25)
    >>> float(c.C11), float(c.C22), float(c.C23), float(c.C33)
    (4.12, 3.67, 1.47, 1.19)
    """
    ratio = np.asarray(a_over_b, dtype=float)
    nu = np.asarray(nu, dtype=float)
    low = _AOB_MIN * (1.0 - _RANGE_RTOL)
    high = _AOB_MAX * (1.0 + _RANGE_RTOL)
    # min/max propagate nan and the comparisons are False for it, so one test
    # covers the range and finiteness.
    if ratio.size and not (low <= ratio.min() and ratio.max() <= high):
        raise ValueError(
            f"a_over_b must be finite and lie in Kalker's table range "
            f"[{_AOB_MIN:g}, {_AOB_MAX:g}], got values from {np.min(ratio):g} to "
            f"{np.max(ratio):g}"
        )
    if nu.size and not (_NU_MIN <= nu.min() and nu.max() <= _NU_MAX):
        raise ValueError(
            f"nu must be finite and lie in Kalker's table range [{_NU_MIN:g}, "
            f"{_NU_MAX:g}], got values from {np.min(nu):g} to {np.max(nu):g}"
        )
    if nu.ndim > 0:
        try:
            ratio, nu = np.broadcast_arrays(ratio, nu)
        except ValueError as err:
            raise ValueError(
                f"a_over_b of shape {ratio.shape} and nu of shape {nu.shape} do not "
                "broadcast together"
            ) from err
    if nu.ndim == 0:
        coefficients = kalker_kernel(ratio, float(nu))
    else:
        nodes = _LOG_AOB_NODES
        log_ratio, row = _table_rows(ratio)
        table = _log_table(_poisson_weights(nu))
        index = row[np.newaxis, np.newaxis]
        log_c_row = np.take_along_axis(table, index, axis=1)[:, 0]
        slope = (np.take_along_axis(table, index + 1, axis=1)[:, 0] - log_c_row) / (
            nodes[row + 1] - nodes[row])
        coefficients = np.exp(log_c_row + slope * (log_ratio - nodes[row]))
    if coefficients.ndim == 1:
        return KalkerCoefficients(*coefficients.tolist())
    return KalkerCoefficients(*coefficients)
