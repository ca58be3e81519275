// `pupilxt assign`: which telescope feeds which pupil position. The layout's point-source
// breakdown (evaluate), then every assignment scored by the calibrated error on a resolved
// target; JSON (docs/assign.md) and OIFITS of the best assignment.
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "cli/condition_options.hpp"
#include "cli/progress.hpp"
#include "cli/sky_options.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::cli {

namespace {

struct AssignCommand {
  std::string layout;
  ConditionArguments conditions;
  SamplingArguments sampling;
  SkyArguments sky;
  std::string calibrator_alpha_factor, calibrator_conditions, metric = "absolute", date = "2027-01-01";
  std::string json_path, oifits_path, checkpoint_path, config_path;
  int top = 10, exhaustive_beams = 9, restarts = 200;
  bool quiet = false;
};

// The flags onto the options, every output checked against the inputs before anything is computed.
AssignTelescopesOptions assign_options(AssignCommand& a) {
  AssignTelescopesOptions o;
  o.envelope = configured_envelope(a.conditions, a.sampling, a.config_path, o.sampling);
  if (!a.calibrator_conditions.empty())
    o.calibrator_envelope = conditions_from_json(read_json_file(a.calibrator_conditions), a.calibrator_conditions);
  o.calibrator_alpha_factor = a.calibrator_alpha_factor;
  const std::size_t calibrator = o.calibrator().size();
  std::vector<OutputPath> written = checkpoint_outputs(a.checkpoint_path, o.envelope.size());
  for (auto& file : checkpoint_outputs(a.checkpoint_path.empty() ? "" : a.checkpoint_path + ".calibrator", calibrator))
    written.push_back(file);
  written.insert(written.end(), {{"--json", a.json_path}, {"--oifits", a.oifits_path}});
  check_outputs({{"--layout", layout_file(a.layout).string()}, {"--config", a.config_path},
                 {"--conditions", a.conditions.conditions_path}, {"--calibrator-conditions", a.calibrator_conditions},
                 {"--target", a.sky.target}, {"--array", array_file(a.sky.array).string()}},
                written);
  o.layout = resolve_layout_on_any_grid(a.layout, "--layout", &o.name);
  AssignOptions& options = o.assignment;
  options = a.sky.resolve();
  options.metric = assign_metric_of(a.metric);
  options.top = a.top;
  options.exhaustive_beams = a.exhaustive_beams;
  options.restarts = a.restarts;
  (void)o.observation();  // checked before the simulation
  if (!a.oifits_path.empty()) {
    (void)mjd_at_midnight(a.date, "--date");
    SkyArguments::require_coordinates(options.target, "--oifits");
  }
  return o;
}

int run_assign(AssignCommand& a, const CommandContext& context) {
  const AssignTelescopesOptions options = assign_options(a);
  AssignResult result;
  return run_verb({context.processes, a.quiet, a.checkpoint_path, ".c*", ""},
                  [&](const Control& control) { result = run(options, control); },
                  [&](OutputBatch& outputs) {
    if (!a.json_path.empty()) outputs.stage_json(a.json_path, result.to_json());
    if (!a.oifits_path.empty()) {
      const OifitsFile file = oifits_of(result.best, result.options, a.date);
      outputs.stage(a.oifits_path, oifits_bytes(a.oifits_path, file));
    }
    return result.brief_report();
  });
}

}  // namespace

void add_assign_command(CLI::App& app, CommandContext& context) {
  auto a = std::make_shared<AssignCommand>();
  CLI::App* cmd = app.add_subcommand("assign", "Rank the telescope-to-position assignments of a layout by calibrated error");
  add_layout_flag(*cmd, a->layout, "0,2,9,14,20,24");
  a->sky.add_to(*cmd, true);
  auto* factor = cmd->add_option("--calibrator-alpha-factor", a->calibrator_alpha_factor,
                                 "the calibrator seen with alpha x F (seeing changed between target and calibrator)");
  cmd->add_option("--calibrator-conditions", a->calibrator_conditions, "the calibrator's conditions, one per target condition")
      ->excludes(factor);
  cmd->add_option("--metric", a->metric, "rank by: absolute (calibrated error), relative, bias (uniform-disk diameter), closure-phase")
      ->capture_default_str();
  cmd->add_option("--top", a->top, "assignments listed")->capture_default_str();
  cmd->add_option("--exhaustive-beams", a->exhaustive_beams, "every permutation up to this many beams, else local search")
      ->capture_default_str();
  cmd->add_option("--restarts", a->restarts, "local search: random starts")->capture_default_str();
  add_envelope_flags(*cmd, a->conditions, a->sampling, a->config_path, "");
  add_json_flag(*cmd, a->json_path, "result", "assign");
  add_oifits_flags(*cmd, a->oifits_path, a->date, "write the best assignment's calibrated V^2", "");
  cmd->add_option("--checkpoint", a->checkpoint_path, "save the simulation's finished bins to FILE.c<condition>; rerun to resume");
  add_quiet_flag(*cmd, a->quiet);
  cmd->callback([a, &context] { context.exit_status = run_assign(*a, context); });
}

}  // namespace pupilxt::cli
