# tagnav demo end to end: exits 0, its table lists every method, and the report it writes
# opens in headless Chromium without errors with every figure and series (web/check_report.mjs).
set(TAGNAV_DEMO_DIR "${CMAKE_BINARY_DIR}/demo-test")
add_test(NAME cli.demo
         COMMAND sh -c "\"$<TARGET_FILE:tagnav_cli>\" --quiet demo -o \"$1\" 2>&1; echo \"[exit $?]\""
                 sh "${TAGNAV_DEMO_DIR}")
set_tests_properties(cli.demo PROPERTIES
  PASS_REGULAR_EXPRESSION "togashi.*multilateration.*rfid-ekf.*fusion-ekf.*fukf.*dr.*wrote.*\\[exit 0\\]"
  FIXTURES_SETUP demo_output LABELS "cli;demo" TIMEOUT 300)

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
