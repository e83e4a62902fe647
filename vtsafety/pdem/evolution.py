"""Density evolution of one index at one speed: GDEE (PDEM) and its Monte Carlo counterpart.

Pure numpy + the kernels of :mod:`vtsafety.pdem.kernels`; knows nothing of files.

Evolution variable.  The GDEE runs in time t = (s - s0) / v along the stored positions s (v the
running speed); the velocity a_k(t) = dX_k/dt = v dX_k/ds is constant on each stored interval
(linear interpolation of the history).  The discrete result at the stored positions does not
depend on v (see :mod:`.kernels`), so results are reported against the position s.

Extreme value (first passage).  For each point the extreme W_k of the index over the evaluation
window is formed according to the limit (table below); the virtual process Z_k(tau) = W_k tau,
tau in [0, 1], satisfies the GDEE with constant velocity W_k, and its density at tau = 1 is the
density of the extreme W (Li & Chen 2009, section 7.3; Chen & Li, Struct. Saf. 29 (2007) 77-93).
The first-passage reliability is P(X(t) inside the limit for all t in the window) = P(W safe).

============ =================================== ================== ==========================
limit kind   safe set                            W_k                first-passage reliability
============ =================================== ================== ==========================
upper        X <= upper                          max X              G(upper)
lower        X >= lower                          min X              1 - G(lower)
absolute     abs(X) <= upper                     max abs(X)         G(upper)
two_sided    lower <= X <= upper                 max abs(X - c) / h G(1), c, h centre, half
none         (no limit)                          max X              NaN
============ =================================== ================== ==========================

G is the CDF of W.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, NamedTuple, Sequence

import numpy as np

from vtsafety.pdem import kernels, statistics
from vtsafety.pdem.limiters import get_limiter

DEFAULT_LEVELS = (0.5, 0.683, 0.954, 0.997)
LIMIT_KINDS = ("upper", "lower", "two_sided", "absolute", "none")

#: points per kernel call; fixed, so that the summation order (and the result, to the last bit)
#: does not depend on the number of workers
CHUNK_POINTS = 64


class GdeeSettings(NamedTuple):
    """Numerical settings of the GDEE solution.

    Attributes
    ----------
    limiter : str
        Flux limiter: ``superbee`` (default), ``minmod``, ``vanleer``; ``lax_wendroff`` and
        ``upwind`` for verification only.
    cfl : float
        Largest Courant number per substep, in (0, 1] [1].  Default 0.9.
    n_grid : int
        Number of grid nodes per index.  Default 256.
    margin : float
        Grid range = data range widened by this fraction on each side [1].  Default 0.1.
    trim : float
        Probability below which an edge cell leaves the active window [1].  Default 1e-14.
    max_substeps : int
        Largest number of substeps per history interval.  Default 100000.
    """

    limiter: str = "superbee"
    cfl: float = 0.9
    n_grid: int = 256
    margin: float = 0.1
    trim: float = 1e-14
    max_substeps: int = 100_000


class Grid(NamedTuple):
    """Uniform grid ``x_j = x_first + j dx``, j = 0 .. n_grid - 1 [unit]."""

    x_first: float
    dx: float
    n_grid: int

    @property
    def nodes(self) -> np.ndarray:
        return self.x_first + self.dx * np.arange(self.n_grid)


class Limit(NamedTuple):
    """Safety limit of an index: ``kind`` (see the module table), ``lower``, ``upper`` [unit]."""

    kind: str = "none"
    lower: float = math.nan
    upper: float = math.nan


def make_grid(lo: float, hi: float, n_grid: int, margin: float) -> Grid:
    """A grid covering ``[lo, hi]`` widened by ``margin`` of the range (and two cells) per side."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError("grid range is not finite")
    if n_grid < 8:
        raise ValueError("n_grid must be >= 8")
    width = hi - lo
    if width <= 0.0:
        width = max(abs(hi), 1.0) * 1e-6
        lo, hi = lo - 0.5 * width, hi + 0.5 * width
    lo -= margin * width
    hi += margin * width
    dx = (hi - lo) / (n_grid - 5)
    return Grid(lo - 2.0 * dx, dx, int(n_grid))


def extreme_values(extreme_max: np.ndarray, extreme_min: np.ndarray, limit: Limit) -> np.ndarray:
    """The extreme W_k over the window for the limit kind (module table)."""
    mx = np.asarray(extreme_max, dtype=float)
    mn = np.asarray(extreme_min, dtype=float)
    if limit.kind == "lower":
        return mn.copy()
    if limit.kind == "absolute":
        return np.maximum(np.abs(mx), np.abs(mn))
    if limit.kind == "two_sided":
        c = 0.5 * (limit.upper + limit.lower)
        h = 0.5 * (limit.upper - limit.lower)
        return np.maximum(mx - c, c - mn) / h
    return mx.copy()


def extreme_within(w: np.ndarray, limit: Limit) -> np.ndarray:
    """True where the extreme ``w`` (:func:`extreme_values`) lies within the limit (all True for
    kind ``none``)."""
    w = np.asarray(w, dtype=float)
    if limit.kind == "upper" or limit.kind == "absolute":
        return w <= limit.upper
    if limit.kind == "lower":
        return w >= limit.lower
    if limit.kind == "two_sided":
        return w <= 1.0
    return np.ones(w.shape, dtype=bool)


def extreme_units(limit: Limit, units: str) -> str:
    """Unit of W: dimensionless for a two-sided limit (normalised by the half-width)."""
    return "1" if limit.kind == "two_sided" else units


def check_limit(limit: Limit, name: str = "limit") -> Limit:
    """Validate a :class:`Limit`; a kind whose bounds are missing becomes ``none``."""
    from vtsafety.errors import ConfigError

    kind = str(limit.kind).strip().lower()
    if kind not in LIMIT_KINDS:
        raise ConfigError(f"[{name}] unknown limit kind {limit.kind!r}; valid: {', '.join(LIMIT_KINDS)}")
    lo, up = float(limit.lower), float(limit.upper)
    need = {"upper": (up,), "absolute": (up,), "lower": (lo,), "two_sided": (lo, up), "none": ()}[kind]
    if any(not math.isfinite(v) for v in need):
        return Limit("none", lo, up)
    if kind == "two_sided" and not up > lo:
        raise ConfigError(f"[{name}] two-sided limit needs lower < upper (got {lo}, {up})")
    if kind == "absolute" and not up > 0:
        raise ConfigError(f"[{name}] absolute limit must be > 0 (got {up})")
    return Limit(kind, lo, up)


@dataclasses.dataclass
class GdeeResult:
    """Summed density of a batch of points on a grid."""

    pdf: np.ndarray  # float64[n_pos, n_grid] [1/unit]
    status: np.ndarray  # int8[n_point]
    mass_end: np.ndarray  # float64[n_point]
    substeps: np.ndarray  # int64[n_point]


def gdee_density(
    histories: np.ndarray,
    probability: np.ndarray,
    grid: Grid,
    settings: GdeeSettings = GdeeSettings(),
    *,
    progress: Callable[[int], None] | None = None,
) -> GdeeResult:
    """p(x, t_i) = sum_k P_k p_k(x, t_i) by the GDEE for every point (paper eqs. 5-6).

    Parameters
    ----------
    histories : float64[n_point, n_pos]
        X(theta_k, s_i) [unit].
    probability : float64[n_point]
        P_k [1] (used as given: renormalise beforehand).
    grid : Grid
        Grid; must contain every initial value.
    settings : GdeeSettings
        Limiter, CFL, trimming.
    progress : callable, optional
        Called with the number of points just finished after each chunk.

    Returns
    -------
    GdeeResult
        ``pdf`` float64[n_pos, n_grid] [1/unit]; per-point ``status``, ``mass_end``,
        ``substeps``.  Points with a non-zero status contribute nothing.
    """
    h = np.ascontiguousarray(histories, dtype=np.float64)
    w = np.ascontiguousarray(probability, dtype=np.float64)
    n_point, n_pos = h.shape
    code = get_limiter(settings.limiter)
    pdf = np.zeros((n_pos, grid.n_grid))
    part = np.zeros_like(pdf)
    status = np.zeros(n_point, dtype=np.int8)
    mass_end = np.zeros(n_point)
    substeps = np.zeros(n_point, dtype=np.int64)
    for c0 in range(0, n_point, CHUNK_POINTS):
        c1 = min(c0 + CHUNK_POINTS, n_point)
        part[:] = 0.0
        kernels.evolve_points(
            h[c0:c1], w[c0:c1], float(grid.x_first), float(grid.dx), int(grid.n_grid), code,
            float(settings.cfl), float(settings.trim), int(settings.max_substeps),
            part, mass_end[c0:c1], substeps[c0:c1], status[c0:c1],
        )  # fmt: skip
        pdf += part
        if progress is not None:
            progress(c1 - c0)
    return GdeeResult(pdf, status, mass_end, substeps)


@dataclasses.dataclass
class IndexEvolution:
    """All outputs of one index at one speed (shapes below; ``unit`` = the index's unit).

    ``method`` is ``pdem`` or ``mc``; band fields are NaN for ``pdem``.
    """

    method: str
    grid: Grid
    pdf_rows: np.ndarray  # int64[n_pdf]: positions (indices) where pdf/cdf are kept
    pdf: np.ndarray  # float64[n_pdf, n_grid] [1/unit]
    cdf: np.ndarray  # float64[n_pdf, n_grid] [1] at the nodes
    mass: np.ndarray  # float64[n_pos] [1] sum p dx (PDEM); 1 for mc
    mean: np.ndarray  # float64[n_pos] [unit]
    std: np.ndarray  # float64[n_pos] [unit]
    quantile_upper: np.ndarray  # float64[n_level, n_pos] [unit] F(x) = q
    quantile_lower: np.ndarray  # float64[n_level, n_pos] [unit] F(x) = 1 - q
    reliability: np.ndarray  # float64[n_pos] [1] P(X(s) within the limit)
    reliability_low: np.ndarray  # float64[n_pos] Wilson band (mc)
    reliability_high: np.ndarray  # float64[n_pos]
    extreme_grid: Grid
    extreme_pdf: np.ndarray  # float64[n_grid] [1/unit of W]
    extreme_cdf: np.ndarray  # float64[n_grid] [1]
    extreme_mass: float
    extreme_quantile: np.ndarray  # float64[n_level] [unit of W]
    first_passage: float  # [1]
    first_passage_low: float
    first_passage_high: float
    cdf_band: float  # DKW half-width (mc), NaN for pdem
    n_eff: float
    max_courant: float
    substeps: int  # GDEE substeps (all points, both GDEE solutions); 0 for mc
    point_status: np.ndarray  # int8[n_point] kernel status per point (0 for mc)


def _instant_reliability_grid(pdf, grid: Grid, limit: Limit) -> np.ndarray:
    if limit.kind == "none":
        return np.full(pdf.shape[0], np.nan)
    if limit.kind == "upper":
        return statistics.cdf_at(pdf, grid.x_first, grid.dx, limit.upper)
    if limit.kind == "lower":
        return 1.0 - statistics.cdf_at(pdf, grid.x_first, grid.dx, limit.lower)
    if limit.kind == "absolute":
        f = statistics.cdf_at(pdf, grid.x_first, grid.dx, np.array([-limit.upper, limit.upper]))
    else:
        f = statistics.cdf_at(pdf, grid.x_first, grid.dx, np.array([limit.lower, limit.upper]))
    return np.clip(f[..., 1] - f[..., 0], 0.0, 1.0)


def _safe_mask(values: np.ndarray, limit: Limit) -> np.ndarray:
    if limit.kind == "upper":
        return values <= limit.upper
    if limit.kind == "lower":
        return values >= limit.lower
    if limit.kind == "absolute":
        return np.abs(values) <= limit.upper
    return (values >= limit.lower) & (values <= limit.upper)


def _first_passage_from_cdf(cdf_fn, limit: Limit) -> float:
    if limit.kind == "none":
        return math.nan
    if limit.kind == "lower":
        return float(1.0 - cdf_fn(limit.lower))
    if limit.kind == "two_sided":
        return float(cdf_fn(1.0))
    return float(cdf_fn(limit.upper))


def _pdf_rows(n_pos: int, pdf_rows) -> np.ndarray:
    if pdf_rows is None:
        return np.arange(n_pos, dtype=np.int64)
    rows = np.asarray(pdf_rows, dtype=np.int64)
    if rows.size == 0 or rows.min() < 0 or rows.max() >= n_pos:
        raise ValueError("pdf_rows out of range")
    return rows


def _max_courant(h: np.ndarray, cfl: float, dx: float) -> float:
    """Largest Courant number of the GDEE substeps |dX| / (m dx), m = ceil(|dX| / (cfl dx)),
    over all points and intervals (in blocks of CHUNK_POINTS rows, to bound the temporaries)."""
    best = 0.0
    for c0 in range(0, h.shape[0], CHUNK_POINTS):
        steps = np.abs(np.diff(h[c0 : c0 + CHUNK_POINTS], axis=1))
        if steps.size == 0:
            continue
        with np.errstate(invalid="ignore", divide="ignore"):
            m = np.ceil(steps / (cfl * dx))
            cour = np.where(m > 0, steps / (np.maximum(m, 1) * dx), 0.0)
        best = max(best, float(np.nanmax(cour)))
    return best


def evolve_index(
    histories: np.ndarray,
    probability: np.ndarray,
    extreme_max: np.ndarray | None = None,
    extreme_min: np.ndarray | None = None,
    *,
    limit: Limit = Limit(),
    levels: Sequence[float] = DEFAULT_LEVELS,
    settings: GdeeSettings = GdeeSettings(),
    method: str = "pdem",
    pdf_rows=None,
    confidence: float = 0.95,
    grid: Grid | None = None,
    extreme_grid: Grid | None = None,
    progress: Callable[[int], None] | None = None,
    failed_mass: float = 0.0,
) -> IndexEvolution:
    """Every output of one index at one speed, by PDEM (GDEE) or Monte Carlo.

    Parameters
    ----------
    histories : float64[n_point, n_pos]
        Index histories of the successful points [unit].
    probability : float64[n_point]
        Their probabilities, summing to 1 [1].
    extreme_max, extreme_min : float64[n_point], optional
        Extremes over the evaluation window [unit]; default: over the whole history.
    limit : Limit
        Safety limit of the index.
    levels : sequence of float
        Probability levels of the equal-probability curves, each in (0, 1).
    settings : GdeeSettings
        GDEE numerics (grid nodes, limiter, CFL).
    method : {"pdem", "mc"}
        ``pdem`` solves the GDEE; ``mc`` uses the weighted empirical distribution.
    pdf_rows : int array, optional
        Positions (row numbers) at which to keep the PDF and CDF; default all.
    confidence : float
        Confidence level of the Monte Carlo bands.
    grid, extreme_grid : Grid, optional
        Override the grids chosen from the data (e.g. to compare two runs on one grid).
    progress : callable, optional
        Called with a number of points finished (PDEM only).
    failed_mass : float
        Probability of the samples that did not finish (failed, not run, non-finite) [1], in
        [0, 1).  It counts as exceedance: a point mass beyond the limit on the unsafe side
        (+inf; -inf for a ``lower`` limit) at every position and for the extreme value.
        ``probability`` is then that of the finished samples renormalised to 1, and the result
        is transformed by :func:`with_failed_mass`.

    Returns
    -------
    IndexEvolution
    """
    levels = np.asarray(levels, dtype=float)
    if np.any((levels <= 0) | (levels >= 1)):
        raise ValueError("levels must lie in (0, 1)")
    f = float(failed_mass)
    if not 0.0 <= f < 1.0:
        raise ValueError("failed_mass must lie in [0, 1)")
    if f == 0.0:
        return _evolve_conditional(histories, probability, extreme_max, extreme_min, limit, levels, settings,
                                   method, pdf_rows, confidence, grid, extreme_grid, progress)
    # quantiles at the levels of the finished samples' (conditional) distribution that give
    # the requested levels of the full one; the rest lie at the failed mass
    top = limit.kind != "lower"  # where the failed mass sits: +inf, or -inf for a lower limit
    lev_c = np.concatenate([_conditional_levels(levels, f, top), _conditional_levels(1.0 - levels, f, top)])
    inner = np.clip(lev_c, 0.5 / (1 << 52), 1.0 - 0.5 / (1 << 52))
    ev = _evolve_conditional(histories, probability, extreme_max, extreme_min, limit, inner, settings, method,
                             pdf_rows, confidence, grid, extreme_grid, progress)
    return with_failed_mass(ev, f, limit, levels, lev_c, confidence)


def _conditional_levels(levels: np.ndarray, f: float, top: bool) -> np.ndarray:
    """Levels q_c of the finished samples' CDF F_c with F(x) = q for the full CDF.

    Mass f at +inf (``top``): F = (1 - f) F_c, q_c = q / (1 - f) (> 1: the quantile is +inf).
    Mass f at -inf: F = f + (1 - f) F_c, q_c = (q - f) / (1 - f) (< 0: -inf).
    """
    return levels / (1.0 - f) if top else (levels - f) / (1.0 - f)


def with_failed_mass(ev: IndexEvolution, f: float, limit: Limit, levels: np.ndarray,
                     lev_c: np.ndarray, confidence: float = 0.95) -> IndexEvolution:
    """The distribution of all samples from that of the finished ones, failed mass ``f`` beyond the limit.

    ``ev`` was computed at the conditional levels ``lev_c`` (clipped into (0, 1)): the first
    ``levels.size`` for ``F = q``, the others for ``F = 1 - q``.  Densities are scaled by
    ``1 - f`` (they integrate to ``(1 - f) mass``); CDFs become ``(1 - f) F_c`` (``+ f`` for a
    lower limit); reliabilities and first passage ``(1 - f) R_c``; quantiles whose level falls
    in the failed mass are +inf (-inf for a lower limit).  Monte Carlo bands: Wilson intervals
    of ``(1 - f) R_c`` with the finished samples' effective count (smaller than that of all the
    samples, so the band is, if anything, too wide).  ``mass``, ``mean`` and ``std`` stay those of
    the finished samples.
    """
    n = levels.size
    keep = 1.0 - f
    top = limit.kind != "lower"
    inf = math.inf if top else -math.inf

    def quantiles(q, lc):  # q float64[n] or [n, n_pos]; lc float64[n]
        q = np.array(q, dtype=float)
        q[(lc >= 1.0) if top else (lc <= 0.0)] = inf
        return q

    shift = 0.0 if top else f
    e_q = quantiles(ev.extreme_quantile[:n], lev_c[:n])
    rel_lo, rel_hi = keep * ev.reliability_low, keep * ev.reliability_high
    fp_lo, fp_hi = keep * ev.first_passage_low, keep * ev.first_passage_high
    if ev.method == "mc" and limit.kind != "none":
        rel_lo, rel_hi = statistics.wilson_interval(keep * ev.reliability, ev.n_eff, confidence)
        lo_, hi_ = statistics.wilson_interval(keep * ev.first_passage, ev.n_eff, confidence)
        fp_lo, fp_hi = float(lo_), float(hi_)
    return dataclasses.replace(
        ev, pdf=ev.pdf * keep, cdf=shift + keep * ev.cdf,
        quantile_upper=quantiles(ev.quantile_upper[:n], lev_c[:n]),
        quantile_lower=quantiles(ev.quantile_upper[n:], lev_c[n:]),
        reliability=keep * ev.reliability, reliability_low=rel_lo, reliability_high=rel_hi,
        extreme_pdf=ev.extreme_pdf * keep, extreme_cdf=shift + keep * ev.extreme_cdf,
        extreme_quantile=e_q,
        first_passage=keep * ev.first_passage, first_passage_low=fp_lo, first_passage_high=fp_hi,
    )


def _evolve_conditional(histories, probability, extreme_max, extreme_min, limit, levels, settings, method,
                        pdf_rows, confidence, grid, extreme_grid, progress) -> IndexEvolution:
    """:func:`evolve_index` of the finished samples alone (``probability`` summing to 1)."""
    h = np.asarray(histories, dtype=float)
    w = np.asarray(probability, dtype=float)
    n_point, n_pos = h.shape
    if n_point == 0:
        raise ValueError("no successful points to evolve")
    mx = np.nanmax(h, axis=1) if extreme_max is None else np.asarray(extreme_max, dtype=float)
    mn = np.nanmin(h, axis=1) if extreme_min is None else np.asarray(extreme_min, dtype=float)
    rows = _pdf_rows(n_pos, pdf_rows)
    if grid is None:
        grid = make_grid(float(np.min(h)), float(np.max(h)), settings.n_grid, settings.margin)
    x = grid.nodes
    wv = extreme_values(mx, mn, limit)
    if extreme_grid is None:
        extreme_grid = make_grid(
            min(0.0, float(np.min(wv))), max(0.0, float(np.max(wv))), settings.n_grid, settings.margin
        )
    xw = extreme_grid.nodes
    n_eff = statistics.effective_sample_size(w)
    nan_pos = np.full(n_pos, np.nan)

    if method == "pdem":
        res = gdee_density(h, w, grid, settings, progress=progress)
        pdf_all = res.pdf
        mass, mean, std = statistics.grid_moments(pdf_all, x, grid.dx)
        q_up = statistics.grid_quantiles(pdf_all, grid.x_first, grid.dx, levels)
        q_lo = statistics.grid_quantiles(pdf_all, grid.x_first, grid.dx, 1.0 - levels)
        rel = _instant_reliability_grid(pdf_all, grid, limit)
        pdf = pdf_all[rows]
        cdf = statistics.cdf_nodes(pdf, grid.dx)
        # virtual process Z_k(tau) = W_k tau, tau in [0, 1]
        virtual = np.stack([np.zeros_like(wv), wv], axis=1)
        ext = gdee_density(virtual, w, extreme_grid, settings)
        e_pdf = ext.pdf[1]
        e_mass = float(e_pdf.sum() * extreme_grid.dx)
        e_cdf = statistics.cdf_nodes(e_pdf, extreme_grid.dx)
        e_q = statistics.grid_quantiles(e_pdf[None, :], extreme_grid.x_first, extreme_grid.dx, levels)[:, 0]
        fp = _first_passage_from_cdf(
            lambda b: statistics.cdf_at(e_pdf, extreme_grid.x_first, extreme_grid.dx, b), limit
        )
        max_courant = _max_courant(h, settings.cfl, grid.dx)
        return IndexEvolution(
            method="pdem", grid=grid, pdf_rows=rows, pdf=pdf, cdf=cdf, mass=mass, mean=mean,
            std=std, quantile_upper=q_up, quantile_lower=q_lo, reliability=rel,
            reliability_low=nan_pos.copy(), reliability_high=nan_pos.copy(),
            extreme_grid=extreme_grid, extreme_pdf=e_pdf, extreme_cdf=e_cdf, extreme_mass=e_mass,
            extreme_quantile=e_q, first_passage=fp, first_passage_low=math.nan,
            first_passage_high=math.nan, cdf_band=math.nan, n_eff=n_eff,
            max_courant=max_courant,
            substeps=int(res.substeps.sum() + ext.substeps.sum()),
            point_status=np.maximum(res.status, ext.status),
        )  # fmt: skip
    if method != "mc":
        raise ValueError(f"unknown method {method!r}")

    wn = w / w.sum()
    pdf = np.zeros((rows.size, grid.n_grid))
    for r_i, row in enumerate(rows):
        kernels.spread_samples(
            np.ascontiguousarray(h[:, row]), wn, grid.x_first, grid.dx, grid.n_grid, pdf[r_i]
        )
    cdf = statistics.empirical_cdf(h[:, rows], wn, x)
    mean = wn @ h
    std = np.sqrt(np.clip(wn @ (h - mean) ** 2, 0.0, None))
    q_up = statistics.empirical_quantiles(h, wn, levels)
    q_lo = statistics.empirical_quantiles(h, wn, 1.0 - levels)
    confidence = float(confidence)
    if limit.kind == "none":
        rel = nan_pos.copy()
        rel_lo, rel_hi = nan_pos.copy(), nan_pos.copy()
    else:
        rel = wn @ _safe_mask(h, limit).astype(float)
        rel_lo, rel_hi = statistics.wilson_interval(rel, n_eff, confidence)
    e_pdf = np.zeros(extreme_grid.n_grid)
    kernels.spread_samples(
        np.ascontiguousarray(wv), wn, extreme_grid.x_first, extreme_grid.dx, extreme_grid.n_grid, e_pdf
    )
    e_cdf = statistics.empirical_cdf(wv, wn, xw)
    e_q = statistics.empirical_quantiles(wv, wn, levels)[:, 0]
    if limit.kind == "none":
        fp, fp_lo, fp_hi = math.nan, math.nan, math.nan
    else:
        fp = float(_first_passage_from_cdf(lambda b: statistics.empirical_cdf(wv, wn, np.array([b]))[0], limit))
        if limit.kind == "lower":  # P(min X >= lower), inclusive
            fp = float(wn @ (wv >= limit.lower))
        lo_, hi_ = statistics.wilson_interval(fp, n_eff, confidence)
        fp_lo, fp_hi = float(lo_), float(hi_)
    return IndexEvolution(
        method="mc", grid=grid, pdf_rows=rows, pdf=pdf, cdf=cdf, mass=np.ones(n_pos), mean=mean,
        std=std, quantile_upper=q_up, quantile_lower=q_lo, reliability=rel,
        reliability_low=rel_lo, reliability_high=rel_hi, extreme_grid=extreme_grid,
        extreme_pdf=e_pdf, extreme_cdf=e_cdf, extreme_mass=1.0, extreme_quantile=e_q,
        first_passage=fp, first_passage_low=fp_lo, first_passage_high=fp_hi,
        cdf_band=statistics.dkw_halfwidth(n_eff, confidence), n_eff=n_eff, max_courant=0.0,
        substeps=0, point_status=np.zeros(n_point, dtype=np.int8),
    )  # fmt: skip


__all__ = [
    "CHUNK_POINTS",
    "DEFAULT_LEVELS",
    "GdeeResult",
    "GdeeSettings",
    "Grid",
    "IndexEvolution",
    "LIMIT_KINDS",
    "Limit",
    "check_limit",
    "evolve_index",
    "extreme_values",
    "with_failed_mass",
    "gdee_density",
    "make_grid",
]
