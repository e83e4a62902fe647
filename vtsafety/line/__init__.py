"""The line: design geometry (curvature, cant) along the distance, read by the step kernel.

The irregularity is the other position-dependent input; it is superposed on the design
geometry (the rails' irregular positions are measured in the track frame that follows the line).
See ``docs/curved-track.md`` for the equations the design geometry adds.
"""

from vtsafety.line.alignment import Segment, alignment_knots, alignment_warnings
from vtsafety.line.geometry import (
    LINE_START,
    LineModel,
    balance_speed,
    build_line,
    cant_height,
    evaluate,
    roll_angle,
    tangent_line,
    unbalanced_acceleration,
)

__all__ = [
    "LINE_START",
    "LineModel",
    "Segment",
    "alignment_knots",
    "alignment_warnings",
    "balance_speed",
    "build_line",
    "cant_height",
    "evaluate",
    "roll_angle",
    "tangent_line",
    "unbalanced_acceleration",
]
