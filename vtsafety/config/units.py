"""Physical quantities at the configuration boundary.

Every dimensional field of a scenario accepts either a plain number, read in the SI unit that its
description ends with (``[m/s]``, ``[N/m]`` ...), or a string ``"<number> <unit>"`` in any unit of
the same dimension listed here (``"350 km/h"``, ``"13 kN"``, ``"60 kN/mm"``).  The value is
converted to SI once, when the scenario is validated; nothing downstream sees non-SI numbers.
"""

from __future__ import annotations

import math
import re

# dimension -> {unit spelling: factor to SI}
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3},
    "speed": {"m/s": 1.0, "km/h": 1.0 / 3.6, "kmh": 1.0 / 3.6, "kph": 1.0 / 3.6},
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "g": 9.80665},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6},
    "frequency": {"Hz": 1.0, "kHz": 1e3},
    "mass": {"kg": 1.0, "t": 1e3},
    "inertia": {"kg*m^2": 1.0, "kg·m²": 1.0, "kg*m2": 1.0, "t*m^2": 1e3},
    "force": {"N": 1.0, "kN": 1e3, "MN": 1e6},
    "stiffness": {"N/m": 1.0, "kN/m": 1e3, "MN/m": 1e6, "kN/mm": 1e6, "N/mm": 1e3},
    "damping": {"N*s/m": 1.0, "N·s/m": 1.0, "Ns/m": 1.0, "kN*s/m": 1e3, "kN·s/m": 1e3, "kNs/m": 1e3},
    "area_stiffness": {"N/m^3": 1.0, "MN/m^3": 1e6, "MPa/m": 1e6},
    "area_damping": {"N*s/m^3": 1.0, "kN*s/m^3": 1e3},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "density": {"kg/m^3": 1.0, "t/m^3": 1e3},
    "mass_per_length": {"kg/m": 1.0},
    "second_moment": {"m^4": 1.0, "cm^4": 1e-8, "mm^4": 1e-12},
    "torsional_rigidity": {"N*m^2": 1.0, "N·m²": 1.0},
    "rotational_stiffness": {"N*m/rad": 1.0, "N·m/rad": 1.0, "kN*m/rad": 1e3, "MN*m/rad": 1e6},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0, "mrad": 1e-3},
    "rotational_inertia_per_length": {"kg*m": 1.0, "kg·m": 1.0},
    "dimensionless": {"": 1.0, "%": 0.01},
}

SI_UNIT: dict[str, str] = {
    "length": "m",
    "speed": "m/s",
    "acceleration": "m/s^2",
    "time": "s",
    "frequency": "Hz",
    "mass": "kg",
    "inertia": "kg*m^2",
    "force": "N",
    "stiffness": "N/m",
    "damping": "N*s/m",
    "area_stiffness": "N/m^3",
    "area_damping": "N*s/m^3",
    "pressure": "Pa",
    "density": "kg/m^3",
    "mass_per_length": "kg/m",
    "second_moment": "m^4",
    "torsional_rigidity": "N*m^2",
    "rotational_stiffness": "N*m/rad",
    "angle": "rad",
    "rotational_inertia_per_length": "kg*m",
    "dimensionless": "-",
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def to_si(value, dimension: str) -> float:
    """Convert a number (already SI) or a ``"<number> <unit>"`` string to SI.

    Raises ``ValueError`` with the list of accepted units when the unit is unknown; pydantic turns
    it into a located message.
    """
    if isinstance(value, bool):
        raise ValueError("expected a number or a '<number> <unit>' string, got a boolean")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"expected a number or a '<number> <unit>' string, got {type(value).__name__}")
    match = _QUANTITY.match(value)
    if not match:
        raise ValueError(f"cannot read {value!r} as '<number> <unit>'")
    number, unit = float(match.group(1)), match.group(2)
    table = UNITS[dimension]
    if unit not in table:
        accepted = ", ".join(repr(u) for u in table if u) or "none"
        raise ValueError(f"unit {unit!r} is not a {dimension.replace('_', ' ')} unit (accepted: {accepted})")
    return number * table[unit]


def kmh(speed_ms):
    """Speed in km/h from m/s, rounded to 1e-9 km/h: 300 km/h read in as 300/3.6 m/s comes back as
    exactly 300.0 (not 300.00000000000006), so that ``speed_kmh == 300`` selects it in a table.
    Works on floats and numpy arrays."""
    import numpy as np

    value = np.round(np.asarray(speed_ms, dtype=float) * 3.6, 9)
    return float(value) if value.ndim == 0 else value
