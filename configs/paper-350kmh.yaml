# The study of the paper "Stochastic Analysis of Nonlinear Vehicle-Track Coupled Dynamic System and
# Its Application in Vehicle Operation Safety Evaluation" (Shock and Vibration 2019, art. 3236093),
# sections 3.1-3.2: one vehicle at 350 km/h on CRTS II slab track, TB/T 3352-2014 irregularity
# over 2-120 m, PDEM with scrambled Sobol points.
#
# Every number carries its unit (numbers without a unit are SI) and its source:
#   [T2]  the paper's Table 2
#   [CRH] CRH380A-type data for items Table 2 omits (DESIGN 2.1)
#   [CHN60] CHN60 rail section data (DESIGN 2.2)
#   [P3.2] the paper's section 3.2 limits
name: paper-350kmh
description: Paper sections 3.1-3.2 - 350 km/h, TB/T 3352-2014 spectrum 2-120 m, PDEM (Sobol)

vehicle:
  name: paper-table2
  carbody:                       # [T2]
    mass: 33.2 t
    inertia_roll: 1.07568e5 kg*m^2
    inertia_pitch: 1.6268e6 kg*m^2
    inertia_yaw: 1.4027e6 kg*m^2
  bogie:                         # [T2]
    mass: 2.6 t
    inertia_roll: 2106 kg*m^2
    inertia_pitch: 1424 kg*m^2
    inertia_yaw: 2600 kg*m^2
  wheelset:                      # [T2]
    mass: 1.97 t
    inertia_roll: 623 kg*m^2
    inertia_pitch: 78 kg*m^2
    inertia_yaw: 623 kg*m^2
  primary:                       # per axlebox [T2]
    kx: 9.8e6 N/m
    ky: 9.8e6 N/m
    kz: 1.176e6 N/m
    cx: 0 N*s/m
    cy: 0 N*s/m
    # [T2] prints 0.196e3 N*s/m (damping ratio ~0.1 %, taken as a misprint); [CRH] 19.6e3 is used.
    cz: 19.6e3 N*s/m
    spring_half_spacing: 1.0 m   # d_wk [T2]
    damper_half_spacing: 1.0 m   # d_wc [T2]
  secondary:                     # per side [T2]
    kx: 1.784e5 N/m
    ky: 1.931e5 N/m
    kz: 1.931e5 N/m
    cx: 0 N*s/m
    cy: 5.88e4 N*s/m
    cz: 9.8e4 N*s/m
    spring_half_spacing: 1.25 m  # d_sk [T2]
    damper_half_spacing: 1.25 m  # d_sc [T2]
  anti_yaw_damper:               # eq. 19 law, [CRH] data
    enabled: true
    damping: 2.4525e6 N*s/m
    knee_velocity: 0.004 m/s
    damping_beyond_knee: 49.95e3 N*s/m
    series_stiffness: 8.82e6 N/m
    half_spacing: 1.35 m         # [CRH] assumed
  anti_roll_stiffness: 1.0e6 N*m/rad   # eq. 20, [CRH]
  geometry:
    h_cb: 0.644 m                # [T2]
    h_bt: 0.29 m                 # [T2]
    h_tw: 0.08 m                 # [T2]
    half_bogie_distance: 8.75 m  # L_c [T2]
    half_wheelbase: 1.25 m       # L_t [T2]
    wheel_radius: 0.43 m         # r0 [CRH]
    contact_half_spacing: 0.7465 m   # [CRH]

track:
  model: slab
  rail:                          # [CHN60]
    mass_per_length: 60.64 kg/m
    youngs_modulus: 2.059e11 Pa
    density: 7850 kg/m^3
    second_moment_vertical: 3.217e-5 m^4
    second_moment_lateral: 5.24e-6 m^4
    polar_second_moment: 3.741e-5 m^4
    torsional_rigidity: 1.9587e5 N*m^2
    shear_centre_depth: 0.09453 m
    shear_centre_to_foot: 0.08147 m   # H_ra of eq. 23: 0.176 - 0.09453
    foot_half_width: 0.075 m          # L_r of eq. 23
    lateral_position: 0.7525 m        # half gauge + half head width
    damping_ratio: 0
  fastener:                      # DESIGN 2.2: high-speed slab-track fasteners
    spacing: 0.625 m
    vertical_stiffness: 60e6 N/m
    vertical_damping: 50e3 N*s/m
    lateral_stiffness: 30e6 N/m
    lateral_damping: 50e3 N*s/m
  slab:                          # CRTS II slab (continuous), C55: GB 50010-2010 table 4.1.5
    youngs_modulus: 3.55e10 Pa
    density: 2500 kg/m^3
    poisson_ratio: 0.2
    thickness: 0.2 m
    width: 2.55 m
  mortar:                        # CRTS II high-modulus CA mortar, E ~ 8 GPa over 0.03 m
    vertical_stiffness: 266666666666.6667 N/m^3     # 8e9 Pa / 0.03 m
    vertical_damping: 1.0e5 N*s/m^3         # assumed
    lateral_stiffness: 111111111111.11111 N/m^3     # G = E/2.4 over 0.03 m
    lateral_damping: 1.0e5 N*s/m^3          # assumed
  base:                          # hydraulically bonded supporting layer, taken as C15
    youngs_modulus: 2.2e10 Pa
    density: 2500 kg/m^3
    poisson_ratio: 0.2
    thickness: 0.3 m
    width: 2.95 m
  subgrade:                      # K30 >= 190 MPa/m (TB 10001)
    vertical_stiffness: 1.9e8 N/m^3
    vertical_damping: 2.0e5 N*s/m^3         # assumed
    lateral_stiffness: 6.0e7 N/m^3          # assumed
    lateral_damping: 2.0e5 N*s/m^3          # assumed
  end_margin: 60 m
  rail_modes: converged          # 1.6 per support (docs/track-convergence.md); 'paper' = half the supports (section 2.4)
  slab_modes: 0
  window_length: 160 m           # moving segment following the vehicle (0 m: one fixed segment holding the run)
  window_step: 10 m

contact:
  # The paper does not name its profiles.  This is the default pairing: the S1002 wheel as defined
  # (EN 13715, 32.5 mm flange) at the standard-gauge nominal back-to-back, on the line's CHN60 rail;
  # equivalent conicity 0.158 (UIC 519, 3 mm; vts contact).  At 1353 mm it would be 0.015.
  wheel_profile: S1002
  rail_profile: CHN60
  rail_cant: 0.025               # 1:40
  track_gauge: 1435 mm
  gauge_measuring_depth: 16 mm
  flange_back_distance: 1360 mm  # A_R nominal (EBO Anlage 6); S_R = 1425 mm (TSI LOC&PAS 6.2.3.6: 1420-1426)
  flange_back_position: -70 mm   # S1002 profile coordinates
  friction: 0.3
  youngs_modulus: 2.1e11 Pa
  poisson_ratio: 0.3
  normal_model: hertz
  creep_model: kalker_table
  geometry: table
  points: multi                  # tread and gauge-side tread both carry load near |y| = 0.83 mm
  flank: conformal               # from 10 degrees of contact angle (flange root, flank): conformal patches

irregularity:                    # paper section 2.3 / 3.1.1
  spectrum: tbt3352
  wavelength_min: 2 m
  wavelength_max: 120 m
  frequencies: 4096
  spacing: 0.25 m

sampling:
  method: sobol
  points: 128
  seed: 20190101
  probability_accuracy: 0.1

operation:
  speeds: [350 km/h]

solver:
  time_step: auto                # 0.6 x the rail integration's stability limit, <= 1e-4 s (paper section 2.4 bound)
  lead_in: 100 m
  evaluation_length: 1000 m
  output_spacing: 0.25 m
  max_contact_loss_time: 0.05 s

evaluation:
  limit_set: paper               # [P3.2]: dP/P 0.3, Q/P 0.15, H 13 kN, a_z 0.5, a_y 1.0 m/s^2
  probability_levels: [0.5, 0.683, 0.954, 0.997]
  required_reliability: 0.997
