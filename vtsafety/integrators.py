"""The two time integrators of the coupled model, each written once (DESIGN 2.4).

**Zhai's explicit two-step method** (Zhai 1996) advances the vehicle, the anti-yaw dampers'
series deformations and the rails' modal coordinates::

    X_{n+1} = X_n + V_n dt + (1/2 + psi) A_n dt^2 - psi A_{n-1} dt^2
    V_{n+1} = V_n + (1 + phi) A_n dt - phi A_{n-1} dt

with psi = phi = 1/2 (second order), and psi = phi = 0 on the first step (no A_{-1}).
:func:`zhai_coefficients` folds dt into four factors once per step; :func:`zhai_displacement`
and :func:`zhai_velocity` apply them to one coordinate.

**Average-acceleration Newmark** (beta = 1/4, gamma = 1/2; unconditionally stable) advances the
slab and its supporting layer implicitly: :func:`newmark_coefficients` gives the factors of the
effective stiffness ``K + a0 M + a1 C`` and of the right-hand side, :func:`newmark_state` the
velocity and acceleration at n + 1 from the new displacement.
"""

from __future__ import annotations

from vtsafety._jit import njit

#: Zhai's parameters after the first step (second-order accurate)
ZHAI_PSI = 0.5
ZHAI_PHI = 0.5


@njit(inline="always")
def zhai_coefficients(dt, psi, phi):
    """(c_a, c_ap, d_a, d_ap): X += V dt + c_a A - c_ap A_prev, V += d_a A - d_ap A_prev."""
    return (0.5 + psi) * dt * dt, psi * dt * dt, (1.0 + phi) * dt, phi * dt


@njit(inline="always")
def zhai_displacement(x, v, a, a_prev, dt, c_a, c_ap):
    """Zhai's predicted displacement at n + 1."""
    return x + (v * dt + c_a * a - c_ap * a_prev)


@njit(inline="always")
def zhai_velocity(v, a, a_prev, d_a, d_ap):
    """Zhai's predicted velocity at n + 1."""
    return v + (d_a * a - d_ap * a_prev)


@njit(inline="always")
def newmark_coefficients(dt):
    """(a0, a1, a2, h) = (4/dt^2, 2/dt, 4/dt, dt/2): effective stiffness K + a0 M + a1 C,
    right-hand side F + M (a0 u + a2 v + a) + C (a1 u + v)."""
    return 4.0 / (dt * dt), 2.0 / dt, 4.0 / dt, 0.5 * dt


@njit(inline="always")
def newmark_state(u_new, u, v, a, a0, a2, h):
    """(v_new, a_new) of the average-acceleration rule from the new displacement."""
    a_new = a0 * (u_new - u) - a2 * v - a
    return v + h * (a + a_new), a_new


__all__ = ["ZHAI_PHI", "ZHAI_PSI", "newmark_coefficients", "newmark_state", "zhai_coefficients",
           "zhai_displacement", "zhai_velocity"]
