# tagnav bound: a Togashi preset bounds in well under a few seconds and writes the CSV; a
# dataset directory (with ground truth) is bounded with the documented defaults; bad input
# fails with file, line and field.
set(_bound_csv "${CMAKE_CURRENT_BINARY_DIR}/bound_togashi_main_0p5.csv")
tagnav_cli_test(bound_togashi_main_0p5 "\"filtering\": \\{\"rms_along_m\": [0-9.e-]+, \"rms_cross_m\": [0-9.e-]+"
                bound "${PROJECT_SOURCE_DIR}/scenarios/togashi_main_0p5.yaml" -o "${_bound_csv}" --json --quiet)
set_tests_properties(cli.bound_togashi_main_0p5 PROPERTIES TIMEOUT 30)
tagnav_cli_test(bound_song_window "smoothing +[0-9.]+ +[0-9.]+ +[0-9.]+"
                bound "${PROJECT_SOURCE_DIR}/scenarios/song_straight_walls.yaml" --window 3 27 --seed 2)
set(_bound_dataset "${CMAKE_CURRENT_BINARY_DIR}/bound_dataset")
tagnav_cli_test(bound_dataset_setup "wrote" simulate "${PROJECT_SOURCE_DIR}/scenarios/togashi_back_2.yaml"
                -o "${_bound_dataset}" --quiet)
set_tests_properties(cli.bound_dataset_setup PROPERTIES FIXTURES_SETUP bound_dataset)
tagnav_cli_test(bound_dataset "dataset defaults" bound "${_bound_dataset}")
set_tests_properties(cli.bound_dataset PROPERTIES FIXTURES_REQUIRED bound_dataset)
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/bad_bound_config.yaml" "channel:\n  shadowing_sigma_db: -1\n")
tagnav_cli_fail_test(bound_bad_config "bad_bound_config.yaml:.*channel.shadowing_sigma_db|shadowing_sigma_db"
                     bound "${PROJECT_SOURCE_DIR}/scenarios/togashi_main_0p5.yaml"
                     --config "${CMAKE_CURRENT_BINARY_DIR}/bad_bound_config.yaml")
tagnav_cli_fail_test(bound_seed_on_dataset "--seed only applies to a scenario" bound "${PROJECT_SOURCE_DIR}/tests" --seed 2)
