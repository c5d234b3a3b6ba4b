name: model_test
description: the baseline on a 600 mm sheet for 1 s (five passes of each blade), with sleeping ice - mesh S4
propeller:
  blades: 4
  diameter_mm: 300.0
  hub_ratio: 0.3
  hand: right
  generator:
    pitch_ratio: 0.76
    ear: 0.669
    thickness_scale: 1.5
    leading_edge_thickness_mm: 1.0
    trailing_edge_thickness_mm: 1.0
    rake_deg: 0.0
    skew_deg: 0.0
    tables: null
    radial_sections: 48
    chordwise_points: 36
    hub_segments: 96
  stl: null
ice:
  length_y_mm: 300.0
  thickness_x_mm: 600.0
  height_z_mm: 70.0
  cutting_depth_mm: 35.0
  clearance_mm: 1.0
mesh:
  size: S4
materials:
  ice:
    density_kgpm3: 910.0
    youngs_modulus_gpa: 5.0
    poisson_ratio: 0.3
    yield_stress_kpa: 200.0
    crushed_strain: 0.35
    failure_strain: 0.5
    residual_yield_ratio: 0.05
    crushed_layer_mm: null
  cohesive:
    youngs_modulus_gpa: 5.0
    poisson_ratio: 0.3
    tensile_strength_kpa: 500.0
    shear_strength_kpa: 100.0
    mode1_energy_jpm2: 30.0
    mode2_energy_jpm2: 30.0
    stiffness_factor: 20.0
    mixed_mode_exponent: 1.0
    failed_points_to_delete: 4
  propeller:
    density_kgpm3: 7850.0
    youngs_modulus_gpa: 200.0
    poisson_ratio: 0.3
  water:
    density_kgpm3: 1000.0
contact:
  propeller_ice_friction: 0.2
  ice_ice_friction: 0.1
  ice_face_points: 0
motion:
  rotation_rps: 3.0
  advance_mps: 0.5
  initial_angle_deg: null
effects:
- crushing
- erosion
- fracture
- propeller_contact
- friction
- ice_ice_contact
time:
  end_s: 0.16666666666666666
  output_interval_s: 0.0001
  field_interval_s: 0.05
  checkpoint_interval_s: 0.01
  dt_safety: 0.9
  mass_scaling_dt_s: null
  mass_scaling_ratio: 1.0
  mass_scaling_max_share: 0.05
numerics:
  hourglass: viscous
  hourglass_qh: 0.1
  element: full
  cohesive: extrinsic
  bulk_viscosity_q1: 1.5
  bulk_viscosity_q2: 0.06
  max_elements: 5000000.0
  sleep:
    enabled: true
    look_ahead_mm: 30.0
post:
  window_s:
  - 0.08333333333333333
  - 0.16666666666666666
