// `pupilxt rank`: candidates from the search (or a JSON list) screened with cached term curves,
// the best verified by the full n-beam simulation; ranking, Pareto front, JSON (docs/evaluate.md).
#include <filesystem>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "cli/condition_options.hpp"
#include "cli/detector_options.hpp"
#include "cli/options.hpp"
#include "cli/progress.hpp"
#include "cli/sky_options.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/sky.hpp"

namespace pupilxt::cli {

namespace {

struct RankCommand {
  int beams = 5;
  LimitArguments limits;
  std::string max_length, slack, candidates_path, cache, config_path;
  ConditionArguments conditions;
  SamplingArguments sampling;
  int top = 20, verify = 3;
  bool no_cache = false, quiet = false;
  std::string json_path;
  SkyArguments sky;                    // optional: rank by the best telescope assignment
  std::string metric;                  // with --array: the assignment's; else RankOptions::metric
  DetectorArguments detector;          // optional: rank by the total error (docs/detector.md)
  std::string magnitudes;              // FROM:TO:COUNT: the winner at each
};

// The flags onto RankOptions (the library's defaults where none is given).
RankOptions rank_options(RankCommand& a) {
  RankOptions o;
  if (!a.candidates_path.empty()) {
    candidates_from_json(read_json_file(a.candidates_path), a.candidates_path, o);
  } else {
    o.search.beams = a.beams;
    a.limits.text(a.max_length, a.slack).apply_to(o.search);
  }
  o.envelope = configured_envelope(a.conditions, a.sampling, a.config_path, o.sampling, "detector",
                                   [&](const std::string& key, const nlohmann::json& value) {
                                     return a.detector.read_config_key(key, value, a.config_path);
                                   });
  o.top = a.top;
  o.verify = a.verify;
  if (a.sky.given()) o.assignment = a.sky.resolve();
  o.set_metric(a.metric);
  if (a.detector.given() || !a.magnitudes.empty()) {
    if (a.sky.given())
      throw InputError(a.detector.given() ? "--magnitude" : "--magnitudes", "is given with --array/--target",
                       "one of them: the total error is a point source's, the assignment's score its own");
    o.detector = a.detector.resolve(a.sky.resolution, !a.magnitudes.empty());
    o.rank_by_total_error = a.detector.given();
    if (!a.magnitudes.empty()) o.magnitudes = parse_magnitudes(a.magnitudes, "--magnitudes");
  } else {
    (void)a.detector.resolve(a.sky.resolution);  // a detector flag alone is refused
  }
  o.cache_directory = cache_directory_of(!a.no_cache, a.cache);
  return o;
}

int run_rank(RankCommand& a, const CommandContext& context) {
  // rank makes its cache folder before any work (docs/evaluate.md): an output may go into it.
  open_cache_directory(cache_directory_of(!a.no_cache, a.cache), context.processes);
  check_outputs({{"--candidates", a.candidates_path}, {"--config", a.config_path},
                 {"--conditions", a.conditions.conditions_path}, {"--cache", a.cache}, {"--target", a.sky.target},
                 {"--array", array_file(a.sky.array).string()}},
                {{"--json", a.json_path}});
  const RankOptions o = rank_options(a);
  std::optional<RankResult> result;
  const std::string survives =
      o.cache_directory.empty() ? std::string("nothing written")
                                : "nothing written; finished screening curves and verification bins are cached in " +
                                      o.cache_directory + ", rerun to resume";
  return run_verb_to_json({context.processes, a.quiet, "", "", survives}, o, a.json_path, result);
}

}  // namespace

void add_rank_command(CLI::App& app, CommandContext& context) {
  auto a = std::make_shared<RankCommand>();
  CLI::App* cmd = app.add_subcommand("rank", "Rank candidate layouts by worst crosstalk (screened, best verified)");
  cmd->add_option("--beams", a->beams, "number of beams")->capture_default_str();
  a->limits.add_to(*cmd);
  auto* max_length = cmd->add_option("--max-length", a->max_length, "candidates up to this length (beam diameters)");
  auto* slack = cmd->add_option("--slack", a->slack, "candidates up to the shortest length + this (beam diameters)");
  max_length->excludes(slack);
  auto* candidates = cmd->add_option("--candidates", a->candidates_path, "JSON list of layouts instead of a search");
  candidates->excludes(max_length)->excludes(slack);
  add_envelope_flags(*cmd, a->conditions, a->sampling, a->config_path, kDetectorConfigKeys);
  cmd->add_option("--top", a->top, "layouts listed in full")->capture_default_str();
  cmd->add_option("--verify", a->verify, "the ranking's best this many verified by the full simulation (more when verified ones fall)")->capture_default_str();
  cmd->add_option("--cache", a->cache, "screening-curve cache folder (default: ~/.cache/pupilxt or $PUPILXT_CACHE)");
  auto* cache = cmd->get_option("--cache");
  cmd->add_flag("--no-cache", a->no_cache, "neither read nor write cached screening curves")->excludes(cache);
  add_json_flag(*cmd, a->json_path, "ranking", "evaluate");
  a->sky.add_to(*cmd, false);
  cmd->add_option("--metric", a->metric,
                  "rank by: delta-v2 (default), closure-phase (worst |closure-phase bias|) or both (Pareto layers of the "
                  "two); with --array/--target the assignment's: absolute (default), relative, bias (docs/assign.md)");
  a->detector.add_to(*cmd);
  cmd->add_option("--magnitudes", a->magnitudes,
                  "FROM:TO:COUNT (or a list): the layout with the smallest worst total error at each magnitude (docs/detector.md)");
  add_quiet_flag(*cmd, a->quiet);
  cmd->callback([a, &context] { context.exit_status = run_rank(*a, context); });
}

}  // namespace pupilxt::cli
