"""Report figures with matplotlib (optional extra ``plot``), each saved as PNG and SVG.

Figures are built on :class:`matplotlib.figure.Figure` directly (Agg canvas for PNG, the SVG
backend for SVG), so pyplot's global state and the user's interactive backend are never touched.
matplotlib is imported on first use; :func:`require_matplotlib` gives the clear error when it is
missing.
"""

from __future__ import annotations

import gc
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from vtsafety.errors import ConfigError
from vtsafety.indices import INDICES
from vtsafety.report.render import page_units

_DPI = 110

#: Most mileage columns a PDF-surface map draws (its axes are ~560 pixels wide at _DPI).
SURFACE_COLUMNS = 800


def require_matplotlib() -> None:
    """Raise :class:`ConfigError` (exit 2) with the install hint when matplotlib is missing."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise ConfigError(
            "the report plots need matplotlib, which is not installed: "
            "pip install 'vtsafety[plot]' (or build the report without plots: --no-plots)"
        ) from None


def _figure(rows: int = 1, cols: int = 1, size=(7.0, 4.2)):
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=_DPI, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def _save(fig, stem: Path, header: Sequence[str], rows: Sequence[Sequence]) -> list[Path]:
    """PNG, SVG and the figure's data as CSV (``header`` with units; ``rows``), side by side."""
    import csv

    png, svg, table = stem.with_suffix(".png"), stem.with_suffix(".svg"), stem.with_suffix(".csv")
    fig.savefig(png, format="png")
    fig.savefig(svg, format="svg")
    # a figure is a web of reference cycles that only the cycle collector frees: without this, a
    # report's memory grows by ~100 MB per uncollected PDF-surface figure
    fig.clear()
    gc.collect()
    with open(table, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows([("" if isinstance(v, float) and not math.isfinite(v) else (f"{v:.10g}" if isinstance(v, float) else v))
                     for v in row] for row in rows)
    return [png, svg, table]


def pretty_units(units: str) -> str:
    """Units as printed on an axis: ``m/s^2`` -> ``m/s²`` (as in the page's text)."""
    return page_units(units) if units else units


def _unit(units: str) -> str:
    return "" if units in ("", "1", "-") else f" [{pretty_units(units)}]"


#: Physical names for axis labels: the safety indices' own (vtsafety.indices), and the curve
#: channel shown beside them.
QUANTITY = {**{ix.name: ix.quantity for ix in INDICES}, "unbalanced_acceleration": "unbalanced lateral acceleration"}


def quantity(name: str) -> str:
    """The physical name of index ``name`` (e.g. ``derailment_left`` -> ``derailment coefficient Q/P, left``)."""
    label = QUANTITY.get(name)
    if label is None:
        return name.replace("_", " ")
    side = name.rpartition("_")[2]
    return f"{label}, {side}" if side in ("left", "right") else label


def _legend(ax, **kw) -> None:
    """A legend beside the axes, never over the data."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def _limit_lines(ax, kind: str, lower: float, upper: float, vertical: bool) -> None:
    vals = []
    if kind in ("upper", "two_sided") and math.isfinite(upper):
        vals.append(upper)
    if kind in ("lower", "two_sided") and math.isfinite(lower):
        vals.append(lower)
    if kind == "absolute" and math.isfinite(upper):
        vals += [upper, -upper]
    for i, v in enumerate(vals):
        kw = dict(color="crimson", linestyle="--", linewidth=1.0, label="limit" if i == 0 else None)
        (ax.axvline if vertical else ax.axhline)(v, **kw)


def surface_columns(positions: np.ndarray, p: np.ndarray, most: int = SURFACE_COLUMNS) -> tuple[np.ndarray, np.ndarray, int]:
    """The sections a PDF-surface map draws: all of them up to ``most``, else block means.

    With more sections than the map has pixel columns, each column shows the mean density of a
    block of ``k`` consecutive sections (what a pixel can show) at the block's mean mileage,
    rather than every k-th section; the drawing then holds ~30 MB instead of ~120 MB at 4001
    sections.  Returns (positions float64[n_shown], p float64[n_shown, n_grid], k).
    """
    if positions.size <= most:
        return positions, p, 1
    k = -(-positions.size // most)
    starts = np.arange(0, positions.size, k)
    counts = np.diff(np.append(starts, positions.size)).astype(float)
    return np.add.reduceat(positions, starts) / counts, np.add.reduceat(p, starts, axis=0) / counts[:, None], k


def pdf_surface(stem: Path, *, title: str, units: str, positions: np.ndarray, x: np.ndarray,
                pdf: np.ndarray, limit: tuple[str, float, float], n_slices: int = 5, name: str = "x") -> list[Path]:  # fmt: skip
    """PDF p(x, s) as a colour map over mileage s and index x, with slices at a few sections.

    ``positions`` float64[n_pdf] [m], ``x`` float64[n_grid] [unit], ``pdf`` float64[n_pdf, n_grid].
    The CSV holds the slices: x and p(x) at each sliced section.
    """
    fig, ax = _figure(1, 2, size=(11.0, 4.2))
    a0, a1 = ax[0, 0], ax[0, 1]
    p = np.where(np.isfinite(pdf), np.clip(pdf, 0.0, None), 0.0)
    density = _unit(f"1/({units})" if units not in ("", "1") else "")
    label = quantity(name) + _unit(units)
    surface_title = "PDF surface"
    if positions.size >= 2:
        shown_s, shown_p, k = surface_columns(positions, p)
        if k > 1:
            surface_title += f" (mean of {k} sections per column)"
        mesh = a0.pcolormesh(shown_s, x, shown_p.T, shading="nearest", cmap="viridis", rasterized=True)
        fig.colorbar(mesh, ax=a0, label="p(x, s)" + density)
    else:
        a0.plot(x, p[0])
    a0.set_xlabel("mileage s [m]")
    a0.set_ylabel(label)
    a0.set_title(surface_title)
    _limit_lines(a0, *limit, vertical=False)
    rows = np.unique(np.linspace(0, positions.size - 1, min(n_slices, positions.size)).round().astype(int))
    for r in rows:
        a1.plot(x, p[r], linewidth=1.0, label=f"s = {positions[r]:.6g} m")
    _limit_lines(a1, *limit, vertical=True)
    a1.set_xlabel(label)
    a1.set_ylabel("p(x)" + density)
    a1.set_title("PDF slices")
    _legend(a1)
    fig.suptitle(title)
    header = [f"x [{units or '1'}]"] + [f"p(x) at s = {positions[r]:.6g} m [1/({units or '1'})]" for r in rows]
    return _save(fig, stem, header, [[float(x[j])] + [float(p[r, j]) for r in rows] for j in range(x.size)])


def _draw_cdfs(a, curves: Sequence[tuple], *, linewidth: float) -> list[list]:
    """Draw ``(label, x, F[, style])`` curves on axes ``a`` (style: colour, line style and ``band``,
    the half-width of a band drawn around the curve); return the rows label, x, F, band."""
    rows = []
    named = set()  # one legend entry per distinct band (the speeds of one Monte Carlo set share it)
    for curve in curves:
        label, x, f = curve[:3]
        style = dict(curve[3]) if len(curve) > 3 else {}
        band = style.pop("band", None)
        (line,) = a.plot(x, f, linewidth=linewidth, label=label, **style)
        if band is not None and math.isfinite(band) and band > 0:
            text = f"DKW band ±{band:.3f}"
            a.fill_between(x, np.clip(f - band, 0, 1), np.clip(f + band, 0, 1), color=line.get_color(), alpha=0.15,
                           linewidth=0, label=text if text not in named else "_nolegend_")
            named.add(text)
        rows += [[label, float(xi), float(fi), float(band) if band is not None else math.nan] for xi, fi in zip(x, f)]
    return rows


def cdf_section(stem: Path, *, title: str, units: str, curves: Sequence[tuple], limit: tuple[str, float, float],
                name: str = "x") -> list[Path]:  # fmt: skip
    """CDFs F(x) at one section, one curve per ``(label, x, F)`` or ``(label, x, F, style)``.

    ``style`` may set ``color`` and ``linestyle`` (curves of one speed share a colour) and
    ``band``, the half-width of a confidence band drawn around the curve (Monte Carlo: the DKW
    band).  The CSV is long: curve, x, F (and the band).
    """
    fig, ax = _figure(size=(8.5, 4.4))
    a = ax[0, 0]
    rows = _draw_cdfs(a, curves, linewidth=1.3)
    _limit_lines(a, *limit, vertical=True)
    a.set_ylim(0.0, 1.0)
    a.set_xlabel(quantity(name) + _unit(units))
    a.set_ylabel("F(x)")
    a.grid(alpha=0.3)
    _legend(a)
    a.set_title(title)
    return _save(fig, stem, ["curve", f"x [{units or '1'}]", "F", "band half-width"], rows)


def cdf_panels(stem: Path, *, title: str, panels: Sequence[tuple]) -> list[Path]:
    """One CDF panel per ``(name, units, curves, limit)`` (curves as for :func:`cdf_section`),
    in a grid of two columns, one legend per panel below it; the CSV is long: index, curve, x, F."""
    n = len(panels)
    cols = 2 if n > 1 else 1
    rows_n = (n + cols - 1) // cols
    fig, ax = _figure(rows_n, cols, size=(6.0 * cols, 5.0 * rows_n))
    rows = []
    for k, (name, units, curves, limit) in enumerate(panels):
        a = ax[k // cols, k % cols]
        rows += [[name, *row[:3]] for row in _draw_cdfs(a, curves, linewidth=1.2)]
        _limit_lines(a, *limit, vertical=True)
        a.set_ylim(0.0, 1.0)
        a.set_xlabel(quantity(name) + _unit(units))
        a.set_ylabel("F(x)")
        a.grid(alpha=0.3)
        a.legend(fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.2), borderaxespad=0.0)
    for k in range(n, rows_n * cols):
        ax[k // cols, k % cols].set_visible(False)
    fig.suptitle(title)
    return _save(fig, stem, ["index", "curve", "x [index unit]", "F"], rows)


def mileage(stem: Path, *, title: str, units: str, position: np.ndarray, mean: np.ndarray,
            levels: np.ndarray, q_upper: np.ndarray, q_lower: np.ndarray, reliability: np.ndarray,
            band: tuple[np.ndarray, np.ndarray] | None, required: float,
            limit: tuple[str, float, float], name: str = "x") -> list[Path]:  # fmt: skip
    """Equal-probability curves and instantaneous reliability along the mileage (paper Fig. 13)."""
    fig, ax = _figure(2, 1, size=(9.0, 6.0))
    a0, a1 = ax[0, 0], ax[1, 0]
    a0.plot(position, mean, color="black", linewidth=1.0, label="mean")
    colours = ("tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:gray")
    header = ["position [m]", f"mean [{units or '1'}]"]
    columns = [position, mean]
    for i, q in enumerate(levels):
        c = colours[i % len(colours)]
        lower = 1.0 - q
        a0.plot(position, q_upper[i], color=c, linewidth=1.0, label=f"F = {q:g}" if abs(lower - q) < 1e-12
                else f"F = {q:g} (solid) / {lower:.4g} (dotted)")
        header.append(f"x at F = {q:g} [{units or '1'}]")
        columns.append(q_upper[i])
        if abs(lower - q) > 1e-12:  # F = 0.5 is one curve, not two
            a0.plot(position, q_lower[i], color=c, linewidth=1.0, linestyle=":")
            header.append(f"x at F = {lower:.4g} [{units or '1'}]")
            columns.append(q_lower[i])
    _limit_lines(a0, *limit, vertical=False)
    a0.set_ylabel(quantity(name) + _unit(units))
    a0.set_title("equal-probability curves")
    _legend(a0)
    a0.grid(alpha=0.3)
    if np.any(np.isfinite(reliability)):
        a1.plot(position, reliability, color="tab:blue", linewidth=1.2, label="P(within limit)")
        if band is not None and np.any(np.isfinite(band[0])):
            a1.fill_between(position, band[0], band[1], color="tab:blue", alpha=0.2, label="confidence band")
        a1.axhline(required, color="crimson", linestyle="--", linewidth=1.0, label=f"required {required:g}")
        low = float(np.nanmin(np.concatenate([reliability, [required]] + ([band[0]] if band is not None else []))))
        bottom = max(0.0, low - 0.1 * (1.0 - low) - 1e-4)
        a1.set_ylim(bottom, 1.0 + 0.02 * (1.0 - bottom))  # a probability: the axis ends just above 1
        a1.set_yticks([t for t in a1.get_yticks() if bottom <= t <= 1.0])
        _legend(a1)
    else:
        a1.text(0.5, 0.5, "no limit: no reliability", ha="center", va="center", transform=a1.transAxes)
    a1.set_xlabel("mileage s [m]")
    a1.set_ylabel("reliability")
    a1.set_title("reliability along the mileage")
    a1.grid(alpha=0.3)
    fig.suptitle(title)
    header.append("reliability")
    columns.append(reliability)
    return _save(fig, stem, header, [[float(c[j]) for c in columns] for j in range(position.size)])


def speed_dependence(stem: Path, *, title: str, units: str, speed_kmh: np.ndarray,
                     values: Sequence[tuple[str, np.ndarray]], limit_value: float, name: str = "x",
                     x: np.ndarray | None = None, x_label: str | None = None) -> list[Path]:  # fmt: skip
    """Extreme value at several probabilities versus speed (paper Fig. 14), or versus another
    per-speed quantity ``x`` (e.g. the cant deficiency; the CSV keeps the speed beside it)."""
    fig, ax = _figure(size=(8.0, 4.2))
    a = ax[0, 0]
    xs = speed_kmh if x is None else x
    for label, v in values:
        a.plot(xs, v, marker="o", linewidth=1.2, label=label)
    if math.isfinite(limit_value):
        a.axhline(limit_value, color="crimson", linestyle="--", linewidth=1.0, label="limit")
    a.set_xlabel("speed [km/h]" if x is None else x_label)
    a.set_ylabel(f"extreme value of the {quantity(name)}" + _unit(units))
    a.grid(alpha=0.3)
    _legend(a)
    a.set_title(title)
    header = ["speed [km/h]"] + ([] if x is None else [x_label]) + [f"W at {label} [{units or '1'}]" for label, _v in values]
    rows = [[float(v)] + ([] if x is None else [float(x[i])]) + [float(col[i]) for _l, col in values]
            for i, v in enumerate(speed_kmh)]
    return _save(fig, stem, header, rows)


__all__ = ["cdf_panels", "cdf_section", "mileage", "pdf_surface", "pretty_units", "quantity", "require_matplotlib",
           "speed_dependence"]


def sensitivity(stem: Path, *, title: str, units: str, limit_value: float | None, extreme: np.ndarray,
                within: np.ndarray, probability: np.ndarray, parameters: Sequence[tuple]) -> list[Path]:
    """Each sample's extreme value W against each uncertain parameter (one panel per parameter),
    with the exceedance probability of the parameter's bins on the right axis.

    ``parameters``: ``(label, units, values[n], S_extreme, S_exceedance, edges[nb + 1], bin_reliability[nb])``.
    Samples that did not finish are drawn as crosses on the top edge of each panel.
    """
    m = len(parameters)
    cols = min(3, m)
    rows_n = (m + cols - 1) // cols
    fig, axes = _figure(rows_n, cols, size=(3.6 * cols, 2.9 * rows_n + 0.4))
    fin = np.isfinite(extreme)
    top = float(np.nanmax(extreme[fin])) if fin.any() else 1.0
    if limit_value is not None and math.isfinite(limit_value):
        top = max(top, float(limit_value))
    for j, (label, punits, x, s_w, s_e, edges, rel) in enumerate(parameters):
        ax = axes[j // cols][j % cols]
        ok = fin & within
        bad = fin & ~within
        ax.scatter(x[ok], extreme[ok], s=6, color="C0", label="within the limit")
        if bad.any():
            ax.scatter(x[bad], extreme[bad], s=8, color="crimson", label="beyond the limit")
        if (~fin).any():
            ax.scatter(x[~fin], np.full(int((~fin).sum()), top), marker="x", s=14, color="k", label="did not finish")
        if limit_value is not None and math.isfinite(limit_value):
            ax.axhline(limit_value, color="crimson", linestyle="--", linewidth=1.0)
        ax.set_xlabel(f"{label}{_unit(punits)}", fontsize="small")
        if j % cols == 0:
            ax.set_ylabel(f"W{_unit(units)}", fontsize="small")
        st = "n/a" if not math.isfinite(s_w) else f"{s_w:.2f}"
        se = "n/a" if not math.isfinite(s_e) else f"{s_e:.2f}"
        ax.set_title(f"S(W) = {st}, S(exceed) = {se}", fontsize="small")
        ax.tick_params(labelsize="x-small")
        ax.xaxis.get_offset_text().set_fontsize("x-small")
        good = np.isfinite(edges)
        if good.all():
            twin = ax.twinx()
            twin.stairs(1.0 - np.asarray(rel, dtype=float), edges, color="0.35", linewidth=1.2, baseline=None)
            twin.set_ylim(bottom=0.0)
            twin.tick_params(labelsize="x-small")
            if j % cols == cols - 1 or j == m - 1:
                twin.set_ylabel("P(exceed | bin)", fontsize="small")
    for j in range(m, rows_n * cols):
        axes[j // cols][j % cols].set_visible(False)
    handles, labels = axes[0][0].get_legend_handles_labels()
    if handles:  # one legend for all panels, below them
        fig.legend(handles, labels, loc="outside lower center", ncols=len(handles), fontsize="small")
    fig.suptitle(title, fontsize="medium")
    header = ["point", "probability", f"W [{units}]", "within_limit"] + [f"{p[0]} [{p[1]}]" for p in parameters]
    rows = [[k, float(probability[k]), float(extreme[k]), int(within[k])] + [float(p[2][k]) for p in parameters]
            for k in range(extreme.size)]
    return _save(fig, stem, header, rows)

