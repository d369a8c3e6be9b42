# tagnav demo: configuration of rfid-ekf, run with --ranging survey/ranging.model
ranging:
  max_range_m: 8
  sigma_from_model: true
