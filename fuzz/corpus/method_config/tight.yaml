# tagnav demo: configuration of tight, run with --ranging survey/ranging.model
ranging:
  r1: -69.791843416071544
  exponent: 2
image:
  frequency_mhz: 312
  wall_reflection: -0.64569654684345446
  floor_reflection: -0.49420204528461137
  ceiling_reflection: -0.5573312389610211
  max_order: 3
  width_m: 7
  height_m: 5
  units_per_db: 1
rssi_sigma: 3.1260104686136168
start:
  station_step_m: 0.5
  lateral_step_m: 0.875
  max_hypotheses: 20000
imu_timeout_s: 5
lock:
  max_gated: 3
