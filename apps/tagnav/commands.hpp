#pragma once
/// \file
/// The subcommands of the tagnav CLI, one cmd_<name>.cpp each. The CLI only parses, loads,
/// calls the library and prints; no algorithm lives in apps/.

#include <CLI/CLI.hpp>

namespace tagnav::cli {

/// Options every subcommand shares.
struct GlobalOptions {
  bool quiet = false;  ///< no progress output
  int exit_code = 0;   ///< set by a subcommand that ran but found problems (e.g. validate)
};

// One declaration per subcommand: void add_<name>_command(CLI::App& app, GlobalOptions& global);
void add_validate_command(CLI::App& app, GlobalOptions& global);
void add_simulate_command(CLI::App& app, GlobalOptions& global);
void add_calibrate_command(CLI::App& app, GlobalOptions& global);
void add_locate_command(CLI::App& app, GlobalOptions& global);
void add_demo_command(CLI::App& app, GlobalOptions& global);
void add_report_command(CLI::App& app, GlobalOptions& global);
void add_export_command(CLI::App& app, GlobalOptions& global);
void add_evaluate_command(CLI::App& app, GlobalOptions& global);
void add_reproduce_command(CLI::App& app, GlobalOptions& global);
void add_benchmark_command(CLI::App& app, GlobalOptions& global);
void add_plan_command(CLI::App& app, GlobalOptions& global);
void add_bound_command(CLI::App& app, GlobalOptions& global);

}  // namespace tagnav::cli
