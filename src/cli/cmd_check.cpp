// `pupilxt check`: is a proposed layout non-redundant, does it respect the spacing, baseline and
// gap limits, and how far is it from the shortest layout under the same limits?
#include <iostream>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/search.hpp"
#include "pupilxt/version.hpp"

namespace pupilxt::cli {

namespace {

// "auto" searches the optimum only when the search's own estimate says it is quick.
constexpr double kAutomaticOptimumSeconds = 10.0;

struct CheckArguments {
  std::string layout;
  LimitArguments limits;
  std::string optimum = "auto";
  std::string json_path;
};

std::optional<std::int64_t> optimum_if_wanted(const CheckArguments& arguments, int beams) {
  if (arguments.optimum == "never") return std::nullopt;
  SearchOptions options;
  options.beams = beams;
  arguments.limits.apply_to(options);
  if (arguments.optimum == "auto" && estimated_search_seconds(options) > kAutomaticOptimumSeconds) return std::nullopt;
  return optimal_length_in_steps(beams, arguments.limits.limits());
}

int run_check(const CheckArguments& arguments) {
  const Rational step = arguments.limits.grid_step();
  const LayoutLimits limits = arguments.limits.limits();
  const Layout layout = resolve_layout(arguments.layout, step, "--layout");
  const auto violations = limit_violations(layout, limits);
  const auto optimum = optimum_if_wanted(arguments, layout.beam_count());

  auto shown = [&](std::int64_t steps) { return Rational{steps * step.numerator, step.denominator}.to_string(); };
  std::ostringstream text;
  text << "layout      ";
  for (double position : layout.positions_in_beam_diameters()) text << ' ' << position;
  text << "  (" << layout.beam_count() << " beams, beam diameters)\n"
       << "length       " << shown(layout.length_in_steps()) << "\n"
       << "non-redundant " << (layout.is_non_redundant() ? "yes" : "no") << "\n"
       << "min spacing  " << shown(layout.min_spacing_in_steps()) << " (limit " << shown(limits.min_spacing_in_steps)
       << ")\n"
       << "min baseline " << shown(layout.min_baseline_in_steps()) << " (limit "
       << shown(limits.min_baseline_in_steps) << ")\n"
       << "min gap      " << shown(layout.min_gap_in_steps()) << " between MTF terms, DC included (limit "
       << shown(limits.gap_in_steps) << ")\n";
  if (optimum) {
    const std::int64_t excess = layout.length_in_steps() - *optimum;
    text << "optimal length under these limits " << shown(*optimum) << "; this layout is "
         << (excess >= 0 ? shown(excess) + " longer" : shown(-excess) + " shorter (only a layout breaking the limits can be)")
         << "\n";
  }
  else
    text << "optimal length not searched (" << layout.beam_count() << " beams; use --optimum always)\n";
  text << (violations.empty() ? "OK: the layout satisfies the limits\n" : "VIOLATES the limits:\n");
  for (const auto& reason : violations) text << "  - " << reason << "\n";
  std::cout << text.str();

  if (!arguments.json_path.empty()) {
    nlohmann::json document{{"schema_version", 1},
                            {"program", std::string("pupilxt ") + kVersion},
                            {"query", arguments.limits.to_json()},
                            {"layout", to_json(layout)},
                            {"satisfied", violations.empty()},
                            {"violations", violations}};
    document["optimal_length"] = optimum ? nlohmann::json(layout.to_beam_diameters(*optimum)) : nlohmann::json();
    write_json_atomically(arguments.json_path, document);
  }
  return violations.empty() ? 0 : 1;
}

}  // namespace

void add_check_command(CLI::App& app, ExitStatus& status) {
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
  command->callback([arguments, &status] { status.value = run_check(*arguments); });
}

}  // namespace pupilxt::cli
