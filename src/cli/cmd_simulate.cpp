// `pupilxt simulate`: the two-beam crosstalk simulator on the command line (condition and sampling
// flags, config file, progress, Ctrl-C, checkpoint, outputs). All physics lives in the library.
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "cli/condition_options.hpp"
#include "cli/progress.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/simulate.hpp"

namespace pupilxt::cli {

namespace {

struct SimulateArguments {
  ConditionArguments condition;
  SamplingArguments sampling;
  std::string separation;
  std::string json_path, csv_path, paper_csv_path, config_path, checkpoint_path, images_path;
  bool quiet = false;
};

int run_simulate(SimulateArguments& a, const CommandContext& context) {
  check_outputs({{"--config", a.config_path}},
                {{"--checkpoint", a.checkpoint_path}, {"--json", a.json_path}, {"--csv", a.csv_path},
                 {"--paper-csv", a.paper_csv_path}, {"--save-images", a.images_path, true}});
  SimulateOptions options;
  options.condition = a.condition.preset;
  if (!a.config_path.empty())
    read_config(a.config_path, options.condition, options.sampling, "separation",
                [&](const std::string& key, const nlohmann::json& v) {
                  if (key != "separation") return false;
                  options.separation = real_from_json(v, a.config_path + ".separation", "beam diameters, 0 for the paper's default");
                  return true;
                });
  a.condition.apply_to(options.condition);
  a.sampling.apply_to(options.sampling);
  if (!a.separation.empty())
    options.separation = parse_real(a.separation, "--separation", "beam diameters, 0 for the paper's default");

  SimulationResult result;
  return run_verb({context.processes, a.quiet, a.checkpoint_path, "", ""},
                  [&](const Control& control) { result = run(options, control); },
                  [&](OutputBatch& outputs) {
    if (!a.json_path.empty()) outputs.stage_json(a.json_path, result.to_json());
    if (!a.csv_path.empty()) outputs.stage(a.csv_path, result.to_csv());
    if (!a.paper_csv_path.empty()) outputs.stage(a.paper_csv_path, result.to_paper_csv());
    if (!a.images_path.empty())
      outputs.stage_folder(a.images_path, [&](const std::string& folder) { write_simulation_images(result, folder); });
    return result.brief_report();
  });
}

}  // namespace

void add_simulate_command(CLI::App& app, CommandContext& context) {
  auto a = std::make_shared<SimulateArguments>();
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate two-beam crosstalk (the paper's pipeline) and estimate V^2(f)");
  a->condition.add_to(*cmd, Condition::paper_two_beam(), false);
  cmd->add_option("--separation", a->separation, "beam separation, beam diameters (default 4, or beta if beta > 4)");
  a->sampling.add_to(*cmd);
  add_json_flag(*cmd, a->json_path, "result", "simulate");
  cmd->add_option("--csv", a->csv_path, "write spatial_frequency,v2,v2_stderr");
  cmd->add_option("--paper-csv", a->paper_csv_path, "write V per bin in the layout of the paper's curves");
  cmd->add_option("--config", a->config_path, "JSON object with condition and sampling keys (and separation); flags override it");
  cmd->add_option("--checkpoint", a->checkpoint_path, "save finished bins here; rerun to resume");
  cmd->add_option("--save-images", a->images_path, "write FITS pictures of the first realisation and the curves here");
  cmd->add_flag("--quiet", a->quiet, "no progress bar or summary");
  cmd->callback([a, &context] { context.exit_status = run_simulate(*a, context); });
}

}  // namespace pupilxt::cli
