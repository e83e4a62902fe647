"""The line: the two inputs that vary along the distance, read by the step kernel.

* Design geometry (curvature, cant, their rates): compiled by :func:`build_line` into a segment
  table, read in the step by ``vtsafety.line.kernels`` (``line_at``, ``body_frame``).
* Irregularity: the rails' irregular positions on a uniform grid, superposed on the design
  geometry (measured in the track frame that follows the line), read in the step by
  ``vtsafety.line.irregularity.irregularity_at`` (interpolation and fade-in).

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
