# tagnav demo end to end: exits 0, its table lists every method, and the report it writes
# opens in headless Chromium without errors with every figure and series (web/check_report.mjs).
set(TAGNAV_DEMO_DIR "${CMAKE_BINARY_DIR}/demo-test")
add_test(NAME cli.demo
         COMMAND sh -c "\"$<TARGET_FILE:tagnav_cli>\" --quiet demo -o \"$1\" 2>&1; echo \"[exit $?]\""
                 sh "${TAGNAV_DEMO_DIR}")
set_tests_properties(cli.demo PROPERTIES
  PASS_REGULAR_EXPRESSION "ranging: lssvm model fitted on a simulated site survey.*tight: (image|log-distance) law fitted to the survey.*togashi.*multilateration.*rfid-ekf.*fusion-ekf.*fukf.*dr.*wrote.*survey.*configs.*\\[exit 0\\]"
  FIXTURES_SETUP demo_output LABELS "cli;demo" TIMEOUT 300)

# What the demo writes is enough to re-run a method by hand: `locate` with the demo's config
# and surveyed ranging model gives the demo's estimates byte for byte.
add_test(NAME cli.demo.rerun_with_survey
         COMMAND sh -c "\"$1\" --quiet locate \"$2/dataset\" --method fukf --config \"$2/configs/fukf.yaml\" --ranging \"$2/survey/ranging.model\" -o \"$2/fukf-rerun.csv\" && cmp \"$2/estimates/fukf.csv\" \"$2/fukf-rerun.csv\" && echo identical-estimates"
                 sh "$<TARGET_FILE:tagnav_cli>" "${TAGNAV_DEMO_DIR}")
set_tests_properties(cli.demo.rerun_with_survey PROPERTIES
  FIXTURES_REQUIRED demo_output PASS_REGULAR_EXPRESSION "identical-estimates" LABELS "cli;demo")

# tight's config carries the RSSI law the demo fitted to the survey: it too re-runs by hand.
add_test(NAME cli.demo.rerun_tight_with_survey_law
         COMMAND sh -c "\"$1\" --quiet locate \"$2/dataset\" --method tight --config \"$2/configs/tight.yaml\" --ranging \"$2/survey/ranging.model\" -o \"$2/tight-rerun.csv\" && cmp \"$2/estimates/tight.csv\" \"$2/tight-rerun.csv\" && grep -q '^image:' \"$2/configs/tight.yaml\" && echo identical-estimates"
                 sh "$<TARGET_FILE:tagnav_cli>" "${TAGNAV_DEMO_DIR}")
set_tests_properties(cli.demo.rerun_tight_with_survey_law PROPERTIES
  FIXTURES_REQUIRED demo_output PASS_REGULAR_EXPRESSION "identical-estimates" LABELS "cli;demo")

# On a scenario of S's hardware (0-255 RSSI, one antenna) the demo follows the benchmark's
# protocol: togashi ranges with the surveyed model (T eq. (1) is a dBm law) instead of refusing
# the unit and ending the demo, and a method without an estimate is listed with its reason.
add_test(NAME cli.demo.song_scenario
         COMMAND sh -c "\"$1\" --quiet demo --scenario \"$2\" -o \"$3\" 2>&1; echo \"[exit $?]\""
                 sh "$<TARGET_FILE:tagnav_cli>" "${PROJECT_SOURCE_DIR}/scenarios/song_straight_walls.yaml"
                 "${CMAKE_BINARY_DIR}/demo-song-test")
set_tests_properties(cli.demo.song_scenario PROPERTIES
  PASS_REGULAR_EXPRESSION "for the Song methods and togashi \\(T eq. \\(1\\) needs dBm\\).*tight .*no estimate .*togashi: no estimate from [0-9]+ events.*antennas_without_position.*\\[exit 0\\]"
  LABELS "cli;demo" TIMEOUT 300)

find_program(TAGNAV_CHROMIUM chromium)
find_program(TAGNAV_NODE node)
if(TAGNAV_CHROMIUM AND TAGNAV_NODE AND EXISTS "${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core")
  add_test(NAME report.chromium
           COMMAND ${TAGNAV_NODE} "${PROJECT_SOURCE_DIR}/web/check_report.mjs"
                   "${TAGNAV_DEMO_DIR}/report.html" "${TAGNAV_DEMO_DIR}/report.png"
                   togashi multilateration rfid-ekf fusion-ekf fukf dr)
  set_tests_properties(report.chromium PROPERTIES
    ENVIRONMENT "CHROMIUM=${TAGNAV_CHROMIUM}" FIXTURES_REQUIRED demo_output
    PASS_REGULAR_EXPRESSION "report OK" LABELS "report" TIMEOUT 180)
else()
  message(STATUS "chromium/node/playwright-core not found: the report browser test is not registered "
                 "(scripts/install-deps.sh --with-browser installs it)")
endif()
