# tagnav plan file (docs/planning.md): a 1 km two-lane road tunnel (6 m wide, 5 m high) at
# 50 km/h, S's tunnel channel and sensors.
# tagnav plan scenarios/plans/tunnel_1km.yaml --target-lateral-p95 0.5 -o plan_tunnel
road:
  shape: straight
  length_m: 1000
  lanes: 2
  lane_width_m: 3.0
  tunnel_height_m: 5.0
profile: song
speed_kmh: 50
segment_m: 200
seed: 1
sweep:
  spacing_m: [1, 2, 6, 10, 30]
  layouts: [edges, lane_boundaries, walls, clustered]
  antennas: [1, 2, 4, 8]
  tx_interval_s: [1, 3]
