#pragma once
// Checking a proposed layout: is it non-redundant, does it respect the spacing, baseline and MTF-gap
// limits, and how far is it from the shortest layout under the same limits? What `pupilxt check`
// prints and writes, as one result for every front end.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/cluster.hpp"
#include "pupilxt/layout.hpp"

namespace pupilxt {

// Whether to search the optimal length under the limits for the comparison.
enum class OptimumSearch {
  automatic,  // only when the search's own estimate is under kAutomaticOptimumSeconds
  always,
  never,
};
inline constexpr double kAutomaticOptimumSeconds = 10.0;
// "auto", "always" or "never" (the flag's and keyword's words); InputError(field) otherwise.
OptimumSearch optimum_search_of(const std::string& text, const std::string& field = "optimum");

struct CheckOptions {
  Layout layout{{0, 1}, Rational{1, 1}};  // the layout checked (the front door's; check_layout takes it apart)
  Rational grid_step{1, 1};  // beam diameters per grid step: the unit of the limits and the report
  LayoutLimits limits;       // in grid steps
  OptimumSearch optimum = OptimumSearch::automatic;
  int threads = 0;           // of the optimal-length search; 0 = all cores

  // The query as beam diameters: grid, min_spacing, min_baseline, gap, optimum ("auto", "always",
  // "never").
  nlohmann::json to_json() const;
};

struct CheckResult {
  nlohmann::json query;                   // CheckOptions::to_json() and the layout's "positions"
  Layout layout;
  Rational grid_step{1, 1};
  LayoutLimits limits;                    // grid steps
  std::vector<std::string> violations;    // one sentence per violated limit (limit_violations)
  std::optional<std::int64_t> optimal_length_in_steps;  // unset when not searched

  bool satisfied() const { return violations.empty(); }
  // The lines `pupilxt check` prints: positions, length, redundancy, each limit, the optimum
  // comparison and the verdict with its reasons.
  std::string brief_report() const;
  // document_head("check", query) with layout (to_json(Layout)), satisfied, violations and
  // optimal_length (beam diameters, null when not searched).
  nlohmann::json to_json() const;
};

// Checks `layout` against options.limits (in options.grid_step steps); the optimal-length search,
// when there is one, runs under `control` (its Ctrl-C, processes and progress). InputError from that
// search only.
CheckResult check_layout(const Layout& layout, const CheckOptions& options, const Control& control = {});
// The verb's front door: check_layout(options.layout, options, control).
CheckResult run(const CheckOptions& options, const Control& control = {});

}  // namespace pupilxt
