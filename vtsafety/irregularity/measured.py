"""Measured track irregularities from a CSV file, as a deterministic input.

File format
-----------
Plain text, comma separated.  Lines starting with ``#`` and blank lines are ignored.  The first
other line is the header; it names five columns, in any order, case-insensitive:

``mileage``, ``vertical``, ``alignment``, ``cross_level``, ``gauge``

(``cross-level``, ``crosslevel`` and ``gage`` are accepted spellings).  Each name may carry its
unit in brackets: ``mileage [m]`` or ``[km]``; the components ``[m]`` or ``[mm]``.  Components
without a bracketed unit take the ``units`` argument (default metres).  Example::

    # line 17, measured 2023-05-04, detrended
    mileage [m], vertical [mm], alignment [mm], cross_level [mm], gauge [mm]
    0.00, 0.12, -0.30, 0.05, 0.40
    0.25, 0.15, -0.28, 0.06, 0.38

Meaning and signs are those of :data:`~vtsafety.irregularity.spectra.COMPONENTS`: vertical
profile positive up, alignment positive to the left, cross level = left minus right rail
height, gauge positive when the track is wider than nominal.  Mileage must increase strictly.

Errors are :class:`~vtsafety.errors.ConfigError` located as ``file:line: message``.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass

import numpy as np

from vtsafety.errors import ConfigError
from vtsafety.irregularity.spectra import COMPONENTS

_ALIASES = {
    "mileage": "mileage",
    "x": "mileage",
    "vertical": "vertical",
    "alignment": "alignment",
    "cross_level": "cross_level",
    "cross-level": "cross_level",
    "crosslevel": "cross_level",
    "gauge": "gauge",
    "gage": "gauge",
}
_LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
_MILEAGE_UNITS = {"m": 1.0, "km": 1e3}
#: Irregularities larger than this [m] in a file read as metres are almost surely millimetres.
PLAUSIBLE_MAX = 0.2

_HEADER_RE = re.compile(r"^\s*([A-Za-z_\-]+)\s*(?:\[\s*([A-Za-z]+)\s*\])?\s*$")


@dataclass(frozen=True)
class MeasuredIrregularity:
    """A measured irregularity record.

    Attributes
    ----------
    mileage : float64[n]
        Positions along the track, strictly increasing [m].
    irregularity : float64[4, n]
        (vertical, alignment, cross_level, gauge) [m].
    source : str
        File it was read from.
    """

    mileage: np.ndarray
    irregularity: np.ndarray
    source: str = ""

    def resample(self, x_new, *, wavelength_min: float | None = None, wavelength_max: float | None = None) -> np.ndarray:
        """Values at new positions, optionally band-limited first.

        Parameters
        ----------
        x_new : float64[n_x]
            Positions [m], inside the measured mileage range (no extrapolation).
        wavelength_min : float, optional
            Low-pass: remove wavelengths shorter than this [m] (zero-phase 4th-order
            Butterworth, applied forward and backward on a uniform grid at the file's median
            spacing) before interpolation.  Must exceed two such spacings (Nyquist).
        wavelength_max : float, optional
            High-pass: remove wavelengths longer than this [m], same filter.  Its start-up
            transient decays over a few ``wavelength_max`` from each end of the record: give a
            record that extends that far beyond the positions needed.

        Returns
        -------
        float64[4, n_x]
            (vertical, alignment, cross_level, gauge) at ``x_new`` [m], linear interpolation.
        """
        x_new = np.asarray(x_new, dtype=np.float64)
        if x_new.ndim != 1 or not np.all(np.isfinite(x_new)):
            raise ConfigError("resample positions must be a finite one-dimensional array [m]")
        lo, hi = self.mileage[0], self.mileage[-1]
        if x_new.size and (x_new.min() < lo - 1e-9 * max(1.0, abs(lo)) or x_new.max() > hi + 1e-9 * max(1.0, abs(hi))):
            raise ConfigError(
                f"{self.source}: requested positions [{x_new.min():g}, {x_new.max():g}] m lie outside "
                f"the measured mileage [{lo:g}, {hi:g}] m"
            )
        x, y = self.mileage, self.irregularity
        if wavelength_min is not None or wavelength_max is not None:
            x, y = self._band_limited(wavelength_min, wavelength_max)
        out = np.empty((len(COMPONENTS), x_new.size), dtype=np.float64)
        for c in range(len(COMPONENTS)):
            out[c] = np.interp(x_new, x, y[c])
        return out

    def _band_limited(self, wavelength_min, wavelength_max):
        from scipy.signal import butter, sosfiltfilt

        dx = float(np.median(np.diff(self.mileage)))
        n = int(math.floor((self.mileage[-1] - self.mileage[0]) / dx)) + 1
        xu = self.mileage[0] + dx * np.arange(n)
        yu = np.stack([np.interp(xu, self.mileage, row) for row in self.irregularity])
        f_nyq = 0.5 / dx
        if wavelength_min is not None and not (wavelength_min > 2.0 * dx):
            raise ConfigError(f"wavelength_min {wavelength_min} m must exceed twice the sampling interval {dx:g} m")
        if wavelength_max is not None and wavelength_min is not None and not (wavelength_max > wavelength_min):
            raise ConfigError("wavelength_max must exceed wavelength_min")
        if wavelength_min is not None and wavelength_max is not None:
            sos = butter(4, [1.0 / wavelength_max / f_nyq, 1.0 / wavelength_min / f_nyq], btype="bandpass", output="sos")
        elif wavelength_min is not None:
            sos = butter(4, 1.0 / wavelength_min / f_nyq, btype="lowpass", output="sos")
        else:
            sos = butter(4, 1.0 / wavelength_max / f_nyq, btype="highpass", output="sos")
        if n <= 3 * (2 * sos.shape[0] + 1):
            raise ConfigError(f"{self.source}: record too short ({n} samples) to filter")
        return xu, sosfiltfilt(sos, yu, axis=1)


QUOTE_CHARS = 24
"""Most characters of a file's content quoted in an error message.  A located message must show
what it could not read, but a wrong path (a key file, someone else's data) should not have its
content copied into logs and CI output: a short, printable excerpt says enough."""


def _quote(text: str) -> str:
    """``text`` for an error message: printable characters only, at most QUOTE_CHARS of them."""
    clean = "".join(ch if ch.isprintable() else "?" for ch in text)
    return repr(clean if len(clean) <= QUOTE_CHARS else clean[:QUOTE_CHARS] + "...")


def _parse_header(cells: list[str], where: str, units: str) -> tuple[list[str], list[float]]:
    names, factors = [], []
    for cell in cells:
        m = _HEADER_RE.match(cell)
        if not m:
            raise ConfigError(f"{where}: cannot read header cell {_quote(cell)}; expected a name with an optional [unit]")
        raw, unit = m.group(1).lower(), m.group(2)
        name = _ALIASES.get(raw)
        if name is None:
            raise ConfigError(f"{where}: unknown column {_quote(raw)}; expected mileage, {', '.join(COMPONENTS)}")
        if name in names:
            raise ConfigError(f"{where}: column {name!r} appears twice")
        if name == "mileage":
            unit = unit or "m"
            if unit.lower() not in _MILEAGE_UNITS:
                raise ConfigError(f"{where}: mileage unit [{unit}] not understood; use [m] or [km]")
            factor = _MILEAGE_UNITS[unit.lower()]
        else:
            unit = (unit or units).lower()
            if unit not in _LENGTH_UNITS:
                raise ConfigError(f"{where}: {name} unit [{unit}] not understood; use [m] or [mm]")
            factor = _LENGTH_UNITS[unit]
        names.append(name)
        factors.append(factor)
    missing = [c for c in ("mileage",) + COMPONENTS if c not in names]
    if missing:
        raise ConfigError(f"{where}: header lacks column(s) {', '.join(missing)}")
    return names, factors


def read_measured_csv(path, *, units: str = "m") -> MeasuredIrregularity:
    """Read and validate a measured irregularity CSV (format in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    units : {"m", "mm"}
        Unit of component columns whose header has no ``[unit]``.

    Returns
    -------
    MeasuredIrregularity

    Raises
    ------
    ConfigError
        Missing file, bad header, a row with the wrong number of fields, a non-numeric or
        non-finite value, mileage not strictly increasing, fewer than two rows, or values
        implausibly large for metres (> 0.2 m: probably millimetres) — each located
        ``file:line``.
    """
    if units.lower() not in _LENGTH_UNITS:
        raise ConfigError(f"units must be 'm' or 'mm', got {units!r}")
    fname = os.fspath(path)
    try:
        with open(fname, encoding="utf-8-sig") as fh:
            lines = fh.read().splitlines()
    except FileNotFoundError:
        raise ConfigError(f"{fname}: measured irregularity file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{fname}: cannot read measured irregularity file: {exc}") from None

    header = None
    rows, lineno = [], []
    for i, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        cells = [c.strip() for c in text.split(",")]
        if header is None:
            header = _parse_header(cells, f"{fname}:{i}", units)
            continue
        if len(cells) != len(header[0]):
            raise ConfigError(f"{fname}:{i}: expected {len(header[0])} fields, found {len(cells)}")
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            bad = next(c for c in cells if not _is_float(c))
            raise ConfigError(f"{fname}:{i}: {_quote(bad)} is not a number") from None
        if not all(math.isfinite(v) for v in vals):
            raise ConfigError(f"{fname}:{i}: non-finite value")
        rows.append(vals)
        lineno.append(i)
    if header is None:
        raise ConfigError(f"{fname}: no header line (expected mileage, {', '.join(COMPONENTS)})")
    if len(rows) < 2:
        raise ConfigError(f"{fname}: needs at least two data rows, found {len(rows)}")

    names, factors = header
    data = np.asarray(rows, dtype=np.float64) * np.asarray(factors)
    col = {name: j for j, name in enumerate(names)}
    mileage = np.ascontiguousarray(data[:, col["mileage"]])
    steps = np.diff(mileage)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise ConfigError(f"{fname}:{lineno[k]}: mileage {rows[k][col['mileage']]} does not increase (previous row {rows[k - 1][col['mileage']]})")
    irr = np.stack([data[:, col[c]] for c in COMPONENTS])
    big = np.abs(irr) > PLAUSIBLE_MAX
    if np.any(big):
        c, k = np.argwhere(big)[0]
        raise ConfigError(
            f"{fname}:{lineno[k]}: {COMPONENTS[c]} = {irr[c, k]:g} m is implausibly large for a track "
            f"irregularity; if the file is in millimetres, write [mm] in the header or pass units='mm'"
        )
    mileage.setflags(write=False)
    irr.setflags(write=False)
    return MeasuredIrregularity(mileage=mileage, irregularity=irr, source=fname)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


__all__ = ["MeasuredIrregularity", "read_measured_csv", "PLAUSIBLE_MAX"]
