# locate --follow on junk and hostile live input (issue 15, docs/reliability.md): every event
# passes the limits `validate` applies to files; refused lines are counted, never fatal.
set(follow_site "${PROJECT_SOURCE_DIR}/tests/data/follow_site")
set(follow_exe "$<TARGET_FILE:tagnav_cli>")

# tagnav_follow_test(NAME INPUT_SHELL REGEX [locate options...]): INPUT_SHELL is a shell
# command whose stdout is the live input; REGEX must match stdout+stderr. The short inputs
# give dr no start (no initial state, no RFID fix), so the run must end with dr's "could not
# start" message and exit code 1 (issue 12: never 0 with 0 estimates) after handling every
# line as REGEX says.
function(tagnav_follow_test name input regex)
  add_test(NAME cli.follow.${name}
           COMMAND sh -c "exe=$1; site=$2; shift 2; { ${input}; } | \"$exe\" locate \"$site\" --method dr --follow -o - \"$@\" 2>&1; echo \"[exit $?]\""
                   sh "${follow_exe}" "${follow_site}" ${ARGN})
  set_tests_properties(cli.follow.${name} PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "${regex}.*dr could not start: .*\\[exit 1\\]")
endfunction()

# "Why" 1: an accelerometer value of 1e6, a gyro of 1e300, RSSI above the declared range and
# a compass yaw of 100 rad are refused with the file limits' message and counted.
tagnav_follow_test(limits
  "printf 'imu,0,0,0,9.8,0,0,0\\nimu,0.1,1e6,0,9.8,0,0,0\\nimu,0.2,0,0,9.8,1e300,0,0\\nrfid,0.3,0,1,50\\ncompass,0.4,100\\nwheel,0.5,3\\n'"
  "<stdin>:2: ax: 1e\\+06 outside the plausible range \\[-160, 160\\] m/s\\^2.*<stdin>:3: gx: 1e\\+300 outside the plausible range.*<stdin>:4: rssi: 50 outside the declared RSSI range.*<stdin>:5: yaw: 100 outside the plausible range.*ax outside the plausible range.*gx outside the plausible range.*rssi outside the declared RSSI range.*yaw outside the plausible range")
# "Why" 2: one future timestamp is refused, not adopted: later events are still used.
tagnav_follow_test(time_jump
  "printf 'compass,0,0\\nwheel,0.1,8\\nwheel,9000000000,8.0\\nimu,0.2,0,0,9.8,0,0,0\\nwheel,0.3,8\\n'"
  "<stdin>:3: t = 9e\\+09 jumps .* ahead of the last event.*\"before initialisation\": 4.*\"time jump beyond --max-time-jump\": 1"
  --json)
tagnav_follow_test(time_jump_option
  "printf 'compass,0,0\\nwheel,0.5,8\\nwheel,3.5,8\\n'"
  "<stdin>:3: t = 3.5 jumps 3 s ahead .*at most --max-time-jump 2 s"
  --max-time-jump 2)
tagnav_cli_fail_test(follow.time_jump_bad "--max-time-jump: must be a finite number of seconds > 0"
                     locate "${follow_site}" --method dr --follow --max-time-jump 0 -o /dev/null)
# "Why" 5: a 300 kB line is skipped with its echo cut to 64 characters + "...".
tagnav_follow_test(long_line
  "head -c 300000 /dev/zero | tr '\\0' x; printf '\\nwheel,0.1,8\\n'"
  "<stdin>:1: line of 300000 bytes longer than 1024 \\('x{64}\\.\\.\\.'; line skipped\\).*line too long")
# "Why" 6: a cut last line (no final newline) is refused, not parsed as a shorter number.
tagnav_follow_test(cut_last_line
  "printf 'compass,0,0\\nwheel,0.1,8\\nwheel,0.2,8.3'"
  "<stdin>:3: input ends without a newline.*cut line at end of input")
# "Why" 6: --follow reads only dataset.yaml and tags.csv: the site directory's imu.csv is
# junk (a sensor file there would fail read_dataset) and the run still works.
tagnav_follow_test(site_only
  "printf 'compass,0,0\\nwheel,0.1,8\\n'" "dr: 0 estimates")
# "Why" 6: --json with --follow prints the summary to stdout (stderr discarded here).
add_test(NAME cli.follow.json_stdout
         COMMAND sh -c "printf 'compass,0,0\\nwheel,0.1,8\\n' | \"$1\" locate \"$2\" --method dr --follow --json -o \"$3\" 2>/dev/null; echo \"[exit $?]\""
                 sh "${follow_exe}" "${follow_site}" "${CMAKE_BINARY_DIR}/follow-json.csv")
set_tests_properties(cli.follow.json_stdout PROPERTIES LABELS cli
                     PASS_REGULAR_EXPRESSION "\"method\": \"dr\".*\\[exit 1\\]")

# Every method is on the one event pipeline (issue 12): the demo's drive fed as a live stream
# (its CSVs merged into --follow lines in io::EventStream order: by time, ties imu < wheel <
# compass < rfid, each file's own order kept) gives the demo's batch estimates byte for byte,
# for togashi and for tight with the demo's survey-fitted law; the summary counts every row
# written (the live loop counts its estimates instead of keeping them: memory O(1) in time).
foreach(method togashi tight)
  add_test(NAME cli.follow.equals_batch_${method}
           COMMAND sh -c "d=$2; m=$3; opts=''; if [ \"$m\" = tight ]; then opts=\"--config $d/configs/tight.yaml --ranging $d/survey/ranging.model\"; fi; for k in imu wheel compass rfid; do tail -n +2 \"$d/dataset/$k.csv\" | sed \"s/^/$k,/\"; done | sort -s -t, -k2,2g | \"$1\" --quiet locate \"$d/dataset\" --method $m $opts --follow --json -o \"$d/$m-follow.csv\" > \"$d/$m-follow.json\" && cmp \"$d/estimates/$m.csv\" \"$d/$m-follow.csv\" && n=$(($(wc -l < \"$d/$m-follow.csv\") - 1)) && grep -q \"\\\"estimates\\\": $n,\" \"$d/$m-follow.json\" && echo stream-equals-batch"
                   sh "${follow_exe}" "${CMAKE_BINARY_DIR}/demo-test" "${method}")
  set_tests_properties(cli.follow.equals_batch_${method} PROPERTIES
    FIXTURES_REQUIRED demo_output PASS_REGULAR_EXPRESSION "stream-equals-batch" LABELS "cli;demo")
endforeach()

# GNSS fixes in WGS-84 on the live stream (issue 12): `gnss_wgs84,t,lat,lon,h,...` lines are
# converted about DIR's origin by the code that reads gnss.csv's lat,lon,h columns, so the GNSS
# drive with a WGS-84 gnss.csv (tests/data/gnss_outage_wgs84_gnss.csv: the ENU fixes of
# gnss_outage through geo::LocalFrame::to_geodetic, shortest round-trip text) gives the same
# fusion-ekf estimates batch and followed, byte for byte.
add_test(NAME cli.follow.gnss_wgs84_equals_batch
         COMMAND sh -c "d=$2/follow-wgs84; rm -rf \"$d\" && cp -r \"$3/gnss_outage\" \"$d\" && cp \"$3/gnss_outage_wgs84_gnss.csv\" \"$d/gnss.csv\" && \"$1\" --quiet locate \"$d\" --method fusion-ekf -c \"$2/cli-v2-r255.yaml\" -o \"$d/batch.csv\" && for k in imu wheel compass gnss rfid; do w=$k; if [ $k = gnss ]; then w=gnss_wgs84; fi; tail -n +2 \"$d/$k.csv\" | sed \"s/^/$w,/\"; done | sort -s -t, -k2,2g | \"$1\" --quiet locate \"$d\" --method fusion-ekf -c \"$2/cli-v2-r255.yaml\" --follow --json -o \"$d/follow.csv\" > \"$d/follow.json\" && ! grep -q 'malformed line' \"$d/follow.json\" && cmp \"$d/batch.csv\" \"$d/follow.csv\" && echo stream-equals-batch"
                 sh "${follow_exe}" "${CMAKE_BINARY_DIR}" "${PROJECT_SOURCE_DIR}/tests/data")
set_tests_properties(cli.follow.gnss_wgs84_equals_batch PROPERTIES LABELS cli
                     PASS_REGULAR_EXPRESSION "stream-equals-batch")
# Without an origin in DIR (uwb_robot has none) a gnss_wgs84 line is refused with the reason,
# counted as a malformed line; the ENU gnss line after it is used (dr starts from it).
add_test(NAME cli.follow.gnss_wgs84_needs_origin
         COMMAND sh -c "printf 'gnss_wgs84,0,35.68,139.76,,1.5,,,\\ngnss,0.5,1,2,,1.5,,,\\n' | \"$1\" locate \"$2\" --method dr --follow -o - --json 2>&1; echo \"[exit $?]\""
                 sh "${follow_exe}" "${PROJECT_SOURCE_DIR}/tests/data/uwb_robot")
set_tests_properties(cli.follow.gnss_wgs84_needs_origin PROPERTIES LABELS cli
                     PASS_REGULAR_EXPRESSION "<stdin>:1: gnss_wgs84 needs the dataset's geodetic origin \\(dataset.yaml `origin:`\\).*\\(this dataset has no origin\\) \\(line skipped\\).*\"events_used\": 1.*\"malformed line\": 1")
