# tagnav plan file (docs/planning.md): a 1 km open two-lane road at 50 km/h, T's hardware.
# tagnav plan scenarios/plans/road_1km_two_lanes.yaml --target-lateral-p95 0.5 -o plan_road
road:
  shape: straight
  length_m: 1000
  lanes: 2
  lane_width_m: 3.5
profile: togashi
speed_kmh: 50
segment_m: 200
seed: 1
sweep:
  spacing_m: [0.5, 1, 2, 5, 10, 20]
  layouts: [edges, lane_boundaries, walls, clustered]
  antennas: [1, 2, 4, 8]
  tx_interval_s: [1, 3]
cost:            # T §VI's values (the defaults)
  tag_usd: 25
  battery_usd: 1
  battery_life_years: 1
  tag_lifetime_years: 5
  horizon_years: 5
