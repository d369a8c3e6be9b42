# The demo drive (`tagnav demo`, `tagnav simulate scenarios/default.yaml -o DIR`):
# a two-lane road tunnel, 5 m high, with a gentle curve and a 1 % grade; tags every 2 m on
# both road edges and on the line between the lanes (T Fig. 1); a car with 8 antennas
# (T Table IV note b) and S's in-vehicle sensors (IMU 100 Hz, wheel 100 Hz, compass 10 Hz);
# the tunnel channel (ray-optical image model). About 75 s of driving with two lane changes.
name: default
description: Two-lane curved tunnel, tags on every lane boundary every 2 m, 8 antennas, two lane changes.
seed: 1
profile: togashi
road:
  shape: arc
  entry_length_m: 250
  radius_m: 400
  turn_deg: 25
  transition_length_m: 40
  exit_length_m: 200
  lanes: 2
  lane_width_m: 3.5
  gradient: 0.01
  tunnel_height_m: 5.0
tags:
  layout: boundaries
  spacing_m: 2.0
  boundaries: all
vehicle:
  length_m: 3.5
  width_m: 1.5
  antennas: corners_midsides8
motion:
  start_station_m: 5
  start_lane: 0
  initial_speed_kmh: 30
  speed:
    - {kind: accelerate, to_kmh: 40, duration_s: 8}
    - {kind: constant, duration_s: 40}
    - {kind: decelerate, to_kmh: 30, duration_s: 8}
  lane_changes:
    - {start_station_m: 120, to_lane: 1, duration_s: 4}
    - {start_station_m: 480, to_lane: 0, duration_s: 5}
channel:
  propagation: image
sensors:
  profile: song
