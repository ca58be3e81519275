// pupilxt: the command-line front end. Each subcommand lives in its own cmd_*.cpp.
#include <cstdio>
#include <iostream>
#include <string>

#include "cli/commands.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/version.hpp"

namespace {

// CLI11's own messages span several lines; users (and scripts) get one.
std::string one_line_failure(const CLI::App*, const CLI::Error& error) {
  std::string message = error.what();
  for (char& c : message)
    if (c == '\n') c = ' ';
  return "pupilxt: error: " + message + " (see --help)\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pupilxt: layouts and crosstalk for image-plane beam combiners"};
  app.set_version_flag("--version", std::string("pupilxt ") + pupilxt::kVersion);
  app.require_subcommand(1);
  app.failure_message(one_line_failure);

  pupilxt::cli::ExitStatus status;
  pupilxt::cli::add_search_command(app, status);
  pupilxt::cli::add_check_command(app, status);
  pupilxt::cli::add_simulate_command(app, status);
  pupilxt::cli::add_conditions_command(app, status);
  pupilxt::cli::add_evaluate_command(app, status);
  pupilxt::cli::add_rank_command(app, status);
  pupilxt::cli::add_plot_command(app, status);
  pupilxt::cli::add_report_command(app, status);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForVersion& version) {
    return app.exit(version);
  } catch (const CLI::ParseError& error) {
    app.exit(error);
    return 2;
  } catch (const pupilxt::InputError& error) {
    std::cerr << "pupilxt: error: " << error.what() << "\n";
    return 2;
  } catch (const std::exception& error) {
    std::cerr << "pupilxt: internal error: " << error.what() << "\n";
    return 3;
  }
  return status.value;
}
