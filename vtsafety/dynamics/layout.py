"""The run layout: where a run starts, where its outputs fall, and which irregularity grid it reads.

One source for every layer: the scenario steps plan the irregularity grid and the stored output
positions with :func:`planned_layout`; the coupled model reads the same quantities from the grid
it is given with :func:`grid_layout`.  On a planned grid both agree to round-off (the leading
wheelset starts at running distance 0 and the outputs fall on ``lead_in + k * output_spacing``).

Running distance is that of the leading wheelset.  At the start the whole vehicle stands on the
grid with ``START_NODES`` grid intervals behind its trailing wheelset; the grid ends ``END_MARGIN``
beyond the run, and the track segment of a flexible track holds ``TRACK_SLACK`` beyond it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: grid intervals between the grid's first node and the trailing wheelset at the start
START_NODES = 2
#: grid beyond the end of the run [m]
END_MARGIN = 5.0
#: length a flexible track's segment holds beyond lead-in + evaluation window [m] (the start may
#: lie a few grid intervals off 0 on a grid not planned here)
TRACK_SLACK = 5.0


class RunLayout(NamedTuple):
    """Positions of one run (running distance of the leading wheelset) [m]."""

    grid_start: float  # first node of the irregularity grid
    grid_spacing: float  # interval of the irregularity grid
    s_start: float  # leading wheelset at the start of the run (static equilibrium)
    s_out0: float  # first output position (start of the evaluation window)
    dx_out: float  # output spacing
    n_out: int  # number of outputs
    run_length: float  # lead-in + evaluation window (the nominal run from s_start)

    @property
    def s_end(self) -> float:
        """Last output position."""
        return self.s_out0 + (self.n_out - 1) * self.dx_out

    @property
    def grid_needed_to(self) -> float:
        """The grid must reach this far (two intervals of interpolation beyond the last output)."""
        return self.s_end + 2 * self.grid_spacing

    def positions(self) -> np.ndarray:
        """The output positions, float64[n_out]."""
        return self.s_out0 + self.dx_out * np.arange(self.n_out)

    def n_steps(self, speed: float, dt: float) -> int:
        """Time steps from the start to past the last output."""
        return int(np.ceil((self.s_end - self.s_start) / (speed * dt))) + 2


def n_outputs(evaluation_length: float, output_spacing: float) -> int:
    """Outputs over the evaluation window, both ends included (a window not a whole number of
    spacings long ends at the last whole one)."""
    return int(math.floor(evaluation_length / output_spacing + 1e-9)) + 1


def grid_layout(vehicle_length: float, grid_start: float, grid_spacing: float, lead_in: float,
                evaluation_length: float, output_spacing: float) -> RunLayout:
    """The layout of a run on a given irregularity grid (first node, interval)."""
    s_start = float(grid_start) + vehicle_length + START_NODES * float(grid_spacing)
    s_out0 = s_start + lead_in
    return RunLayout(float(grid_start), float(grid_spacing), s_start, s_out0, float(output_spacing),
                     n_outputs(evaluation_length, output_spacing), float(lead_in + evaluation_length))


def planned_layout(vehicle_length: float, grid_spacing: float, lead_in: float, evaluation_length: float,
                   output_spacing: float) -> RunLayout:
    """The layout a scenario plans: the grid starts so that the leading wheelset starts at 0 and
    the outputs fall exactly on ``lead_in + k * output_spacing``."""
    return RunLayout(-vehicle_length - START_NODES * grid_spacing, float(grid_spacing), 0.0, float(lead_in),
                     float(output_spacing), n_outputs(evaluation_length, output_spacing),
                     float(lead_in + evaluation_length))


def planned_grid(layout: RunLayout) -> np.ndarray:
    """The irregularity grid of a planned layout: from ``grid_start`` to ``END_MARGIN`` beyond
    the run, float64[n_x]."""
    stop = layout.s_start + layout.run_length + END_MARGIN
    n = int(math.ceil((stop - layout.grid_start) / layout.grid_spacing)) + 1
    return layout.grid_start + layout.grid_spacing * np.arange(n)


def track_run_length(lead_in: float, evaluation_length: float) -> float:
    """Running distance a flexible track's segment must hold [m]."""
    return float(lead_in + evaluation_length + TRACK_SLACK)


__all__ = ["END_MARGIN", "START_NODES", "TRACK_SLACK", "RunLayout", "grid_layout", "n_outputs", "planned_grid",
           "planned_layout", "track_run_length"]
