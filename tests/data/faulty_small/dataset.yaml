format_version: 1
sensors:
  imu:
    rate: 100
vehicle:
  antennas:
    - [1.5, 0.8, 1.2]
    - [-1.5, -0.8, 1.2]
rssi: {unit: dbm, min: -110, max: -20}
