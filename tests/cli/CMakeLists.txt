# CLI behaviour through CTest: exit codes and messages of the real binary.
# tagnav_cli_test(NAME REGEX ARGS...) passes when the output matches REGEX (and the exit code
# is 0); tagnav_cli_fail_test(NAME REGEX ARGS...) expects a non-zero exit and a message.
# (CTest ignores the exit code when a regex decides, so the exit code is printed and matched.)
function(tagnav_cli_test name regex)
  add_test(NAME cli.${name}
           COMMAND sh -c "\"$<TARGET_FILE:tagnav_cli>\" \"$@\" 2>&1; echo \"[exit $?]\"" sh ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${regex}.*\\[exit 0\\]" LABELS cli)
endfunction()
function(tagnav_cli_fail_test name regex)
  add_test(NAME cli.${name} COMMAND tagnav_cli ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES WILL_FAIL FALSE LABELS cli)
  # A non-zero exit with the expected message: run through sh so both can be checked.
  add_test(NAME cli.${name}.message
           COMMAND sh -c "\"$<TARGET_FILE:tagnav_cli>\" \"$@\" 2>&1; test $? -ne 0" sh ${ARGN})
  set_tests_properties(cli.${name}.message PROPERTIES PASS_REGULAR_EXPRESSION "${regex}" LABELS cli)
  set_tests_properties(cli.${name} PROPERTIES WILL_FAIL TRUE)
endfunction()

tagnav_cli_test(version "tagnav [0-9]+\\.[0-9]+\\.[0-9]+" --version)
tagnav_cli_test(help "Usage: tagnav" --help)
tagnav_cli_fail_test(unknown_subcommand "" no-such-command)

# Further CLI cases live in one file per subcommand.
file(GLOB cli_case_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cmake")
foreach(case_file IN LISTS cli_case_files)
  include(${case_file})
endforeach()
