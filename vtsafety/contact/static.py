"""Quasi-static helpers: where a rigid wheelset rests on its rails.

Used for the static-equilibrium start of the coupled solver and by ``vts contact``.  Both work in
the model's geometry mode (online search or table) at zero yaw.
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.contact.kernel import CONTACT_LIFT, CONTACT_OK, CONTACT_RANGE, _locate


@njit
def _gaps(cm, y, z, phi, rail):
    # the side as a value computed at run time, not a constant: one compiled search for both
    # wheels, as in the contact kernel (kernel.wheelset_contact)
    gl = 0.0
    gr = 0.0
    status = CONTACT_OK
    for w in range(2):
        t = _locate(cm, 1 - 2 * w, y, z, phi, 0.0, rail[w, 0], rail[w, 1], rail[w, 2])
        if w == 0:
            gl = t[0]
        else:
            gr = t[0]
        if t[6] == CONTACT_RANGE:
            status = CONTACT_RANGE
    return gl, gr, status


@njit
def touch_height(cm, y, phi, rail, out_gaps):
    """Wheelset vertical position z [m] at which the lower of the two wheels just touches.

    Parameters
    ----------
    cm : ContactModel
    y, phi : float
        Wheelset lateral displacement [m] and roll [rad] (yaw zero).
    rail : float64[2, >=3]
        Rail head [y, z, phi] per rail (row 0 left), as for ``wheelset_contact``.
    out_gaps : float64[2]
        <- vertical gaps of the left and right wheel at the returned z (one of them 0) [m].

    Returns
    -------
    float
        z of the wheelset centre from its nominal height [m].  The gap is linear in z up to the
        rail roll (cos phi_rail), so three fixed-point steps converge to machine precision.
    """
    z = 0.0
    gl = 0.0
    gr = 0.0
    for _ in range(4):
        gl, gr, st = _gaps(cm, y, z, phi, rail)
        z -= min(gl, gr)
    gl, gr, st = _gaps(cm, y, z, phi, rail)
    out_gaps[0] = gl
    out_gaps[1] = gr
    return z


@njit
def rigid_contact_position(cm, y, rail, out):
    """Roll and height of a rigid wheelset shifted by ``y`` touching both rails (zero yaw).

    Parameters
    ----------
    cm : ContactModel
    y : float
        Lateral displacement of the wheelset [m].
    rail : float64[2, >=3]
        Rail head [y, z, phi] per rail.
    out : float64[2]
        <- [z, phi]: vertical position from nominal [m] and roll [rad] at which both vertical
        gaps vanish.

    Returns
    -------
    int
        ``CONTACT_OK``; ``CONTACT_RANGE`` when a contact point left the profiles/table;
        ``CONTACT_LIFT`` when the secant iteration on the roll did not converge.
    """
    # f(phi) = gap_left - gap_right is monotone increasing in phi (positive roll lifts the left)
    p0 = 0.0
    gl, gr, st = _gaps(cm, y, 0.0, p0, rail)
    f0 = gl - gr
    p1 = 1.0e-4
    gl, gr, st = _gaps(cm, y, 0.0, p1, rail)
    f1 = gl - gr
    status = CONTACT_LIFT
    for _ in range(60):
        if f1 == f0:
            break
        p2 = p1 - f1 * (p1 - p0) / (f1 - f0)
        if p2 > p1 + 0.01:
            p2 = p1 + 0.01
        elif p2 < p1 - 0.01:
            p2 = p1 - 0.01
        p0, f0 = p1, f1
        p1 = p2
        gl, gr, st = _gaps(cm, y, 0.0, p1, rail)
        f1 = gl - gr
        if abs(f1) < 1.0e-12:
            status = CONTACT_OK
            break
    if abs(f1) < 1.0e-10:
        status = CONTACT_OK
    if st == CONTACT_RANGE:
        status = CONTACT_RANGE
    out[0] = -0.5 * (gl + gr)
    out[1] = p1
    if math.isnan(p1):
        status = CONTACT_LIFT
    return status
