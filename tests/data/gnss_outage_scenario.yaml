# tests/data/gnss_outage: a GNSS-outage road dataset (dataset format v2: gnss.csv with gaps,
# imu, wheel, compass, rfid tags only inside the covered section). Regenerate
# (docs/scenarios.md, "Test datasets"):
#   tagnav simulate tests/data/gnss_outage_scenario.yaml -o tests/data/gnss_outage
name: gnss_outage
description: >-
  A 300 m two-lane road (2 x 3 m) whose stations 100-200 m are a tunnel: GNSS (2 Hz, 1.5 m
  horizontal, 3 m vertical, errors correlated over 20 s, with speed and course) has no fix
  there, and none for 2 s under a bridge at t = 3-5 s; RFID tags on both walls every 6 m inside
  the tunnel only (S's hardware profile); IMU 30 Hz, wheel speed and compass 10 Hz. 36 km/h.
seed: 1
profile: song
road:
  shape: straight
  length_m: 300
  lanes: 2
  lane_width_m: 3.0
  tunnel_height_m: 5.0
  origin: {latitude_deg: 35.681236, longitude_deg: 139.767125, height_m: 40}
tags:
  layout: walls
  spacing_m: 6
  start_station_m: 100
  end_station_m: 200
vehicle:
  length_m: 4.3
  width_m: 1.7
  antennas: centre
motion:
  start_station_m: 2
  start_lane: 0
  initial_speed_kmh: 36
sensors:
  profile: song
  imu: {rate_hz: 30}
  wheel: {rate_hz: 10}
  gnss:
    present: true
    rate_hz: 2
    noise_h_m: 1.5
    noise_v_m: 3.0
    correlation_time_s: 20
    velocity: true
    speed_noise_mps: 0.1
    course_noise_deg: 1.0
    covered:
      - {start_station_m: 100, end_station_m: 200}
    outages:
      - {start_s: 3, duration_s: 2}
groundtruth_rate_hz: 10
