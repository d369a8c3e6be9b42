# tagnav calibrate: fits, statistics, JSON, curve file and bad-input messages.
set(ranging_data "${PROJECT_SOURCE_DIR}/tests/data/ranging")
set(ranging_out "${CMAKE_CURRENT_BINARY_DIR}/calibrate")
file(MAKE_DIRECTORY "${ranging_out}")

tagnav_cli_test(calibrate.lssvm
  "model lssvm \\(lssvm\\) fitted to 45 samples.*gamma .*5-fold cross-validation.*test samples \\(.*lab_test.csv\\)"
  calibrate "${ranging_data}/lab_samples.csv" --model lssvm -o "${ranging_out}/lssvm.txt"
  --test "${ranging_data}/lab_test.csv")
tagnav_cli_test(calibrate.log_distance_json
  "\"model\": \"log-distance\".*\"cross_validation\": {\"folds\": 3.*\"test\": {\"file\""
  calibrate "${ranging_data}/lab_samples.csv" --model log-distance --folds 3 --json
  -o "${ranging_out}/log.txt" --test "${ranging_data}/lab_test.csv")
tagnav_cli_test(calibrate.free_space_fixed_r1
  "model free-space \\(free-space\\).*RSSI residual"
  calibrate "${ranging_data}/lab_samples.csv" --model free-space --r1 150 --folds 0
  -o "${ranging_out}/fs.txt")
tagnav_cli_test(calibrate.fixed_size
  "lssvm-fixed-size.*kernel centres"
  calibrate "${ranging_data}/tunnel_samples.csv" --model lssvm --prototypes 20 --folds 2
  -o "${ranging_out}/fixed.txt")

# --curve writes a plot-ready CSV; a second test reads it back (fixture ordering).
tagnav_cli_test(calibrate.curve "wrote .*lssvm_curve.txt, .*curve.csv"
  calibrate "${ranging_data}/tunnel_samples.csv" --folds 0 -o "${ranging_out}/lssvm_curve.txt"
  --curve "${ranging_out}/curve.csv")
set_tests_properties(cli.calibrate.curve PROPERTIES FIXTURES_SETUP calibrate_curve)
add_test(NAME cli.calibrate.curve_file COMMAND ${CMAKE_COMMAND} -E cat "${ranging_out}/curve.csv")
set_tests_properties(cli.calibrate.curve_file PROPERTIES FIXTURES_REQUIRED calibrate_curve
  PASS_REGULAR_EXPRESSION "rssi,distance,sigma,in_range\n[-0-9.e+]+,[0-9.e+-]+,[0-9.e+-]+,0\n"
  LABELS cli)

tagnav_cli_fail_test(calibrate.nan "bad_nan.csv:3: rssi: not a finite number"
  calibrate "${ranging_data}/bad_nan.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.negative_distance "bad_negative.csv:3: distance: distance must be > 0 m and <= 1000 m"
  calibrate "${ranging_data}/bad_negative.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.too_few "need at least 3 samples to fit a ranging model, found 2"
  calibrate "${ranging_data}/bad_two.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.same_rssi "rssi: all 3 samples have the same RSSI"
  calibrate "${ranging_data}/bad_same_rssi.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.bad_header "bad_header.csv:1: dist: unknown column"
  calibrate "${ranging_data}/bad_header.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.missing_file "no_such.csv: cannot open sample file"
  calibrate "${ranging_data}/no_such.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.unknown_model "--model: svm not in"
  calibrate "${ranging_data}/lab_samples.csv" --model svm -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.one_fold "--folds: must be 0 \\(none\\) or >= 2"
  calibrate "${ranging_data}/lab_samples.csv" --folds 1 -o "${ranging_out}/x.txt")
# Distance 0 is refused the same way by both model families (issue 15 "Why" 7), at file:line.
tagnav_cli_fail_test(calibrate.log_needs_positive_distance "zero_distance.csv:2: distance: distance must be > 0 m"
  calibrate "${ranging_data}/zero_distance.csv" --model log-distance -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.lssvm_zero_distance "zero_distance.csv:2: distance: distance must be > 0 m"
  calibrate "${ranging_data}/zero_distance.csv" --model lssvm -o "${ranging_out}/x.txt")

# Issue 15 "Why" 7: calibration input a user's spreadsheet produces.
tagnav_cli_test(calibrate.plus_sign "model log-distance .*fitted to 4 samples"
  calibrate "${ranging_data}/plus_sign.csv" --model log-distance --folds 0 -o "${ranging_out}/plus.txt")
tagnav_cli_test(calibrate.utf8_bom "model log-distance .*fitted to 4 samples"
  calibrate "${ranging_data}/bom.csv" --model log-distance --folds 0 -o "${ranging_out}/bom.txt")
tagnav_cli_fail_test(calibrate.huge_number "huge_number.csv:3: rssi: '1e400' is out of range for a double"
  calibrate "${ranging_data}/huge_number.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.one_distance "one_distance.csv:2: distance: all 4 samples are at the same distance"
  calibrate "${ranging_data}/one_distance.csv" -o "${ranging_out}/x.txt")
tagnav_cli_fail_test(calibrate.far_distance "far_distance.csv:4: distance: distance must be > 0 m and <= 1000 m, found 1e\\+09"
  calibrate "${ranging_data}/far_distance.csv" -o "${ranging_out}/x.txt")
tagnav_cli_test(calibrate.exact_max_switch "using the fixed-size \\(Nystrom\\) LS-SVM: 45 samples exceed --exact-max 40.*lssvm-fixed-size"
  calibrate "${ranging_data}/lab_samples.csv" --exact-max 40 --folds 0 -o "${ranging_out}/switch.txt")

# --survey: tight's RSSI law from a survey drive (the simulated demo drive of the cli_drive
# fixture, tests/cli/locate_report.cmake), written as a tight config that `locate` takes.
tagnav_cli_test(calibrate.survey_image
  "image law: r1 -[67][0-9.]+, wall -0\\.[0-9]+.*chosen: image law: image residual RMS.*wrote .*tight_law.yaml"
  calibrate --survey "${CMAKE_BINARY_DIR}/cli-drive" --frequency-mhz 312
  -o "${ranging_out}/tight_law.yaml")
set_tests_properties(cli.calibrate.survey_image PROPERTIES FIXTURES_REQUIRED cli_drive
  FIXTURES_SETUP calibrate_tight_law)
tagnav_cli_test(calibrate.survey_law_locates "tight: [1-9][0-9]* estimates"
  --quiet locate "${CMAKE_BINARY_DIR}/cli-drive" --method tight
  --config "${ranging_out}/tight_law.yaml" -o "${ranging_out}/tight_law_estimates.csv")
set_tests_properties(cli.calibrate.survey_law_locates PROPERTIES
  FIXTURES_REQUIRED "cli_drive;calibrate_tight_law")
tagnav_cli_test(calibrate.survey_json
  "\"law\": \"log-distance\".*\"pairs\": [1-9][0-9]*.*\"log_distance\": {\"r1\": -[0-9.]+, \"exponent\""
  calibrate --survey "${CMAKE_BINARY_DIR}/cli-drive" --model log-distance --json
  -o "${ranging_out}/tight_distance_law.yaml")
set_tests_properties(cli.calibrate.survey_json PROPERTIES FIXTURES_REQUIRED cli_drive)
# A drive without its reference trajectory: valid_small less groundtruth.csv.
file(COPY "${PROJECT_SOURCE_DIR}/tests/data/valid_small/" DESTINATION "${ranging_out}/no_truth"
     PATTERN "groundtruth.csv" EXCLUDE)
tagnav_cli_fail_test(calibrate.survey_without_truth
  "no_truth/groundtruth.csv: groundtruth: a survey needs its reference trajectory"
  calibrate --survey "${ranging_out}/no_truth" -o "${ranging_out}/x.yaml")
tagnav_cli_fail_test(calibrate.survey_too_few_pairs
  "valid_small/rfid.csv: rfid: 6 of 6 readings pair with the reference trajectory.*at least 50"
  calibrate --survey "${PROJECT_SOURCE_DIR}/tests/data/valid_small" -o "${ranging_out}/x.yaml")
tagnav_cli_fail_test(calibrate.survey_without_readings
  "uwb_robot/rfid.csv: rfid: a survey needs RSSI readings"
  calibrate --survey "${PROJECT_SOURCE_DIR}/tests/data/uwb_robot" -o "${ranging_out}/x.yaml")
tagnav_cli_fail_test(calibrate.survey_image_needs_carrier
  "--frequency-mhz: --model image needs the reader's carrier"
  calibrate --survey "${PROJECT_SOURCE_DIR}/tests/data/valid_small" --model image
  -o "${ranging_out}/x.yaml")
tagnav_cli_fail_test(calibrate.samples_or_survey "give either a samples CSV or --survey DIR"
  calibrate "${ranging_data}/lab_samples.csv" --survey "${PROJECT_SOURCE_DIR}/tests/data/valid_small"
  -o "${ranging_out}/x.yaml")
