"""Assembly of the track model: parameters -> numba-ready arrays, and a fresh state.

Modal layout (see the package docstring for the full derivation)
----------------------------------------------------------------
The segment [0, L] carries N fasteners at x_i = i a (i = 1..N), L = (N + 1) a = M a.  Each rail
field (lateral y, vertical z, torsion phi) is a sum of simply supported modes sin(k pi x / L),
k = 1..n_modes, with *physical* amplitudes (m, or rad for torsion).  Sampled at the supports,
mode k equals sigma_k sin(r pi i / M) with r its alias class (k = r + 2 M j -> sigma = +1,
k = 2 M j - r -> sigma = -1, k = j M -> not seen by the supports).  The sines sin(r pi i / M),
r = 1..N, are orthogonal on the supports (discrete sine transform, DST-I), so the fastener
forces, and the slab / supporting layer written in the same sines, couple only modes of the same
class: every step costs O(n_modes), with no transform at all.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from vtsafety.errors import ConfigError
from vtsafety.integrators import ZHAI_PHI, ZHAI_PSI, zhai_coefficients
from vtsafety.track.foundation import FOUNDATION_CRTS2, FOUNDATIONS
from vtsafety.track.params import TrackParams

FIELD_LATERAL = 0
FIELD_VERTICAL = 1
FIELD_TORSION = 2
LEFT = 0
RIGHT = 1
SLAB = 0
BASE = 1


class TrackModel(NamedTuple):
    """Compiled track: floats and float64/int64 arrays usable inside numba kernels.

    Attributes
    ----------
    length : float
        Segment length L = (n_supports + 1) * spacing [m].
    spacing : float
        Fastener spacing a [m].
    n_supports, n_modes, n_classes, n_slab_modes : int
        Fasteners N; rail modes per field; support classes in use min(n_modes, N); slab modes.
    foundation : int
        The foundation below the fasteners (vtsafety.track.foundation: FOUNDATION_CRTS2 for the
        flexible slab and supporting layer, FOUNDATION_RIGID).
    x_start : float
        Track position of the front wheel at running distance 0 [m].
    run_length : float
        Running distance the segment was sized for [m].
    rail_field_mass : float64[3]
        Mass per length of each rail field: m_r, m_r, rho_r I_0 [kg/m, kg/m, kg m].
    rail_omega2 : float64[3, n_modes]
        Squared free-beam modal frequencies (no fasteners) [rad^2/s^2]:
        E I (k pi / L)^4 / m (eqs. 25-26), G K (k pi / L)^2 / (rho I_0) (eq. 27).
    rail_damp : float64[3, n_modes]
        Rail material modal damping 2 zeta omega_k [1/s].
    mode_class : int64[n_modes]
        0-based support class of each mode, -1 when the mode vanishes at all supports.
    mode_sign : float64[n_modes]
        sigma_k (+1, -1, 0).
    kv, cv, kh, ch : float
        Fastener stiffness / damping, vertical and lateral [N/m], [N s/m].
    arm_foot : float
        H_ra, shear centre to rail foot [m].
    foot_half_width : float
        L_r [m].
    rail_y : float64[2]
        Lateral position of the left and right rail centre line, +y left [m].
    head_height : float
        Shear centre to top of head [m].
    slab_mass : float64[3, 2]
        [field, layer] mass per length (slab, supporting layer); torsion: mass moment [kg m].
    slab_k, slab_c : float64[3, n_slab_modes, 2, 2]
        Modal stiffness / damping per length of the slab-supporting layer pair, *including* the
        fastener stiffness / damping acting on the slab ([N/m^2], [N s/m^2]; torsion per rad).
    window_bays : int
        Moving segment: bays the state is shifted by at each transfer; 0 for a fixed segment.
    window_shift : float64[n_modes, n_modes]
        Transposed transfer matrix of one moving-segment shift: the new amplitudes are
        q_new[k] = sum_k' window_shift[k', k] q[k'] (see :func:`window_shift_matrix`); shape
        (0, 0) for a fixed segment.  Its leading n x n block is the transfer of the first n modes
        (the slab and supporting layer).
    class_layout : int
        How the rail modes fall onto the support classes, for the step's projections:
        ``CLASSES_IDENTITY`` when every mode is its own class with sign +1 (n_modes <= N): the
        support projection is a copy; ``CLASSES_FOLDED`` when modes 0 .. N - 1 are classes
        0 .. N - 1 with sign +1, mode N (a node at every support) none and the modes above fold
        back, mode k onto class 2 N - k with sign -1 (N < n_modes <= 2 N + 1, such as the
        converged default's 408 modes on 255 supports); ``CLASSES_GENERAL`` otherwise.
    slab_c_t : float64[3, 2, 2, n_slab_modes]
        slab_c with the mode index last (contiguous per matrix entry, for the step loop).
    """

    length: float
    spacing: float
    n_supports: int
    n_modes: int
    n_classes: int
    n_slab_modes: int
    foundation: int
    x_start: float
    run_length: float
    rail_field_mass: np.ndarray
    rail_omega2: np.ndarray
    rail_damp: np.ndarray
    mode_class: np.ndarray
    mode_sign: np.ndarray
    kv: float
    cv: float
    kh: float
    ch: float
    arm_foot: float
    foot_half_width: float
    rail_y: np.ndarray
    head_height: float
    slab_mass: np.ndarray
    slab_k: np.ndarray
    slab_c: np.ndarray
    window_bays: int
    window_shift: np.ndarray
    class_layout: int
    slab_c_t: np.ndarray


class TrackState(NamedTuple):
    """Mutable state of one run (float64 arrays, changed in place by the kernels).

    Attributes
    ----------
    rail_x, rail_v, rail_a, rail_a_prev : float64[3, 2, n_modes]
        Rail modal amplitudes [m or rad], their rates, accelerations at step n and n - 1;
        index [field (0 lateral y, 1 vertical z, 2 torsion phi), rail (0 left, 1 right), mode].
        The amplitudes are those of the shear-centre line: y(x) = sum_k rail_x[0, s, k]
        sin((k + 1) pi x / L).
    slab_u, slab_v, slab_a : float64[3, 2, n_slab_modes]
        Slab (layer 0) and supporting layer (layer 1) modal amplitudes, rates, accelerations;
        index [field (0 lateral, 1 vertical, 2 roll), layer, mode].
    fastener : float64[3, 2, n_classes]
        DST coefficients of the fastener force ON the rail [N]: the force at support i
        (x_i = i a) is sum_r fastener[f, s, r] sin((r + 1) pi i / (N + 1));
        field 0 lateral force, 1 vertical force, 2 torsional moment about the shear centre [N m].
    support_x, support_v : float64[3, 2, n_classes]
        Scratch: rail displacement / velocity at the supports in the same DST coefficients.
    newmark_inv : float64[3, 2, 2, n_slab_modes]
        Cached inverse of the Newmark effective stiffness for ``newmark_dt[0]`` (matrix entry
        first, mode last).
    newmark_dt : float64[1]
        Time step the cache belongs to (0: not built yet).
    window_buf : float64[n_modes]
        Scratch of the moving-segment transfer.
    load_x : float64[LOAD_SLOTS]
        Track positions the cached mode shapes ``load_sin`` belong to.
    load_n : int64[1]
        Number of valid entries of ``load_x`` (0: no cache).
    load_sin : float64[LOAD_SLOTS, n_modes]
        sin((k + 1) pi x_j / L) at the wheel positions of the current step, computed once by
        :func:`~vtsafety.track.kernels.rails_at` and reused for the wheel loads.
    load_sin_t : float64[n_modes, LOAD_SLOTS]
        The same, transposed (the wheels side by side for the rail-head sums).
    load_cos_t : float64[n_modes, LOAD_SLOTS]
        Scratch: the cosines of the mode-shape recurrence.
    load_gain : float64[LOAD_SLOTS, 3, 2]
        Scratch: per cached wheel position, field and rail, the factor of its mode shapes in the
        rail accelerations (before that, in [j, 0, :], the rotation of its mode-shape recurrence).
    """

    rail_x: np.ndarray
    rail_v: np.ndarray
    rail_a: np.ndarray
    rail_a_prev: np.ndarray
    slab_u: np.ndarray
    slab_v: np.ndarray
    slab_a: np.ndarray
    fastener: np.ndarray
    support_x: np.ndarray
    support_v: np.ndarray
    newmark_inv: np.ndarray
    newmark_dt: np.ndarray
    window_buf: np.ndarray
    load_x: np.ndarray
    load_n: np.ndarray
    load_sin: np.ndarray
    load_sin_t: np.ndarray
    load_cos_t: np.ndarray
    load_gain: np.ndarray


LOAD_SLOTS = 8
"""Wheel positions per step whose mode shapes are cached (more loads are computed directly)."""

#: TrackModel.class_layout: modes and support classes in no pattern the step exploits
CLASSES_GENERAL = 0
#: every mode its own class, sign +1
CLASSES_IDENTITY = 1
#: modes 0 .. N - 1 on classes 0 .. N - 1 (+1), mode N on none, mode k > N on class 2 N - k (-1)
CLASSES_FOLDED = 2


def class_layout(cls: np.ndarray, sign: np.ndarray, n_classes: int) -> int:
    """The ``CLASSES_*`` pattern of the mode-to-class map ``cls`` (-1: none) with signs ``sign``."""
    n_modes = cls.shape[0]
    k = np.arange(n_modes)
    if n_modes <= n_classes and np.array_equal(cls, k) and bool(np.all(sign == 1.0)):
        return CLASSES_IDENTITY
    n = n_classes
    if n < n_modes <= 2 * n + 1:
        low, high = slice(0, n), slice(n + 1, n_modes)
        if (np.array_equal(cls[low], k[low]) and bool(np.all(sign[low] == 1.0)) and cls[n] == -1
                and np.array_equal(cls[high], 2 * n - k[high]) and bool(np.all(sign[high] == -1.0))):
            return CLASSES_FOLDED
    return CLASSES_GENERAL


def _check(params: TrackParams) -> None:
    positive = (
        "rail_mass", "rail_young", "rail_inertia_vertical", "rail_inertia_lateral",
        "rail_torsion_stiffness", "rail_density", "rail_polar_inertia", "fastener_spacing",
        "slab_width", "slab_thickness", "slab_young", "slab_density", "base_width",
        "base_thickness", "base_young", "base_density", "run_length",
    )
    for name in positive:
        value = getattr(params, name)
        if not (math.isfinite(value) and value > 0.0):
            raise ConfigError(f"[track -> {name}] must be a finite number > 0, got {value!r}")
    non_negative = (
        "rail_head_to_shear_centre", "rail_shear_centre_to_foot", "rail_foot_half_width",
        "rail_lateral_position", "rail_damping_ratio", "fastener_vertical_stiffness",
        "fastener_vertical_damping", "fastener_lateral_stiffness", "fastener_lateral_damping",
        "mortar_vertical_modulus", "mortar_vertical_damping", "mortar_lateral_modulus",
        "mortar_lateral_damping", "subgrade_vertical_modulus", "subgrade_vertical_damping",
        "subgrade_lateral_modulus", "subgrade_lateral_damping", "vehicle_length", "end_margin",
        "slab_poisson", "base_poisson",
    )
    for name in non_negative:
        value = getattr(params, name)
        if not (math.isfinite(value) and value >= 0.0):
            raise ConfigError(f"[track -> {name}] must be a finite number >= 0, got {value!r}")
    if params.slab_model not in FOUNDATIONS:
        raise ConfigError(
            f"[track -> slab_model] unknown foundation {params.slab_model!r}; "
            f"valid: {', '.join(FOUNDATIONS)}"
        )
    if params.n_rail_modes < 0 or params.n_slab_modes < 0:
        raise ConfigError("[track -> n_rail_modes / n_slab_modes] must be >= 0")
    if not (math.isfinite(params.rail_modes_per_support) and 0.0 <= params.rail_modes_per_support <= 8.0):
        raise ConfigError("[track -> rail_modes_per_support] must lie in [0, 8]")
    for name in ("window_length", "window_step"):
        value = getattr(params, name)
        if not (math.isfinite(value) and value >= 0.0):
            raise ConfigError(f"[track -> {name}] must be a finite number >= 0, got {value!r}")


def mode_classes(n_modes: int, n_supports: int) -> tuple[np.ndarray, np.ndarray]:
    """Support class (0-based, -1 if unseen) and sign of each simply supported mode k = 1..n_modes.

    sin(k pi i / M) with M = n_supports + 1 equals sigma sin(r pi i / M), r in 1..N.
    """
    m = n_supports + 1
    k = np.arange(1, n_modes + 1)
    rem = k % (2 * m)
    cls = np.full(n_modes, -1, dtype=np.int64)
    sign = np.zeros(n_modes)
    low = (rem > 0) & (rem < m)
    high = rem > m
    cls[low] = rem[low] - 1
    sign[low] = 1.0
    cls[high] = 2 * m - rem[high] - 1
    sign[high] = -1.0
    return cls, sign


def build_track(params: TrackParams = TrackParams()) -> TrackModel:
    """Compile :class:`TrackParams` into a :class:`TrackModel`.

    The segment is sized for the run: L >= 2 end_margin + vehicle_length + run_length, rounded
    up to a whole number of fastener bays; the front wheel starts at
    x_start = end_margin + vehicle_length.  With ``window_length > 0`` it is a moving segment
    of that length instead (whole bays), the vehicle mid-way: x_start = rear + vehicle_length
    with the rear margin (window_length - vehicle_length - window_step) / 2 rounded down to
    whole bays; ``window_bays`` = window_step in whole bays.

    Raises
    ------
    ConfigError
        A parameter is out of range.
    """
    _check(params)
    a = float(params.fastener_spacing)
    window_bays = 0
    if params.window_length > 0.0:
        n_bays, window_bays, rear = _window_layout(params)
        x_start = rear + params.vehicle_length
    else:
        needed = 2.0 * params.end_margin + params.vehicle_length + params.run_length
        n_bays = max(int(math.ceil(needed / a - 1e-9)), 4)
        x_start = params.end_margin + params.vehicle_length
    n_sup = n_bays - 1
    length = n_bays * a
    if params.rail_modes_per_support > 0.0:
        n_modes = max(int(round(params.rail_modes_per_support * n_sup)), 1)
    else:
        n_modes = params.n_rail_modes if params.n_rail_modes > 0 else max(n_sup // 2, 1)
    n_classes = min(n_modes, n_sup)
    n_slab = params.n_slab_modes if params.n_slab_modes > 0 else n_classes
    if n_slab > n_classes:
        raise ConfigError(
            f"[track -> n_slab_modes] = {n_slab} exceeds the {n_classes} support classes the "
            "rail couples to"
        )
    foundation = FOUNDATIONS[params.slab_model]
    has_slab = foundation == FOUNDATION_CRTS2

    kappa = np.arange(1, n_modes + 1) * math.pi / length  # wavenumbers [rad/m]
    m_r = params.rail_mass
    j_r = params.rail_density * params.rail_polar_inertia
    field_mass = np.array([m_r, m_r, j_r])
    omega2 = np.empty((3, n_modes))
    omega2[FIELD_LATERAL] = params.rail_young * params.rail_inertia_lateral * kappa**4 / m_r  # eq. 25
    omega2[FIELD_VERTICAL] = params.rail_young * params.rail_inertia_vertical * kappa**4 / m_r  # eq. 26
    omega2[FIELD_TORSION] = params.rail_torsion_stiffness * kappa**2 / j_r  # eq. 27
    damp = 2.0 * params.rail_damping_ratio * np.sqrt(omega2)
    cls, sign = mode_classes(n_modes, n_sup)
    if window_bays > 0:
        points = n_modes // n_bays + 1  # lattice points per bay: P M - 1 >= n_modes
        shift_t = window_shift_matrix(n_modes, n_bays, points, window_bays)
    else:
        shift_t = np.zeros((0, 0))
    layout = class_layout(cls, sign, n_sup)

    # Slab (layer 0) and supporting layer (layer 1), per unit length.
    ks = np.arange(1, n_slab + 1) * math.pi / length
    slab_mass = np.zeros((3, 2))
    slab_k = np.zeros((3, n_slab, 2, 2))
    slab_c = np.zeros((3, n_slab, 2, 2))
    if has_slab:
        layers = (
            (params.slab_width, params.slab_thickness, params.slab_young, params.slab_density,
             params.slab_poisson),
            (params.base_width, params.base_thickness, params.base_young, params.base_density,
             params.base_poisson),
        )
        bend = np.zeros((3, 2, n_slab))
        for layer, (b, h, e, rho, nu) in enumerate(layers):
            area = b * h
            slab_mass[FIELD_LATERAL, layer] = rho * area
            slab_mass[FIELD_VERTICAL, layer] = rho * area
            slab_mass[FIELD_TORSION, layer] = rho * area * (b * b + h * h) / 12.0
            g = e / (2.0 * (1.0 + nu))
            # Saint-Venant torsion constant of a rectangle, b >= h (Roark, table 10.7 case 4).
            t_const = b * h**3 * (1.0 / 3.0 - 0.21 * (h / b) * (1.0 - h**4 / (12.0 * b**4)))
            bend[FIELD_LATERAL, layer] = e * (h * b**3 / 12.0) * ks**4
            bend[FIELD_VERTICAL, layer] = e * (b * h**3 / 12.0) * ks**4
            bend[FIELD_TORSION, layer] = g * t_const * ks**2
        bs, bb = params.slab_width, params.base_width
        layer_k = {  # [field] -> (mortar per length, subgrade per length)
            FIELD_LATERAL: (params.mortar_lateral_modulus * bs, params.subgrade_lateral_modulus * bb),
            FIELD_VERTICAL: (params.mortar_vertical_modulus * bs, params.subgrade_vertical_modulus * bb),
            FIELD_TORSION: (params.mortar_vertical_modulus * bs**3 / 12.0,
                            params.subgrade_vertical_modulus * bb**3 / 12.0),
        }
        layer_c = {
            FIELD_LATERAL: (params.mortar_lateral_damping * bs, params.subgrade_lateral_damping * bb),
            FIELD_VERTICAL: (params.mortar_vertical_damping * bs, params.subgrade_vertical_damping * bb),
            FIELD_TORSION: (params.mortar_vertical_damping * bs**3 / 12.0,
                            params.subgrade_vertical_damping * bb**3 / 12.0),
        }
        d = params.rail_lateral_position
        lr2 = params.rail_foot_half_width**2
        # Fastener stiffness / damping seen by the slab, smeared per length (two rails).
        fk = {
            FIELD_LATERAL: 2.0 * params.fastener_lateral_stiffness / a,
            FIELD_VERTICAL: 2.0 * params.fastener_vertical_stiffness / a,
            FIELD_TORSION: 2.0 * params.fastener_vertical_stiffness * (d * d + lr2) / a,
        }
        fc = {
            FIELD_LATERAL: 2.0 * params.fastener_lateral_damping / a,
            FIELD_VERTICAL: 2.0 * params.fastener_vertical_damping / a,
            FIELD_TORSION: 2.0 * params.fastener_vertical_damping * (d * d + lr2) / a,
        }
        for f in range(3):
            kl, kg = layer_k[f]
            cl, cg = layer_c[f]
            slab_k[f, :, 0, 0] = bend[f, 0] + kl + fk[f]
            slab_k[f, :, 0, 1] = -kl
            slab_k[f, :, 1, 0] = -kl
            slab_k[f, :, 1, 1] = bend[f, 1] + kl + kg
            slab_c[f, :, 0, 0] = cl + fc[f]
            slab_c[f, :, 0, 1] = -cl
            slab_c[f, :, 1, 0] = -cl
            slab_c[f, :, 1, 1] = cl + cg

    return TrackModel(
        length=float(length),
        spacing=a,
        n_supports=int(n_sup),
        n_modes=int(n_modes),
        n_classes=int(n_classes),
        n_slab_modes=int(n_slab if has_slab else 0),
        foundation=foundation,
        x_start=float(x_start),
        run_length=float(params.run_length),
        rail_field_mass=field_mass,
        rail_omega2=omega2,
        rail_damp=damp,
        mode_class=cls,
        mode_sign=sign,
        kv=float(params.fastener_vertical_stiffness),
        cv=float(params.fastener_vertical_damping),
        kh=float(params.fastener_lateral_stiffness),
        ch=float(params.fastener_lateral_damping),
        arm_foot=float(params.rail_shear_centre_to_foot),
        foot_half_width=float(params.rail_foot_half_width),
        rail_y=np.array([params.rail_lateral_position, -params.rail_lateral_position]),
        head_height=float(params.rail_head_to_shear_centre),
        slab_mass=slab_mass,
        slab_k=slab_k[:, : (n_slab if has_slab else 0)].copy(),
        slab_c=slab_c[:, : (n_slab if has_slab else 0)].copy(),
        window_bays=int(window_bays),
        window_shift=shift_t,
        class_layout=layout,
        slab_c_t=np.ascontiguousarray(
            slab_c[:, : (n_slab if has_slab else 0)].transpose(0, 2, 3, 1)),
    )


def window_shift_matrix(n_modes: int, n_bays: int, points: int, shift_bays: int) -> np.ndarray:
    """Transposed transfer matrix of the moving segment, float64[n_modes, n_modes].

    A field of modes sin(k pi x / L), k = 1..n_modes, is sampled on the lattice x_j = j a / P
    (j = 1..P M - 1, P = ``points`` per bay, M = ``n_bays``), shifted backwards by
    ``shift_bays * P`` lattice points (zero entering at the front, the rear part dropped) and
    projected back with the discrete sine transform, which is exact on that lattice for
    k < P M.  That map is linear and the same at every transfer:
    T[k, k'] = 2 / (P M) sum_j B[j, k] B[j + shift, k'] with B[j, k] = sin(k pi j / (P M)).
    Returned as T transposed; its leading n x n block is T for the first n modes.  The sum is
    taken by numpy's einsum loop (no BLAS), so the matrix is bit-identical in every process.
    """
    total = points * n_bays
    j = np.arange(1, total)
    basis = np.sin(np.outer(j, np.arange(1, n_modes + 1)) * (math.pi / total))
    shift = shift_bays * points
    kept = basis.shape[0] - shift
    # T^T[k', k] = scale sum_j B[j + shift, k'] B[j, k]
    t_t = np.einsum("jp,jk->pk", basis[shift:], basis[:kept], optimize=False)
    return np.ascontiguousarray(t_t * (2.0 / total))


def _window_layout(params: TrackParams) -> tuple[int, int, float]:
    """Moving segment: (bays of the segment, bays per transfer, rear margin at x_start [m]).

    The rear margin is a whole number of bays, so the wheels keep their position relative to
    the fasteners across a transfer.
    """
    a = float(params.fastener_spacing)
    n_bays = int(round(params.window_length / a))
    step = int(math.floor(params.window_step / a + 1e-9))
    if step < 1:
        raise ConfigError(
            f"[track -> window_step] = {params.window_step!r} m is shorter than one fastener bay "
            f"({a} m)"
        )
    rear_bays = int(math.floor((n_bays * a - params.vehicle_length - step * a) / (2.0 * a) + 1e-9))
    if rear_bays * a < 20.0:
        raise ConfigError(
            f"[track -> window_length] = {params.window_length!r} m leaves {rear_bays * a:.2f} m "
            "of track beyond the vehicle; it must exceed vehicle_length + window_step + 2 x 20 m"
        )
    return n_bays, step, rear_bays * a


def new_track_state(track: TrackModel) -> TrackState:
    """A track at rest and undeformed (all zeros)."""
    nm, nc, ns = track.n_modes, track.n_classes, track.n_slab_modes
    return TrackState(
        rail_x=np.zeros((3, 2, nm)),
        rail_v=np.zeros((3, 2, nm)),
        rail_a=np.zeros((3, 2, nm)),
        rail_a_prev=np.zeros((3, 2, nm)),
        slab_u=np.zeros((3, 2, ns)),
        slab_v=np.zeros((3, 2, ns)),
        slab_a=np.zeros((3, 2, ns)),
        fastener=np.zeros((3, 2, nc)),
        support_x=np.zeros((3, 2, nc)),
        support_v=np.zeros((3, 2, nc)),
        newmark_inv=np.zeros((3, 2, 2, ns)),
        newmark_dt=np.zeros(1),
        window_buf=np.zeros(nm),
        load_x=np.zeros(LOAD_SLOTS),
        load_n=np.zeros(1, dtype=np.int64),
        load_sin=np.zeros((LOAD_SLOTS, nm)),
        load_sin_t=np.zeros((nm, LOAD_SLOTS)),
        load_cos_t=np.zeros((nm, LOAD_SLOTS)),
        load_gain=np.zeros((LOAD_SLOTS, 3, 2)),
    )


# ----------------------------------------------------------------------------------------------
# Stability of the explicit step


def zhai_spectral_radius(omega: float, damping: float, dt: float, psi: float = ZHAI_PSI,
                         phi: float = ZHAI_PHI) -> float:
    """Spectral radius of Zhai's two-step method on x'' = -omega^2 x - damping x'.

    State (X_n, V_n, A_{n-1}); A_n = -omega^2 X_n - damping V_n (DESIGN 2.4).
    """
    return _radius(np.array([[omega * omega]]), np.array([[damping]]), dt, psi, phi)


def _amplification(k: np.ndarray, c: np.ndarray, dt: float, psi: float, phi: float) -> np.ndarray:
    n = k.shape[0]
    eye = np.eye(n)
    # A_n = -K X_n - C V_n (mass-normalised)
    ax, av = -k, -c
    g = np.zeros((3 * n, 3 * n))
    # the step of vtsafety.integrators as a linear map of (X_n, V_n, A_{n-1})
    c_a, c_ap, d_a, d_ap = zhai_coefficients(dt, psi, phi)
    # X_{n+1}
    g[:n, :n] = eye + c_a * ax
    g[:n, n:2 * n] = dt * eye + c_a * av
    g[:n, 2 * n:] = -c_ap * eye
    # V_{n+1}
    g[n:2 * n, :n] = d_a * ax
    g[n:2 * n, n:2 * n] = eye + d_a * av
    g[n:2 * n, 2 * n:] = -d_ap * eye
    # A_n becomes the previous acceleration
    g[2 * n:, :n] = ax
    g[2 * n:, n:2 * n] = av
    return g


def _radius(k, c, dt, psi, phi) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(_amplification(k, c, dt, psi, phi)))))


def _critical_dt(k: np.ndarray, c: np.ndarray, psi: float, phi: float) -> float:
    lam = float(np.max(np.abs(np.linalg.eigvals(k))))
    hi = 4.0 / math.sqrt(lam) if lam > 0 else 1.0
    lo = 0.0
    while _radius(k, c, hi, psi, phi) <= 1.0 + 1e-9:
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _radius(k, c, mid, psi, phi) <= 1.0 + 1e-9:
            lo = mid
        else:
            hi = mid
    return lo


def _class_matrices(track: TrackModel, cls: int) -> tuple[np.ndarray, np.ndarray]:
    """Mass-normalised stiffness and damping of the rail modes of one support class (both
    the lateral-torsion pair and the vertical field, as one block), slab held fixed."""
    members = np.flatnonzero(track.mode_class == cls) if cls >= 0 else np.array([], dtype=int)
    n = members.size
    a = track.spacing
    mf = track.rail_field_mass
    # DOF order: lateral modes, vertical modes, torsion modes
    size = 3 * n
    kmat = np.zeros((size, size))
    cmat = np.zeros((size, size))
    sig = track.mode_sign[members]
    for f in range(3):
        sl = slice(f * n, (f + 1) * n)
        kmat[sl, sl] = np.diag(track.rail_omega2[f, members])
        cmat[sl, sl] = np.diag(track.rail_damp[f, members])
    # fastener energy per unit length: 1/(2a) [kh (uy + H uphi)^2 + kv uz^2 + kv Lr^2 uphi^2]
    # with u = sum sigma_k x_k; generalised forces divided by the field mass per length.
    h, lr2 = track.arm_foot, track.foot_half_width**2
    gy = np.concatenate([sig, np.zeros(n), h * sig])
    gz = np.concatenate([np.zeros(n), sig, np.zeros(n)])
    gp = np.concatenate([np.zeros(n), np.zeros(n), sig])
    minv = np.concatenate([np.full(n, 1 / mf[0]), np.full(n, 1 / mf[1]), np.full(n, 1 / mf[2])])
    kf = (track.kh * np.outer(gy, gy) + track.kv * np.outer(gz, gz) + track.kv * lr2 * np.outer(gp, gp)) / a
    cf = (track.ch * np.outer(gy, gy) + track.cv * np.outer(gz, gz) + track.cv * lr2 * np.outer(gp, gp)) / a
    kmat += minv[:, None] * kf
    cmat += minv[:, None] * cf
    return kmat, cmat


def stable_time_step(track: TrackModel, psi: float = ZHAI_PSI, phi: float = ZHAI_PHI) -> float:
    """Largest time step [s] for which Zhai's explicit step is stable on the retained rail modes.

    Checks the support classes holding the highest modes (and the highest mode no support
    sees), each as the full mass-normalised class system with its fastener stiffness and
    (explicitly treated) damping, slab held fixed; the slab / supporting layer is integrated by
    the unconditionally stable average-acceleration Newmark rule and does not limit the step.
    The solver should refuse a step above this value (a margin of a few percent is prudent).
    """
    order = np.argsort(-track.rail_omega2[FIELD_VERTICAL] - track.rail_omega2[FIELD_TORSION])
    classes: list[int] = []
    for k in order[: min(6, track.n_modes)]:
        c = int(track.mode_class[k])
        if c >= 0 and c not in classes:
            classes.append(c)
    best = math.inf
    for c in classes:
        kmat, cmat = _class_matrices(track, c)
        best = min(best, _critical_dt(kmat, cmat, psi, phi))
    unseen = np.flatnonzero(track.mode_class < 0)
    if unseen.size:
        k = unseen[-1]
        for f in range(3):
            best = min(best, _critical_dt(np.array([[track.rail_omega2[f, k]]]),
                                          np.array([[track.rail_damp[f, k]]]), psi, phi))
    return best


__all__ = [
    "TrackModel", "TrackState", "build_track", "new_track_state", "stable_time_step",
    "mode_classes", "window_shift_matrix", "LOAD_SLOTS", "zhai_spectral_radius",
    "FIELD_LATERAL", "FIELD_VERTICAL", "FIELD_TORSION", "LEFT", "RIGHT", "SLAB", "BASE",
]
