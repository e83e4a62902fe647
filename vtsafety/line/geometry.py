"""Design geometry of the line: curvature and cant as functions of the distance along the line.

The alignment is given by knots ``(s_i, kappa_i, phi_i)``: distance along the line [m],
horizontal curvature [1/m] (positive: the centre of the curve to the left, the track frame's +y)
and the roll angle of the track plane [rad] (positive: the left rail up, so a left-hand curve
with cant has ``phi < 0``).  Between consecutive knots both vary linearly -- constant on a
tangent or a circular curve, a linear ramp on a transition, which makes the curvature ramp a
clothoid and the cant ramp linear in the roll angle (``cant = s_c sin(phi)``, within 0.2 % of
linear in the cant height for 200 mm).  Two knots at the same distance are a step (a curve without
a transition).  Before the first knot the line is tangent and level; after the last it keeps
the last knot's values.

The kernel reads the line through a table of segments, one row each::

    s0, kappa0, dkappa, theta0, integral0, phi0, dphi

with ``theta`` the heading change since the line's start (the integral of the curvature) and
``integral`` the integral of ``theta``; both are exact (polynomial) within a segment, so that
the lateral offset between two points of the line in the frame of the first, ``I(s_b) - I(s_a)
- theta(s_a) (s_b - s_a)``, is exact to first order in the heading difference, transitions
included.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

#: distance of the table's leading tangent row [m]: far before any run
LINE_START = -1.0e6

COLS = 7
S0, KAPPA0, DKAPPA, THETA0, INTEGRAL0, PHI0, DPHI = range(COLS)


class LineModel(NamedTuple):
    """The line's design geometry, compiled for the kernel.

    Attributes
    ----------
    table : float64[n_seg, 7]
        Segments (columns ``S0 ... DPHI``, module docstring), the first a tangent from
        ``LINE_START``.
    curved : bool
        False when the line is tangent and level everywhere: the kernel then skips every curve
        term, so that tangent-track runs are bit-identical to a model without a line.
    rail_spacing : float
        Lateral distance of the rails' running-circle contact points the cant refers to
        (``cant = rail_spacing * sin(|phi|)``) [m].
    rounding : float
        Length over which the changes of the curvature and cant rates at the ends of the
        transitions are spread (the frames' angular accelerations) [m].
    """

    table: np.ndarray
    curved: bool
    rail_spacing: float
    rounding: float = 5.0


def tangent_line(rail_spacing: float = 1.5) -> LineModel:
    """A straight, level line."""
    return build_line([], rail_spacing=rail_spacing)


def build_line(knots: Sequence[tuple[float, float, float]], *, rail_spacing: float = 1.5,
               rounding: float = 5.0) -> LineModel:
    """Compile knots ``(s [m], kappa [1/m], phi [rad])`` into a :class:`LineModel`.

    Raises ``ValueError`` when the distances decrease, a value is not finite, or three knots
    share a distance.
    """
    k = np.asarray(list(knots), dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(k)):
        raise ValueError("line knots must be finite")
    if k.shape[0] and np.any(np.diff(k[:, 0]) < 0):
        raise ValueError("line knots must be in increasing distance")
    if k.shape[0] > 2 and np.any((np.diff(k[:, 0])[:-1] == 0) & (np.diff(k[:, 0])[1:] == 0)):
        raise ValueError("at most two line knots may share a distance (a step)")
    if k.shape[0] and k[0, 0] <= LINE_START:
        raise ValueError(f"line knots must lie after {LINE_START:g} m")
    pts = [(LINE_START, 0.0, 0.0)]
    if k.shape[0]:
        pts.append((float(k[0, 0]), 0.0, 0.0))  # tangent and level up to the first knot
        pts.extend((float(s), float(c), float(p)) for s, c, p in k)
    rows = []
    theta = 0.0
    integral = 0.0
    for i, (s, c, p) in enumerate(pts):
        if i + 1 < len(pts):
            s1, c1, p1 = pts[i + 1]
            length = s1 - s
        else:
            s1, c1, p1, length = s, c, p, 0.0
        if i + 1 < len(pts) and length == 0.0:
            continue  # a step: the next knot starts the following segment
        dk = (c1 - c) / length if length > 0 else 0.0
        dp = (p1 - p) / length if length > 0 else 0.0
        rows.append((s, c, dk, theta, integral, p, dp))
        if length > 0:
            integral += theta * length + c * length**2 / 2.0 + dk * length**3 / 6.0
            theta += c * length + dk * length**2 / 2.0
    table = np.ascontiguousarray(np.array(rows, dtype=float).reshape(-1, COLS))
    curved = bool(np.any(table[:, [KAPPA0, DKAPPA, PHI0, DPHI]] != 0.0))
    if not rounding > 0.0:
        raise ValueError("the rounding length must be > 0")
    return LineModel(table=table, curved=curved, rail_spacing=float(rail_spacing), rounding=float(rounding))


def evaluate(line: LineModel, s) -> dict[str, np.ndarray]:
    """Curvature, its rate, heading, heading integral, roll angle and its rate at distances ``s``
    (vectorised reference of the kernel's ``line_at``)."""
    s = np.asarray(s, dtype=float)
    t = line.table
    row = np.clip(np.searchsorted(t[:, S0], s, side="right") - 1, 0, t.shape[0] - 1)
    u = s - t[row, S0]
    c0, dk, th0, i0, p0, dp = (t[row, c] for c in (KAPPA0, DKAPPA, THETA0, INTEGRAL0, PHI0, DPHI))
    return {
        "kappa": c0 + dk * u,
        "dkappa": dk + 0.0 * u,
        "theta": th0 + c0 * u + dk * u**2 / 2.0,
        "integral": i0 + th0 * u + c0 * u**2 / 2.0 + dk * u**3 / 6.0,
        "phi": p0 + dp * u,
        "dphi": dp + 0.0 * u,
    }


def cant_height(phi, rail_spacing: float = 1.5):
    """Cant [m] of a track plane rolled by ``phi`` [rad]: ``rail_spacing * sin(|phi|)``."""
    return rail_spacing * np.sin(np.abs(phi))


def roll_angle(cant: float, rail_spacing: float = 1.5) -> float:
    """Magnitude of the track-plane roll angle [rad] of a cant [m]."""
    if not 0.0 <= cant < rail_spacing:
        raise ValueError(f"cant must be in [0, {rail_spacing:g}) m, not {cant:g}")
    return float(np.arcsin(cant / rail_spacing))


def unbalanced_acceleration(speed: float, kappa, phi, g: float = 9.81):
    """Unbalanced lateral acceleration in the track plane [m/s^2], positive towards the outside
    of the curve (cant deficiency): ``sign(kappa) (V^2 kappa cos(phi) + g sin(phi))``."""
    kappa = np.asarray(kappa, dtype=float)
    phi = np.asarray(phi, dtype=float)
    sgn = np.where(kappa < 0.0, -1.0, 1.0)
    return sgn * (speed**2 * kappa * np.cos(phi) + g * np.sin(phi))


def balance_speed(radius: float, cant: float, rail_spacing: float = 1.5, g: float = 9.81) -> float:
    """Speed [m/s] at which the unbalanced lateral acceleration vanishes:
    ``sqrt(g R tan(phi))``, ``sin(phi) = cant / rail_spacing`` (the railway formula
    ``sqrt(g R h / s)`` is its first-order form, 0.3 % lower at 175 mm)."""
    return float(np.sqrt(g * radius * np.tan(roll_angle(cant, rail_spacing))))


__all__ = [
    "LineModel",
    "LINE_START",
    "balance_speed",
    "build_line",
    "cant_height",
    "evaluate",
    "roll_angle",
    "tangent_line",
    "unbalanced_acceleration",
]
