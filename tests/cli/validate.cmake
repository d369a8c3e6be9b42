# tagnav validate: a valid dataset prints its summary and exits 0; a dataset with planted
# faults (tests/data/faulty_small/README.md) exits 1 and lists every fault with its line.
set(tagnav_data "${PROJECT_SOURCE_DIR}/tests/data")

tagnav_cli_test(validate.help "Usage: tagnav validate \\[OPTIONS\\] DIR" validate --help)
# Exit status 0 checked on its own (a PASS_REGULAR_EXPRESSION test ignores the exit code).
add_test(NAME cli.validate.valid_exit_code COMMAND tagnav_cli validate "${tagnav_data}/valid_small")
set_tests_properties(cli.validate.valid_exit_code PROPERTIES LABELS cli)
tagnav_cli_test(validate.valid "valid_small: OK \\(dataset format version 1\\)"
                validate "${tagnav_data}/valid_small")
tagnav_cli_test(validate.valid_summary_counts
                "imu +10 +10\\.00 +10\\.00.*rfid +6 .*tags +4 \\(4 heard in rfid\\.csv\\)\nantennas +2"
                validate "${tagnav_data}/valid_small")
tagnav_cli_test(validate.valid_rssi "rssi +dbm, valid range \\[-110, -20\\]"
                validate "${tagnav_data}/valid_small")
tagnav_cli_test(validate.valid_json
                "\"ok\": true,\n  \"errors\": \\[\\],.*\"imu\": \\{\"present\": true, \"records\": 10,"
                validate --json "${tagnav_data}/valid_small")

tagnav_cli_fail_test(validate.faulty "faulty_small: INVALID: 12 error\\(s\\)"
                     validate "${tagnav_data}/faulty_small")
tagnav_cli_fail_test(validate.faulty_json "\"ok\": false,.*\"line\": 3, \"field\": \"tag_id\""
                     validate --json "${tagnav_data}/faulty_small")
tagnav_cli_fail_test(validate.missing_dir "not a dataset directory"
                     validate "${tagnav_data}/no_such_dataset")

# One test per planted fault: the message must name file, line and field, and the exit status
# must be 1 (printed after the output, since a regex test ignores the exit code itself).
set(tagnav_faults
    "dataset.yaml:4: sensors.imu.rate: unknown key 'rate'"
    "tags.csv:5: tag_id: duplicate tag id 2 \\(first on line 3\\)"
    "rfid.csv:3: tag_id: unknown tag id 99"
    "rfid.csv:4: rssi: 12 outside the declared RSSI range \\[-110, -20\\]"
    "rfid.csv:5: antenna: antenna 3 not declared"
    "rfid.csv:7: t: time 0.5 before the previous row's 0.6 \\(line 6\\)"
    "imu.csv:3: ax: bad number '0.1.1'"
    "imu.csv:5: gy: 'nan' is not finite"
    "imu.csv:6: expected 7 fields \\(as in the header on line 1\\), found 6"
    "wheel.csv:3: speed: 300 outside the plausible range \\[-100, 100\\] m/s"
    "compass.csv:3: yaw: 90 outside the plausible range"
    "groundtruth.csv: empty file")
set(fault_index 0)
foreach(fault IN LISTS tagnav_faults)
  math(EXPR fault_index "${fault_index} + 1")
  add_test(NAME cli.validate.fault_${fault_index}
           COMMAND sh -c "\"$<TARGET_FILE:tagnav_cli>\" validate \"$1\"; echo \"exit status $?\"" sh
                   "${tagnav_data}/faulty_small")
  set_tests_properties(cli.validate.fault_${fault_index} PROPERTIES
                       PASS_REGULAR_EXPRESSION "faulty_small/${fault}.*exit status 1" LABELS cli)
endforeach()
