"""Jitted evaluation of the rail irregularity inputs at a wheel's running position.

The four inputs (left vertical, right vertical, left lateral, right lateral) [m] are given on a
uniform grid of running distance.  Between nodes they are interpolated by a Catmull-Rom cubic
(C1-continuous), so that the input velocity ``V d eta/dx`` has no jumps at the nodes (a
piecewise-linear input would kick the contact every 0.25 m with a velocity step).  The
interpolation attenuates short waves: a wave sampled 8 times per wavelength (2 m on the default
0.25 m grid, the shortest wave of the paper's band) keeps its amplitude to 0.3 %, one sampled 4
times loses about 6 %; use a finer grid for shorter waves.  A raised-
cosine ramp from 0 to 1 over ``[ramp_start, ramp_start + ramp_length]`` fades the input in during
the lead-in, so the run starts from the static equilibrium on perfect track.
"""

from __future__ import annotations

import numpy as np

from vtsafety._jit import njit


@njit(refcount=False)
def ramp_value(x, ramp_start, ramp_length):
    """Raised-cosine fade-in w(x) and its derivative dw/dx [1/m]."""
    if ramp_length <= 0.0:
        return (1.0, 0.0) if x >= ramp_start else (0.0, 0.0)
    if x <= ramp_start:
        return 0.0, 0.0
    if x >= ramp_start + ramp_length:
        return 1.0, 0.0
    u = (x - ramp_start) / ramp_length
    return 0.5 - 0.5 * np.cos(np.pi * u), 0.5 * np.pi * np.sin(np.pi * u) / ramp_length


@njit(refcount=False)
def irregularity_at(irr, x0, dx, x, ramp_start, ramp_length, out):
    """Value and slope of the four irregularity components at running position x.

    Parameters
    ----------
    irr : float64[4, n]
        Left vertical, right vertical, left lateral, right lateral [m] at ``x0 + i dx``.
    x0, dx : float
        Grid origin and spacing [m].
    x : float
        Running position [m]; outside the grid the end values are held.
    ramp_start, ramp_length : float
        Fade-in ramp [m].
    out : float64[4, 2]
        Output: value [m] and slope d/dx [-] of each component, ramp included.
    """
    n = irr.shape[1]
    w, dw = ramp_value(x, ramp_start, ramp_length)
    if w == 0.0 and dw == 0.0:
        for c in range(4):
            out[c, 0] = 0.0
            out[c, 1] = 0.0
        return
    u = (x - x0) / dx
    i = int(np.floor(u))
    if i < 1:
        i = 1
        u = 1.0 if u > 1.0 else u
    if i > n - 3:
        i = n - 3
    t = u - i
    if t < 0.0:
        t = 0.0
    if t > 1.0:
        t = 1.0
    t2 = t * t
    t3 = t2 * t
    # Catmull-Rom basis and its derivative
    b0 = -0.5 * t3 + t2 - 0.5 * t
    b1 = 1.5 * t3 - 2.5 * t2 + 1.0
    b2 = -1.5 * t3 + 2.0 * t2 + 0.5 * t
    b3 = 0.5 * t3 - 0.5 * t2
    d0 = -1.5 * t2 + 2.0 * t - 0.5
    d1 = 4.5 * t2 - 5.0 * t
    d2 = -4.5 * t2 + 4.0 * t + 0.5
    d3 = 1.5 * t2 - t
    for c in range(4):
        p0 = irr[c, i - 1]
        p1 = irr[c, i]
        p2 = irr[c, i + 1]
        p3 = irr[c, i + 2]
        v = b0 * p0 + b1 * p1 + b2 * p2 + b3 * p3
        s = (d0 * p0 + d1 * p1 + d2 * p2 + d3 * p3) / dx
        out[c, 0] = w * v
        out[c, 1] = w * s + dw * v
