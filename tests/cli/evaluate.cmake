# tagnav evaluate: metrics of hand-made estimates against tests/data/valid_small's truth
# (t = 0 .. 2.7 s at y = 1.75, 5 m/s east). Errors 0.5, 0 and 1 m at t = 0.3, 0.6, 0.9 s:
# RMS sqrt(1.25 / 3) = 0.645, mean 0.5, median 0.5, max 1.
set(tagnav_data "${PROJECT_SOURCE_DIR}/tests/data")
set(evaluate_dir "${CMAKE_CURRENT_BINARY_DIR}/evaluate")
file(WRITE "${evaluate_dir}/good.csv"
     "t,x,y,z,vx,vy,yaw,cov_xx,cov_xy,cov_yy,lane,lane_prob,signals_used\n"
     "0.3,1.5,2.25,0,,,,,,,,,3\n"
     "0.6,3.0,1.75,0,,,,,,,,,3\n"
     "0.9,4.5,0.75,0,,,,,,,,,3\n")
file(WRITE "${evaluate_dir}/bad.csv"
     "t,x,y\n"
     "0.3,1.5,2.15\n"
     "0.6,3.0,north\n")

tagnav_cli_test(evaluate.help "Usage: tagnav evaluate \\[OPTIONS\\] DIR ESTIMATES" evaluate --help)
add_test(NAME cli.evaluate.exit_code COMMAND tagnav_cli evaluate "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
set_tests_properties(cli.evaluate.exit_code PROPERTIES LABELS cli)
tagnav_cli_test(evaluate.text "horizontal +0\\.645 +0\\.500 +0\\.500 +0\\.950 +1\\.000 +m +\\(n = 3\\)"
                evaluate "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
# Lanes from the positions: y = 2.25 and 1.75 are lane 1 (as the truth), 0.75 too.
tagnav_cli_test(evaluate.lanes "lane recognition: 100\\.0 % of 3 epochs"
                evaluate "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
tagnav_cli_test(evaluate.json "\"epochs_scored\": 3,.*\"horizontal_m\": \\{\"count\": 3, \"rms\": 0\\.645[0-9]*, \"mean\": 0\\.5, \"median\": 0\\.5"
                evaluate --json "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
tagnav_cli_test(evaluate.exclude_ends "\"horizontal_m\": \\{\"count\": 1, \"rms\": 0,"
                evaluate --json --exclude-ends "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
tagnav_cli_test(evaluate.window "\"horizontal_m\": \\{\"count\": 2, \"rms\": 0\\.7071"
                evaluate --json --window 0.5 1.0 "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
# --max-gap (issue 12): the truth samples are 0.3 s apart, so a 0.2 s limit leaves no epoch
# scorable and 0.5 s keeps all three; a non-positive limit is refused.
tagnav_cli_test(evaluate.max_gap_below_the_truth_interval "\"epochs_scored\": 0,\n *\"outside_truth\": 3"
                evaluate --json --max-gap 0.2 "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
tagnav_cli_test(evaluate.max_gap_above_the_truth_interval "\"epochs_scored\": 3,"
                evaluate --json --max-gap 0.5 "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
tagnav_cli_fail_test(evaluate.max_gap_not_positive "--max-gap: expected a positive time"
                     evaluate --max-gap 0 "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
tagnav_cli_fail_test(evaluate.bad_estimates "bad\\.csv:3: y: expected a number, got 'north'"
                     evaluate "${tagnav_data}/valid_small" "${evaluate_dir}/bad.csv")
tagnav_cli_fail_test(evaluate.missing_estimates "nowhere\\.csv: cannot open estimates file"
                     evaluate "${tagnav_data}/valid_small" "${evaluate_dir}/nowhere.csv")
tagnav_cli_fail_test(evaluate.reversed_window "--window: expected T0 <= T1"
                     evaluate --window 2 1 "${tagnav_data}/valid_small" "${evaluate_dir}/good.csv")
