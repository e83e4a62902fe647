"""Alignment by segments -- tangent, transition, circular curve -- turned into line knots.

A transition ramps curvature and cant linearly from the segment before it to the segment after
it (a clothoid with a linear cant ramp); a tangent and a curve hold them constant.  A curve
directly after a tangent (or two curves in a row) is a curvature step, which
:func:`alignment_warnings` reports.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

from vtsafety.line.geometry import roll_angle


class Segment(NamedTuple):
    """One alignment element (SI): ``kind`` tangent / transition / curve; ``radius`` [m] and
    ``cant`` [m] of a curve, ``direction`` +1 for a left-hand curve, -1 for a right-hand one."""

    kind: str
    length: float
    radius: float = 0.0
    direction: int = 1
    cant: float = 0.0


def _values(seg: Segment, rail_spacing: float) -> tuple[float, float]:
    if seg.kind == "tangent":
        return 0.0, 0.0
    if seg.kind == "curve":
        return seg.direction / seg.radius, -seg.direction * roll_angle(seg.cant, rail_spacing)
    raise ValueError(f"no fixed curvature for a {seg.kind!r} segment")


def alignment_knots(segments: Sequence[Segment], *, start: float = 0.0,
                    rail_spacing: float = 1.5) -> list[tuple[float, float, float]]:
    """Knots ``(s, kappa, phi)`` of consecutive segments starting at distance ``start`` [m].

    A transition takes its end values from its neighbours (tangent and level before the first
    segment and after the last one).
    """
    segs = list(segments)
    for i, seg in enumerate(segs):
        if seg.kind not in ("tangent", "transition", "curve"):
            raise ValueError(f"segment {i + 1}: unknown kind {seg.kind!r}")
        if not seg.length >= 0.0:
            raise ValueError(f"segment {i + 1}: length must be >= 0")
        if seg.kind == "curve" and not seg.radius > 0.0:
            raise ValueError(f"segment {i + 1}: a curve needs a radius > 0")
    knots = []
    s = start
    for i, seg in enumerate(segs):
        if seg.kind == "transition":
            before = _values(segs[i - 1], rail_spacing) if i > 0 and segs[i - 1].kind != "transition" else (0.0, 0.0)
            after = (_values(segs[i + 1], rail_spacing)
                     if i + 1 < len(segs) and segs[i + 1].kind != "transition" else (0.0, 0.0))
            knots.append((s, *before))
            knots.append((s + seg.length, *after))
        else:
            c, p = _values(seg, rail_spacing)
            knots.append((s, c, p))
            knots.append((s + seg.length, c, p))
        s += seg.length
    # merge duplicate knots (equal distance and values)
    out: list[tuple[float, float, float]] = []
    for k in knots:
        if out and out[-1] == k:
            continue
        out.append(k)
    if out and (out[-1][1] != 0.0 or out[-1][2] != 0.0):
        out.append((out[-1][0], 0.0, 0.0))  # after the last segment: tangent again
    return out


def alignment_warnings(segments: Sequence[Segment]) -> list[str]:
    """Curvature (or cant) steps between consecutive segments without a transition between them
    (the scenario refuses cant steps; a curvature step is a common idealisation, warned of)."""
    out = []
    segs = list(segments)
    for i in range(len(segs) + 1):
        a = segs[i - 1] if i > 0 else Segment("tangent", 0.0)
        b = segs[i] if i < len(segs) else Segment("tangent", 0.0)
        if "transition" in (a.kind, b.kind):
            continue
        if (a.kind, b.kind) == ("tangent", "tangent"):
            continue
        ca = a.direction / a.radius if a.kind == "curve" else 0.0
        cb = b.direction / b.radius if b.kind == "curve" else 0.0
        ha = a.direction * a.cant if a.kind == "curve" else 0.0
        hb = b.direction * b.cant if b.kind == "curve" else 0.0
        if ca != cb or ha != hb:
            where = f"between segments {i} and {i + 1}" if 0 < i < len(segs) else (
                "at the start of segment 1" if i == 0 else f"at the end of segment {len(segs)}")
            out.append(f"curvature step {where} (no transition): the unbalanced lateral acceleration "
                       "jumps there")
    return out


__all__ = ["Segment", "alignment_knots", "alignment_warnings"]
