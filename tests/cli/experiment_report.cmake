# report.html of `tagnav reproduce` (report::write_experiment_outputs) in headless Chromium: a
# small sample report (tests/tools/sample_experiment_report.cpp, no simulation needed) must open
# without errors with one plotly chart per figure, every trace and every table row
# (web/check_experiment_report.mjs). Registered like report.chromium in demo.cmake.
add_executable(tagnav_sample_experiment_report
               "${PROJECT_SOURCE_DIR}/tests/tools/sample_experiment_report.cpp")
target_link_libraries(tagnav_sample_experiment_report PRIVATE tagnav::report tagnav::warnings
                                                              tagnav::sanitize)
set(TAGNAV_SAMPLE_EXPERIMENT_DIR "${CMAKE_BINARY_DIR}/sample-experiment")
add_test(NAME report.experiment.sample
         COMMAND tagnav_sample_experiment_report "${TAGNAV_SAMPLE_EXPERIMENT_DIR}")
set_tests_properties(report.experiment.sample PROPERTIES
  PASS_REGULAR_EXPRESSION "wrote [0-9]+ files" FIXTURES_SETUP sample_experiment LABELS "report")

find_program(TAGNAV_CHROMIUM chromium)
find_program(TAGNAV_NODE node)
if(TAGNAV_CHROMIUM AND TAGNAV_NODE AND EXISTS "${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core")
  add_test(NAME report.experiment.chromium
           COMMAND ${TAGNAV_NODE} "${PROJECT_SOURCE_DIR}/web/check_experiment_report.mjs"
                   "${TAGNAV_SAMPLE_EXPERIMENT_DIR}/report.html"
                   "${TAGNAV_SAMPLE_EXPERIMENT_DIR}/report.png"
                   figure:sample_fig_spacing:3 figure:sample_fig_count:1
                   table:sample_table1:3 table:sample_table2:2)
  set_tests_properties(report.experiment.chromium PROPERTIES
    ENVIRONMENT "CHROMIUM=${TAGNAV_CHROMIUM}" FIXTURES_REQUIRED sample_experiment
    PASS_REGULAR_EXPRESSION "experiment report OK" LABELS "report" TIMEOUT 180)
endif()
