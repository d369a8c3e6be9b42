# Written by hand (not by make_presets.py). Issue 14's dead-reckoning target: biases learnt
# from GNSS on 1.5 km of open road, then a 600 m covered section without GNSS or tags.
# Measure: tagnav simulate scenarios/gnss_outage_dr.yaml --seed S -o D;
#   tagnav locate D -m METHOD -o E; tagnav evaluate D E   (its "GNSS gap" line)
name: gnss_outage_dr
description: >-
  Dead reckoning through a GNSS outage: a two-lane road (2 x 3.5 m) with a 90 degree curve,
  GNSS at 1 Hz (1.5 m, errors correlated over 20 s, with speed and course) except on stations
  1500-2100 m (covered: no GNSS and no tags anywhere), 60 km/h. Sensor errors as issue 14
  states them: compass bias 7 degrees, gyro turn-on bias sigma 0.573 deg/s (0.01 rad/s),
  wheel speed scale +0.5 %. No RFID reader.
seed: 1
profile: togashi
road:
  shape: arc
  entry_length_m: 700
  radius_m: 400
  turn_deg: 90
  transition_length_m: 60
  exit_length_m: 1300
  lanes: 2
  lane_width_m: 3.5
  tunnel_height_m: 5.0
  origin: {latitude_deg: 35.681236, longitude_deg: 139.767125, height_m: 40}
vehicle:
  length_m: 4.3
  width_m: 1.7
  antennas: centre
motion:
  start_station_m: 5
  start_lane: 0
  initial_speed_kmh: 60
channel:
  present: false
  unit: dbm
sensors:
  profile: song
  imu: {rate_hz: 100, gyro_bias_deg_s: 0.573}
  wheel: {rate_hz: 100, scale_factor_error: 0.005}
  compass: {rate_hz: 10, bias_deg: 7}
  gnss:
    present: true
    rate_hz: 1
    noise_h_m: 1.5
    noise_v_m: 3.0
    correlation_time_s: 20
    velocity: true
    speed_noise_mps: 0.1
    course_noise_deg: 1.0
    covered:
      - {start_station_m: 1500, end_station_m: 2100}
groundtruth_rate_hz: 10
