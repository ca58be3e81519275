// `pupilxt search`: optimal and near-optimal non-redundant beam layouts under spacing, baseline
// and gap constraints. The flags become SearchOptions; the library's table goes to stdout and its
// JSON document to --json; progress on stderr only when it is a terminal.
#include <memory>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/progress.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/search.hpp"

namespace pupilxt::cli {

namespace {

struct SearchArguments {
  int beams = 0;
  LimitArguments limits;
  std::string max_length;
  std::string slack;
  std::int64_t limit = 0;  // meaningful only when given
  bool limit_given = false;
  int threads = 0;
  std::string memory_limit;  // GiB, as parse_real reads it; empty: 0 (90 % of what is available)
  std::string json_file;
  bool quiet = false;
};

SearchOptions search_options(const SearchArguments& arguments) {
  SearchOptions options;
  options.beams = arguments.beams;
  arguments.limits.text(arguments.max_length, arguments.slack).apply_to(options);
  if (arguments.limit_given) options.limit = arguments.limit;
  options.threads = arguments.threads;
  if (!arguments.memory_limit.empty())
    options.memory_limit_gib = parse_real(arguments.memory_limit, "--memory-limit", ">= 0 GiB (0 = 90 % of what is available)");
  return options;
}

int run_search(const SearchArguments& arguments, const CommandContext& context) {
  const SearchOptions options = search_options(arguments);
  check_outputs({}, {{"--json", arguments.json_file}});
  std::optional<SearchResult> result;
  VerbTail tail{context.processes, arguments.quiet, "", "", ""};
  tail.progress_unit = "nodes";
  tail.report_when_quiet = true;  // the listing is the result
  return run_verb_to_json(tail, options, arguments.json_file, result);
}

}  // namespace

void add_search_command(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<SearchArguments>();
  CLI::App* command = app.add_subcommand(
      "search", "List the optimal (shortest) non-redundant beam layouts, or all up to a length, exactly");
  command->add_option("--beams", arguments->beams, "Number of beams (2.." + std::to_string(kMaxSearchBeams) + ")")
      ->required();
  arguments->limits.add_to(*command);
  auto* max_length = command->add_option("--max-length", arguments->max_length,
                                         "List every layout up to this length (beam diameters)");
  auto* slack = command->add_option("--slack", arguments->slack,
                                    "List every layout up to the optimal length + this (beam diameters)");
  max_length->excludes(slack);
  auto* limit = command->add_option("--limit", arguments->limit, "List at most this many layouts, shortest first");
  command->add_option("--threads", arguments->threads, "Threads (0: all cores)")->capture_default_str();
  command->add_option("--memory-limit", arguments->memory_limit,
                      "GiB the listing may hold (0 = 90 % of what is available); beyond, refused");
  command->add_option("--json", arguments->json_file, "Also write the result as JSON to this file");
  command->add_flag("--quiet", arguments->quiet, "No progress on stderr");
  command->callback([arguments, &context, limit] {
    arguments->limit_given = limit->count() > 0;
    context.exit_status = run_search(*arguments, context);
  });
}

}  // namespace pupilxt::cli
