"""The safety indices: one table, shared by every layer.

Each :class:`Index` names an aggregated channel of the simulator and says what it is (units,
physical quantity, description), how its limit applies (``upper``: value <= limit;
``absolute``: |value| <= limit), which entry of the scenario's limits (``evaluation.limits`` and
the named limit sets) gives the limit, and whether it exists on every line or only on curved
ones.  From it come the simulator's channel names, units and descriptions and the order of the
aggregates the step kernel writes (``vtsafety.dynamics.indices``), the resolved limits and limit
kinds of a scenario (``vtsafety.config``), the default indices of the density evolution
(``vtsafety.pdem.store``), and the report's labels.  A new index is one row here plus its
computation in the kernel.
"""

from __future__ import annotations

from typing import NamedTuple


class Index(NamedTuple):
    """One safety index."""

    name: str  # channel name
    units: str  # SI units ("1": dimensionless)
    quantity: str  # physical name for labels
    description: str  # channel description (HDF5 metadata)
    limit_kind: str  # "upper" or "absolute"
    limit: str  # key of the limit in evaluation.limits / the named limit sets
    curved_only: bool = False  # written and evaluated on curved lines only
    guiding: bool = False  # a guiding (lateral wheel-rail) quantity: shown against cant deficiency


#: The rule "10 kN + P0/3" of a limit (Prud'homme's limit, EN 14363's track shift force), P0 the
#: static axle load; a limit set may give it in place of a number.
PRUDHOMME = "10kN+P0/3"

INDICES: tuple[Index, ...] = (
    Index("load_reduction_left", "1", "wheel load reduction ΔP/P", "Largest wheel load reduction rate of the left wheels",
          "upper", "load_reduction"),
    Index("load_reduction_right", "1", "wheel load reduction ΔP/P",
          "Largest wheel load reduction rate of the right wheels", "upper", "load_reduction"),
    Index("derailment_left", "1", "derailment coefficient Q/P",
          "Largest derailment coefficient |Q|/P of the left wheels", "upper", "derailment", guiding=True),
    Index("derailment_right", "1", "derailment coefficient Q/P",
          "Largest derailment coefficient |Q|/P of the right wheels", "upper", "derailment", guiding=True),
    Index("wheelset_lateral_force", "N", "wheelset lateral force H",
          "Largest wheelset lateral force |H| of the four wheelsets", "absolute", "wheelset_lateral_force",
          guiding=True),
    Index("carbody_acc_vertical", "m/s^2", "car-body vertical acceleration",
          "Car-body vertical acceleration at the evaluated floor point(s): the signed value of largest magnitude "
          "(evaluation.carbody_points; paper: the reference point 0)", "absolute", "carbody_acc_vertical"),
    Index("carbody_acc_lateral", "m/s^2", "car-body lateral acceleration",
          "Car-body lateral acceleration at the evaluated floor point(s): the signed value of largest magnitude "
          "(evaluation.carbody_points; paper: the reference point 0)", "absolute", "carbody_acc_lateral"),
    Index("track_shift_force", "N", "track shift force ΣY (2 m)",
          "Largest track shift force |SY| (2 m sliding mean) of the four wheelsets", "absolute", "track_shift_force",
          curved_only=True, guiding=True),
)

BY_NAME = {ix.name: ix for ix in INDICES}

#: The seven indices of the paper (section 3.2, Table 3), on every line.
PAPER_INDICES = tuple(ix.name for ix in INDICES if not ix.curved_only)
#: Indices evaluated in addition on a curved line (EN 14363's track shift force).
CURVE_INDICES = tuple(ix.name for ix in INDICES if ix.curved_only)
#: The curve channel kept beside the indices (the quasi-static cant deficiency of each speed).
CURVE_CHANNELS = ("unbalanced_acceleration",)
#: How each index's limit applies.
LIMIT_KINDS = {ix.name: ix.limit_kind for ix in INDICES}


def line_indices(curved: bool) -> tuple[Index, ...]:
    """The indices of a tangent (``curved=False``) or curved line, in table order."""
    return tuple(ix for ix in INDICES if curved or not ix.curved_only)


__all__ = ["BY_NAME", "CURVE_CHANNELS", "CURVE_INDICES", "INDICES", "LIMIT_KINDS", "PAPER_INDICES", "PRUDHOMME",
           "Index", "line_indices"]
