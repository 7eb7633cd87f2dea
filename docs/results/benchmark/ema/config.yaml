command: benchmark
scenario: paper_sim
seed: 0
map:
  size_m: 15.0
  resolution_m: 0.1
  ema_alpha: 0.05
  fusion_lambda: 0.15
  weights:
  - 0.5
  - 0.0
  - 0.5
  - 0.0
  - 0.0
  lethal_tau: 0.05
  temporal: ema
  var_floor: 0.0001
  distance_scale_m: 2.5
costmap:
  unknown_cost: 0.5
  lethal_tau: 0.05
  use_footprint: true
  footprint_length_m: 0.7
  footprint_width_m: 0.31
  footprint_padding_m: 0.0
  footprint_bins: 32
  cost_inflation_m: 0.2
navigator:
  replan_hz: 1.0
  goal_tol_m: 0.2
  goal_tol_rad: 0.25
  final_rotate_m: 0.15
  rotate_max_wz_rad_s: 0.8
  switch_margin: 0.1
  turning_radius_m: 0.5
  motion_model: diff
  num_headings: 16
  planner:
    goal_tolerance_m: 0.25
    goal_heading_tolerance_bins: 0
    max_iterations: 1000000
    max_planning_time_s: 2.0
    change_penalty: 0.05
    non_straight_penalty: 1.05
    cost_penalty: 2.0
    retrospective_penalty: 0.015
    rotation_penalty: 5.0
    use_analytic_expansion: true
    analytic_expansion_ratio: 3.5
    analytic_expansion_max_length_m: 3.0
    analytic_expansion_max_cost: 0.7936507936507936
    use_obstacle_heuristic: true
    downsample_obstacle_heuristic: false
    distance_heuristic: auto
    distance_heuristic_radius_m: 10.0
    sample_spacing_cells: 0.5
    compiled_search: true
  follower:
    max_vx_m_s: 0.5
    max_vy_m_s: 0.3
    max_wz_rad_s: 1.0
    lookahead_m: 0.6
    regulated_min_radius_m: 0.9
    min_vx_m_s: 0.1
    approach_dist_m: 0.8
    min_approach_vx_m_s: 0.05
    rotate_to_heading_min_angle_rad: 0.785
    rotate_gain: 2.0
    min_wz_rad_s: 0.1
    lateral_gain: 1.0
    use_lateral: false
    goal_tolerance_m: 0.12
    yaw_tolerance_rad: 0.12
  recovery:
    relocate: true
    relocate_max_m: 2.0
    behaviours:
    - clear_around_robot
    - back_up
    - spin
    - clear_costmap
    clear_radius_m: 1.5
    clear_hold_s: 10.0
    backup_dist_m: 0.3
    backup_speed_m_s: 0.15
    spin_rad: 1.5707963267948966
    spin_speed_rad_s: 0.6
    timeout_factor: 3.0
continual:
  variant: clp
  mode: inline
  val_fraction: 0.2
  duplicate_cosine: 0.995
  min_recent_train: 50
  min_recent_val: 10
  replay_max: 150
  replay_scope: bounded
  memory_capacity: 1000
  slip_bins: 10
  offline_fraction: 0.5
  max_steps: 50
  refit_every: 0
  lr: 0.001
  batch_size: 64
  lambda_e: 0.01
  weight_decay: 0.0
  optimizer: adamw
  momentum: 0.9
  delta_min: 0.0
  rho_max: 0.0015
  probe_size: 64
  seed: 0
  lr_grid:
  - 0.1
  - 0.03
  - 0.01
  - 0.003
  - 0.001
  - 0.0003
  - 0.0001
  - 3.0e-05
  - 1.0e-05
  - 3.0e-06
  - 1.0e-06
  calibration_k: 5
  informative_shift_std: 1.0
trials:
  methods:
  - offline
  - clp
  - naive
  - oracle
  trials: 5
  model: null
  workers: 1
  backend: process
  max_time_s: 180.0
  start_jitter_m: 0.05
  start_jitter_rad: 0.05
  command_hz: 10.0
  record_path_every_s: 0.5
  association_views: 1
campaign:
  methods:
  - offline
  - clp
  - replay
  - naive
  - oracle
  trials: 10
  seeds:
  - 0
  - 1
  - 2
  retention_scenario: null
  retention_trials: 3
controller:
  body_height_m: 0.3
  foot_y_m: 0.142
  kp_xy: 25.0
  kd_xy: 12.0
  kp_z: 150.0
  kd_z: 20.0
  kp_att:
  - 200.0
  - 200.0
  - 100.0
  kd_att:
  - 20.0
  - 20.0
  - 60.0
  max_pos_err_m: 0.05
  max_yaw_err_rad: 0.15
  swing_kp: 600.0
  swing_kd: 15.0
  raibert_gain_s: 0.05
  max_foot_offset_m: 0.15
  max_cmd:
  - 1.0
  - 0.5
  - 1.2
  max_acc:
  - 0.5
  - 0.5
  - 1.0
  control_every: 2
  qp_every: 2
  contact_band_m: 0.03
  max_ground_step_m: 0.04
  qp:
    friction: 0.4
    f_min_n: 5.0
    f_max_n: 180.0
    weights:
    - 1.0
    - 1.0
    - 2.0
    - 5.0
    - 20.0
    - 10.0
    regularisation: 0.0001
  backend: reference
contacts:
  n_min_samples: 25
  kappa_min: 0.1
  v_min_m_per_s: 0.05
  eps_f_n: 1.0
  reject_below: 0.25
  loading_window_s: 0.05
  touchdown_force_n: 20.0
  liftoff_force_n: 10.0
  still_foot_speed_m_per_s: 0.1
  light_touch_force_n: 2.0
  contact_height_band_m: 0.03
  grf:
    damping_mu: 0.001
    plane_min_spread_m: 0.02
    plane_max_tilt_rad: 0.6981317007977318
    backend: reference
  contact_source: sensor
  grf_estimator: torque
  max_sensor_delay_samples: 8
  sensor_bounce_s: 0.02
args:
  backend: process
  collect_minutes: 3.0
  map_minutes: 1.5
  max_epochs: null
  max_time: 180.0
  no_progress: true
  overwrite: false
  seed: 0
  trials: 1
  views: 8
  weights: null
  workers: 1
  worlds: 10
