# Dataset format version 2 end to end (issue 12 "done when"): a UWB-style robot (ranges.csv to
# four anchors + odometry.csv, no RFID/IMU) and a road drive with a GNSS outage (gnss.csv with
# gaps, imu/wheel/compass, rfid inside the gap) go through validate -> locate -> evaluate ->
# report with no conversion tricks. The datasets are tests/data/uwb_robot and
# tests/data/gnss_outage (`tagnav simulate tests/data/<name>_scenario.yaml -o tests/data/<name>`).
set(v2_data "${PROJECT_SOURCE_DIR}/tests/data")
set(v2_out "${CMAKE_BINARY_DIR}/cli-v2")

tagnav_cli_test(v2.validate_uwb
  "uwb_robot: OK \\(dataset format version 2\\).*ranges +1563 .*odometry +803 "
  validate "${v2_data}/uwb_robot")
tagnav_cli_test(v2.validate_gnss
  "gnss_outage: OK \\(dataset format version 2\\).*gnss +36 "
  validate "${v2_data}/gnss_outage")

# validate -> locate METHOD -> evaluate -> report in one case per dataset and method; the
# evaluate line must show a finite horizontal RMS (a number, not "-").
function(tagnav_v2_chain name dataset method)
  add_test(NAME cli.v2.chain.${name}
           COMMAND sh -c "set -e; exe=$1; data=$2; out=$3; m=$4; shift 4; mkdir -p \"$out\"
\"$exe\" --quiet locate \"$data\" --method \"$m\" -o \"$out/$m.csv\" \"$@\"
\"$exe\" evaluate \"$data\" \"$out/$m.csv\"
\"$exe\" --quiet report \"$data\" -e \"$out/$m.csv\" -o \"$out/$m.html\"
echo '[chain ok]'" sh "$<TARGET_FILE:tagnav_cli>" "${v2_data}/${dataset}" "${v2_out}/${name}"
                   ${method} ${ARGN})
  set_tests_properties(cli.v2.chain.${name} PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "horizontal +[0-9]+\\.[0-9]+ .*wrote .*${method}\\.html.*\\[chain ok\\]")
endfunction()

# The 0-255 RSSI of the GNSS drive needs the documented law of S's reader scale
# (docs/methods/fusion-ekf.md); written by CMake so the case needs no checked-in config.
file(WRITE "${CMAKE_BINARY_DIR}/cli-v2-r255.yaml" "ranging: {r1: 170, exponent: 8.5}\n")
file(WRITE "${CMAKE_BINARY_DIR}/cli-v2-tight255.yaml"
     "ranging: {r1: 170, exponent: 8.5}\nrssi_sigma: 12\n")

# UWB robot: ranges used directly (no RSSI model), odometry as the only motion input.
tagnav_v2_chain(uwb_multilateration uwb_robot multilateration)
tagnav_v2_chain(uwb_fusion_ekf uwb_robot fusion-ekf)
tagnav_v2_chain(uwb_fukf uwb_robot fukf)
tagnav_v2_chain(uwb_dr uwb_robot dr)
# GNSS outage: the fusion methods and tight start from the first GNSS fix and bridge the
# 100 m tunnel with RFID.
tagnav_v2_chain(gnss_fusion_ekf gnss_outage fusion-ekf -c "${CMAKE_BINARY_DIR}/cli-v2-r255.yaml")
tagnav_v2_chain(gnss_ukf gnss_outage ukf -c "${CMAKE_BINARY_DIR}/cli-v2-r255.yaml")
tagnav_v2_chain(gnss_tight gnss_outage tight -c "${CMAKE_BINARY_DIR}/cli-v2-tight255.yaml")
# A method without the input it needs says so and exits non-zero (never 0 with 0 estimates).
tagnav_cli_fail_test(v2.togashi_without_rfid "togashi could not start: no estimate from 2366 events"
                     --quiet locate "${v2_data}/uwb_robot" --method togashi -o "${CMAKE_BINARY_DIR}/cli-v2-togashi.csv")
tagnav_cli_fail_test(v2.tight_without_start "tight could not start: "
                     --quiet locate "${v2_data}/uwb_robot" --method tight -o "${CMAKE_BINARY_DIR}/cli-v2-tight.csv")
# Dead-reckoning drift through the GNSS gap (the 100 m tunnel, 9.5-20 s; the 2 s bridge
# outage is below the 5 s default): evaluate prints it and --json has it under gnss_gaps.
add_test(NAME cli.v2.gnss_gap_drift
         COMMAND sh -c "set -e; exe=$1; data=$2; out=$3; mkdir -p \"$out\"
\"$exe\" --quiet locate \"$data\" --method fusion-ekf -c \"$4\" -o \"$out/e.csv\"
\"$exe\" evaluate \"$data\" \"$out/e.csv\" --no-bound
\"$exe\" evaluate \"$data\" \"$out/e.csv\" --no-bound --json | grep -A1 gnss_gaps
\"$exe\" evaluate \"$data\" \"$out/e.csv\" --no-bound --gnss-gap 1"
                 sh "$<TARGET_FILE:tagnav_cli>" "${v2_data}/gnss_outage" "${v2_out}/gnss_gap"
                 "${CMAKE_BINARY_DIR}/cli-v2-r255.yaml")
set_tests_properties(cli.v2.gnss_gap_drift PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "GNSS gap 9\\.5-20\\.0 s \\(105 m, [0-9]+ epochs\\): error [0-9.]+ -> [0-9.]+ m \\(max [0-9.]+ m\\), growth -?[0-9.]+ m per 100 m.*\"gnss_gaps\": \\[\\{\"t_begin_s\": 9\\.5, \"t_end_s\": 20, \"distance_m\": 105,.*GNSS gap 2\\.5-5\\.0 s \\([0-9]+ m, [0-9]+ epochs\\).*shorter than 100 m: no growth rate.*GNSS gap 9\\.5-20\\.0 s")
tagnav_cli_fail_test(v2.gnss_gap_bad "--gnss-gap: expected a positive time"
                     evaluate "${v2_data}/gnss_outage" "${v2_data}/gnss_outage/groundtruth.csv" --gnss-gap 0)
