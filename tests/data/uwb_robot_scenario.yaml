# tests/data/uwb_robot: a UWB-style robot dataset (dataset format v2: ranges.csv + odometry.csv,
# no RFID, no IMU). Regenerate (docs/scenarios.md, "Test datasets"):
#   tagnav simulate tests/data/uwb_robot_scenario.yaml -o tests/data/uwb_robot
name: uwb_robot
description: >-
  A wheeled robot (0.6 m x 0.5 m) drives a rounded 16 m x 8 m loop at 1 m/s among four UWB
  anchors 2.5 m high; a ranging radio on the robot ranges to all four at 10 Hz (0.1 m noise,
  5 % NLOS readings, 2 % dropouts); differential-drive odometry (speed + yaw rate) at 20 Hz.
  No RFID reader, no IMU, no wheel-speed or compass files.
seed: 1
profile: togashi
road:
  shape: segments
  lanes: 1
  lane_width_m: 2.0
  segments:
    - straight: 12
    - arc: {radius_m: 2, turn_deg: 90}
    - straight: 4
    - arc: {radius_m: 2, turn_deg: 90}
    - straight: 12
    - arc: {radius_m: 2, turn_deg: 90}
    - straight: 3
tags:
  layout: explicit          # the anchors (tags.csv lists them with their positions)
  tags:
    - {id: 1, position: [-4, -2, 2.5]}
    - {id: 2, position: [16, -2, 2.5]}
    - {id: 3, position: [16, 10, 2.5]}
    - {id: 4, position: [-4, 10, 2.5]}
vehicle:
  length_m: 0.6
  width_m: 0.5
  height_m: 0.4
  antennas: [[0, 0, 0.3]]   # the robot's UWB antenna
motion:
  initial_speed_mps: 1.0
channel:
  present: false            # no RFID reader
sensors:
  imu: {present: false}
  wheel: {present: false}
  compass: {present: false}
  ranges:
    present: true
    rate_hz: 10
    antenna: 0
    noise_m: 0.1
    max_range_m: 30
    dropout_probability: 0.02
    nlos_probability: 0.05
    nlos_bias_mean_m: 0.5
  odometry:
    present: true
    rate_hz: 20
    speed_noise_mps: 0.02
    speed_scale_factor_error: 0.01
    yaw_rate_noise_deg_s: 0.5
    yaw_rate_bias_deg_s: 0.2
groundtruth_rate_hz: 10
