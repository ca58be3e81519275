// `pupilxt check`: is a proposed layout non-redundant, does it respect the spacing, baseline and
// gap limits, and how far is it from the shortest layout under the same limits? The flags become
// CheckOptions; the library's report goes to stdout and its JSON document to --json.
#include <memory>
#include <optional>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/progress.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/check.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::cli {

namespace {

struct CheckArguments {
  std::string layout;
  LimitArguments limits;
  std::string optimum = "auto";
  std::string json_path;
};

int run_check(const CheckArguments& arguments) {
  const SearchLimitText limits = arguments.limits.text();
  CheckOptions options;
  options.grid_step = limits.grid_step();
  options.limits = limits.limits_in_steps();
  options.optimum = optimum_search_of(arguments.optimum);
  check_outputs({{"--layout", layout_file(arguments.layout).string()}}, {{"--json", arguments.json_path}});
  options.layout = resolve_layout(arguments.layout, options.grid_step, "--layout");
  std::optional<CheckResult> result;  // a CheckResult holds its layout: none before the run
  // The root alone checks (under mpirun the others do nothing), so its search is one process's.
  const int status =
      run_verb_to_json({cluster::Communicator::single_process(), false, "", "", ""}, options, arguments.json_path, result);
  return status != 0 ? status : result->satisfied() ? 0 : 1;
}

}  // namespace

void add_check_command(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<CheckArguments>();
  CLI::App* command = app.add_subcommand(
      "check", "Check a proposed layout: redundancy, spacing, baseline, MTF gaps, distance from the optimum. "
               "Exit 0 when it satisfies the limits, 1 when not, 2 for malformed input");
  command->add_option("--layout", arguments->layout, "Comma list (beam diameters), JSON file or catalogue name")
      ->required();
  arguments->limits.add_to(*command);
  command->add_option("--optimum", arguments->optimum,
                      "Search the optimal length: auto (when estimated under 10 s), always, never")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  command->add_option("--json", arguments->json_path, "Write the check as JSON to this file");
  command->callback([arguments, &context] {
    if (context.is_root()) context.exit_status = run_check(*arguments);  // under mpirun: the root alone
  });
}

}  // namespace pupilxt::cli
