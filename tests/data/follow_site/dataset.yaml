# The site of tests/data/valid_small for `locate --follow` tests (tests/cli/follow.cmake): its
# imu.csv is junk on purpose, since --follow must read only dataset.yaml and tags.csv.
format_version: 1
origin:
  latitude_deg: 35.681236
  longitude_deg: 139.767125
  height_m: 40
rssi:
  unit: dbm
  min: -110
  max: -20
vehicle:
  antennas:            # body frame (x forward, y left, z up) [m]; index = rfid.csv antenna
    - [1.5, 0.8, 1.2]
    - [-1.5, -0.8, 1.2]
  imu_lever_arm: [0.1, 0, 0.3]
sensors:
  imu: {rate_hz: 10, noise_sigma: 0.1}
  wheel: {rate_hz: 5, noise_sigma: 0.05}
  compass: {rate_hz: 2.5, noise_sigma: 0.01}
  rfid: {rate_hz: 1, noise_sigma: 2}
road:
  centreline:
    - [0, 0, 0]
    - [100, 0, 0.5]
  lane_widths_m: [3.5, 3.5]
  height_m: 0
provenance: "hand-written for the tagnav CLI tests"
