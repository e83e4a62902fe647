"""Numerical linearisation of the vehicle on rigid track about its static equilibrium.

Used for verification: the suspension stiffness matrix (compared with the paper's eqs. 14-15)
and a frequency-domain solution of the linearised model (compared with the nonlinear time
integration).  First-order state ``z = [X (35), V (35), u_yd (n_yd)]``; rail-head inputs
``r = rails.ravel()`` (float64[48] = 4 wheelsets x 2 rails x [y, z, phi, y_dot, z_dot, phi_dot]).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from vtsafety.dynamics import kernel as K


class LinearModel(NamedTuple):
    """``z_dot = A z + B r``, wheel loads ``P = P0 + C z + D r`` (all about the equilibrium)."""

    A: np.ndarray  # float64[n, n]
    B: np.ndarray  # float64[n, 48]
    C: np.ndarray  # float64[8, n]
    D: np.ndarray  # float64[8, 48]
    z0: np.ndarray  # float64[n]
    P0: np.ndarray  # float64[8]


def _eval(model, kp, z, r, n_yd):
    zdot = np.zeros(70 + n_yd)
    p = np.zeros(8)
    K.state_derivative(model.vehicle, kp, model.contact_conical, model.contact_profile, z[:35].copy(), z[35:70].copy(),
                       z[70:].copy(), r.reshape(4, 2, 6).copy(), zdot, p)
    return zdot, p


def linearise(model, X0: np.ndarray, speed: float, kp, *, h: float = 1e-7) -> LinearModel:
    """Central-difference Jacobians of the state derivative at ``X0`` (velocities zero)."""
    kp = kp._replace(speed=float(speed))
    n_yd = model.vehicle.yd_body.shape[0]
    n = 70 + n_yd
    z0 = np.zeros(n)
    z0[:35] = X0
    r0 = np.zeros(48)
    f0, p0 = _eval(model, kp, z0, r0, n_yd)
    A = np.zeros((n, n))
    C = np.zeros((8, n))
    for i in range(n):
        zp = z0.copy()
        zm = z0.copy()
        zp[i] += h
        zm[i] -= h
        fp, pp = _eval(model, kp, zp, r0, n_yd)
        fm, pm = _eval(model, kp, zm, r0, n_yd)
        A[:, i] = (fp - fm) / (2 * h)
        C[:, i] = (pp - pm) / (2 * h)
    B = np.zeros((n, 48))
    D = np.zeros((8, 48))
    for i in range(48):
        rp = r0.copy()
        rm = r0.copy()
        rp[i] += h
        rm[i] -= h
        fp, pp = _eval(model, kp, z0, rp, n_yd)
        fm, pm = _eval(model, kp, z0, rm, n_yd)
        B[:, i] = (fp - fm) / (2 * h)
        D[:, i] = (pp - pm) / (2 * h)
    return LinearModel(A, B, C, D, z0, p0)


def suspension_stiffness(model, *, h: float = 1e-6) -> np.ndarray:
    """Stiffness matrix K = -dF/dX [N/m, N/rad, ...] of the vehicle-internal elements only.

    Contact forces excluded (wheelsets free of the rails), velocities and damper states zero.
    """
    from vtsafety.line.kernels import N_FRAME
    from vtsafety.vehicle.forces import vehicle_forces

    veh = model.vehicle
    n_yd = veh.yd_body.shape[0]
    Kmat = np.zeros((35, 35))
    for i in range(35):
        cols = []
        for sgn in (1.0, -1.0):
            X = np.zeros(35)
            X[i] = sgn * h
            F = np.zeros(35)
            vehicle_forces(veh, X, np.zeros(35), np.zeros(n_yd), 0.0, F, np.zeros(n_yd), np.zeros(16),
                           np.zeros((7, N_FRAME)), False)
            cols.append(F)
        Kmat[:, i] = -(cols[0] - cols[1]) / (2 * h)
    return Kmat


def harmonic_vertical_response(lin: LinearModel, model, speed: float, wavelength: float,
                               amplitude: float):
    """Complex amplitudes of the state and wheel loads under an in-phase vertical rail wave.

    Both rails carry ``eta(x) = amplitude * exp(i k x)``, k = 2 pi / wavelength; wheelset j sees
    it delayed by its distance behind the leading wheelset.  Returns (Z, P) with
    ``z(t) = Re(Z exp(i omega t))`` for the leading-wheelset position ``s = V t``.
    """
    k = 2 * np.pi / wavelength
    omega = k * speed
    veh = model.vehicle
    r = np.zeros(48, dtype=complex)
    for j in range(4):
        lag = veh.x_wheelset[0] - veh.x_wheelset[j]
        e = amplitude * np.exp(-1j * k * lag)
        for side in range(2):
            base = 12 * j + 6 * side
            r[base + 1] = e  # z
            r[base + 4] = 1j * omega * e  # z_dot
    n = lin.A.shape[0]
    Z = np.linalg.solve(1j * omega * np.eye(n) - lin.A, lin.B @ r)
    P = lin.C @ Z + lin.D @ r
    return Z, P, omega
