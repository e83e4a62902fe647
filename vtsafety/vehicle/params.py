"""Vehicle data (:class:`VehicleParams`) and the compiled body/element tables (:class:`VehicleModel`).

Nomenclature (symbol in the paper's Table 2, field name, unit):

=========  ==========  =====================================================  ===========
symbol     field       meaning                                                unit
=========  ==========  =====================================================  ===========
m_c        m_c         car-body mass                                          kg
Ix_c ...   I_cx ...    car-body moments of inertia about x, y, z              kg m^2
m_t        m_t         bogie-frame mass                                       kg
m_w        m_w         wheelset mass                                          kg
k_px ...   k_px ...    primary stiffness per axlebox, x / y / z               N/m
c_px ...   c_px ...    primary damping per axlebox, x / y / z                 N s/m
k_sx ...   k_sx ...    secondary stiffness per side (per bogie), x / y / z    N/m
c_sx ...   c_sx ...    secondary damping per side, x / y / z                  N s/m
d_wk       d_wk        half lateral spacing of primary springs                m
d_wc       d_wc        half lateral spacing of primary vertical dampers       m
d_sk       d_sk        half lateral spacing of secondary springs              m
d_sc       d_sc        half lateral spacing of secondary vertical dampers     m
H_cb       H_cb        car-body CG above the secondary lateral suspension     m
H_bt       H_bt        secondary lateral suspension above bogie CG            m
H_tw       H_tw        bogie CG above the primary lateral suspension          m
L_c        L_c         half distance between bogie centres                    m
L_t        L_t         half bogie wheelbase                                   m
=========  ==========  =====================================================  ===========
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

GRAVITY = 9.81  # [m/s^2]

# body indices
CAR, BOGIE1, BOGIE2 = 0, 1, 2
WHEELSETS = (3, 4, 5, 6)
N_BODY = 7
N_WHEELSET = len(WHEELSETS)
N_WHEEL = 2 * N_WHEELSET
# DOF indices inside a body
DY, DZ, DROLL, DPITCH, DYAW = 0, 1, 2, 3, 4
DOF_PER_BODY = 5
N_DOF = DOF_PER_BODY * N_BODY  # 35
#: first DOF of the leading wheelset (wheelset j's lateral displacement is DOF_WS + 5 j)
DOF_WS = DOF_PER_BODY * WHEELSETS[0]


class VehicleParams(NamedTuple):
    """Data of the 35-DOF vehicle, SI units.

    Defaults are the paper's Table 2 exactly as printed, except ``c_pz`` (see below), plus
    CRH380A-type values for what the table omits (wheel radius, contact spacing, anti-roll bar,
    anti-yaw dampers).

    ``c_pz``: Table 2 prints 0.196e3 N s/m.  With k_pz = 1.176e6 N/m that leaves the bogie bounce
    mode on the primary suspension with a damping ratio of 0.35 % (c = 4 x 196 N s/m,
    m_t = 2600 kg, omega = 42.5 rad/s), which no high-speed bogie has; CRH380A data give
    19.6e3 N s/m (damping ratio 35 %), i.e. the printed value has lost a factor 100.  The default
    is 19.6e3; pass ``c_pz=0.196e3`` to reproduce the table literally.

    Anti-yaw dampers: CRH380A-type bilinear law, ``c_yd1`` up to the knee velocity ``v_yd0`` and
    ``c_yd2`` beyond (paper eq. 19 is the special case ``c_yd2 = 0``: saturation at
    F_max = c_yd1 v_yd0), in series with a rubber-joint stiffness ``k_yd_series`` (0 = rigid
    joint, the damper law then acts on the attachment-point velocity directly).  One damper per
    bogie side, longitudinal, between bogie frame and car body at the secondary suspension
    height, half lateral spacing ``d_yd``.  ``c_yd1 = 0`` removes the dampers (no elements).
    """

    # car body (Table 2)
    m_c: float = 33.2e3  # Car-body mass [kg]
    I_cx: float = 1.07568e5  # Car-body roll inertia [kg m^2]
    I_cy: float = 1.6268e6  # Car-body pitch inertia [kg m^2]
    I_cz: float = 1.4027e6  # Car-body yaw inertia [kg m^2]
    # bogie frame (Table 2)
    m_t: float = 2.6e3  # Bogie-frame mass [kg]
    I_tx: float = 2106.0  # Bogie roll inertia [kg m^2]
    I_ty: float = 1424.0  # Bogie pitch inertia [kg m^2]
    I_tz: float = 2600.0  # Bogie yaw inertia [kg m^2]
    # wheelset (Table 2)
    m_w: float = 1.97e3  # Wheelset mass [kg]
    I_wx: float = 623.0  # Wheelset roll inertia [kg m^2]
    I_wy: float = 78.0  # Wheelset spin inertia [kg m^2]
    I_wz: float = 623.0  # Wheelset yaw inertia [kg m^2]
    # primary suspension, per axlebox (Table 2; c_pz see class docstring)
    k_px: float = 9.8e6  # Primary longitudinal stiffness per axlebox [N/m]
    k_py: float = 9.8e6  # Primary lateral stiffness per axlebox [N/m]
    k_pz: float = 1.176e6  # Primary vertical stiffness per axlebox [N/m]
    c_px: float = 0.0  # Primary longitudinal damping per axlebox [N s/m]
    c_py: float = 0.0  # Primary lateral damping per axlebox [N s/m]
    c_pz: float = 19.6e3  # Primary vertical damping per axlebox [N s/m] (Table 2 prints 0.196e3)
    # secondary suspension, per bogie side (Table 2)
    k_sx: float = 1.784e5  # Secondary longitudinal stiffness per side [N/m]
    k_sy: float = 1.931e5  # Secondary lateral stiffness per side [N/m]
    k_sz: float = 1.931e5  # Secondary vertical stiffness per side [N/m]
    c_sx: float = 0.0  # Secondary longitudinal damping per side [N s/m]
    c_sy: float = 5.88e4  # Secondary lateral damping per side [N s/m]
    c_sz: float = 9.8e4  # Secondary vertical damping per side [N s/m]
    # geometry (Table 2)
    d_wk: float = 1.0  # Half lateral spacing of primary springs [m]
    d_wc: float = 1.0  # Half lateral spacing of primary vertical dampers [m]
    d_sk: float = 1.25  # Half lateral spacing of secondary springs [m]
    d_sc: float = 1.25  # Half lateral spacing of secondary vertical dampers [m]
    H_cb: float = 0.644  # Car-body CG above secondary lateral suspension [m]
    H_bt: float = 0.29  # Secondary lateral suspension above bogie CG [m]
    H_tw: float = 0.08  # Bogie CG above primary lateral suspension (wheelset centre) [m]
    L_c: float = 8.75  # Half distance between bogie centres [m]
    L_t: float = 1.25  # Half bogie wheelbase [m]
    # CRH380A-type values not in Table 2
    r0: float = 0.43  # Nominal rolling radius [m] (CRH380A)
    b0: float = 0.7465  # Half lateral distance of the nominal contact points [m] (CRH380A)
    k_roll: float = 1.0e6  # Anti-roll bar stiffness per bogie, eq. 20 [N m/rad] (CRH380A-type)
    c_yd1: float = 2.4525e6  # Anti-yaw damper damping below the knee [N s/m] (CRH380A)
    v_yd0: float = 0.004  # Anti-yaw damper knee velocity [m/s] (CRH380A)
    c_yd2: float = 49.95e3  # Anti-yaw damper damping beyond the knee [N s/m] (CRH380A)
    k_yd_series: float = 8.82e6  # Anti-yaw damper series (joint) stiffness [N/m] (CRH380A)
    d_yd: float = 1.35  # Half lateral spacing of anti-yaw dampers [m] (typical CRH-type bogie)


class VehicleModel(NamedTuple):
    """Compiled vehicle: diagonal mass, gravity and force-element tables (numba-friendly).

    Linear spring-damper elements join an upper body ``a`` and a lower body ``b``; arms are
    attachment-point offsets from each body's centre of gravity in the track frame.  The force
    on ``a`` is ``F = -K (r_a - r_b) - C (v_a - v_b) + f0`` (component-wise; ``f0`` is the static
    preload), on ``b`` it is ``-F``, moments are ``arm x F`` (first-order kinematics:
    ``r = r_cg + theta x arm``).

    Attributes
    ----------
    mass : float64[35]
        Diagonal of the mass matrix [kg, kg m^2].
    gravity : float64[35]
        Weight forces (−m g on each z DOF) [N].
    el_body : int64[n_el, 2]
        Bodies (a, b) of each linear element.
    el_arm : float64[n_el, 6]
        Arm of a (0:3) and of b (3:6) [m].
    el_k, el_c : float64[n_el, 3]
        Stiffness [N/m] and damping [N s/m] along x, y, z.
    el_f0 : float64[n_el, 3]
        Static preload on body a [N].
    roll_body : int64[n_roll, 2]
        (car, bogie) of each anti-roll bar; ``roll_k`` float64[n_roll] [N m/rad] (eq. 20).
    yd_body : int64[n_yd, 2], yd_arm : float64[n_yd, 6]
        (car, bogie) and arms of the anti-yaw dampers (longitudinal).
    yd_par : float64[4]
        c_yd1 [N s/m], v_yd0 [m/s], c_yd2 [N s/m], k_yd_series [N/m].
    x_wheelset : float64[4]
        Longitudinal position of the wheelsets relative to the car centre [m].
    x_bogie : float64[2]
        Longitudinal position of the bogie centres [m].
    z_cg : float64[7]
        Height of each body's CG above the top of rail [m].
    static_wheel_load : float64[4]
        Weight share of one wheel of each wheelset (m_c/8 + m_t/4 + m_w/2) g [N].
    r0, b0 : float
        Nominal rolling radius and half contact spacing [m].
    I_wy : float
        Wheelset spin inertia [kg m^2] (gyroscopic terms, eq. 18).
    """

    mass: np.ndarray
    gravity: np.ndarray
    el_body: np.ndarray
    el_arm: np.ndarray
    el_k: np.ndarray
    el_c: np.ndarray
    el_f0: np.ndarray
    roll_body: np.ndarray
    roll_k: np.ndarray
    yd_body: np.ndarray
    yd_arm: np.ndarray
    yd_par: np.ndarray
    x_wheelset: np.ndarray
    x_bogie: np.ndarray
    z_cg: np.ndarray
    static_wheel_load: np.ndarray
    r0: float
    b0: float
    I_wy: float


def vehicle_length(p: VehicleParams) -> float:
    """Distance from the leading to the trailing wheelset, 2 (L_c + L_t) [m]."""
    return 2.0 * (p.L_c + p.L_t)


def build_vehicle(p: VehicleParams | None = None) -> VehicleModel:
    """Compile :class:`VehicleParams` into the element tables of :class:`VehicleModel`.

    Layout: bogie 1 at x = +L_c, bogie 2 at −L_c; wheelsets at bogie ± L_t (wheelset 1 leading).
    Primary elements join bogie (a) and wheelset (b) at each axlebox (y = ±d_wk, wheelset-centre
    height; vertical dampers separately at ±d_wc); secondary elements join car (a) and bogie (b)
    at y = ±d_sk, at the height of the secondary lateral suspension (dampers at ±d_sc).
    Preloads are the statically determinate weight shares of the symmetric vehicle:
    primary (m_c/8 + m_t/4) g per axlebox, secondary m_c g / 4 per side.
    """
    p = VehicleParams() if p is None else p
    g = GRAVITY
    mass = np.zeros(N_DOF)
    gravity = np.zeros(N_DOF)
    inertias = [
        (p.m_c, p.I_cx, p.I_cy, p.I_cz),
        (p.m_t, p.I_tx, p.I_ty, p.I_tz),
        (p.m_t, p.I_tx, p.I_ty, p.I_tz),
    ] + [(p.m_w, p.I_wx, p.I_wy, p.I_wz)] * 4
    for b, (m, ix, iy, iz) in enumerate(inertias):
        mass[5 * b : 5 * b + 5] = (m, m, ix, iy, iz)
        gravity[5 * b + DZ] = -m * g

    x_bogie = np.array([p.L_c, -p.L_c])
    x_ws = np.array([p.L_c + p.L_t, p.L_c - p.L_t, -p.L_c + p.L_t, -p.L_c - p.L_t])
    z_w = p.r0
    z_b = z_w + p.H_tw
    z_c = z_b + p.H_bt + p.H_cb
    z_cg = np.array([z_c, z_b, z_b, z_w, z_w, z_w, z_w])

    p1 = (p.m_c / 8.0 + p.m_t / 4.0) * g  # primary preload per axlebox [N]
    p2 = p.m_c * g / 4.0  # secondary preload per side [N]

    body, arm, kk, cc, f0 = [], [], [], [], []

    def element(a, b, arm_a, arm_b, k, c, pre):
        body.append((a, b))
        arm.append(tuple(arm_a) + tuple(arm_b))
        kk.append(k)
        cc.append(c)
        f0.append((0.0, 0.0, pre))

    for j, ws in enumerate(WHEELSETS):
        bg = BOGIE1 if j < 2 else BOGIE2
        dx = x_ws[j] - x_bogie[bg - 1]
        for side in (1.0, -1.0):
            # springs (and the x/y dampers) at the primary spring position
            element(bg, ws, (dx, side * p.d_wk, -p.H_tw), (0.0, side * p.d_wk, 0.0),
                    (p.k_px, p.k_py, p.k_pz), (p.c_px, p.c_py, 0.0), p1)
            # vertical damper
            element(bg, ws, (dx, side * p.d_wc, -p.H_tw), (0.0, side * p.d_wc, 0.0),
                    (0.0, 0.0, 0.0), (0.0, 0.0, p.c_pz), 0.0)
    for i, bg in enumerate((BOGIE1, BOGIE2)):
        for side in (1.0, -1.0):
            element(CAR, bg, (x_bogie[i], side * p.d_sk, -p.H_cb), (0.0, side * p.d_sk, p.H_bt),
                    (p.k_sx, p.k_sy, p.k_sz), (p.c_sx, p.c_sy, 0.0), p2)
            element(CAR, bg, (x_bogie[i], side * p.d_sc, -p.H_cb), (0.0, side * p.d_sc, p.H_bt),
                    (0.0, 0.0, 0.0), (0.0, 0.0, p.c_sz), 0.0)

    yd_body, yd_arm = [], []
    if p.c_yd1 > 0.0:  # c_yd1 = 0: no anti-yaw dampers (the elements are absent, not zero-rate)
        for i, bg in enumerate((BOGIE1, BOGIE2)):
            for side in (1.0, -1.0):
                yd_body.append((CAR, bg))
                yd_arm.append((x_bogie[i], side * p.d_yd, -p.H_cb, 0.0, side * p.d_yd, p.H_bt))

    static_wheel_load = np.full(4, (p.m_c / 8.0 + p.m_t / 4.0 + p.m_w / 2.0) * g)
    return VehicleModel(
        mass=mass,
        gravity=gravity,
        el_body=np.array(body, dtype=np.int64),
        el_arm=np.array(arm, dtype=np.float64),
        el_k=np.array(kk, dtype=np.float64),
        el_c=np.array(cc, dtype=np.float64),
        el_f0=np.array(f0, dtype=np.float64),
        roll_body=np.array([(CAR, BOGIE1), (CAR, BOGIE2)], dtype=np.int64),
        roll_k=np.array([p.k_roll, p.k_roll]),
        yd_body=np.array(yd_body, dtype=np.int64).reshape(-1, 2),
        yd_arm=np.array(yd_arm, dtype=np.float64).reshape(-1, 6),
        yd_par=np.array([p.c_yd1, p.v_yd0, p.c_yd2, p.k_yd_series]),
        x_wheelset=x_ws,
        x_bogie=x_bogie,
        z_cg=z_cg,
        static_wheel_load=static_wheel_load,
        r0=float(p.r0),
        b0=float(p.b0),
        I_wy=float(p.I_wy),
    )
