"""Output channels (names, units, descriptions) and the Sperling ride index.

Channel layout (``n_floor`` car-body floor points)::

    P_w{j}{L,R}      8   wheel load, vertical force of rail on wheel                    [N]
    Q_w{j}{L,R}      8   lateral force of rail on wheel (track y, + to the left)        [N]
    dPP_w{j}{L,R}    8   load reduction rate (P_bar - P) / P_bar                        [-]
    QP_w{j}{L,R}     8   derailment coefficient Q / P (signed)                          [-]
    H_ws{j}          4   wheelset lateral force Q_L + Q_R                               [N]
    y_ws{j}          4   wheelset lateral displacement relative to the track centre     [m]
    acc_z_fp{k}, acc_y_fp{k}  2 n_floor   car-body floor acceleration, vertical/lateral [m/s^2]
    load_reduction_left, load_reduction_right     max dPP over the left / right wheels  [-]
    derailment_left, derailment_right             max |Q|/P over left / right wheels    [-]
    wheelset_lateral_force                        max |H| over the wheelsets            [N]
    carbody_acc_vertical, carbody_acc_lateral     signed, largest |a| over the evaluated
                                                  floor points (default: point 0)       [m/s^2]

On a curved line (``curved=True``) eight channels follow::

    curvature                 design curvature at the car-body centre (+ left)          [1/m]
    cant                      design cant at the car-body centre (+ outer rail high)    [m]
    unbalanced_acceleration   V^2/R cos(phi) - g sin(phi) at the car body (+ outwards)  [m/s^2]
    SY_ws{j}              4   track shift force: H of wheelset j, 2 m sliding mean      [N]
    track_shift_force         max |SY| over the wheelsets                               [N]

With multi-point contact (``multi_point=True``, ``contact.points: multi``) eight more follow::

    P2_w{j}{L,R}      8   wheel load through the wheel's further contact points (all but
                          the deepest; > 0 in two-point contact), filtered like P       [N]
"""

from __future__ import annotations

import numpy as np

from vtsafety.indices import BY_NAME, PAPER_INDICES, line_indices

AGGREGATES = PAPER_INDICES

N_WHEELSET = 4
_WHEELS = [f"w{j}{side}" for j in range(1, N_WHEELSET + 1) for side in ("L", "R")]

# The per-wheel and per-wheelset blocks at the head of the channel vector: (key, name prefix,
# names, units, description of one channel).  The kernel's offsets below are derived from it.
_BLOCKS = (
    ("P", "P_", _WHEELS, "N", "Wheel load of wheel {}: vertical force of the rail on the wheel"),
    ("Q", "Q_", _WHEELS, "N", "Lateral force of the rail on wheel {} (track frame, positive to the left)"),
    ("DPP", "dPP_", _WHEELS, "1", "Wheel load reduction rate (P_bar - P)/P_bar of wheel {}"),
    ("QP", "QP_", _WHEELS, "1", "Derailment coefficient Q/P of wheel {} (signed)"),
    ("H", "H_", [f"ws{j}" for j in range(1, N_WHEELSET + 1)], "N", "Lateral force of wheelset {}: Q_L + Q_R"),
    ("YW", "y_", [f"ws{j}" for j in range(1, N_WHEELSET + 1)], "m",
     "Lateral displacement of wheelset {} relative to the track centre line"),
)
_offsets = {}
_at = 0
for _key, _prefix, _members, _u, _d in _BLOCKS:
    _offsets[_key] = _at
    _at += len(_members)
#: channel offsets of the blocks, then two per floor point (vertical, lateral acceleration), then
#: the paper's aggregates (AGG_* relative to their first), then on a curved line the curve block
CH_P, CH_Q, CH_DPP, CH_QP, CH_H, CH_YW = (_offsets[k] for k in ("P", "Q", "DPP", "QP", "H", "YW"))
CH_ACC = _at
N_AGG = len(AGGREGATES)
AGG_LRL, AGG_LRR, AGG_DL, AGG_DR, AGG_H, AGG_AZ, AGG_AY = (AGGREGATES.index(n) for n in (
    "load_reduction_left", "load_reduction_right", "derailment_left", "derailment_right", "wheelset_lateral_force",
    "carbody_acc_vertical", "carbody_acc_lateral"))

#: the curve block after the aggregates: (name, units, description)
CURVE_BLOCK = (
    ("curvature", "1/m", "Design curvature of the line at the car-body centre (positive: curve to the left)"),
    ("cant", "m", "Design cant at the car-body centre (positive: the outer rail of the curve high)"),
    ("unbalanced_acceleration", "m/s^2", "Unbalanced lateral acceleration in the track plane at the car-body "
     "centre, V^2/R cos(phi) - g sin(phi) (positive outwards: cant deficiency)"),
    *((f"SY_ws{j}", "N", f"Track shift force of wheelset {j}: its lateral force H, trailing 2 m sliding mean")
      for j in range(1, N_WHEELSET + 1)),
    *((ix.name, ix.units, ix.description) for ix in line_indices(True) if ix.curved_only),
)
_curve_names = [c[0] for c in CURVE_BLOCK]
CC_KAPPA = _curve_names.index("curvature")
CC_CANT = _curve_names.index("cant")
CC_AQ = _curve_names.index("unbalanced_acceleration")
CC_SY = _curve_names.index("SY_ws1")
CC_SYMAX = _curve_names.index("track_shift_force")
N_CURVE_CH = len(CURVE_BLOCK)


#: the further-point block (multi-point contact), after the curve block
FURTHER_BLOCK = tuple((f"P2_{w}", "N", f"Wheel load of wheel {w} through its further contact points (multi-point "
                       "contact: all but the deepest; positive in two-point contact)") for w in _WHEELS)


def channel_table(n_floor: int, curved: bool = False,
                  multi_point: bool = False) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """Names, units and descriptions of the channels for ``n_floor`` floor points (and the
    curve channels on a ``curved`` line, the further-point channels with ``multi_point``
    contact)."""
    names, units, desc = [], [], []

    def add(n, u, d):
        names.append(n)
        units.append(u)
        desc.append(d)

    for _key, prefix, members, u, d in _BLOCKS:
        for m in members:
            add(prefix + m, u, d.format(m))
    for k in range(n_floor):
        add(f"acc_z_fp{k}", "m/s^2", f"Car-body vertical acceleration at floor point {k}")
        add(f"acc_y_fp{k}", "m/s^2", f"Car-body lateral acceleration at floor point {k}")
    for name in AGGREGATES:
        ix = BY_NAME[name]
        add(ix.name, ix.units, ix.description)
    if curved:
        for n, u, d in CURVE_BLOCK:
            add(n, u, d)
    if multi_point:
        for n, u, d in FURTHER_BLOCK:
            add(n, u, d)
    return tuple(names), tuple(units), tuple(desc)


def sperling_weighting(f: np.ndarray, direction: str) -> np.ndarray:
    """Sperling frequency correction factor F(f) (GB 5599-85 / Sperling's original curves).

    Vertical: 0.325 f^2 (0.5-5.9 Hz), 400/f^2 (5.9-20 Hz), 1 (> 20 Hz).
    Lateral:  0.8 f^2 (0.5-5.4 Hz), 650/f^2 (5.4-26 Hz), 1 (> 26 Hz).
    """
    f = np.asarray(f, dtype=float)
    if direction == "vertical":
        f1, c1, f2, c2 = 5.9, 0.325, 20.0, 400.0
    elif direction == "lateral":
        f1, c1, f2, c2 = 5.4, 0.8, 26.0, 650.0
    else:
        raise ValueError(f"direction must be 'vertical' or 'lateral', not {direction!r}")
    out = np.where(f < f1, c1 * f**2, np.where(f < f2, c2 / np.maximum(f, 1e-12) ** 2, 1.0))
    return out


def sperling_index(acc: np.ndarray, fs: float, direction: str, *, segment_s: float = 5.0,
                   f_lo: float = 0.5, f_hi: float = 40.0) -> float:
    """Sperling ride index W_z of an acceleration record.

    Parameters
    ----------
    acc : float64[n]
        Car-body acceleration [m/s^2], uniformly sampled.
    fs : float
        Sampling frequency [Hz].
    direction : {"vertical", "lateral"}
    segment_s : float
        Length of the evaluation segments [s]; the index is computed per segment and the largest
        value is returned (records shorter than one segment are evaluated whole).
    f_lo, f_hi : float
        Frequency band of the evaluation [Hz].

    Returns
    -------
    float
        W_z [-]; NaN when the record is too short to hold a line in the band.

    Notes
    -----
    For each spectral line of a segment (one-sided peak amplitude A_i in cm/s^2 from the FFT,
    frequency f_i) Sperling's single-frequency index is ``W_i = 0.896 (A_i^3 F(f_i) / f_i)^0.1``
    and lines combine as ``W = (sum W_i^10)^0.1`` (Sperling 1941; GB 5599-85, where the same
    formula reads ``7.08 (A^3 F/f)^0.1`` with A in g).  The mean is removed; no taper window is
    applied, because a window spreads one tone over three lines and the sum of W_i^10 (cubic in
    the amplitudes) would count it 25 % too high (Hann).
    """
    acc = np.asarray(acc, dtype=float)
    n_seg = int(round(segment_s * fs))
    if n_seg <= 0 or acc.size < n_seg:
        n_seg = acc.size
    if n_seg < 4:
        return float("nan")
    best = -np.inf
    for start in range(0, acc.size - n_seg + 1, n_seg):
        seg = acc[start : start + n_seg]
        seg = seg - seg.mean()
        spec = np.fft.rfft(seg)
        amp = 2.0 * np.abs(spec) / n_seg * 100.0  # one-sided peak amplitude [cm/s^2]
        f = np.fft.rfftfreq(n_seg, d=1.0 / fs)
        band = (f >= f_lo) & (f <= f_hi)
        if not np.any(band):
            continue
        w10 = 0.896**10 * amp[band] ** 3 * sperling_weighting(f[band], direction) / f[band]
        best = max(best, float(np.sum(w10) ** 0.1))
    return best if np.isfinite(best) else float("nan")
