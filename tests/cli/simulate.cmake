# tagnav simulate: the demo scenario simulates and the result passes `tagnav validate`;
# bad scenario input fails with file, line and field; calibration samples are written.
set(_sim_out "${CMAKE_CURRENT_BINARY_DIR}/simulate_default")
tagnav_cli_test(simulate_default "wrote .*simulate_default: .* rfid readings"
                simulate "${PROJECT_SOURCE_DIR}/scenarios/default.yaml" -o "${_sim_out}" --seed 3 --quiet)
set_tests_properties(cli.simulate_default PROPERTIES FIXTURES_SETUP sim_default)
tagnav_cli_test(simulate_default_validates "OK \\(dataset format version 1\\)" validate "${_sim_out}")
set_tests_properties(cli.simulate_default_validates PROPERTIES FIXTURES_REQUIRED sim_default)

# Every preset, shortened runs are in the unit tests; here two of each family end to end.
foreach(_preset togashi_back_0p5 song_comprehensive_clustered multilane_lane_changes)
  set(_out "${CMAKE_CURRENT_BINARY_DIR}/simulate_${_preset}")
  tagnav_cli_test(simulate_${_preset} "\"rfid_readings\": [1-9][0-9]*"
                  simulate "${PROJECT_SOURCE_DIR}/scenarios/${_preset}.yaml" -o "${_out}" --json)
  set_tests_properties(cli.simulate_${_preset} PROPERTIES FIXTURES_SETUP sim_${_preset})
  tagnav_cli_test(simulate_${_preset}_validates "OK \\(dataset format version 1\\)" validate "${_out}")
  set_tests_properties(cli.simulate_${_preset}_validates PROPERTIES FIXTURES_REQUIRED sim_${_preset})
endforeach()

file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/bad_scenario.yaml"
     "name: bad\nroad:\n  shape: straight\n  length_m: 100\ntags:\n  layout: boundaries\n  spacing_m: -2\nmotion:\n  initial_speed_kmh: 30\n")
tagnav_cli_fail_test(simulate_bad_spacing "bad_scenario.yaml:7: tags.spacing_m: "
                     simulate "${CMAKE_CURRENT_BINARY_DIR}/bad_scenario.yaml" -o "${CMAKE_CURRENT_BINARY_DIR}/bad_out")
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/bad_scenario_key.yaml"
     "name: bad\nroad:\n  shape: straight\n  length_m: 100\n  lenght_m: 100\nmotion:\n  initial_speed_kmh: 30\n")
tagnav_cli_fail_test(simulate_unknown_key "bad_scenario_key.yaml:5: road.lenght_m: unknown key"
                     simulate "${CMAKE_CURRENT_BINARY_DIR}/bad_scenario_key.yaml" -o "${CMAKE_CURRENT_BINARY_DIR}/bad_out")
tagnav_cli_fail_test(simulate_missing_file "no_such_scenario.yaml"
                     simulate no_such_scenario.yaml -o "${CMAKE_CURRENT_BINARY_DIR}/bad_out")

tagnav_cli_test(simulate_calibration_samples "wrote .*: 54000 readings \\(180 location x tag means\\)"
                simulate --calibration-samples tunnel -o "${CMAKE_CURRENT_BINARY_DIR}/calibration_tunnel.csv"
                --means "${CMAKE_CURRENT_BINARY_DIR}/calibration_tunnel_means.csv")
tagnav_cli_fail_test(simulate_calibration_bad_channel "calibration-samples"
                     simulate --calibration-samples cave -o "${CMAKE_CURRENT_BINARY_DIR}/x.csv")
