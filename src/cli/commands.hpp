#pragma once
// Each pupilxt subcommand registers itself on the top-level CLI11 app through one of these.
// The callbacks throw pupilxt::InputError for bad input (exit 2), pupilxt::OutputError when a file
// cannot be written (exit 4), and return the exit status (main.cpp maps the rest).
#include <CLI/CLI.hpp>

namespace pupilxt::cli {

// The exit status the chosen subcommand asks for; set by its callback.
struct ExitStatus {
  int value = 0;
};

void add_search_command(CLI::App& app, ExitStatus& status);
void add_check_command(CLI::App& app, ExitStatus& status);
void add_simulate_command(CLI::App& app, ExitStatus& status);
void add_conditions_command(CLI::App& app, ExitStatus& status);
void add_evaluate_command(CLI::App& app, ExitStatus& status);
void add_rank_command(CLI::App& app, ExitStatus& status);
void add_plot_command(CLI::App& app, ExitStatus& status);
void add_report_command(CLI::App& app, ExitStatus& status);

}  // namespace pupilxt::cli
