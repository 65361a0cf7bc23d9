# The hand-picked profile: the paper profile in the set-up chosen by hand before `pps-drake identify`
# (the camera 2.05 m high above Baxter's head, a 45 degree view that holds the home hand). The study's
# starting point, kept so that both set-ups can be run and compared (docs/experiments.md).
seed: 0
world:
  mode: kinematic
  home_q: [-0.4, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0]
  home_aperture: 100.0
  camera:
    width: 160
    height: 120
    fov_y_degrees: 45.0
    position: [0.25, 0.05, 2.05]
    look_at: [0.75, 0.05, 0.8]
    z_near: 0.1
    z_far: 6.0
  scene:
    robot_base_xyz: [0.0, 0.0, 0.93]
    table_xy: [0.88, 0.0]
    table_top_z: 0.775
    blocks: []
    palm_marker: true
    block_size: [0.035, 0.035, 0.11]
  control:
    time_step: 0.002
    arm_kp: [800.0, 800.0, 400.0, 400.0, 100.0, 100.0, 50.0]
    arm_kd: [60.0, 60.0, 25.0, 25.0, 4.0, 4.0, 2.0]
    finger_kp: 2000.0
    finger_kd: 20.0
    robot_gravity: false
    free_motion: kinematic
    free_motion_margin: 0.05
    free_motion_step: 0.01
  agent:
    update_period: 0.02
    max_joint_speed: 1.0
    settle_tolerance: 0.005
    settle_timeout: 2.0
  reflex:
    enabled: false
    period: 0.004
perception:
  self_model_frames: 40
  change_threshold: 40
  self_ratio: 0.5
  palm_hue: [20, 40]
  palm_min_saturation: 80
  palm_min_value: 40
  hand_radius_factor: 2.5
  min_palm_pixels: 3
  min_object_pixels: 6
  object_hue_tolerance: 15.0
  object_min_saturation: 30
  object_min_value: 20
  silhouette_margin_px: 10
  silhouette_stand_off_m: 0.008
  past_hand_border_px: 4
  top_face_depth_m: 0.02
babble:
  nodes: 3000
  sigma_fraction: 0.1
  view_margin_px: 2.0
  max_proposals_per_node: 10000
  checkpoint_every: 250
reach:
  trials: 40
  exp2_blocks: [red, green, blue]
  exp2_min_bumps: 20
  exp2_max_trajectories: 300
  target_block: red
  apparent_change_iou: 0.8
  moved_threshold_m: 0.005
  depth_scale_px_per_m: 0.0
  distance_thresholds: [4.0, 8.0, 12.0, 16.0, 24.0, 32.0]
  jacobian_estimator: paper
  probe_delta: 0.05
grasp:
  exp9_apertures: [0.0, 25.0, 50.0, 75.0]
  reflex_drop_percent: 20.0
  preshape_offset_px: 0.0
  w2_step: 0.2
  w2_max_steps: 8
  exp12_max_rounds: 3
exp13:
  approach_points_m: [0.08, 0.05, 0.03, 0.015, 0.0, -0.015]
  servo_iterations: 8
  servo_tolerance_px: 1.0
  servo_max_step: 0.3
  gripper_vector_px: 10.0
  short_gripper_cost: 5.0
  across_cosine: 0.25
  from_above_deg: 45.0
  face_tolerance_deg: 10.0
  roll_candidates: 36
  roll_tolerance: 0.05
  axis_checks: 4
  reach_tolerance_px: 3.0
  reach_checks: 2
  lift_points_m: [0.05, 0.1]
  lift_iterations: 2
  carry_stride: 2
  carry_joint_speeds: []
  attempts: 5
  wave: 8
  ablation_placements: 10
analysis:
  perception_nodes: 200
  probe_nodes: 150
