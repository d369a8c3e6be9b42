// tagnav: command-line front end of libtagnav. Exit codes: 0 success, 1 bad input or a failed
// check (one line on stderr naming file, line and field), 2 usage error, 3 internal error.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "commands.hpp"
#include "tagnav/core/error.hpp"

namespace {

// glibc's allocator serves a block above its mmap threshold (128 KB at first, raised as such
// blocks are freed) from fresh pages and gives a freed heap top back above its trim threshold.
// The LS-SVM search allocates and frees several 200 x 200 matrices per candidate (~600
// candidate solves in one `tagnav calibrate` with its 5-fold check): each came back as fresh
// pages, 0.6-0.9 s of page faults in a 1.6-2.2 s calibrate of N = 5,000 readings. Fixed
// thresholds keep freed memory in the process for the next allocation: the same calibrate in
// 0.4-0.5 s (docs/performance.md "Session 14"). A command-line process; the library does not
// touch the allocator.
void keep_freed_memory() {
#if defined(__GLIBC__)
  constexpr int kMmapThresholdBytes = 32 << 20;  // glibc's largest allowed value
  constexpr int kTrimThresholdBytes = 256 << 20;
  mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes);
  mallopt(M_TRIM_THRESHOLD, kTrimThresholdBytes);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();
  CLI::App app{
      "tagnav - lane-level vehicle positioning from roadside RFID tags and in-vehicle sensors\n"
      "(IMU, wheel speed, compass) where GPS fails. Implements Togashi et al. (multi-antenna\n"
      "pair-wise dynamic weighting) and Song et al. (LS-SVM ranging, EKF, federated UKF).",
      "tagnav"};
  app.set_version_flag("--version", std::string("tagnav ") + TAGNAV_VERSION);
  app.require_subcommand(1);
  tagnav::cli::GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "No progress output on stderr");

  // One line per subcommand (apps/tagnav/cmd_<name>.cpp).
  tagnav::cli::add_validate_command(app, global);
  tagnav::cli::add_simulate_command(app, global);
  tagnav::cli::add_calibrate_command(app, global);
  tagnav::cli::add_locate_command(app, global);
  tagnav::cli::add_demo_command(app, global);
  tagnav::cli::add_report_command(app, global);
  tagnav::cli::add_export_command(app, global);
  tagnav::cli::add_evaluate_command(app, global);
  tagnav::cli::add_reproduce_command(app, global);
  tagnav::cli::add_benchmark_command(app, global);
  tagnav::cli::add_plan_command(app, global);
  tagnav::cli::add_bound_command(app, global);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const tagnav::Error& e) {
    const auto& issues = e.issues();
    for (const auto& issue : issues) std::cerr << "tagnav: error: " << issue.to_string() << '\n';
    return 1;
  } catch (const tagnav::InternalError& e) {
    std::cerr << "tagnav: " << e.what() << " (please report this)\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "tagnav: error: " << e.what() << '\n';
    return 1;
  }
  return global.exit_code;
}
