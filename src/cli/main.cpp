// pupilxt: the command-line front end. Each subcommand lives in its own cmd_*.cpp.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <new>
#include <string>
#include <thread>

#include "cli/commands.hpp"
#include "cli/field_flags.hpp"
#include "pupilxt/cluster.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/version.hpp"

namespace {

// Exit statuses (README "Errors and exit status"): 0 done, 1 `check` found a violated limit.
constexpr int kBadInput = 2;       // InputError, CLI11 parse errors
constexpr int kInternalError = 3;  // anything else: a bug
constexpr int kOutputFailed = 4;   // OutputError: a file could not be written
constexpr int kOutOfMemory = 5;    // ResourceError or std::bad_alloc

// CLI11's own messages span several lines; users (and scripts) get one.
std::string one_line_failure(const CLI::App*, const CLI::Error& error) {
  std::string message = error.what();
  for (char& c : message)
    if (c == '\n') c = ' ';
  return "pupilxt: error: " + message + " (see --help)\n";
}

// The one-line message of an error that is not a bug.
int reported(const std::string& message, int status) {
  std::cerr << message << "\n";
  return status;
}

// The library names a parameter by its key ("max_length: ..."); the command line says it as the flag
// of the subcommand run ("--max-length: ..."): the dashed key, or the spelling a table gives it.
std::string as_typed(const CLI::App& app, const std::string& message, const std::string& field) {
  if (field.empty() || field.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos) return message;
  for (const CLI::App* command : app.get_subcommands())
    for (const std::string& flag : pupilxt::cli::flags_of_key(field))
      if (command->get_option_no_throw(flag)) return flag + message.substr(field.size());
  return message;
}

// The exit status and one-line message of the exception in flight (or of CLI11's help/version,
// which print themselves and exit 0).
int failure(CLI::App& app, std::string& message) {
  try {
    throw;
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForVersion& version) {
    return app.exit(version);
  } catch (const CLI::ParseError& error) {
    // Returned, not printed (app.exit would): under mpirun only the root prints it (end_job).
    message = one_line_failure(&app, error);
    message.pop_back();
    return kBadInput;
  } catch (const pupilxt::InputError& error) {
    message = "pupilxt: error: " + as_typed(app, error.what(), error.field());
    return kBadInput;
  } catch (const pupilxt::OutputError& error) {
    message = std::string("pupilxt: error: ") + error.what();
    return kOutputFailed;
  } catch (const pupilxt::ResourceError& error) {
    message = "pupilxt: error: " + as_typed(app, error.what(), error.field());
    return kOutOfMemory;
  } catch (const pupilxt::Interrupted&) {
    message = "pupilxt: interrupted";
    return pupilxt::cli::kInterrupted;
  } catch (const std::bad_alloc&) {
    message = "pupilxt: error: not enough memory (smaller sizes or fewer threads need less)";
    return kOutOfMemory;
  } catch (const std::exception& error) {
    message = std::string("pupilxt: internal error: ") + error.what();
    return kInternalError;
  }
}

// Under mpirun a failed process must end the job, or the others wait for it in their next
// collective step. The root reports and ends it; another process first gives the root (which
// usually fails alike, bad input being the same everywhere) a moment to do so, then reports
// its own failure and ends the job itself.
[[noreturn]] void end_job(const pupilxt::cluster::Communicator& processes, const std::string& message, int status) {
  if (!processes.is_root()) std::this_thread::sleep_for(std::chrono::seconds(3));
  if (!message.empty())
    std::cerr << (processes.is_root() ? message : message + " (MPI process " + std::to_string(processes.rank()) + ")")
              << std::endl;
  processes.abort(status);
  std::_Exit(status);  // abort() does not return; this tells the compiler so
}

// "pupilxt: 2 MPI processes, 1.2 MB in 340 messages": what the processes sent each other.
void report_traffic(const pupilxt::cluster::Communicator& processes) {
  const pupilxt::cluster::Traffic mine = processes.traffic();
  const std::uint64_t bytes = processes.sum(mine.bytes_sent), messages = processes.sum(mine.messages);
  if (processes.is_root())
    std::fprintf(stderr, "pupilxt: %d MPI processes; %.3g MB sent in %llu messages\n", processes.size(),
                 static_cast<double>(bytes) / 1e6, static_cast<unsigned long long>(messages));
}

// No option of any subcommand takes an empty value ("--json ''", a trailing comma in a list): an
// empty text is never meaningful, and taken as "not given" it would silently skip an output.
void refuse_empty_values(CLI::App& app) {
  const CLI::Validator non_empty(
      [](std::string& value) { return value.empty() ? std::string("must not be empty") : std::string(); }, "");
  for (CLI::App* command : app.get_subcommands([](CLI::App*) { return true; }))
    for (CLI::Option* option : command->get_options([](CLI::Option* o) { return o->get_type_size() != 0; }))
      option->check(non_empty);
}

}  // namespace

int main(int argc, char** argv) {
  std::unique_ptr<pupilxt::cluster::Communicator> processes;
  try {
    processes = pupilxt::cluster::Communicator::Create();
  } catch (const pupilxt::InputError& error) {
    return reported(std::string("pupilxt: error: ") + error.what(), kBadInput);
  } catch (const std::exception& error) {
    return reported(std::string("pupilxt: error: ") + error.what(), kInternalError);
  }
  CLI::App app{"pupilxt: layouts and crosstalk for image-plane beam combiners"};
  app.set_version_flag("--version", std::string("pupilxt ") + pupilxt::kVersion + ", " +
                                        pupilxt::cluster::build_description());
  app.require_subcommand(1);
  app.failure_message(one_line_failure);

  pupilxt::cli::CommandContext context{*processes};
  pupilxt::cli::add_search_command(app, context);
  pupilxt::cli::add_check_command(app, context);
  pupilxt::cli::add_simulate_command(app, context);
  pupilxt::cli::add_conditions_command(app, context);
  pupilxt::cli::add_evaluate_command(app, context);
  pupilxt::cli::add_rank_command(app, context);
  pupilxt::cli::add_assign_command(app, context);
  pupilxt::cli::add_plot_command(app, context);
  pupilxt::cli::add_report_command(app, context);
  pupilxt::cli::add_schema_command(app, context);
  refuse_empty_values(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success&) {
    if (!processes->is_root()) return 0;  // --help, --version: printed once, by the root
    std::string ignored;
    return failure(app, ignored);
  } catch (...) {
    std::string message;
    const int status = failure(app, message);
    if (processes->size() > 1 && status != 0) end_job(*processes, message, status);
    return message.empty() ? status : reported(message, status);
  }
  // A report that did not reach stdout (a full disk, `> /dev/full`, a closed pipe) is a failed
  // output, not a success (issue #21).
  std::cout.flush();
  if (!std::cout && context.exit_status == 0)
    context.exit_status = reported("pupilxt: error: standard output: cannot be written (disk full or closed)", kOutputFailed);
  if (processes->size() > 1 && context.exit_status == pupilxt::cli::kInterrupted) end_job(*processes, "", pupilxt::cli::kInterrupted);
  if (processes->size() > 1) report_traffic(*processes);
  return context.exit_status;
}
