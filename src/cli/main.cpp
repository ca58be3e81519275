// pupilxt: the command-line front end. Each subcommand lives in its own cmd_*.cpp.
#include <cstdio>
#include <iostream>
#include <new>
#include <string>

#include "cli/commands.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/version.hpp"

namespace {

// Exit statuses (README "Errors and exit status"): 0 done, 1 `check` found a violated limit.
constexpr int kBadInput = 2;       // InputError, CLI11 parse errors
constexpr int kInternalError = 3;  // anything else: a bug
constexpr int kOutputFailed = 4;   // OutputError: a file could not be written
constexpr int kOutOfMemory = 5;    // ResourceError or std::bad_alloc
constexpr int kInterrupted = 130;  // Interrupted (the long commands report it themselves, cli/progress.hpp)

// CLI11's own messages span several lines; users (and scripts) get one.
std::string one_line_failure(const CLI::App*, const CLI::Error& error) {
  std::string message = error.what();
  for (char& c : message)
    if (c == '\n') c = ' ';
  return "pupilxt: error: " + message + " (see --help)\n";
}

// The one-line message of an error that is not a bug.
int reported(const std::exception& error, int status) {
  std::cerr << "pupilxt: error: " << error.what() << "\n";
  return status;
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
    return kBadInput;
  } catch (const pupilxt::InputError& error) {
    return reported(error, kBadInput);
  } catch (const pupilxt::OutputError& error) {
    return reported(error, kOutputFailed);
  } catch (const pupilxt::ResourceError& error) {
    return reported(error, kOutOfMemory);
  } catch (const pupilxt::Interrupted&) {
    std::cerr << "pupilxt: interrupted\n";
    return kInterrupted;
  } catch (const std::bad_alloc&) {
    std::cerr << "pupilxt: error: not enough memory (smaller sizes or fewer threads need less)\n";
    return kOutOfMemory;
  } catch (const std::exception& error) {
    std::cerr << "pupilxt: internal error: " << error.what() << "\n";
    return kInternalError;
  }
  return status.value;
}
