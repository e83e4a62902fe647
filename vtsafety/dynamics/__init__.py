"""The coupled vehicle-track model: one deterministic run per sample.

API
---
>>> from vtsafety.dynamics import build_model, run_sample, VehicleParams, SolverParams
>>> model = build_model(VehicleParams(), track=None, contact=None)      # doctest: +SKIP
>>> res = run_sample(model, x=x, rail_irregularity=irr, speed=350 / 3.6)  # doctest: +SKIP
>>> res.status, res.histories.shape                                       # doctest: +SKIP

* :class:`VehicleParams` — the 35-DOF vehicle (paper Table 2 + CRH380A-type data).
* :class:`SolverParams` — time step, Zhai's psi/phi, lead-in, evaluation length, output spacing,
  contact-loss and lateral-excursion limits.
* :class:`EvaluationParams` — low-pass cut-off, car-body floor points, static wheel load.
* :func:`build_model` → :class:`CoupledModel`; :func:`run_sample` → :class:`RunResult`.
* ``CHANNELS``, ``CHANNEL_UNITS``, ``CHANNEL_DESCRIPTIONS`` for the default evaluation (three
  floor points); a model with other floor points carries its own in ``model.channels``.
* Status codes ``RUN_OK``, ``RUN_NONFINITE``, ``RUN_CONTACT_LOST``, ``RUN_UNSTABLE``,
  ``RUN_DERAILED``, ``RUN_INPUT``, ``RUN_STATIC_FAILED`` (``STATUS_NAMES`` maps them to text).

Conventions: track frame x forward, y left, z up; running distance ``position`` is that of the
leading wheelset; wheel ``w{j}{L,R}`` is the left/right wheel of wheelset j (1 leading).

Run layout (``vtsafety.dynamics.layout``, the one definition every layer uses): the leading
wheelset starts at ``x[0] + vehicle length + 2 dx`` (whole vehicle on the irregularity grid),
at the static equilibrium on perfect track (the irregularity fades in over
``SolverParams.ramp_length``), runs ``lead_in`` and then ``evaluation_length`` metres; the grid
must reach two intervals beyond the last output (else status ``RUN_INPUT``).
``planned_layout``/``planned_grid`` give the grid on which the start is running distance 0.

Contact: pass ``contact=vtsafety.contact.build_contact_model(...)`` (profile based; the table
geometry mode is about twice as fast) or a :class:`~vtsafety.dynamics.conical.ConicalContact`
(closed-form verification contact, also the default when ``contact=None``).

Track: ``track=None`` is rigid track; a ``vtsafety.track.TrackParams`` gives the flexible track,
whose ``run_length`` and ``vehicle_length`` are set by :func:`build_model` from the solver's run
layout and the vehicle (the segment holds the whole run).

A failed sample never raises: ``RunResult.status`` / ``reason`` say what happened, histories
are NaN from where it stopped and the extremes are NaN.  Invalid arguments (shapes, a
non-uniform grid, speed <= 0, dt above the rail's stability limit) raise ``ValueError``.
"""

from __future__ import annotations

from vtsafety.dynamics.indices import AGGREGATES, channel_table, sperling_index
from vtsafety.dynamics.model import (
    RUN_CONTACT_LOST,
    RUN_DERAILED,
    RUN_INPUT,
    RUN_NONFINITE,
    RUN_OK,
    RUN_STATIC_FAILED,
    RUN_UNSTABLE,
    STATUS_NAMES,
    CoupledModel,
    EvaluationParams,
    RunResult,
    SolverParams,
    build_model,
    compile_kernels,
    run_sample,
    static_equilibrium,
)
from vtsafety.vehicle import VehicleParams

CHANNELS, CHANNEL_UNITS, CHANNEL_DESCRIPTIONS = channel_table(len(EvaluationParams().floor_points))

__all__ = [
    "AGGREGATES",
    "CHANNELS",
    "CHANNEL_DESCRIPTIONS",
    "CHANNEL_UNITS",
    "CoupledModel",
    "EvaluationParams",
    "RUN_CONTACT_LOST",
    "RUN_DERAILED",
    "RUN_INPUT",
    "RUN_NONFINITE",
    "RUN_OK",
    "RUN_STATIC_FAILED",
    "RUN_UNSTABLE",
    "RunResult",
    "STATUS_NAMES",
    "SolverParams",
    "VehicleParams",
    "build_model",
    "compile_kernels",
    "channel_table",
    "run_sample",
    "sperling_index",
    "static_equilibrium",
]
