#pragma once
// Command-line pieces shared by `evaluate` and `rank`: one condition from flags or an envelope
// from --conditions FILE, the simulation size, and --layout resolved on the grid it needs.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pupilxt/evaluate.hpp"

namespace pupilxt::cli {

struct ConditionArguments {
  Condition values = Condition::mroi_worst_case();
  std::string beta;            // text: a number or "inf"
  std::string deltas;          // comma list, one per beam
  bool classical = false;
  double gaussian_diameter = 0;
  std::string conditions_path;
  std::vector<CLI::Option*> given;  // the per-condition flags (conflict with --conditions)

  void add_to(CLI::App& command);
  // The envelope: the file's list, or the one condition the flags describe (InputError otherwise).
  std::vector<Condition> envelope() const;
};

struct EvaluateArguments {
  EvaluateOptions values;
  void add_to(CLI::App& command, long default_realisations);
};

// A --layout argument on the coarsest grid of 1, 0.5, 0.25, 0.1, 0.05, 0.01 beam diameters that
// holds it; `name` receives the catalogue key when it was one.
Layout resolve_layout_on_any_grid(const std::string& argument, const std::string& field, std::string* name);

}  // namespace pupilxt::cli
