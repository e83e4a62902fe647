"""Track frames of the vehicle's seven bodies on the line (DESIGN 2.4; docs/curved-track.md)."""

from __future__ import annotations

import numpy as np

from vtsafety._jit import njit
from vtsafety.line.kernels import N_FRAME, N_LINE_OUT, body_frame
from vtsafety.vehicle.params import N_WHEELSET

N_BODY = 7


def frame_buffers() -> tuple[np.ndarray, np.ndarray]:
    """``(fr float64[7, N_FRAME], scratch float64[3, 6])`` for :func:`vehicle_frames`."""
    return np.zeros((N_BODY, N_FRAME)), np.zeros((3, N_LINE_OUT))


@njit(refcount=False)
def vehicle_frames(veh, table, s_front, speed, rounding, lbuf, fr):
    """Frames of car body, bogies and wheelsets with the leading wheelset at distance ``s_front``.

    Each body sits at its own distance along the line (its longitudinal position in the
    vehicle, ``x_bogie``/``x_wheelset``, car centre at 0); the car body's frame is taken
    relative to itself, each bogie's relative to the car body, each wheelset's relative to its
    bogie (wheelsets 1-2 under bogie 1, 3-4 under bogie 2); ``rounding`` [m] see
    ``vtsafety.line.kernels.body_frame``.
    """
    x0 = veh.x_wheelset[0]
    s_car = s_front - x0
    body_frame(table, s_car, s_car, veh.z_cg[0], speed, rounding, lbuf[0], lbuf[1], lbuf[2], fr[0])
    for i in range(2):
        s_b = s_front - (x0 - veh.x_bogie[i])
        body_frame(table, s_car, s_b, veh.z_cg[1 + i], speed, rounding, lbuf[0], lbuf[1], lbuf[2], fr[1 + i])
    for j in range(N_WHEELSET):
        i = j // 2
        s_b = s_front - (x0 - veh.x_bogie[i])
        s_w = s_front - (x0 - veh.x_wheelset[j])
        body_frame(table, s_b, s_w, veh.z_cg[3 + j], speed, rounding, lbuf[0], lbuf[1], lbuf[2], fr[3 + j])
