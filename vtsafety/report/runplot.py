"""Figures of a single run: channel histories along the track and their spectra (``vts plot``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from vtsafety.errors import ConfigError, StoreError
from vtsafety.indices import CURVE_CHANNELS, CURVE_INDICES, PAPER_INDICES
from vtsafety.report.data import _strings

#: Channels drawn when none are named: the safety indices the file holds (on a curved line also
#: the unbalanced lateral acceleration and the track shift force).
DEFAULT_CHANNELS = PAPER_INDICES + CURVE_CHANNELS + CURVE_INDICES


def plot_run(histories_path, output, *, point: int = 0, speed_kmh: float | None = None,
             channels: Sequence[str] | None = None, force: bool = False) -> list[Path]:
    """Draw one sample of a histories file; returns the PNG, SVG, CSV (histories) and NAME.psd.csv
    (spectra) written.

    Raises ConfigError for an unknown channel, speed or point, and StoreError for an existing
    output without ``force`` or a sample that did not finish.
    """
    from scipy.signal import welch

    from vtsafety.config.units import kmh
    from vtsafety.io.hdf5 import open_input
    from vtsafety.report.plots import _figure, _limit_lines, _save, _unit, quantity

    stem = Path(output)
    if stem.suffix.lower() in (".png", ".svg", ".csv"):
        stem = stem.with_suffix("")
    targets = [stem.with_suffix(s) for s in (".png", ".svg", ".csv")] + [stem.with_name(stem.name + ".psd.csv")]
    if not force and any(t.exists() for t in targets):
        raise StoreError(f"{next(t for t in targets if t.exists())}: output exists; pass --force to overwrite it")
    if not stem.parent.is_dir():
        raise StoreError(f"{stem.parent}: output directory does not exist")
    with open_input(histories_path, kind="histories") as f:
        names = _strings(f["channel"])
        units = _strings(f["channel_units"])
        speeds = kmh(f["speed"][()])
        if point >= f["point"].size:
            raise ConfigError(f"[point] {point} is outside 0..{f['point'].size - 1}")
        if speed_kmh is None:
            s = 0
        else:
            match = np.flatnonzero(np.abs(speeds - speed_kmh) < 1e-6)
            if not match.size:
                raise ConfigError(f"[speed] {speed_kmh:g} km/h is not in the file ({', '.join(f'{v:g}' for v in speeds)})")
            s = int(match[0])
        wanted = list(channels) if channels else [c for c in DEFAULT_CHANNELS if c in names] or names[:6]
        unknown = [c for c in wanted if c not in names]
        if unknown:
            raise ConfigError(f"[channels] the file has no channel {', '.join(unknown)} (has: {', '.join(names)})")
        if int(f["status"][s, point]) != 1:
            raise StoreError(f"{histories_path}: point {point} at {speeds[s]:g} km/h did not finish "
                             f"({str(f['status_reason'].asstr()[s, point]) or 'not run'})")
        position = f["position"][()]
        idx = [names.index(c) for c in wanted]
        data = np.vstack([f["histories"][s, point, i] for i in idx])
        upper, lower = f["limit_upper"][()], f["limit_lower"][()]
        kinds = _strings(f["limit_kind"])
    dx = float(np.median(np.diff(position))) if position.size > 1 else 1.0
    v = float(speeds[s]) / 3.6
    fig, ax = _figure(len(wanted), 2, size=(11.0, 2.4 * len(wanted) + 0.6))
    header, columns = ["position [m]"], [position]
    psd_columns: list[np.ndarray] = []
    freq = None
    for r, (name, i) in enumerate(zip(wanted, idx)):
        a0, a1 = ax[r, 0], ax[r, 1]
        y = data[r]
        a0.plot(position, y, linewidth=0.8)
        _limit_lines(a0, kinds[i], float(lower[i]), float(upper[i]), vertical=False)
        a0.set_ylabel(quantity(name) + _unit(units[i]), fontsize="small")
        a0.grid(alpha=0.3)
        nper = int(min(y.size, max(16, 2 ** int(math.log2(max(16, y.size // 4))))))
        freq, pxx = welch(y - np.mean(y), fs=1.0 / dx, nperseg=nper)
        a1.semilogy(freq[1:], np.maximum(pxx[1:], 1e-300), linewidth=0.8)
        a1.set_ylabel("PSD" + _unit(f"({units[i]})^2·m" if units[i] not in ("", "1") else "m"), fontsize="small")
        a1.grid(alpha=0.3, which="both")
        header.append(f"{name} [{units[i] or '1'}]")
        columns.append(y)
        psd_columns.append(pxx)
        if r == 0:
            a0.set_title("along the run")
            a1.set_title("power spectral density (Welch)")
            top = a1.secondary_xaxis("top", functions=(lambda fs: fs * v, lambda hz: hz / v))
            top.set_xlabel("frequency at the run's speed [Hz]", fontsize="small")
    ax[-1, 0].set_xlabel("running distance [m]")
    ax[-1, 1].set_xlabel("spatial frequency [1/m]")
    fig.suptitle(f"{Path(histories_path).name}: point {point} at {speeds[s]:g} km/h")
    rows = [[float(c[j]) for c in columns] for j in range(position.size)]
    files = _save(fig, stem, header, rows)
    # the spectra in a CSV of their own
    import csv

    spectra = stem.with_name(stem.name + ".psd.csv")
    with open(spectra, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["spatial frequency [1/m]", "frequency [Hz]"]
                   + [f"PSD of {n} [({u or '1'})^2 m]" for n, u in zip(wanted, [units[i] for i in idx])])
        w.writerows([f"{freq[j]:.10g}", f"{freq[j] * v:.10g}"] + [f"{p[j]:.10g}" for p in psd_columns]
                    for j in range(freq.size))
    return files + [spectra]


__all__ = ["plot_run", "DEFAULT_CHANNELS"]
