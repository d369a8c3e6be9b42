# locate, report and export end to end on a simulated drive (fixture), plus bad input.
set(tagnav_data "${PROJECT_SOURCE_DIR}/tests/data")
set(drive "${CMAKE_BINARY_DIR}/cli-drive")
set(tagnav_exe "$<TARGET_FILE:tagnav_cli>")

add_test(NAME cli.locate.fixture COMMAND tagnav_cli --quiet simulate "${PROJECT_SOURCE_DIR}/scenarios/default.yaml"
                                          -o "${drive}")
set_tests_properties(cli.locate.fixture PROPERTIES FIXTURES_SETUP cli_drive LABELS cli)

function(tagnav_drive_test name regex)
  tagnav_cli_test(${name} "${regex}" ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES FIXTURES_REQUIRED cli_drive)
endfunction()

tagnav_drive_test(locate.togashi "togashi: [1-9][0-9]* estimates"
                  --quiet locate "${drive}" --method togashi -o "${drive}/togashi.csv")
tagnav_drive_test(locate.json "\"events_total\": [1-9].*\"method\": \"multilateration\""
                  --quiet locate "${drive}" --method multilateration --json -o "${drive}/ml.csv")
set_tests_properties(cli.locate.togashi PROPERTIES FIXTURES_SETUP cli_estimates)
set_tests_properties(cli.locate.json PROPERTIES FIXTURES_SETUP cli_estimates)
# -o - writes the estimates to stdout (the file's bytes), the --json summary after them.
add_test(NAME cli.locate.stdout
         COMMAND sh -c "\"$1\" --quiet locate \"$2\" --method multilateration --json -o - > \"$2/ml-stdout.txt\" && head -n \"$(wc -l < \"$2/ml.csv\")\" \"$2/ml-stdout.txt\" | cmp - \"$2/ml.csv\" && tail -n +\"$(($(wc -l < \"$2/ml.csv\") + 1))\" \"$2/ml-stdout.txt\" | grep -q '\"method\": \"multilateration\"' && echo stdout-ok"
                 sh "${tagnav_exe}" "${drive}")
set_tests_properties(cli.locate.stdout PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "stdout-ok"
                     FIXTURES_REQUIRED "cli_drive;cli_estimates")
tagnav_cli_fail_test(locate.unknown_method "unknown method 'gps' \\(known: togashi, multilateration"
                     locate "${tagnav_data}/valid_small" --method gps -o /dev/null)
tagnav_cli_fail_test(locate.missing_dataset "no-such-dir" locate /no-such-dir --method dr -o /dev/null)

# --follow: events on stdin, bad lines reported with their line number and skipped.
# dr gets no start from these five lines: the bad lines are reported, then the run says so and
# exits 1 (never 0 with 0 estimates).
add_test(NAME cli.locate.follow
         COMMAND sh -c "printf 'imu,0,0,0,9.8,0,0,0\\nbogus,1\\nwheel,0.5,nan\\nwheel,0.5,3\\nimu,0.2,0,0,9.8,0,0,0\\n' | \"$1\" locate \"$2\" --method dr --follow -o - 2>&1; echo \"[exit $?]\""
                 sh "${tagnav_exe}" "${tagnav_data}/valid_small")
set_tests_properties(cli.locate.follow PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION
  "t,x,y,z,vx,vy,yaw.*<stdin>:2: unknown sensor 'bogus'.*<stdin>:3: speed: not a finite number.*<stdin>:5: t = 0.2 goes back in time.*dr could not start: .*\\[exit 1\\]")

tagnav_drive_test(report.two_methods "wrote .*report.html \\(2 method\\(s\\)\\)"
                  report "${drive}" -e "${drive}/togashi.csv" "${drive}/ml.csv" -o "${drive}/report.html")
set_tests_properties(cli.report.two_methods PROPERTIES FIXTURES_REQUIRED "cli_drive;cli_estimates")
tagnav_cli_test(report.other_dataset "other_drive.csv: no estimate falls within the ground truth's time span"
                report "${tagnav_data}/valid_small" -e "${tagnav_data}/estimates/other_drive.csv"
                -o "${CMAKE_BINARY_DIR}/report-other.html")
tagnav_cli_test(report.empty_estimates "empty.csv: no estimates \\(no fix at all\\)"
                report "${tagnav_data}/valid_small" -e "${tagnav_data}/estimates/empty.csv"
                -o "${CMAKE_BINARY_DIR}/report-empty.html")
tagnav_cli_fail_test(report.names_mismatch "give one --name per --estimates file"
                     report "${tagnav_data}/valid_small" -e "${tagnav_data}/estimates/empty.csv" -n a b -o /dev/null)

tagnav_drive_test(export.tum "wrote .*togashi.tum \\([1-9][0-9]* poses, tum\\)"
                  export "${drive}" -e "${drive}/togashi.csv" -f tum -o "${drive}/togashi.tum")
set_tests_properties(cli.export.tum PROPERTIES FIXTURES_REQUIRED "cli_drive;cli_estimates")
tagnav_drive_test(export.groundtruth_geojson "wrote .*truth.geojson \\([1-9][0-9]* poses, geojson\\)"
                  export "${drive}" --groundtruth -f geojson --origin 35.68 139.76 40 -o "${drive}/truth.geojson")
tagnav_drive_test(export.geojson_needs_origin_fails "give one with --origin"
                  export "${drive}" --groundtruth -f geojson -o /dev/null)
set_tests_properties(cli.export.geojson_needs_origin_fails PROPERTIES PASS_REGULAR_EXPRESSION "give one with --origin.*\\[exit 1\\]")
