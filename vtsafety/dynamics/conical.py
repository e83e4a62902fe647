"""A closed-form wheel-rail contact for verification: conical wheels on knife-edge rails.

This is an independent, deliberately simple contact law with the same call signature as the
profile-based kernel of :mod:`vtsafety.contact` (``wheelset_contact``).  The coupled solver can
use either; the verification tests use this one where a property has a closed form (Klingel's
kinematic wavelength holds for conical wheels) or where a second, independent contact law makes
a cross-check meaningful.

Model (small displacements; left wheel s = +1 at y = +b0, right s = −1 at y = −b0):

* rolling radius ``r_s = r0 + s lambda (y_ws - y_rail_s)`` (conicity lambda);
* penetration ``delta_s = z_rail_s - (z_ws + s b0 phi - (r_s - r0))``;
* normal (vertical) load: Hertz, ``P = (delta / G)^1.5`` with Zhai's coefficient for a conical
  tread ``G = 4.57e-8 r0^-0.149`` [m/N^(2/3)] (Zhai, *Vehicle-Track Coupled Dynamics*, 2020,
  section 2.4); lateral component of the normal force on the wheel ``-s lambda P``;
* creepages: ``xi_x = -(r_s - r0)/r0 - r_s beta_dot / V - s b0 psi_dot / V``,
  ``xi_y = (y_dot + r_s phi_dot - y_dot_rail) / V - psi``; Kalker linear creep forces
  ``F = -f xi`` with ``f11 = f22 = f_ref (P / P_ref)^(2/3)`` (the contact area grows as
  P^(2/3)); saturation of the resultant by Shen-Hedrick-Elkins (eq. 36).

Outputs follow the contact interface: forces and moments on the wheelset about its centre in
the track frame, rail loads ``[Fy, Fz, Mx about the shear centre, e]`` (force of the wheel on
the rail), and per-wheel diagnostics in the columns ``DIAG_*`` below.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from vtsafety._jit import njit

DIAG_N = 0
DIAG_P = 1
DIAG_Q = 2
DIAG_DELTA = 3
DIAG_R = 4
DIAG_PEN = 5
DIAG_INCONTACT = 6
N_DIAG = 7

CONTACT_OK = 0
CONTACT_LIFT = 1
CONTACT_OUT_OF_RANGE = 2


class ConicalContact(NamedTuple):
    """Parameters of the conical verification contact (SI)."""

    conicity: float = 0.025  # Tread conicity lambda [-] (1:40)
    r0: float = 0.43  # Nominal rolling radius [m]
    b0: float = 0.7465  # Half lateral distance of the contact points [m]
    hertz_G: float = 4.57e-8 * 0.43**-0.149  # Hertz coefficient G, delta = G P^(2/3) [m/N^(2/3)]
    f_ref: float = 1.0e7  # Kalker creep coefficient f11 = f22 at P_ref [N] (typical magnitude)
    P_ref: float = 70.0e3  # Reference wheel load of f_ref [N]
    mu: float = 0.3  # Friction coefficient [-]
    shear_centre_depth: float = 0.09453  # Rail shear centre below the head [m] (CHN60)
    y_range: float = 0.012  # Lateral wheel-rail offset beyond which the flange would touch [m]


@njit(refcount=False)
def conical_contact(cm, ws, rail, speed, out_ws, out_rail, out_diag):
    """Contact forces of one wheelset on conical wheels (see module docstring).

    Parameters
    ----------
    cm : ConicalContact
    ws : float64[9]
        [y, z, phi, psi, y_dot, z_dot, phi_dot, psi_dot, beta_dot] of the wheelset [m, rad, /s].
    rail : float64[2, 6]
        Rows left/right: [y, z, phi, y_dot, z_dot, phi_dot] of the rail head [m, rad, /s].
    speed : float
        Running speed [m/s].
    out_ws : float64[6]
        Output [Fx, Fy, Fz, Mx, My, Mz] on the wheelset about its centre [N, N m].
    out_rail : float64[2, 4]
        Output per rail [Fy, Fz, Mx, e] of the wheel on the rail [N, N, N m, m].
    out_diag : float64[2, N_DIAG]
        Output per wheel: N, P (rail on wheel, vertical), Q (rail on wheel, lateral), contact
        angle, rolling radius, penetration, in-contact flag.

    Returns
    -------
    int
        CONTACT_OK, CONTACT_LIFT (a wheel without contact) or CONTACT_OUT_OF_RANGE.
    """
    for i in range(6):
        out_ws[i] = 0.0
    status = CONTACT_OK
    lam = cm.conicity
    for w in range(2):
        s = 1.0 if w == 0 else -1.0
        yrel = ws[0] - rail[w, 0]
        if abs(yrel) > cm.y_range:
            status = CONTACT_OUT_OF_RANGE
        r = cm.r0 + s * lam * yrel
        pen = rail[w, 1] - (ws[1] + s * cm.b0 * ws[2] - (r - cm.r0))
        if pen > 0.0:
            P = (pen / cm.hertz_G) ** 1.5
            inc = 1.0
        else:
            P = 0.0
            inc = 0.0
            if status == CONTACT_OK:
                status = CONTACT_LIFT
        fx = 0.0
        fy = 0.0
        if P > 0.0 and speed > 1e-3:
            f = cm.f_ref * (P / cm.P_ref) ** (2.0 / 3.0)
            xix = -(r - cm.r0) / cm.r0 - r * ws[8] / speed - s * cm.b0 * ws[7] / speed
            xiy = (ws[4] + r * ws[6] - rail[w, 3]) / speed - ws[3]
            fx = -f * xix
            fy = -f * xiy
            fr = np.sqrt(fx * fx + fy * fy)
            mp = cm.mu * P
            if fr > 0.0:
                q = fr / mp
                if q <= 3.0:
                    frs = mp * (q - q * q / 3.0 + q * q * q / 27.0)  # eq. 36
                else:
                    frs = mp
                eps = frs / fr
                fx *= eps
                fy *= eps
        qy = fy - s * lam * P  # lateral force of rail on wheel
        out_ws[0] += fx
        out_ws[1] += qy
        out_ws[2] += P
        out_ws[3] += s * cm.b0 * P + r * qy
        out_ws[4] += -r * fx
        out_ws[5] += -s * cm.b0 * fx
        out_rail[w, 0] = -qy
        out_rail[w, 1] = -P
        out_rail[w, 2] = cm.shear_centre_depth * qy  # e fz - h fy with e = 0, fy = -qy
        out_rail[w, 3] = 0.0
        out_diag[w, DIAG_N] = P
        out_diag[w, DIAG_P] = P
        out_diag[w, DIAG_Q] = qy
        out_diag[w, DIAG_DELTA] = s * lam
        out_diag[w, DIAG_R] = r
        out_diag[w, DIAG_PEN] = pen
        out_diag[w, DIAG_INCONTACT] = inc
    return status


@njit(refcount=False)
def conical_static_height(cm, load):
    """Wheelset centre height z [m] (from the touching position) at which each wheel carries ``load`` [N] on level rails."""
    return -cm.hertz_G * load ** (2.0 / 3.0)
