"""Track parameters: flat SI floats with documented defaults and sources.

The scenario layer maps its ``track`` section onto :class:`TrackParams`; nothing here knows of
files or configs.

Sources of the defaults
-----------------------
[R] CHN60 rail, TB/T 2344 and the data used throughout Zhai's vehicle-track coupled dynamics
    (W. Zhai, *Vehicle-Track Coupled Dynamics: Theory and Applications*, Springer 2020, ch. 2):
    m = 60.64 kg/m, E = 2.059e11 Pa, I_y = 3.217e-5 m^4 (vertical bending), I_z = 5.24e-6 m^4
    (lateral bending), GK = 1.9587e5 N m^2, I_0 = I_y + I_z = 3.741e-5 m^4, shear centre
    0.09453 m below the top of the head, rail height 0.176 m, foot width 0.150 m.
[F] Fasteners of high-speed slab track (WJ-7 / Vossloh 300 class), as in the vtsafety design
    plan (DESIGN 2.2): spacing 0.625 m, vertical 60e6 N/m and 50e3 N s/m, lateral 30e6 N/m and
    50e3 N s/m.
[S] CRTS II slab track (longitudinally connected slabs, so the slab is continuous along the
    line): slab 2.55 m wide, 0.20 m thick, C55 concrete; CA mortar layer about 0.03 m with an
    elastic modulus of 7-10 GPa (the high-modulus CRTS II mortar); supporting layer 2.95 m wide,
    0.30 m thick, hydraulically bonded (taken as C15 concrete).
[C] Concrete elastic moduli from GB 50010-2010, table 4.1.5: C55 3.55e10 Pa, C15 2.20e10 Pa;
    density 2500 kg/m^3, Poisson ratio 0.2.
[G] High-speed subgrade surface layer: K30 >= 190 MPa/m (TB 10001 / TB 10621), used as the
    vertical modulus of subgrade reaction 1.9e8 N/m^3.
[A] Assumed (no primary source at hand; stated with the damping ratio they give): mortar and
    subgrade damping per unit area, lateral subgrade modulus.  Values are order-of-magnitude
    engineering choices; the response of the vehicle is insensitive to them (the rail pads are
    far softer than the layers below).
"""

from __future__ import annotations

from typing import NamedTuple


class TrackParams(NamedTuple):
    """Parameters of the flexible slab track, SI units.  Defaults: CHN60 rail on CRTS II slab track.

    Rail (per rail) [R]
    -------------------
    rail_mass : float
        Rail mass per length m_r [kg/m].  60.64 [R].
    rail_young : float
        Rail Young's modulus E_r [Pa].  2.059e11 [R].
    rail_inertia_vertical : float
        Second moment of area for vertical bending I_y [m^4].  3.217e-5 [R].
    rail_inertia_lateral : float
        Second moment of area for lateral bending I_z [m^4].  5.24e-6 [R].
    rail_torsion_stiffness : float
        Torsional stiffness G K [N m^2].  1.9587e5 [R].
    rail_density : float
        Rail steel density rho_r [kg/m^3].  7850.
    rail_polar_inertia : float
        Polar second moment of area I_0 = I_y + I_z [m^4]; rho_r I_0 is the polar mass moment per
        length of eq. 27.  3.741e-5 [R].
    rail_head_to_shear_centre : float
        Distance from the top of the rail head down to the shear centre [m].  0.09453 [R].
    rail_shear_centre_to_foot : float
        H_ra of eq. 23: distance from the shear centre down to the rail foot, where the lateral
        fastener acts [m].  0.176 - 0.09453 = 0.08147 [R].
    rail_foot_half_width : float
        L_r of eq. 23: half the distance between the two vertical spring lines of a fastener
        (half the foot width) [m].  0.075 [R].
    rail_lateral_position : float
        Lateral distance of each rail centre line from the track centre line [m].  0.7525
        (half of 1435 mm gauge plus half the 70 mm head width).
    rail_damping_ratio : float
        Modal damping ratio of the rail's own (material) damping [-].  0 (Zhai's model).

    Fasteners [F]
    -------------
    fastener_spacing : float
        Support spacing a [m].  0.625.
    fastener_vertical_stiffness, fastener_vertical_damping : float
        k_pv [N/m], c_pv [N s/m] per fastener (per rail).  60e6, 50e3.
    fastener_lateral_stiffness, fastener_lateral_damping : float
        k_ph [N/m], c_ph [N s/m] per fastener (per rail).  30e6, 50e3.

    Slab, CA mortar, supporting layer, subgrade [S][C][G][A]
    --------------------------------------------------------
    slab_model : str
        The foundation below the fasteners, one of vtsafety.track.foundation.FOUNDATIONS:
        ``"crts2"``: continuous slab and supporting layer as beams on spring-damper layers
        (vertical bending, lateral bending, torsion with a rigid cross-section);
        ``"rigid"``: fasteners on a rigid foundation.
    slab_width, slab_thickness [m], slab_young [Pa], slab_density [kg/m^3], slab_poisson [-]
        2.55, 0.20, 3.55e10, 2500, 0.2 [S][C].
    mortar_vertical_modulus : float
        CA mortar vertical stiffness per unit area E_ca / t_ca [N/m^3].  8e9 / 0.03 [S].
    mortar_vertical_damping : float
        CA mortar damping per unit area [N s/m^3].  1e5 [A].
    mortar_lateral_modulus : float
        CA mortar shear stiffness per unit area G_ca / t_ca [N/m^3].  8e9 / (2 * 1.2) / 0.03 [S].
    mortar_lateral_damping : float
        [N s/m^3].  1e5 [A].
    base_width, base_thickness [m], base_young [Pa], base_density [kg/m^3], base_poisson [-]
        2.95, 0.30, 2.20e10, 2500, 0.2 [S][C].
    subgrade_vertical_modulus : float
        Modulus of subgrade reaction [N/m^3].  1.9e8 [G].
    subgrade_vertical_damping : float
        [N s/m^3].  2.0e5 [A] (21 % of critical for the rigid bounce of slab and supporting layer
        on the subgrade, 64 Hz); the mortar damping 1e5 gives 0.1 % on the stiff slab-on-base mode.
    subgrade_lateral_modulus, subgrade_lateral_damping : float
        [N/m^3], [N s/m^3].  6e7, 2.0e5 [A].

    Segment
    -------
    run_length : float
        Distance the front wheel runs over the segment [m].  400.
    vehicle_length : float
        Distance from the front to the rear wheelset of the modelled vehicle [m].  20.0
        (2 x (8.75 + 1.25) m, CRH-type bogie centres and wheelbase).
    end_margin : float
        Track modelled beyond the rear wheel at the start and beyond the front wheel at the end
        of the run, so the simply supported ends do not affect the response [m].  60
        (shown sufficient in tests/test_track_dynamics.py).
    n_rail_modes : int
        Rail modes per field (lateral, vertical, torsion); 0 = half the number of supports, as
        in the paper (section 2.4), unless ``rail_modes_per_support`` is set.
    rail_modes_per_support : float
        When > 0: rail modes per field = round(this x number of supports), overriding
        ``n_rail_modes``.  The scenario's default (``track.rail_modes: converged``) is
        :data:`CONVERGED_MODES_PER_SUPPORT`; 0 (the default here) keeps ``n_rail_modes``.
    n_slab_modes : int
        Slab / supporting layer modes per field; 0 = as many as the rail couples to
        (min(n_rail_modes, n_supports)).

    Moving segment (optional; see :func:`~vtsafety.track.kernels.track_transfer`)
    ---------------------------------------------------------------------------
    window_length : float
        Length of a track segment of fixed size that follows the vehicle [m], rounded to whole
        fastener bays; 0 (default) = one fixed segment holding the whole run (``run_length``,
        ``end_margin`` then size it).  With a moving segment the cost per step no longer grows
        with the run.  Must exceed vehicle_length + window_step + 2 x 20 m.
    window_step : float
        Distance the vehicle advances between two transfers of the track state onto a segment
        shifted forward [m], rounded down to whole fastener bays (at least one).  10.
        The vehicle sits mid-segment: the margins behind the rear and ahead of the front
        wheelset vary between (window_length - vehicle_length - window_step) / 2 and that plus
        window_step.
    """

    rail_mass: float = 60.64
    rail_young: float = 2.059e11
    rail_inertia_vertical: float = 3.217e-5
    rail_inertia_lateral: float = 5.24e-6
    rail_torsion_stiffness: float = 1.9587e5
    rail_density: float = 7850.0
    rail_polar_inertia: float = 3.741e-5
    rail_head_to_shear_centre: float = 0.09453
    rail_shear_centre_to_foot: float = 0.08147
    rail_foot_half_width: float = 0.075
    rail_lateral_position: float = 0.7525
    rail_damping_ratio: float = 0.0

    fastener_spacing: float = 0.625
    fastener_vertical_stiffness: float = 60.0e6
    fastener_vertical_damping: float = 50.0e3
    fastener_lateral_stiffness: float = 30.0e6
    fastener_lateral_damping: float = 50.0e3

    slab_model: str = "crts2"
    slab_width: float = 2.55
    slab_thickness: float = 0.20
    slab_young: float = 3.55e10
    slab_density: float = 2500.0
    slab_poisson: float = 0.2
    mortar_vertical_modulus: float = 8.0e9 / 0.03
    mortar_vertical_damping: float = 1.0e5
    mortar_lateral_modulus: float = 8.0e9 / (2.0 * 1.2) / 0.03
    mortar_lateral_damping: float = 1.0e5
    base_width: float = 2.95
    base_thickness: float = 0.30
    base_young: float = 2.20e10
    base_density: float = 2500.0
    base_poisson: float = 0.2
    subgrade_vertical_modulus: float = 1.9e8
    subgrade_vertical_damping: float = 2.0e5
    subgrade_lateral_modulus: float = 6.0e7
    subgrade_lateral_damping: float = 2.0e5

    run_length: float = 400.0
    vehicle_length: float = 20.0
    end_margin: float = 60.0
    n_rail_modes: int = 0
    n_slab_modes: int = 0
    rail_modes_per_support: float = 0.0

    window_length: float = 0.0
    window_step: float = 10.0


#: Rail modes per support of the converged discretisation (``track.rail_modes: converged``), chosen
#: by ``scripts/study_track_convergence.py`` (table in docs/track-convergence.md).
CONVERGED_MODES_PER_SUPPORT = 1.6

__all__ = ["TrackParams", "CONVERGED_MODES_PER_SUPPORT"]
