"""Contact between the back of the wheel flange and the check rail.

Kassa & Nielsen (2009), Eqs. (29)-(31): the normal contact is a unilateral
linear spring k_back that acts only when the flange back penetrates the side
of the check rail, and the tangential contact is taken as full sliding with
friction coefficient mu_back.

Sign conventions (track axes x_t along the track, y_t lateral, z_t vertical)
----------------------------------------------------------------------------
* ``delta_back`` is Eq. (30), delta = y_w,back - (y_r,back + u_y): the lateral
  position of the contact point on the flange back minus that of the
  (displaced) check-rail face. It is positive when they overlap, i.e. when the
  flange back has passed the face in the +y_t direction. The check rail
  therefore lies on the +y_t side of its face.
* ``v_slip`` is v - omega r_w,back: the forward velocity of the wheelset
  minus the circumferential velocity of the wheel at the flange-back contact
  radius, i.e. the longitudinal velocity of the wheel's contact point
  relative to the rail [m/s]. S_x = sign(v_slip) (Eq. 31 rule).
* ``yaw`` is the yaw angle of the wheelset about z_t [rad];
  S_z = -sign(yaw) (Eq. 31 rule).
* The returned vector is Eq. (31) exactly as printed,
  F_back,t = F_n,back [S_x mu_back, 1, S_z mu_back]. With delta_back as
  above its lateral component (+F_n,back) pushes the check rail in +y_t, away
  from the wheel, and its longitudinal component points along the wheel's
  slip: it is the load the wheel applies to the check rail (the track).
  The wheel receives the negative vector. Kassa & Nielsen do not show the
  figure that fixes these directions (Fig. 7b); this reading follows from
  Eq. (30) and the rule for S_x.

Reference
---------
.. [1] E. G. Kassa, J. C. O. Nielsen, "Dynamic train-turnout interaction in an
       extended frequency range using a detailed model of track dynamics",
       J. Sound Vib. 320 (2009) 893-914, Section 6, Eqs. (29)-(31) and
       Section 7 (k_back = 1 GN/m, mu_back = 0.15).
"""
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = [
    "CheckRailForce",
    "CheckRailParameters",
    "check_rail_deformation",
    "check_rail_force",
    "check_rail_force_kernel",
]


@dataclass(frozen=True)
class CheckRailParameters:
    """Contact parameters of the flange back on the check rail.

    Parameters
    ----------
    k_back : float, optional
        Normal contact stiffness [N/m], > 0. Default 1e9 (paper, Section 7).
    mu_back : float, optional
        Friction coefficient [-], >= 0. Default 0.15 (paper, Section 7).
    """

    k_back: float = 1e9
    mu_back: float = 0.15

    def __post_init__(self):
        if not (np.isfinite(self.k_back) and self.k_back > 0.0):
            raise ValueError(
                f"k_back must be a finite stiffness > 0 N/m, got {self.k_back!r}"
            )
        if not (np.isfinite(self.mu_back) and self.mu_back >= 0.0):
            raise ValueError(
                f"mu_back must be a finite friction coefficient >= 0, got {self.mu_back!r}"
            )


class CheckRailForce(NamedTuple):
    """Result of :func:`check_rail_force`.

    Attributes
    ----------
    normal_force : float or ndarray
        F_n,back of Eq. (29) [N], >= 0.
    force : ndarray
        Eq. (31) in track axes, shape ``(..., 3)`` = (x_t, y_t, z_t) [N]; the
        load on the check rail (module docstring).
    """

    normal_force: np.ndarray
    force: np.ndarray


def check_rail_deformation(y_wheel_back, y_rail_back, rail_displacement_y):
    """Normal deformation of the check-rail contact, Eq. (30).

    Parameters
    ----------
    y_wheel_back : float or array_like
        Lateral position of the contact point on the flange back, track axes [m].
    y_rail_back : float or array_like
        Lateral position of the undeformed check-rail face [m].
    rail_displacement_y : float or array_like
        Lateral displacement of the check rail at the contact point, already
        transformed to track axes, (A_b-t u_c,back)_y [m].

    Returns
    -------
    float or ndarray
        delta_back [m]; positive for overlap (contact).

    Raises
    ------
    ValueError
        If any input is not finite or the inputs do not broadcast.
    """
    values = [np.asarray(v, dtype=float) for v in (y_wheel_back, y_rail_back,
                                                    rail_displacement_y)]
    for name, value in zip(("y_wheel_back", "y_rail_back", "rail_displacement_y"),
                           values):
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{name} must be finite [m]; got nan or inf")
    try:
        np.broadcast_shapes(*(v.shape for v in values))
    except ValueError as err:
        raise ValueError(
            "y_wheel_back, y_rail_back and rail_displacement_y do not broadcast: "
            f"shapes {[v.shape for v in values]}"
        ) from err
    y_w, y_r, u_y = values
    return np.asarray(y_w - (y_r + u_y))[()]


def check_rail_force(delta_back, v_slip, yaw, k_back=1e9, mu_back=0.15):
    """Normal and friction forces of the flange-back/check-rail contact.

    Parameters
    ----------
    delta_back : float or array_like
        Normal deformation of Eq. (30) [m]; contact only where >= 0.
    v_slip : float or array_like
        v - omega r_w,back [m/s]; its sign is S_x.
    yaw : float or array_like
        Yaw angle of the wheelset [rad]; S_z = -sign(yaw).
    k_back : float, optional
        Contact stiffness [N/m], > 0. Default 1e9.
    mu_back : float, optional
        Friction coefficient [-], >= 0. Default 0.15.

    Returns
    -------
    CheckRailForce
        ``normal_force`` F_n,back = k_back max(delta_back, 0) [N] (Eq. 29) and
        ``force`` = F_n,back [S_x mu_back, 1, S_z mu_back] [N] (Eq. 31), the
        latter with a trailing axis of length 3; see the module docstring for
        the directions. S_x and S_z are 0 when v_slip or yaw is exactly 0.

    Raises
    ------
    ValueError
        If inputs are not finite or do not broadcast, or k_back, mu_back are
        invalid.
    """
    parameters = CheckRailParameters(k_back=float(k_back), mu_back=float(mu_back))
    values = [np.asarray(v, dtype=float) for v in (delta_back, v_slip, yaw)]
    for name, value in zip(("delta_back", "v_slip", "yaw"), values):
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{name} must be finite; got nan or inf")
    try:
        delta, slip, psi = np.broadcast_arrays(*values)
    except ValueError as err:
        raise ValueError(
            f"delta_back, v_slip and yaw do not broadcast: shapes {[v.shape for v in values]}"
        ) from err
    normal, force = check_rail_force_kernel(delta, slip, psi, parameters.k_back, parameters.mu_back)
    return CheckRailForce(np.asarray(normal)[()], force)


def check_rail_force_kernel(delta_back, v_slip, yaw, k_back, mu_back):
    """:func:`check_rail_force` without input checks, the time-loop entry: arrays of one shape (...) and valid
    k_back [N/m], mu_back [-]; returns F_n,back (...) [N] and Eq. (31), shape (..., 3) [N]."""
    normal = k_back * np.maximum(delta_back, 0.0)
    friction = mu_back * normal
    force = np.empty(normal.shape + (3,))
    force[..., 0] = np.sign(v_slip) * friction
    force[..., 1] = normal
    force[..., 2] = -np.sign(yaw) * friction
    return normal, force
