"""Contact parameters and the compiled contact model of one wheelset on two rails.

:class:`ContactParams` holds the physical and geometric settings (SI floats, int model codes);
:func:`build_contact_model` turns a wheel/rail pair and the parameters into a
:class:`ContactModel`: a flat namedtuple of floats, ints and arrays that the numba kernels in
:mod:`vtsafety.contact.kernel` accept.

Track geometry
--------------
Track frame: x forward, y to the left, z up.  The two rail head reference points (top of each rail's
own axis after canting) lie at y = +/- ``rail_y0`` and z = 0.  ``rail_y0`` follows from the track
gauge: the gauge-side point of the rail profile ``gauge_depth`` below the top lies at y = +/- gauge/2.
The wheel profile reference points (tape circles) lie at +/- b from the wheelset centre along the
axle, b = ``contact_half_distance`` or, when ``back_to_back`` > 0, b = back_to_back/2 -
``flange_back_position`` (the flange back's u in the wheel profile frame, -70 mm for S1002).
The nominal height z0 of the wheelset centre is the one at which the centred, unrolled wheelset
just touches both rails; the wheelset state z is measured from it.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from vtsafety.contact import creep, hertz
from vtsafety.contact.kernel import GEOMETRY_ONLINE, GEOMETRY_TABLE, TABLE_SLOT_FIELDS
from vtsafety.contact.points import MAX_POINTS
from vtsafety.contact.profiles import Profile, rail_gauge_point, rail_profile, wheel_profile
from vtsafety.errors import ConfigError

#: stride of the search that fills the contact table (profile nodes, 0.05 mm each)
TABLE_STRIDE = 2

#: the contact-geometry paths, by the scenario's name (contact.geometry)
GEOMETRY_MODES = {"online": GEOMETRY_ONLINE, "table": GEOMETRY_TABLE}


class ContactParams(NamedTuple):
    """Wheel-rail contact settings (SI).

    Attributes
    ----------
    friction : float
        Wheel-rail friction coefficient mu [-].  Default 0.3 (dry rail, common design value).
    young_modulus : float
        Young's modulus of wheel and rail steel [Pa].  Default 2.059e11 (CHN60 rail, DESIGN 2.2).
    poisson : float
        Poisson ratio of wheel and rail steel [-].  Default 0.3.
    rolling_radius : float
        Nominal rolling radius r0 at the tape circle [m].  Default 0.43 (CRH380A).
    contact_half_distance : float
        Lateral distance b of each tape circle from the wheelset centre [m].  Default 0.7465
        (CRH380A; = 1353/2 + 70 mm for S1002 on a 1353 mm back-to-back wheelset).
    rail_cant : float
        Rail inclination tan(cant) [-]; 1/40 on Chinese high-speed lines.  Use 0 for a rail
        profile file that is already canted.
    track_gauge : float
        Track gauge [m].  Default 1.435.
    gauge_depth : float
        Depth below the rail top where the gauge is measured [m].  Default 0.016 (TB/T; EN uses
        0.014).
    back_to_back : float
        Wheelset back-to-back (flange-back) distance [m]; 0 = use ``contact_half_distance``.
    flange_back_position : float
        u of the flange back in the wheel profile frame [m] (negative: inboard).  Default -0.070
        (S1002).
    shear_centre_depth : float
        Depth of the rail shear centre below the head reference point [m].  Default 0.09453
        (CHN60).
    normal_model : int
        ``NORMAL_HERTZ`` (elliptic integrals, reference) or ``NORMAL_FIT`` (paper eq. 33 form).
    creep_model : int
        ``CREEP_KALKER`` (Table E.3 interpolation) or ``CREEP_FIT`` (paper eq. 39).
    geometry_mode : int
        ``GEOMETRY_ONLINE`` (contact search every call) or ``GEOMETRY_TABLE`` (precomputed table
        versus relative lateral shift and roll).
    multi_point : bool
        Every separate contact point of a wheel carries load (vtsafety.contact.points: tread and
        flange at once); False: the deepest point only (the single-point model).
    conformal : bool
        Points on the flange root and flank are conformal patches (vtsafety.contact.conformal);
        False: Hertz ellipses at the deepest point of the gap everywhere.
    """

    friction: float = 0.3
    young_modulus: float = 2.059e11
    poisson: float = 0.3
    rolling_radius: float = 0.43
    contact_half_distance: float = 0.7465
    rail_cant: float = 1.0 / 40.0
    track_gauge: float = 1.435
    gauge_depth: float = 0.016
    back_to_back: float = 0.0
    flange_back_position: float = -0.070
    shear_centre_depth: float = 0.09453
    normal_model: int = hertz.NORMAL_HERTZ
    creep_model: int = creep.CREEP_KALKER
    geometry_mode: int = GEOMETRY_ONLINE
    multi_point: bool = False
    conformal: bool = True


class ContactModel(NamedTuple):
    """Compiled contact model (all SI); see the module notes for the geometry.

    Profiles are uniform grids: wheel h(u) (radius increase) and rail z(u) (height), each with
    first and second derivatives.  ``table`` is float64[2, 12, n_shift, n_roll] (side left/right;
    per contact slot 0-2 the fields gap at nominal height, wheel u, rail u and wheel u of the
    ridge to slot 0, NaN where a slot is empty; vtsafety.contact.points.fill_table) on the grid
    ``tab_shift0 + i tab_dshift``, ``tab_roll0 + j tab_droll``; a [2, 12, 1, 1] dummy when not
    built.  ``multi_point``: 1 when
    every separate point carries load, 0 for the deepest only.  ``conformal``: 1 when flank points
    are conformal patches (vtsafety.contact.conformal).  ``hertz_tables``: the normal laws'
    tables (hertz.hertz_tables, computed once per process, copied into each model).
    """

    wheel_u0: float
    wheel_du: float
    wheel_h: np.ndarray
    wheel_dh: np.ndarray
    wheel_d2h: np.ndarray
    rail_u0: float
    rail_du: float
    rail_z: np.ndarray
    rail_dz: np.ndarray
    rail_d2z: np.ndarray
    r0: float
    b: float
    rail_y0: float
    z0: float
    cant: float
    shear_centre_depth: float
    mu: float
    e_star: float
    g_mod: float
    nu: float
    normal_model: int
    creep_model: int
    geometry_mode: int
    multi_point: int
    conformal: int
    coarse_stride: int
    hertz_tables: np.ndarray
    kalker_x0: float
    kalker_dx: float
    kalker_values: np.ndarray
    tab_shift0: float
    tab_dshift: float
    tab_roll0: float
    tab_droll: float
    table: np.ndarray


def _check_params(p: ContactParams) -> None:
    def bad(name, msg):
        raise ConfigError(f"[contact -> {name}] {msg}")

    if not 0.0 <= p.friction <= 2.0:
        bad("friction", f"must be in [0, 2], got {p.friction}")
    if not p.young_modulus > 0.0:
        bad("young_modulus", "must be > 0")
    if not 0.0 <= p.poisson < 0.5:
        bad("poisson", "must be in [0, 0.5)")
    if not 0.1 < p.rolling_radius < 2.0:
        bad("rolling_radius", f"must be in (0.1, 2) m, got {p.rolling_radius}")
    if not 0.3 < p.contact_half_distance < 1.5:
        bad("contact_half_distance", "must be in (0.3, 1.5) m")
    if not 0.0 <= p.rail_cant < 0.2:
        bad("rail_cant", "must be in [0, 0.2)")
    if not 0.5 < p.track_gauge < 2.5:
        bad("track_gauge", "must be in (0.5, 2.5) m")
    if not 0.0 < p.gauge_depth < 0.03:
        bad("gauge_depth", "must be in (0, 0.03) m")
    if p.back_to_back < 0.0:
        bad("back_to_back", "must be >= 0 (0 = use contact_half_distance)")
    if p.normal_model not in hertz.NORMAL_MODELS.values():
        bad("normal_model", f"must be one of {sorted(hertz.NORMAL_MODELS.values())}")
    if p.creep_model not in creep.CREEP_MODELS.values():
        bad("creep_model", f"must be one of {sorted(creep.CREEP_MODELS.values())}")
    if p.geometry_mode not in GEOMETRY_MODES.values():
        bad("geometry_mode", f"must be one of {sorted(GEOMETRY_MODES.values())}")


def half_distance(params: ContactParams) -> float:
    """Lateral distance b of the tape circles from the wheelset centre [m]."""
    if params.back_to_back > 0.0:
        return 0.5 * params.back_to_back - params.flange_back_position
    return params.contact_half_distance


@functools.cache
def _hertz_tables() -> np.ndarray:
    return hertz.hertz_tables()


def build_contact_model(
    wheel: str | Profile = "S1002",
    rail: str | Profile = "CHN60",
    params: ContactParams = ContactParams(),
    *,
    coarse_stride: int = 10,
    table_shift: tuple[float, float, float] = (-0.03, 0.03, 2.0e-4),
    table_roll: tuple[float, float, float] | None = None,
) -> ContactModel:
    """Compile a wheel/rail pair and :class:`ContactParams` into a :class:`ContactModel`.

    Parameters
    ----------
    wheel, rail : str or Profile
        Shipped names (see :mod:`vtsafety.contact.profiles`) or a path to a profile file, or a
        :class:`Profile` already built.
    params : ContactParams
        Settings; ``geometry_mode = GEOMETRY_TABLE`` also builds the contact table.
    coarse_stride : int
        Stride (in wheel grid points, 0.05 mm) of the global coarse scan of the online search.
    table_shift, table_roll : (start, stop, step)
        Grids of the table: relative lateral shift of wheelset and rail [m] and relative roll
        [rad].  The roll step defaults to 2 mrad for one point per wheel and to 0.5 mrad with
        every point: a two-point strip runs obliquely through the shift-roll plane (2 mrad of roll
        moves the default pair's swap by 0.5 mm of shift), and in the cells it crosses the nodes'
        valleys are matched by abscissa (vtsafety.contact.points.matched_cell_points) or, where
        that is ambiguous, searched online; finer cells are fewer such cells (a paper sample on
        the default pair, when all of them were searched online: 5.3-6.3 s -> 3.5-4.2 s, two
        timings each; the table takes 2.0 s instead of 0.5 s to build).
    """
    if table_roll is None:
        table_roll = (-0.03, 0.03, 5.0e-4 if params.multi_point else 2.0e-3)
    _check_params(params)
    cant = math.atan(params.rail_cant)
    wp = wheel if isinstance(wheel, Profile) else wheel_profile(wheel)
    rp = rail if isinstance(rail, Profile) else rail_profile(rail, cant)
    if wp.kind != "wheel" or rp.kind != "rail":
        raise ConfigError("wheel and rail profiles swapped")
    b = half_distance(params)
    u_gauge = rail_gauge_point(rp, params.gauge_depth)
    rail_y0 = 0.5 * params.track_gauge - u_gauge
    nu = params.poisson
    e_star = params.young_modulus / (2.0 * (1.0 - nu * nu))
    g_mod = params.young_modulus / (2.0 * (1.0 + nu))
    kx0, kdx, kval = creep.kalker_fine_table(nu)
    dummy = np.full((2, TABLE_SLOT_FIELDS * MAX_POINTS, 1, 1), np.nan)
    w, r = wp.arrays, rp.arrays
    cm = ContactModel(
        w.u0, w.du, w.z, w.dz, w.d2z,
        r.u0, r.du, r.z, r.dz, r.d2z,
        float(params.rolling_radius), float(b), float(rail_y0), float(params.rolling_radius),
        float(cant), float(params.shear_centre_depth),
        float(params.friction), float(e_star), float(g_mod), float(nu),
        int(params.normal_model), int(params.creep_model), GEOMETRY_ONLINE, int(bool(params.multi_point)),
        int(bool(params.conformal)), int(coarse_stride),
        _hertz_tables().copy(), kx0, kdx, kval,
        0.0, 1.0, 0.0, 1.0, dummy,
    )
    from vtsafety.contact import kernel

    # nominal height: the centred wheelset just touches (gap of the left wheel = 0)
    res = np.empty(kernel.N_SEARCH)
    zero_rail = np.zeros(6)
    for _ in range(3):
        kernel.search_wheel(cm, 1, 0.0, 0.0, 0.0, 0.0, zero_rail, res)
        cm = cm._replace(z0=cm.z0 - res[kernel.S_GAP])
    if params.geometry_mode == GEOMETRY_TABLE:
        cm = build_table(cm, table_shift, table_roll)
    return cm


def _table_key(online: ContactModel, shifts: np.ndarray, rolls: np.ndarray) -> str:
    """SHA-256 of everything a contact table is computed from: every field of the model that
    fills it (profiles, pair geometry, elastic constants, search settings) and the grids."""
    import hashlib

    h = hashlib.sha256()
    for name, value in zip(online._fields, online):
        h.update(name.encode())
        if isinstance(value, np.ndarray):
            h.update(f"{value.dtype.str}{value.shape}".encode())
            h.update(np.ascontiguousarray(value).tobytes())
        else:
            h.update(repr(value).encode())
    for grid in (shifts, rolls):
        h.update(np.ascontiguousarray(grid, dtype=np.float64).tobytes())
    return h.hexdigest()


def _table_path(key: str):
    """Where the table of ``key`` is kept: beside the compiled kernels, in the numba cache folder
    of this version of the sources (``vtsafety._jit``), so that a new version never reads a table
    an older one computed and old tables go when that version's folder is pruned."""
    import os
    from pathlib import Path

    # vtsafety._jit (imported with this module's kernels) has set NUMBA_CACHE_DIR to that folder
    return Path(os.environ["NUMBA_CACHE_DIR"]) / "contact-tables" / f"{key}.npy"


def _stored_table(key: str, shape: tuple[int, ...]) -> np.ndarray | None:
    """The table of ``key`` from the cache, or None: missing, unreadable, of another shape, or
    not the bytes whose SHA-256 was stored with it (a damaged file is computed afresh)."""
    import hashlib

    path = _table_path(key)
    try:
        digest = path.with_suffix(".sha256").read_text().strip()
        table = np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        return None
    if table.shape != shape or table.dtype != np.float64 or not table.flags.c_contiguous:
        return None
    if hashlib.sha256(table.tobytes()).hexdigest() != digest:
        return None
    return table


def _store_table(key: str, table: np.ndarray) -> None:
    """Keep a computed table for later processes (workers, later runs): written to a temporary
    file and renamed, so that a reader never sees half a file; a cache that cannot be written
    (read-only, full) is skipped."""
    import hashlib
    import os
    import threading

    path = _table_path(key)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        for suffix, write in ((".npy", lambda fh: np.save(fh, table, allow_pickle=False)),
                              (".sha256", lambda fh: fh.write(hashlib.sha256(table.tobytes()).hexdigest().encode()))):
            # a name of this process and thread (opened with the umask's permissions, as readable
            # as the compiled kernels beside it), renamed into place when complete
            tmp = path.parent / f".{path.stem}.{os.getpid()}.{threading.get_ident()}{suffix}"
            try:
                with open(tmp, "wb") as fh:
                    write(fh)
                os.replace(tmp, path.with_suffix(suffix))
            except BaseException:
                tmp.unlink(missing_ok=True)
                raise
    except OSError:
        pass


def build_table(cm: ContactModel, shift=(-0.03, 0.03, 2.0e-4), roll=(-0.03, 0.03, 2.0e-3)) -> ContactModel:
    """Precompute the contact table of ``cm`` (online search at zero yaw) and switch to it.

    A table once computed is kept on disk (:func:`_table_path`, keyed by the SHA-256 of all it
    depends on) and read back by later processes: a worker or a later run starts in
    milliseconds instead of the ~1 s of the fill, with the same bits.
    """
    from vtsafety.contact import kernel

    shifts = np.arange(shift[0], shift[1] + 0.5 * shift[2], shift[2])
    rolls = np.arange(roll[0], roll[1] + 0.5 * roll[2], roll[2])
    shape = (2, TABLE_SLOT_FIELDS * MAX_POINTS, shifts.size, rolls.size)
    # the table is built once: a fine walk (every second profile node) finds a separate valley as
    # soon as it forms (vtsafety.contact.points)
    online = cm._replace(geometry_mode=GEOMETRY_ONLINE, coarse_stride=TABLE_STRIDE)
    key = _table_key(online, shifts, rolls)
    table = _stored_table(key, shape)
    if table is None:
        table = np.empty(shape)
        kernel.fill_table(online, shifts, rolls, table)
        _store_table(key, table)
    return cm._replace(
        geometry_mode=GEOMETRY_TABLE,
        tab_shift0=float(shifts[0]), tab_dshift=float(shift[2]),
        tab_roll0=float(rolls[0]), tab_droll=float(roll[2]),
        table=np.ascontiguousarray(table),
    )
