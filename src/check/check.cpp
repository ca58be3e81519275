// check_layout: a proposed layout against the limits, and its length against the optimum.
#include "pupilxt/check.hpp"

#include <sstream>

#include "pupilxt/io.hpp"
#include "pupilxt/search.hpp"

namespace pupilxt {

namespace {

const char* optimum_name(OptimumSearch optimum) {
  switch (optimum) {
    case OptimumSearch::always:
      return "always";
    case OptimumSearch::never:
      return "never";
    case OptimumSearch::automatic:
      break;
  }
  return "auto";
}

std::optional<std::int64_t> optimum_if_wanted(const CheckOptions& options, int beams, const Control& control) {
  if (options.optimum == OptimumSearch::never) return std::nullopt;
  if (options.optimum == OptimumSearch::automatic &&
      estimated_search_seconds(beams, options.limits) > kAutomaticOptimumSeconds)
    return std::nullopt;
  return optimal_length_in_steps(beams, options.limits, options.threads, control);
}

}  // namespace

nlohmann::json CheckOptions::to_json() const {
  nlohmann::json query = pupilxt::to_json(limits, grid_step);
  query["optimum"] = optimum_name(optimum);
  return query;
}

CheckResult check_layout(const Layout& layout, const CheckOptions& options, const Control& control) {
  CheckResult result{options.to_json(), layout, options.grid_step, options.limits,
                     limit_violations(layout, options.limits), optimum_if_wanted(options, layout.beam_count(), control)};
  result.query["positions"] = layout.positions_in_beam_diameters();
  return result;
}

std::string CheckResult::brief_report() const {
  auto shown = [&](std::int64_t steps) { return steps_text(steps, grid_step); };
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
  if (optimal_length_in_steps) {
    const std::int64_t excess = layout.length_in_steps() - *optimal_length_in_steps;
    text << "optimal length under these limits " << shown(*optimal_length_in_steps) << "; this layout is "
         << (excess >= 0 ? shown(excess) + " longer" : shown(-excess) + " shorter (only a layout breaking the limits can be)")
         << "\n";
  } else {
    text << "optimal length not searched (" << layout.beam_count() << " beams; use --optimum always)\n";
  }
  text << (violations.empty() ? "OK: the layout satisfies the limits\n" : "VIOLATES the limits:\n");
  for (const auto& reason : violations) text << "  - " << reason << "\n";
  return text.str();
}

nlohmann::json CheckResult::to_json() const {
  nlohmann::json document = document_head("check", query);
  document["layout"] = pupilxt::to_json(layout);
  document["satisfied"] = satisfied();
  document["violations"] = violations;
  document["optimal_length"] =
      optimal_length_in_steps ? nlohmann::json(layout.to_beam_diameters(*optimal_length_in_steps)) : nlohmann::json();
  return document;
}

OptimumSearch optimum_search_of(const std::string& text, const std::string& field) {
  for (const OptimumSearch o : {OptimumSearch::automatic, OptimumSearch::always, OptimumSearch::never})
    if (text == optimum_name(o)) return o;
  throw InputError(field, "'" + text + "' is not a choice", "auto, always, never");
}

CheckResult run(const CheckOptions& options, const Control& control) { return check_layout(options.layout, options, control); }

}  // namespace pupilxt
