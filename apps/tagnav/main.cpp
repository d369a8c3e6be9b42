// tagnav: command-line front end of libtagnav. Exit codes: 0 success, 1 bad input or a failed
// check (one line on stderr naming file, line and field), 2 usage error, 3 internal error.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "commands.hpp"
#include "tagnav/core/error.hpp"

int main(int argc, char** argv) {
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
