"""The scenario: everything a study needs, validated once at the boundary.

A scenario is a YAML file validated into the frozen pydantic model :class:`Scenario`.  Every field
has a description ending in its SI unit in brackets; dimensional fields also accept a string with
a unit (``"350 km/h"``, ``"13 kN"``, see :mod:`vtsafety.config.units`), converted to SI here.
Unknown keys are rejected, numbers are range-checked, named choices are ``Literal``.

The defaults are the paper's study (Shock and Vibration 2019, article 3236093): the vehicle of its
Table 2, completed by CRH380A-type data for what the table omits (each such value says so in its
description), CHN60 rails on a CRTS II slab track, the TB/T 3352-2014 spectrum over 2-120 m.
"""

from __future__ import annotations

import functools
from typing import Annotated, Literal, Optional, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from vtsafety.config.units import SI_UNIT, to_si
from vtsafety.indices import LIMIT_KINDS, PAPER_INDICES, PRUDHOMME, line_indices


def _quantity(dimension: str):
    validator = BeforeValidator(functools.partial(to_si, dimension=dimension))
    schema = {"x-si-unit": SI_UNIT[dimension], "x-dimension": dimension}
    return Annotated[float, validator, Field(json_schema_extra=schema)]


Length = _quantity("length")
Speed = _quantity("speed")
Acceleration = _quantity("acceleration")
Time = _quantity("time")
Frequency = _quantity("frequency")
Mass = _quantity("mass")
Inertia = _quantity("inertia")
Force = _quantity("force")
Stiffness = _quantity("stiffness")
Damping = _quantity("damping")
AreaStiffness = _quantity("area_stiffness")
AreaDamping = _quantity("area_damping")
Pressure = _quantity("pressure")
Density = _quantity("density")
MassPerLength = _quantity("mass_per_length")
SecondMoment = _quantity("second_moment")
TorsionalRigidity = _quantity("torsional_rigidity")
RotationalStiffness = _quantity("rotational_stiffness")
Angle = _quantity("angle")
RotInertiaPerLength = _quantity("rotational_inertia_per_length")


class Section(BaseModel):
    """Base of every scenario section: strict, frozen, finite numbers, validated defaults."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, allow_inf_nan=False, validate_default=True, str_strip_whitespace=True
    )


# --------------------------------------------------------------------------------------- vehicle


class CarBody(Section):
    """Car body (paper Table 2)."""

    mass: Mass = Field(33.2e3, description="Mass m_c (Table 2) [kg]", gt=0)
    inertia_roll: Inertia = Field(1.07568e5, description="Mass moment of inertia about the x axis, I_xc (Table 2) [kg*m^2]", gt=0)
    inertia_pitch: Inertia = Field(1.6268e6, description="Mass moment of inertia about the y axis, I_yc (Table 2) [kg*m^2]", gt=0)
    inertia_yaw: Inertia = Field(1.4027e6, description="Mass moment of inertia about the z axis, I_zc (Table 2) [kg*m^2]", gt=0)


class Bogie(Section):
    """Bogie frame (paper Table 2)."""

    mass: Mass = Field(2.6e3, description="Mass m_t (Table 2) [kg]", gt=0)
    inertia_roll: Inertia = Field(2106.0, description="Mass moment of inertia about the x axis, I_xt (Table 2) [kg*m^2]", gt=0)
    inertia_pitch: Inertia = Field(1424.0, description="Mass moment of inertia about the y axis, I_yt (Table 2) [kg*m^2]", gt=0)
    inertia_yaw: Inertia = Field(2600.0, description="Mass moment of inertia about the z axis, I_zt (Table 2) [kg*m^2]", gt=0)


class Wheelset(Section):
    """Wheelset (paper Table 2)."""

    mass: Mass = Field(1.97e3, description="Mass m_w (Table 2) [kg]", gt=0)
    inertia_roll: Inertia = Field(623.0, description="Mass moment of inertia about the x axis, I_xw (Table 2) [kg*m^2]", gt=0)
    inertia_pitch: Inertia = Field(78.0, description="Mass moment of inertia about the y (axle) axis, I_yw (Table 2) [kg*m^2]", gt=0)
    inertia_yaw: Inertia = Field(623.0, description="Mass moment of inertia about the z axis, I_zw (Table 2) [kg*m^2]", gt=0)


class PrimarySuspension(Section):
    """Primary suspension, per axlebox (paper Table 2)."""

    kx: Stiffness = Field(9.8e6, description="Longitudinal stiffness per axlebox, k_px (Table 2) [N/m]", gt=0)
    ky: Stiffness = Field(9.8e6, description="Lateral stiffness per axlebox, k_py (Table 2) [N/m]", gt=0)
    kz: Stiffness = Field(1.176e6, description="Vertical stiffness per axlebox, k_pz (Table 2) [N/m]", gt=0)
    cx: Damping = Field(0.0, description="Longitudinal damping per axlebox, c_px (Table 2) [N*s/m]", ge=0)
    cy: Damping = Field(0.0, description="Lateral damping per axlebox, c_py (Table 2) [N*s/m]", ge=0)
    cz: Damping = Field(
        19.6e3,
        description=(
            "Vertical damping per axlebox, c_pz. Table 2 prints 0.196e3, which gives a primary "
            "damping ratio near 0.1 % and is taken as a misprint; the default is the CRH380A value "
            "19.6e3 (damping ratio about 0.13). Set 196 to reproduce the printed table [N*s/m]"
        ),
        ge=0,
    )
    spring_half_spacing: Length = Field(1.0, description="Half lateral distance of the primary springs, d_wk (Table 2) [m]", gt=0)
    damper_half_spacing: Length = Field(1.0, description="Half lateral distance of the primary dampers, d_wc (Table 2) [m]", gt=0)


class SecondarySuspension(Section):
    """Secondary suspension, per side of a bogie (paper Table 2)."""

    kx: Stiffness = Field(1.784e5, description="Longitudinal stiffness per side, k_sx (Table 2) [N/m]", gt=0)
    ky: Stiffness = Field(1.931e5, description="Lateral stiffness per side, k_sy (Table 2) [N/m]", gt=0)
    kz: Stiffness = Field(1.931e5, description="Vertical stiffness per side, k_sz (Table 2) [N/m]", gt=0)
    cx: Damping = Field(0.0, description="Longitudinal damping per side, c_sx (Table 2) [N*s/m]", ge=0)
    cy: Damping = Field(5.88e4, description="Lateral damping per side, c_sy (Table 2) [N*s/m]", ge=0)
    cz: Damping = Field(9.8e4, description="Vertical damping per side, c_sz (Table 2) [N*s/m]", ge=0)
    spring_half_spacing: Length = Field(1.25, description="Half lateral distance of the secondary springs, d_sk (Table 2) [m]", gt=0)
    damper_half_spacing: Length = Field(1.25, description="Half lateral distance of the secondary dampers, d_sc (Table 2) [m]", gt=0)


class AntiYawDamper(Section):
    """Anti-yaw (anti-snake) dampers, one per side of each bogie; saturating law of paper eq. 19."""

    enabled: bool = Field(True, description="Fit anti-yaw dampers [-]")
    damping: Damping = Field(2.4525e6, description="Damping below the knee velocity (CRH380A-type) [N*s/m]", gt=0)
    knee_velocity: Speed = Field(0.004, description="Knee (unloading) velocity v0 of eq. 19 (CRH380A-type) [m/s]", gt=0)
    damping_beyond_knee: Damping = Field(
        49.95e3, description="Damping beyond the knee velocity (CRH380A-type; 0 gives eq. 19's constant F_max) [N*s/m]", ge=0
    )
    series_stiffness: Stiffness = Field(8.82e6, description="Series (joint) stiffness of the damper (CRH380A-type) [N/m]", gt=0)
    half_spacing: Length = Field(1.35, description="Half lateral distance of the dampers (CRH-type, assumed) [m]", gt=0)


class Geometry(Section):
    """Vehicle geometry (paper Table 2 plus CRH380A-type wheel data)."""

    h_cb: Length = Field(0.644, description="Height of the car-body centre of gravity above the lateral secondary suspension, H_cb (Table 2) [m]", gt=0)
    h_bt: Length = Field(0.29, description="Height of the lateral secondary suspension above the bogie centre of gravity, H_bt (Table 2) [m]", ge=0)
    h_tw: Length = Field(0.08, description="Height of the bogie centre of gravity above the lateral primary suspension, H_tw (Table 2) [m]", ge=0)
    half_bogie_distance: Length = Field(8.75, description="Half distance between the bogie centres, L_c (Table 2) [m]", gt=0)
    half_wheelbase: Length = Field(1.25, description="Half bogie axle base, L_t (Table 2) [m]", gt=0)
    wheel_radius: Length = Field(0.43, description="Nominal rolling radius r0 (CRH380A) [m]", gt=0.2, lt=0.7)
    contact_half_spacing: Length = Field(0.7465, description="Half distance between the nominal contact points b (CRH380A) [m]", gt=0.5, lt=1.0)


class Vehicle(Section):
    """The 35-DOF vehicle: car body, two bogies, four wheelsets."""

    name: str = Field("paper-table2", description="Label of this vehicle data set [-]")
    carbody: CarBody = Field(default_factory=CarBody, description="Car body (Table 2) [-]")
    bogie: Bogie = Field(default_factory=Bogie, description="Bogie frame (Table 2) [-]")
    wheelset: Wheelset = Field(default_factory=Wheelset, description="Wheelset (Table 2) [-]")
    primary: PrimarySuspension = Field(default_factory=PrimarySuspension, description="Primary suspension [-]")
    secondary: SecondarySuspension = Field(default_factory=SecondarySuspension, description="Secondary suspension [-]")
    anti_yaw_damper: AntiYawDamper = Field(default_factory=AntiYawDamper, description="Anti-yaw dampers [-]")
    anti_roll_stiffness: RotationalStiffness = Field(1.0e6, description="Anti-roll bar stiffness K_rx per bogie, eq. 20 (CRH-type) [N*m/rad]", ge=0)
    geometry: Geometry = Field(default_factory=Geometry, description="Geometry [-]")


# ----------------------------------------------------------------------------------------- track


class Rail(Section):
    """Rail as an Euler beam in vertical and lateral bending and torsion (CHN60, DESIGN 2.2)."""

    mass_per_length: MassPerLength = Field(60.64, description="Mass per unit length (CHN60) [kg/m]", gt=0)
    youngs_modulus: Pressure = Field(2.059e11, description="Young's modulus of rail steel [Pa]", gt=0)
    density: Density = Field(7850.0, description="Density of rail steel (rho of the torsional inertia rho*I0) [kg/m^3]", gt=0)
    second_moment_vertical: SecondMoment = Field(3.217e-5, description="Second moment of area for vertical bending, I_y (CHN60) [m^4]", gt=0)
    second_moment_lateral: SecondMoment = Field(5.24e-6, description="Second moment of area for lateral bending, I_z (CHN60) [m^4]", gt=0)
    polar_second_moment: SecondMoment = Field(3.741e-5, description="Polar second moment I_0 = I_y + I_z (CHN60) [m^4]", gt=0)
    torsional_rigidity: TorsionalRigidity = Field(1.9587e5, description="Torsional rigidity GK (CHN60) [N*m^2]", gt=0)
    shear_centre_depth: Length = Field(0.09453, description="Depth of the shear centre below the rail head top (CHN60) [m]", gt=0)
    shear_centre_to_foot: Length = Field(0.08147, description="H_ra of eq. 23: shear centre to rail foot, 0.176 - 0.09453 (CHN60) [m]", gt=0)
    foot_half_width: Length = Field(0.075, description="L_r of eq. 23: half the rail foot width (CHN60) [m]", gt=0)
    lateral_position: Length = Field(0.7525, description="Distance of each rail centre line from the track centre line [m]", gt=0.5, lt=1.0)
    damping_ratio: float = Field(0.0, description="Modal material damping ratio of the rail [-]", ge=0, lt=1)


class Fastener(Section):
    """Rail fastening, linear spring-dampers at every support (DESIGN 2.2)."""

    spacing: Length = Field(0.625, description="Fastener (support) spacing [m]", gt=0.3, lt=1.0)
    vertical_stiffness: Stiffness = Field(60e6, description="Vertical stiffness per fastener [N/m]", gt=0)
    vertical_damping: Damping = Field(50e3, description="Vertical damping per fastener [N*s/m]", ge=0)
    lateral_stiffness: Stiffness = Field(30e6, description="Lateral stiffness per fastener [N/m]", gt=0)
    lateral_damping: Damping = Field(50e3, description="Lateral damping per fastener [N*s/m]", ge=0)


class Slab(Section):
    """Track slab, CRTS II: longitudinally connected, modelled as a continuous beam (C55 concrete)."""

    youngs_modulus: Pressure = Field(3.55e10, description="Young's modulus, C55 (GB 50010-2010 table 4.1.5) [Pa]", gt=0)
    density: Density = Field(2500.0, description="Density [kg/m^3]", gt=0)
    poisson_ratio: float = Field(0.2, description="Poisson's ratio [-]", ge=0, lt=0.5)
    thickness: Length = Field(0.2, description="Thickness [m]", gt=0)
    width: Length = Field(2.55, description="Width [m]", gt=0)


class Base(Section):
    """Supporting layer (CRTS II hydraulically bonded base, taken as C15 concrete), continuous."""

    youngs_modulus: Pressure = Field(2.2e10, description="Young's modulus, C15 (GB 50010-2010 table 4.1.5) [Pa]", gt=0)
    density: Density = Field(2500.0, description="Density [kg/m^3]", gt=0)
    poisson_ratio: float = Field(0.2, description="Poisson's ratio [-]", ge=0, lt=0.5)
    thickness: Length = Field(0.3, description="Thickness [m]", gt=0)
    width: Length = Field(2.95, description="Width [m]", gt=0)


class Mortar(Section):
    """CA mortar layer between slab and supporting layer, per unit area.

    Stiffness E_ca/t_ca with the high-modulus CRTS II mortar, E about 8 GPa over 0.03 m; shear
    G_ca/t_ca with G = E/2.4; damping assumed (order of magnitude)."""

    vertical_stiffness: AreaStiffness = Field(8e9 / 0.03, description="Vertical stiffness per unit area E_ca/t_ca [N/m^3]", gt=0)
    vertical_damping: AreaDamping = Field(1.0e5, description="Vertical damping per unit area (assumed) [N*s/m^3]", ge=0)
    lateral_stiffness: AreaStiffness = Field(8e9 / 2.4 / 0.03, description="Shear stiffness per unit area G_ca/t_ca [N/m^3]", gt=0)
    lateral_damping: AreaDamping = Field(1.0e5, description="Lateral damping per unit area (assumed) [N*s/m^3]", ge=0)


class Subgrade(Section):
    """Subgrade below the supporting layer, per unit area (K30 >= 190 MPa/m, TB 10001)."""

    vertical_stiffness: AreaStiffness = Field(1.9e8, description="Modulus of subgrade reaction K30 [N/m^3]", gt=0)
    vertical_damping: AreaDamping = Field(2.0e5, description="Vertical damping per unit area (assumed; 21 % of critical on the layer bounce) [N*s/m^3]", ge=0)
    lateral_stiffness: AreaStiffness = Field(6.0e7, description="Lateral stiffness per unit area (assumed) [N/m^3]", gt=0)
    lateral_damping: AreaDamping = Field(2.0e5, description="Lateral damping per unit area (assumed) [N*s/m^3]", ge=0)


class Track(Section):
    """Flexible slab track: rails on fasteners on slab, CA mortar, supporting layer, subgrade (DESIGN 2.2)."""

    model: Literal["slab", "rails", "rigid"] = Field(
        "slab",
        description=(
            "slab: flexible rails on the CRTS II slab track; rails: flexible rails on fasteners over a "
            "rigid foundation; rigid: rails move only with the irregularity (verification) [-]"
        ),
    )
    rail: Rail = Field(default_factory=Rail, description="Rail [-]")
    fastener: Fastener = Field(default_factory=Fastener, description="Fasteners [-]")
    slab: Slab = Field(default_factory=Slab, description="Track slab (CRTS II) [-]")
    mortar: Mortar = Field(default_factory=Mortar, description="CA mortar layer [-]")
    base: Base = Field(default_factory=Base, description="Supporting layer (CRTS II) [-]")
    subgrade: Subgrade = Field(default_factory=Subgrade, description="Subgrade [-]")
    end_margin: Length = Field(
        60.0, description="Track modelled beyond the vehicle at both ends of the run, so the ends do not affect the response [m]",
        ge=20.0, le=1000.0,
    )
    rail_modes: Union[Literal["converged", "paper"], int] = Field(
        "converged", description=(
            "Rail modes per field: 'converged' = 1.6 modes per fastener support, whose safety-index extremes "
            "and rms lie within 0.8 % of a reference with two modes per support, a 400 m segment and dt = 4e-5 s "
            "(with time_step auto; scripts/study_track_convergence.py, docs/track-convergence.md); 'paper' (or 0) = "
            "half the number of supports as in the paper (section 2.4), which makes the rail about 12 % too stiff "
            "under a static load and the load reduction extremes about 12 % too low; or a number of modes [-]"
        ),
    )
    slab_modes: int = Field(0, description="Slab/supporting-layer modes per field; 0 = as many as the rail couples to [-]", ge=0, le=20000)
    window_length: Length = Field(
        160.0, description=(
            "Length of a moving track segment that follows the vehicle, its state shifted forward by whole "
            "fastener bays every window_step (cost per step independent of the run length); 0 = one fixed "
            "segment holding the whole run.  With the converged rail modes the segment length no longer matters: "
            "100, 160, 250 and 400 m give the same index extremes and rms to 0.02 % (docs/track-convergence.md); "
            "with the paper's modes the truncation ripple grows like 1/length (4.1 % of the load-reduction rms "
            "at 250 m) [m]"
        ), ge=0.0, le=5000.0,
    )
    window_step: Length = Field(
        10.0, description="Advance of the vehicle between two transfers of a moving segment, rounded down to whole bays [m]",
        gt=0.0, le=200.0,
    )

    @field_validator("rail_modes", mode="before")
    @classmethod
    def _rail_modes_type(cls, value):
        if isinstance(value, bool):
            raise ValueError("must be 'converged', 'paper' or a number of modes")
        return value

    @field_validator("rail_modes")
    @classmethod
    def _rail_modes(cls, value):
        if isinstance(value, bool):
            raise ValueError("must be 'converged', 'paper' or a number of modes")
        if isinstance(value, int):
            if value == 0:
                return "paper"  # 0 meant half the number of supports before the names existed
            if not 0 < value <= 20000:
                raise ValueError("a number of rail modes must lie in 1..20000")
        return value


# --------------------------------------------------------------------------------------- contact

ProfileName = str
WHEEL_PROFILES = ("S1002", "S1002CN")
S1002_FLANGE_THICKNESS = 0.0325  # S_d of the new S1002, 10 mm above the tread datum (EN 13715) [m]
# S_R range for which an unworn S1002 is presumed to meet the design conicity limits of new wheel
# profiles (Reg. (EU) 1302/2014, TSI LOC&PAS, 6.2.3.6) [m]
TSI_S1002_ACTIVE_FACES = (1.420, 1.426)
RAIL_PROFILES = ("CHN60", "60E1", "UIC60")


def resolve_path(value: str, info: ValidationInfo, what: str) -> str:
    """Resolve a file path against the scenario file's folder and check that it exists."""
    from pathlib import Path

    base = (info.context or {}).get("base_dir") if info is not None else None
    path = Path(value).expanduser()
    if not path.is_absolute() and base is not None:
        path = Path(base) / path
    if not path.is_file():
        raise ValueError(f"{what} file {value!r} not found (looked for {path})")
    return str(path.resolve())


class Contact(Section):
    """Wheel-rail contact (DESIGN 2.3)."""

    wheel_profile: ProfileName = Field(
        "S1002", description="Wheel profile: S1002 (EN 13715, 32.5 mm flange), cone:1/40 (conical, any slope) or a "
                             "profile file path; S1002CN is accepted for older files and read as S1002 (no published "
                             "definition of the CN variant was available) [-]")
    rail_profile: ProfileName = Field("CHN60", description="Rail profile: CHN60, 60E1 or a profile file path [-]")
    rail_cant: float = Field(1.0 / 40.0, description="Rail cant (inclination) as a slope, 1/40 standard; 0 for an already canted profile file [-]", ge=0, le=0.1)
    track_gauge: Length = Field(1.435, description="Track gauge [m]", gt=1.0, lt=1.8)
    gauge_measuring_depth: Length = Field(0.016, description="Depth below the rail top where gauge is measured [m]", gt=0, lt=0.03)
    flange_back_distance: Length = Field(
        1.360, description="Wheelset back-to-back (flange-back) distance A_R: 1360 mm is the standard-gauge nominal "
                           "(EBO Anlage 6, note 2; in-service range 1357-1363 mm for wheels above 840 mm); with the "
                           "S1002's 32.5 mm flange the active-face distance S_R is 1425 mm, inside the 1420-1426 mm "
                           "for which TSI LOC&PAS (Reg. (EU) 1302/2014, 6.2.3.6) presumes an unworn S1002 meets the "
                           "design conicity limits [m]", gt=1.0, lt=1.8)
    flange_back_position: Length = Field(
        -0.070, description="Lateral position of the flange back in the wheel profile's own coordinates (S1002: -70 mm) [m]",
        gt=-0.2, lt=0.0,
    )
    friction: float = Field(0.3, description="Wheel-rail friction coefficient mu [-]", gt=0, le=1.0)
    youngs_modulus: Pressure = Field(2.1e11, description="Young's modulus of wheel and rail steel [Pa]", gt=0)
    poisson_ratio: float = Field(0.3, description="Poisson's ratio of wheel and rail steel [-]", ge=0, lt=0.5)
    normal_model: Literal["hertz", "hertz_fit"] = Field("hertz", description="Normal contact: elliptic-integral Hertz, or the paper's F1/F2 fit (eq. 33) [-]")
    creep_model: Literal["kalker_table", "kalker_fit"] = Field("kalker_table", description="Kalker coefficients: Table E.3 interpolation, or the paper's fit (eq. 39) [-]")
    geometry: Literal["table", "online"] = Field("table", description="Contact geometry: precomputed table fast path, or online search every step [-]")
    flank: Literal["conformal", "hertz"] = Field(
        "conformal", description="Normal contact on the flange root and flank (contact angle above 10 degrees): "
                                 "conformal = a patch over the interpenetration region of the point's valley "
                                 "(its centroid, approach and equivalent curvature; continuous where the deepest "
                                 "point jumps along a conformal flank), blended in up to 16 degrees; hertz = one "
                                 "Hertz ellipse at the deepest point everywhere [-]")
    points: Literal["single", "multi"] = Field(
        "multi", description="Contact points per wheel: multi = every separate valley of the wheel-rail gap carries "
                             "load (tread and flange, or tread and gauge-side tread, at once; a valley joined to the "
                             "deepest one's overlap region is weighted by its prominence; adds the P2_* channels); "
                             "single = the deepest point only, which jumps between valleys where the pairing has "
                             "two-point contact (the default pair at |y| = 0.83 mm) and makes the wheel loads chatter "
                             "there [-]")

    @field_validator("wheel_profile")
    @classmethod
    def _wheel(cls, value: str, info: ValidationInfo) -> str:
        if value in WHEEL_PROFILES:
            return value
        if value.startswith("cone:"):
            from fractions import Fraction

            try:
                slope = float(Fraction(value[5:]))
            except (ValueError, ZeroDivisionError):
                raise ValueError(f"cannot read the cone slope in {value!r} (e.g. cone:1/40)") from None
            if not 0.0 < slope < 0.5:
                raise ValueError(f"cone slope {slope} is outside (0, 0.5)")
            return value
        if "/" in value or "." in value:
            return resolve_path(value, info, "wheel profile")
        raise ValueError(f"must be one of {', '.join(WHEEL_PROFILES)}, cone:SLOPE or a profile file path")

    @field_validator("rail_profile")
    @classmethod
    def _rail(cls, value: str, info: ValidationInfo) -> str:
        if value in RAIL_PROFILES:
            return value
        if "/" in value or "." in value:
            return resolve_path(value, info, "rail profile")
        raise ValueError(f"must be one of {', '.join(RAIL_PROFILES)} or a profile file path")


# ---------------------------------------------------------------------------------- irregularity

SpectrumName = str


class Irregularity(Section):
    """Random track irregularity (DESIGN 2.5)."""

    spectrum: SpectrumName = Field("tbt3352", description="Spectrum name (tbt3352, german_low, german_high, fra_N) [-]")
    wavelength_min: Length = Field(2.0, description="Shortest wavelength of the band [m]", gt=0)
    wavelength_max: Length = Field(120.0, description="Longest wavelength of the band [m]", gt=0)
    frequencies: int = Field(4096, description="Number of discrete frequencies N_omega [-]", ge=16, le=1 << 20)
    spacing: Length = Field(0.25, description="Spatial sampling interval of the synthesised irregularity [m]", gt=0, le=2.0)
    scale: float = Field(1.0, description="Amplitude scale factor applied to all components [-]", ge=0, le=100)
    components: tuple[Literal["vertical", "alignment", "cross_level", "gauge"], ...] = Field(
        ("vertical", "alignment", "cross_level", "gauge"), description="Components to apply (others are zero) [-]"
    )
    measured_file: Optional[str] = Field(None, description="CSV of a measured irregularity (mileage + four components); used by deterministic runs [-]")

    @field_validator("spectrum")
    @classmethod
    def _spectrum(cls, value: str) -> str:
        try:
            from vtsafety.irregularity.spectra import SPECTRA
        except ImportError:  # pragma: no cover - library not importable
            return value
        if value not in SPECTRA:
            raise ValueError(f"must be one of {', '.join(sorted(SPECTRA))}")
        return value

    @field_validator("measured_file")
    @classmethod
    def _measured(cls, value: Optional[str], info: ValidationInfo) -> Optional[str]:
        return None if value is None else resolve_path(value, info, "measured irregularity")

    @model_validator(mode="after")
    def _band(self):
        if self.wavelength_min >= self.wavelength_max:
            raise ValueError("wavelength_min must be smaller than wavelength_max")
        if self.spacing > self.wavelength_min / 2.0:
            raise ValueError(
                f"spacing {self.spacing} m cannot resolve the shortest wavelength {self.wavelength_min} m "
                "(Nyquist: spacing <= wavelength_min / 2)"
            )
        if self.measured_file is None:
            from vtsafety.irregularity.spectra import get_spectrum

            defined = get_spectrum(self.spectrum).components
            missing = [c for c in self.components if c not in defined]
            if missing:
                raise ValueError(
                    f"components: spectrum {self.spectrum} does not define {', '.join(missing)}; list only "
                    f"components it defines (components: [{', '.join(c for c in self.components if c in defined)}])"
                )
        return self


# -------------------------------------------------------------------------------------- sampling


class Sampling(Section):
    """Representative points of the 8 random variables (DESIGN 2.7)."""

    method: Literal["sobol", "mc"] = Field("sobol", description="Scrambled Sobol points (PDEM) or plain Monte Carlo [-]")
    points: int = Field(128, description="Number of representative points / Monte Carlo samples N [-]", ge=2, le=1_000_000)
    seed: int = Field(20190101, description="Root seed of every random choice of the study [-]", ge=0, lt=1 << 128)
    probability_accuracy: float = Field(
        0.1,
        description=(
            "Target relative standard error of an average Voronoi-cell probability P_k; groups of cells, "
            "which the density evolution sums, are known far better (half the probability to ~0.3 % at 0.1) [-]"
        ),
        gt=0, le=0.5,
    )


# ------------------------------------------------------------------------------------- operation


class Operation(Section):
    """Running conditions."""

    speeds: tuple[Speed, ...] = Field((350 / 3.6,), description="Vehicle speeds (batch axis) [m/s]", min_length=1, max_length=64)

    @field_validator("speeds")
    @classmethod
    def _positive(cls, speeds):
        for v in speeds:
            if not (0.0 < v <= 200.0):
                raise ValueError(f"speed {v:.4g} m/s is outside (0, 200] m/s")
        if len(set(speeds)) != len(speeds):
            raise ValueError("speeds must be distinct")
        return tuple(speeds)


# ------------------------------------------------------------------------------------------ line

#: Largest cant accepted [m]; design limits are lower (TB 10621-2014: 175 mm on 350 km/h lines),
#: above LINE_CANT_WARN a warning says so.
LINE_MAX_CANT = 0.200
LINE_CANT_WARN = 0.180
#: Below this radius a warning says the contact table and the wheelset's lateral range may not
#: cover the curving offset [m].
LINE_RADIUS_WARN = 250.0


class LineSegment(Section):
    """One alignment element: a tangent, a transition (clothoid with a linear cant ramp, from the
    element before it to the one after it) or a circular curve."""

    type: Literal["tangent", "transition", "curve"] = Field(..., description="Element kind [-]")
    length: Length = Field(..., description="Length along the line [m]", ge=0, le=1e5)
    radius: Optional[Length] = Field(None, description="Radius of a curve [m]", gt=50, le=1e6)
    direction: Literal["left", "right"] = Field("left", description="Direction of a curve, seen in the running direction [-]")
    cant: Length = Field(0.0, description="Cant of a curve (height of the outer rail over the inner) [m]", ge=0, le=LINE_MAX_CANT)

    @model_validator(mode="after")
    def _kind_fields(self):
        if self.type == "curve" and self.radius is None:
            raise ValueError("a curve needs a radius")
        if self.type != "curve" and (self.radius is not None or self.cant != 0.0):
            raise ValueError(f"a {self.type} takes no radius or cant (a transition ramps between its neighbours)")
        return self


class CurveShorthand(Section):
    """One curve with equal transitions: tangent up to ``start``, transition, circular curve,
    transition, tangent."""

    radius: Length = Field(..., description="Radius of the circular curve [m]", gt=50, le=1e6)
    cant: Length = Field(0.0, description="Cant of the circular curve [m]", ge=0, le=LINE_MAX_CANT)
    transition: Length = Field(0.0, description="Length of each transition [m]", ge=0, le=1e4)
    length: Length = Field(..., description="Length of the circular part [m]", gt=0, le=1e5)
    start: Length = Field(0.0, description="Distance of the first transition's start from the run's start [m]", ge=0)
    direction: Literal["left", "right"] = Field("left", description="Direction of the curve [-]")


class Line(Section):
    """Design geometry of the line (DESIGN 2.4; docs/curved-track.md).  Distances are measured
    from the leading wheelset's start position; the evaluation window starts at
    ``solver.lead_in``.  Without segments the line is tangent.  The irregularity is superposed
    on this geometry."""

    start: Length = Field(0.0, description="Distance of the first segment's start (tangent before it) [m]", ge=0)
    segments: tuple[LineSegment, ...] = Field((), description="Alignment elements in running order [-]", max_length=200)
    curve: Optional[CurveShorthand] = Field(None, description="Shorthand for one curve with transitions (instead of segments) [-]")
    rail_spacing: Length = Field(1.5, description="Distance of the rails' contact points the cant refers to (sin(roll) = cant / rail_spacing) [m]", gt=1.0, lt=2.0)
    rounding: Length = Field(
        5.0, gt=0.1, le=100.0,
        description=("Length over which the jumps of the cant and curvature rates at the transitions' ends are spread "
                     "(rounded ramp ends); an ideal kink would roll and yaw every body impulsively [m]"))

    @model_validator(mode="after")
    def _consistent(self):
        if self.curve is not None and self.segments:
            raise ValueError("give either segments or the curve shorthand, not both")
        start, segs = self.elements()
        if start == 0.0 and segs and segs[0].type == "curve":
            raise ValueError("the run starts at 0 m on tangent track (the static equilibrium is solved there): "
                             "begin with a transition or a tangent, or set the line's start beyond 0 m")
        prev = None
        for i, s in enumerate(list(segs) + [None]):
            if s is not None and s.type == "transition":
                prev = s
                continue
            cant_before = 0.0 if prev is None or prev.type != "curve" else prev.cant * (1 if prev.direction == "left" else -1)
            cant_after = 0.0 if s is None or s.type != "curve" else s.cant * (1 if s.direction == "left" else -1)
            if (prev is None or prev.type != "transition") and cant_before != cant_after:
                where = f"segment {i + 1}" if s is not None else f"the end of segment {i}"
                raise ValueError(f"the cant changes without a transition at {where}: cant can only ramp "
                                 "(a step would lift one rail abruptly)")
            prev = s
        return self

    def elements(self) -> tuple[float, tuple[LineSegment, ...]]:
        """``(start, segments)`` with the shorthand expanded."""
        c = self.curve
        if c is None:
            return self.start, self.segments
        segs = (LineSegment(type="transition", length=c.transition),
                LineSegment(type="curve", length=c.length, radius=c.radius, cant=c.cant, direction=c.direction),
                LineSegment(type="transition", length=c.transition))
        return c.start, tuple(s for s in segs if s.length > 0 or s.type == "curve")


# ---------------------------------------------------------------------------------------- solver


#: Wall time of one time step of the default model on one core [s] (BENCHMARKS.md: 30 us for the
#: converged slab track with table contact), for cost estimates only.
STEP_COST_S = 30e-6
#: Most time steps one sample may need (2e8 steps: about 100 minutes on one core); beyond, a
#: scenario is refused as a mistake (a 1e-9 s step, a 10,000 km run).
MAX_STEPS_PER_SAMPLE = 2e8

#: Upper bound of ``solver.time_step: auto`` [s] (the paper's bound, section 2.4).
AUTO_TIME_STEP_MAX = 1e-4


class Solver(Section):
    """Time integration and run length (DESIGN 2.4)."""

    time_step: Union[Literal["auto"], Time] = Field(
        "auto",
        description=(
            "Integration time step; 'auto' = 0.6 x the stability limit of the explicit rail integration for the "
            "track discretisation, at most 1e-4 s (the paper's bound), e.g. 5.25e-5 s for the converged rail "
            "modes and 1e-4 s for the paper's; a step above 0.7 x that limit is refused, because the lateral "
            "rail modes coupled to the wheel through the creep forces oscillate spuriously from about 0.76 x "
            "(docs/track-convergence.md) [s]"
        ),
    )
    lead_in: Length = Field(100.0, description="Running distance before evaluation starts (discarded) [m]", ge=0)
    evaluation_length: Length = Field(1000.0, description="Running distance evaluated after the lead-in [m]", gt=0)
    output_spacing: Length = Field(
        0.25,
        description=(
            "Spacing of the stored histories along the run; storage only: the extremes and the first-passage "
            "reliability are evaluated at the solver rate whatever it is, while the stored histories (and the "
            "instantaneous PDFs formed from them) are band-limited to 0.4 x speed / output_spacing [m]"
        ),
        gt=0,
        le=10,
    )
    max_contact_loss_time: Time = Field(0.05, description="A wheel off the rail longer than this ends the sample [s]", gt=0)

    @field_validator("time_step")
    @classmethod
    def _time_step(cls, value):
        if value != "auto" and not (0.0 < value <= 1e-3):
            raise ValueError("time step must lie in (0, 1e-3] s, or be 'auto'")
        return value

    def max_time_step(self) -> float:
        """The time step, or its upper bound 1e-4 s when it is 'auto' [s]."""
        return AUTO_TIME_STEP_MAX if self.time_step == "auto" else float(self.time_step)


# ------------------------------------------------------------------------------------ evaluation

INDEX_NAMES = PAPER_INDICES


class Limits(Section):
    """Limits of the seven safety indices; ``None`` for no limit."""

    load_reduction: Optional[float] = Field(None, description="Wheel load reduction rate dP/P limit [-]", gt=0, le=1)
    derailment: Optional[float] = Field(None, description="Derailment coefficient Q/P limit [-]", gt=0, le=5)
    wheelset_lateral_force: Optional[Force] = Field(None, description="Wheelset lateral force H limit [N]", gt=0)
    carbody_acc_vertical: Optional[Acceleration] = Field(None, description="Car-body vertical acceleration limit (absolute value) [m/s^2]", gt=0)
    carbody_acc_lateral: Optional[Acceleration] = Field(None, description="Car-body lateral acceleration limit (absolute value) [m/s^2]", gt=0)
    track_shift_force: Optional[Force] = Field(
        None, gt=0, description="Track shift force limit (SY, 2 m sliding mean; curved lines only); default "
                                "EN 14363's 10 kN + P0/3 whatever the limit set [N]")


# Named limit sets.  'paper' = the paper's section 3.2 values; 'code' = the usual code limits
# (derailment coefficient 0.8, load reduction 0.6 (safety) and H <= 10 + P0/3 kN computed from the
# static axle load P0; accelerations 2.5 / 2.5 m/s^2 alarm values of TB 10761 / GB 5599 class).
LIMIT_SETS: dict[str, dict[str, float | str]] = {
    "paper": {
        "load_reduction": 0.3,
        "derailment": 0.15,
        "wheelset_lateral_force": 13e3,
        "carbody_acc_vertical": 0.5,
        "carbody_acc_lateral": 1.0,
    },
    "code": {
        "load_reduction": 0.6,
        "derailment": 0.8,
        "wheelset_lateral_force": PRUDHOMME,
        "carbody_acc_vertical": 2.5,
        "carbody_acc_lateral": 2.5,
    },
}


#: Bandwidth [Hz] the stored histories must cover to represent raw (unfiltered) evaluation
#: signals of this model: wheel loads carry the P2 resonance (50-100 Hz) and the fastener passing
#: frequency V / 0.63 m (154 Hz at 350 km/h) with its harmonics.  Measured on a 200 m run at
#: 350 km/h (quickstart vehicle, TB/T 3352 sample): stored at 389 Hz (0.1 m) the maxima of the
#: stored load reduction are within 1.1 % of the raw extremes, at 156 Hz (0.25 m) within 4.5 %.
RAW_REFERENCE_BANDWIDTH = 400.0

#: Upper end of the Sperling evaluation band [Hz] (vtsafety.dynamics.indices.sperling_index).
SPERLING_BAND_HZ = 40.0


#: Signal processing of each limit set (evaluation.* fields left at 'limit_set' take these).
#: paper: the paper's raw signals at the car centre.  code: the processing of the standards as
#: far as secondary sources describe it (EN 14363:2016 on-track tests: Y, Q low-passed at 20 Hz,
#: (Y/Q) and (SumY) as 2 m sliding means; car-body accelerations band-limited, measured on the
#: floor above the bogie centres).  The clauses of GB/T 5599-2019, TB 10761-2013 and EN 14363:2016
#: could not be checked against the primary texts; each value is a field to override.
PROCESSING: dict[str, dict] = {
    "paper": {"force_lowpass": "none", "acc_band": "none", "sliding_window": 0.0, "carbody_points": "centre"},
    "code": {"force_lowpass": 20.0, "acc_band": (0.4, 40.0), "sliding_window": 2.0, "carbody_points": "bogies"},
}


class Evaluation(Section):
    """Safety and comfort evaluation (DESIGN 2.6)."""

    limit_set: Literal["paper", "code"] = Field("paper", description="Named limit set the overrides start from [-]")
    limits: Limits = Field(default_factory=Limits, description="Per-index overrides of the named limit set [-]")
    lowpass: Optional[Frequency] = Field(
        None,
        description=(
            "Evaluation filter: cut-off of the 4th-order Butterworth low-pass applied at the solver rate to wheel "
            "loads, lateral forces and car-body accelerations before the indices and their extremes are formed; "
            "none = the raw signals at the solver rate (the paper's processing). The stored histories pass in "
            "addition through an anti-alias filter at 0.4 x the output sampling rate (speed / output_spacing), "
            "which affects only what is stored and the instantaneous PDFs, never the extremes [Hz]"
        ),
        gt=0,
    )
    force_lowpass: Union[Literal["limit_set", "none"], Frequency] = Field(
        "limit_set",
        description=(
            "Low-pass (4th-order Butterworth, at the solver rate) on the wheel-rail forces P and Q before load "
            "reduction, Q/P and H are formed; 'limit_set' takes it from the limit set (paper: none; code: 20 Hz, "
            "the EN 14363:2016 processing of Y and Q as summarised in secondary sources, clause not verified "
            "here); overrides evaluation.lowpass for the forces [Hz]"
        ),
    )
    acc_band: Union[Literal["limit_set", "none"], tuple[Frequency, Frequency]] = Field(
        "limit_set",
        description=(
            "Band-pass (2nd-order Butterworth per edge, at the solver rate) on the car-body accelerations; "
            "'limit_set': paper none, code [0.4, 40] Hz (the wider of the bands quoted for GB/T 5599-2019 (0.4-40 Hz) "
            "and EN 14363 (0.4-10 Hz) in secondary sources, clauses not verified here; the wider band is the "
            "conservative one); overrides evaluation.lowpass for the accelerations [Hz]"
        ),
    )
    sliding_window: Union[Literal["limit_set"], Length] = Field(
        "limit_set",
        description=(
            "Trailing sliding mean of Q/P and of H over this distance, at the solver rate, before their extremes; "
            "0 = none; 'limit_set': paper 0, code 2 m (EN 14363 (Y/Q)2m and (SumY)2m, secondary sources) [m]"
        ),
    )
    carbody_points: Literal["limit_set", "centre", "bogies", "all"] = Field(
        "limit_set",
        description=(
            "Floor points the car-body acceleration indices are evaluated at, reported as the signed value of "
            "largest magnitude over them: centre = the reference floor point (floor_point_x/y, default the car "
            "centre, the paper's); bogies = the floor above each bogie centre, 1 m left of the centre line, at "
            "floor height (GB 5599 / EN 14363 measuring positions; the 1 m offset is common practice, not verified "
            "against the clauses); all = the three; 'limit_set': paper centre, code bogies [-]"
        ),
    )
    floor_point_x: Length = Field(0.0, description="Longitudinal position of the reference floor point from the car-body centre (forward +) [m]")
    floor_point_y: Length = Field(0.0, description="Lateral position of the reference floor point (left +) [m]")
    probability_levels: tuple[float, ...] = Field(
        (0.5, 0.683, 0.954, 0.997), description="Probability levels of the equal-probability curves [-]", min_length=1
    )
    required_reliability: float = Field(0.997, description="Probability of staying within a limit required for a positive verdict [-]", gt=0, lt=1)

    @model_validator(mode="before")
    @classmethod
    def _resolve_processing(cls, data):
        """Resolve 'limit_set' (or absent) processing fields to the limit set's, so that
        `vts config show` prints what is used."""
        if isinstance(data, dict):
            name = data.get("limit_set", "paper")
            base = PROCESSING.get(name) if isinstance(name, str) else None
            if base is not None:
                data = dict(data)
                for key, value in base.items():
                    if data.get(key, "limit_set") == "limit_set":
                        data[key] = value
        return data

    @model_validator(mode="after")
    def _processing(self):
        if isinstance(self.acc_band, tuple) and not 0.0 < self.acc_band[0] < self.acc_band[1]:
            raise ValueError("acc_band must be [low, high] with 0 < low < high")
        if isinstance(self.force_lowpass, float) and not self.force_lowpass > 0.0:
            raise ValueError("force_lowpass must be > 0 Hz or 'none'")
        if not 0.0 <= float(self.sliding_window) <= 100.0:
            raise ValueError("sliding_window must lie in [0, 100] m")
        return self

    @field_validator("probability_levels")
    @classmethod
    def _levels(cls, levels):
        for p in levels:
            if not 0.0 < p < 1.0:
                raise ValueError(f"probability level {p} is outside (0, 1)")
        return tuple(sorted(set(levels)))


# ---------------------------------------------------------------------------------------- output


class Output(Section):
    """What simulate stores."""

    channels: Literal["indices", "all"] = Field("indices", description="Store the seven indices only, or every channel (per-wheel forces...) [-]")
    compression: bool = Field(True, description="gzip+shuffle compression of the histories [-]")


# ------------------------------------------------------------------------------------- uncertain

#: Sections whose numbers may be uncertain parameters: the physical system
UNCERTAIN_SECTIONS = ("vehicle", "track", "contact")
#: Fields that cannot be: they set the run's layout or the track model's discretisation
UNCERTAIN_FIXED = {
    "vehicle.geometry.half_bogie_distance": "it sets the run layout and the floor measuring points",
    "vehicle.geometry.half_wheelbase": "it sets the run layout",
    "track.end_margin": "it is a discretisation setting, not a property of the track",
    "track.window_length": "it is a discretisation setting, not a property of the track",
    "track.window_step": "it is a discretisation setting, not a property of the track",
}
#: Standard normal quantile at which an unbounded distribution must still lie in its field's range
#: (Φ(−6) ≈ 1e-9: far beyond the outermost point of any feasible sample set)
UNCERTAIN_TAIL_Z = 6.0


def uncertain_field(path: str):
    """The scenario field a dotted ``path`` names: ``(FieldInfo, dimension)``; a ValueError that
    says why when it cannot be an uncertain parameter."""
    parts = path.split(".")
    if parts[0] not in UNCERTAIN_SECTIONS:
        raise ValueError(f"{path!r}: uncertain parameters live in {', '.join(UNCERTAIN_SECTIONS)} "
                         "(e.g. vehicle.primary.kz, contact.flange_back_distance)")
    if path in UNCERTAIN_FIXED:
        raise ValueError(f"{path} cannot be uncertain: {UNCERTAIN_FIXED[path]}")
    model = Scenario
    for i, part in enumerate(parts):
        field = model.model_fields.get(part)
        if field is None:
            where = ".".join(parts[:i]) or "the scenario"
            raise ValueError(f"{path!r}: {where} has no field {part!r} (it has: {', '.join(model.model_fields)})")
        if i < len(parts) - 1:
            nxt = field.annotation
            if not (isinstance(nxt, type) and issubclass(nxt, BaseModel)):
                raise ValueError(f"{path!r}: {'.'.join(parts[:i + 1])} is a value, not a section")
            model = nxt
    if field.annotation is not float:
        raise ValueError(f"{path!r} is not a number field (only numbers can be uncertain; it is "
                         f"{getattr(field.annotation, '__name__', field.annotation)})")
    dimension = (field.json_schema_extra or {}).get("x-dimension", "dimensionless")
    return field, dimension


def _field_range_problem(field, low: float, high: float) -> str | None:
    """Why values in [low, high] break the field's own bounds (None when they do not)."""
    import annotated_types as at

    for m in field.metadata:
        if isinstance(m, at.Gt) and not low > m.gt:
            return f"must stay > {m.gt:g}"
        if isinstance(m, at.Ge) and not low >= m.ge:
            return f"must stay >= {m.ge:g}"
        if isinstance(m, at.Lt) and not high < m.lt:
            return f"must stay < {m.lt:g}"
        if isinstance(m, at.Le) and not high <= m.le:
            return f"must stay <= {m.le:g}"
    return None


class UncertainParameter(Section):
    """One uncertain parameter: a number of the vehicle, track or contact sections and its
    distribution (the values in the field's own unit, or as '<number> <unit>' strings)."""

    path: str = Field(..., description="Dotted scenario path of the parameter, e.g. vehicle.primary.kz [-]")
    distribution: Literal["normal", "lognormal", "uniform", "truncated_normal"] = Field(
        ..., description="normal, lognormal (mean and std of the value itself), uniform (low, high) or "
                         "truncated_normal (mean and std of the parent normal, low, high) [-]")
    mean: Optional[float] = Field(None, description="Mean (normal, lognormal, truncated_normal), in the field's unit [-]")
    std: Optional[float] = Field(None, description="Standard deviation, in the field's unit (or give cov) [-]", gt=0)
    cov: Optional[float] = Field(None, description="Coefficient of variation std/mean, instead of std [-]", gt=0, le=2)
    low: Optional[float] = Field(None, description="Lower bound (uniform, truncated_normal), in the field's unit [-]")
    high: Optional[float] = Field(None, description="Upper bound (uniform, truncated_normal), in the field's unit [-]")
    source: str = Field("", description="Where the distribution comes from: a citation, or 'assumed' with the reason [-]")

    @model_validator(mode="before")
    @classmethod
    def _units(cls, data):
        if not isinstance(data, dict) or not isinstance(data.get("path"), str):
            return data
        try:
            _field, dimension = uncertain_field(data["path"].strip())
        except ValueError:
            return data  # reported by the path validator, at the path
        out = dict(data)
        for key in ("mean", "std", "low", "high"):
            if key in out and out[key] is not None:
                out[key] = to_si(out[key], dimension)
        return out

    @field_validator("path")
    @classmethod
    def _path(cls, value: str) -> str:
        uncertain_field(value)
        return value

    @model_validator(mode="after")
    def _complete(self):
        import math

        from vtsafety.uncertain import parameter_quantiles

        kind = self.distribution
        if self.std is not None and self.cov is not None:
            raise ValueError("give std or cov, not both")
        if kind in ("normal", "lognormal", "truncated_normal"):
            if self.mean is None or (self.std is None and self.cov is None):
                raise ValueError(f"{kind} needs mean and std (or cov)")
            if self.cov is not None and not self.mean > 0:
                raise ValueError("cov needs a mean > 0")
        elif self.mean is not None or self.std is not None or self.cov is not None:
            raise ValueError("uniform takes low and high only")
        if kind in ("uniform", "truncated_normal"):
            if self.low is None or self.high is None:
                raise ValueError(f"{kind} needs low and high")
            if not self.low < self.high:
                raise ValueError(f"low {self.low:g} must be below high {self.high:g}")
        elif self.low is not None or self.high is not None:
            raise ValueError(f"{kind} takes no bounds (use truncated_normal for a bounded normal)")
        dist = self.distribution_spec()
        dist.check(self.path)
        lo, hi = parameter_quantiles(dist, UNCERTAIN_TAIL_Z)
        field, _dimension = uncertain_field(self.path)
        problem = _field_range_problem(field, lo, hi)
        if problem is not None:
            tail = "" if kind in ("uniform", "truncated_normal") else (
                f" (its {math.erfc(UNCERTAIN_TAIL_Z / math.sqrt(2)) / 2:.0e} quantiles; use truncated_normal or lognormal)")
            raise ValueError(f"{self.path} {problem}, but the {kind} reaches {lo:g} .. {hi:g}{tail}")
        return self

    def distribution_spec(self):
        """The :class:`vtsafety.uncertain.Distribution` (SI values)."""
        import math

        from vtsafety.uncertain import Distribution

        std = self.std if self.std is not None else (self.cov * self.mean if self.cov is not None else None)
        nan = math.nan
        return Distribution(self.distribution, nan if self.mean is None else self.mean, nan if std is None else std,
                            nan if self.low is None else self.low, nan if self.high is None else self.high)


class Uncertain(Section):
    """System parameters that are random variables beside the irregularity's eight (docs/uncertain.md)."""

    parameters: tuple[UncertainParameter, ...] = Field(..., description="The uncertain parameters (1 to 24) [-]")
    correlation: Optional[tuple[tuple[float, ...], ...]] = Field(
        None, description="Correlation matrix of the parameters' standard normal variables (Nataf model), in the "
                          "order of parameters; none = independent [-]")

    @model_validator(mode="after")
    def _consistent(self):
        from vtsafety.errors import ConfigError
        from vtsafety.uncertain import correlation_factor

        paths = [p.path for p in self.parameters]
        if not 1 <= len(paths) <= 24:
            raise ValueError(f"parameters: list 1 to 24 uncertain parameters, got {len(paths)}")
        dup = sorted({p for p in paths if paths.count(p) > 1})
        if dup:
            raise ValueError(f"parameter(s) listed twice: {', '.join(dup)}")
        try:
            correlation_factor(self.correlation, len(paths))
        except ConfigError as exc:
            raise ValueError(str(exc).replace("[uncertain -> correlation] ", "correlation ")) from None
        return self

    def names(self) -> tuple[str, ...]:
        return tuple(p.path for p in self.parameters)

    def distributions(self) -> list:
        return [p.distribution_spec() for p in self.parameters]

    def units(self) -> tuple[str, ...]:
        return tuple(SI_UNIT[uncertain_field(p.path)[1]] for p in self.parameters)


# -------------------------------------------------------------------------------------- scenario


class Scenario(Section):
    """A complete study: vehicle, track, contact, irregularity, sampling, speeds, solver, evaluation."""

    name: str = Field("scenario", description="Short name of the study [-]", min_length=1, max_length=200)
    description: str = Field("", description="Free text [-]")
    vehicle: Vehicle = Field(default_factory=Vehicle, description="Vehicle [-]")
    track: Track = Field(default_factory=Track, description="Track [-]")
    contact: Contact = Field(default_factory=Contact, description="Wheel-rail contact [-]")
    irregularity: Irregularity = Field(default_factory=Irregularity, description="Track irregularity [-]")
    sampling: Sampling = Field(default_factory=Sampling, description="Representative points [-]")
    operation: Operation = Field(default_factory=Operation, description="Running conditions [-]")
    solver: Solver = Field(default_factory=Solver, description="Time integration [-]")
    evaluation: Evaluation = Field(default_factory=Evaluation, description="Safety evaluation [-]")
    output: Output = Field(default_factory=Output, description="Stored output [-]")
    line: Line = Field(default_factory=Line, description="Design geometry of the line: tangent, or curves with cant and transitions [-]")
    uncertain: Optional[Uncertain] = Field(
        None, description="Uncertain vehicle, track and contact parameters, random variables of the same study "
                          "beside the irregularity (none: the scenario's values are fixed) [-]")

    @model_validator(mode="after")
    def _consistency(self):
        if self.solver.output_spacing < self.irregularity.spacing / 8:
            raise ValueError("solver.output_spacing is finer than an eighth of the irregularity spacing")
        max_step = max(self.operation.speeds) * self.solver.max_time_step()
        if max_step > self.solver.output_spacing:
            raise ValueError(
                f"at {max(self.operation.speeds):.4g} m/s one time step covers {max_step:.4g} m, "
                f"more than solver.output_spacing = {self.solver.output_spacing} m"
            )
        steps = self.steps_per_sample()
        if steps > MAX_STEPS_PER_SAMPLE:
            raise ValueError(
                f"solver: one sample at {min(self.operation.speeds) * 3.6:.4g} km/h needs about {steps:.3g} time steps "
                f"(run length / (speed x time step)), about {steps * STEP_COST_S / 3600:.3g} h on one core; at most "
                f"{MAX_STEPS_PER_SAMPLE:.0e} are accepted: shorten the run or enlarge the time step"
            )
        return self

    def _line_warnings(self) -> list[str]:
        from vtsafety.line import alignment_warnings

        _, segs = self.line.elements()
        out = []
        for i, s in enumerate(segs):
            if s.type == "curve" and s.cant > LINE_CANT_WARN:
                out.append(f"[line -> segment {i + 1}] cant {s.cant * 1e3:.0f} mm is above {LINE_CANT_WARN * 1e3:.0f} mm, "
                           "beyond the design limits of the standards (TB 10621-2014: 175 mm)")
            if s.type == "curve" and s.radius < LINE_RADIUS_WARN:
                out.append(f"[line -> segment {i + 1}] radius {s.radius:g} m: below {LINE_RADIUS_WARN:g} m the "
                           "curving offset may leave the contact table's lateral range")
        for w in alignment_warnings([self._segment(s) for s in segs]):
            out.append(f"[line] {w}")
        return out

    @staticmethod
    def _segment(s: "LineSegment"):
        from vtsafety.line import Segment

        return Segment(s.type, s.length, s.radius or 0.0, 1 if s.direction == "left" else -1, s.cant)

    def line_knots(self) -> list[tuple[float, float, float]]:
        """Knots ``(s [m], curvature [1/m], roll angle [rad])`` of the line (vtsafety.line)."""
        from vtsafety.line import alignment_knots

        start, segs = self.line.elements()
        return alignment_knots([self._segment(s) for s in segs], start=start, rail_spacing=self.line.rail_spacing)

    def steps_per_sample(self) -> float:
        """Time steps of the slowest sample (lowest speed), with the step's upper bound for 'auto'."""
        return self.run_length() / (min(self.operation.speeds) * self.solver.max_time_step())

    # ------------------------------------------------------------------ derived quantities
    def warnings(self) -> list[str]:
        """Valid but questionable settings, one located sentence each (``vts config validate``).

        Storage bandwidth: the stored histories are low-passed at ``0.4 V / output_spacing``.  The
        instantaneous PDFs and the mileage-wise reliabilities are formed from them, so they
        represent the evaluation signals only where that bandwidth covers the evaluation
        bandwidth: the highest of the force low-pass and the acceleration band's upper edge (each
        falling back to ``lowpass``, else ``RAW_REFERENCE_BANDWIDTH`` for raw signals), and the
        Sperling band (40 Hz), which is evaluated on the stored car-body accelerations.
        """
        out = []
        dx = self.solver.output_spacing
        v_min = min(self.operation.speeds)
        stored = 0.4 * v_min / dx
        e = self.evaluation
        raw = (RAW_REFERENCE_BANDWIDTH, f"the raw signals' significant bandwidth (taken as {RAW_REFERENCE_BANDWIDTH:g} Hz)")
        legacy = (e.lowpass, f"the evaluation low-pass of {e.lowpass:g} Hz") if e.lowpass is not None else raw
        force = (e.force_lowpass, f"the force low-pass of {e.force_lowpass:g} Hz") if e.force_lowpass != "none" else legacy
        acc = (e.acc_band[1], f"the acceleration band's {e.acc_band[1]:g} Hz") if e.acc_band != "none" else legacy
        need, what = max(force, acc, key=lambda t: t[0])
        if stored < need:
            out.append(
                f"[solver -> output_spacing] {dx:g} m band-limits the stored histories to {stored:.0f} Hz at "
                f"{v_min * 3.6:.0f} km/h, below {what}: the instantaneous PDFs and mileage-wise reliabilities are "
                f"smoother than the evaluated signals (extremes and first-passage reliability are not affected); "
                f"output_spacing <= {0.4 * v_min / need:.3g} m would represent it"
            )
        out += self._line_warnings()
        out += self._pairing_warnings()
        hours = self.steps_per_sample() * STEP_COST_S * self.sampling.points * len(self.operation.speeds) / 3600
        if hours > 200.0:
            out.append(f"[sampling] {self.sampling.points} points x {len(self.operation.speeds)} speed(s) need about "
                       f"{hours:.0f} core-hours at least ({STEP_COST_S * 1e6:.0f} us per step of the default model)")
        if stored < SPERLING_BAND_HZ:
            out.append(
                f"[solver -> output_spacing] {dx:g} m stores the car-body accelerations band-limited to "
                f"{stored:.0f} Hz at {v_min * 3.6:.0f} km/h, below the Sperling band's {SPERLING_BAND_HZ:g} Hz; "
                f"the Sperling index is then too low; output_spacing <= {0.4 * v_min / SPERLING_BAND_HZ:.3g} m "
                "would represent it"
            )
        return out

    def _pairing_warnings(self) -> list[str]:
        """The wheel-rail pairing: the S1002CN name, and an S1002 wheelset outside the TSI's S_R range."""
        c, out = self.contact, []
        if c.wheel_profile == "S1002CN":
            out.append("[contact -> wheel_profile] S1002CN is read as the S1002 definition (EN 13715): no published "
                       "definition of the CN variant was available; name S1002, or give the profile as a file")
        if c.wheel_profile in ("S1002", "S1002CN"):
            s_r = c.flange_back_distance + 2.0 * S1002_FLANGE_THICKNESS
            low, high = TSI_S1002_ACTIVE_FACES
            if not low - 1e-9 <= s_r <= high + 1e-9:
                out.append(
                    f"[contact -> flange_back_distance] {c.flange_back_distance * 1e3:g} mm with the S1002's "
                    f"{S1002_FLANGE_THICKNESS * 1e3:g} mm flange gives an active-face distance S_R = {s_r * 1e3:g} mm, "
                    f"outside the {low * 1e3:g}-{high * 1e3:g} mm for which TSI LOC&PAS presumes an unworn S1002 "
                    "meets its design conicity limits; check the pairing's equivalent conicity (vts contact)")
        return out

    def limits(self) -> dict[str, float]:
        """Resolved limits of the line's safety indices (SI; vtsafety.indices), from the named set
        plus overrides; an index without a value in either takes the 10 kN + P0/3 rule."""
        base = dict(LIMIT_SETS[self.evaluation.limit_set])
        for key, value in self.evaluation.limits.model_dump().items():
            if value is not None:
                base[key] = value
        out = {}
        for ix in line_indices(self.is_curved()):
            value = base.get(ix.limit, PRUDHOMME)
            out[ix.name] = 10e3 + self.static_axle_load() / 3.0 if value == PRUDHOMME else float(value)
        return out

    def is_curved(self) -> bool:
        """True when the line has curvature or cant anywhere."""
        return any(k[1] != 0.0 or k[2] != 0.0 for k in self.line_knots())

    def static_axle_load(self, g: float = 9.81) -> float:
        """Static axle load P0 of the symmetric vehicle [N]: (m_c/4 + m_t/2 + m_w)·g."""
        v = self.vehicle
        return (v.carbody.mass / 4 + v.bogie.mass / 2 + v.wheelset.mass) * g

    def run_length(self) -> float:
        """Total running distance of one sample: lead-in + evaluation [m]."""
        return self.solver.lead_in + self.solver.evaluation_length


__all__ = ["Scenario", "INDEX_NAMES", "LIMIT_SETS", "LIMIT_KINDS"]
