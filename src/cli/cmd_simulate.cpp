// `pupilxt simulate`: the crosstalk simulator on the command line (options, config file, progress,
// Ctrl-C, checkpoint, outputs). All physics lives in the library (pupilxt/simulate.hpp).
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <string>

#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/simulate.hpp"

namespace pupilxt::cli {

namespace {

struct SimulateArguments {
  std::string beta;
  std::string remove_modes;
  std::string json_path, csv_path, paper_csv_path, config_path, checkpoint_path, images_path;
  bool no_atmosphere = false;
  bool quiet = false;
  SimulationOptions values;
  // The options the user gave, so that they override the config file.
  std::vector<std::pair<CLI::Option*, std::function<void(SimulationOptions&)>>> overrides;
};

double parse_beta(const std::string& text) {
  if (text == "inf" || text == "infinity" || text == "Inf" || text == "INF") return std::numeric_limits<double>::infinity();
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw InputError("--beta", "'" + text + "' is not a number", "[1, 10] or inf");
}

std::pair<int, int> parse_modes(const std::string& text) {
  for (const std::string sep : {"..", "-", ":"}) {
    const auto at = text.find(sep);
    if (at == std::string::npos) continue;
    try {
      return {std::stoi(text.substr(0, at)), std::stoi(text.substr(at + sep.size()))};
    } catch (const std::exception&) {
      break;
    }
  }
  throw InputError("--remove-modes", "'" + text + "' is not a range of Noll indices", "i..j, e.g. 3..15");
}

int run_simulate(SimulateArguments& a) {
  SimulationOptions o;
  if (!a.config_path.empty()) o = SimulationOptions::from_json(read_json_file(a.config_path));
  for (auto& [option, apply] : a.overrides)
    if (option->count() > 0) apply(o);
  if (!a.beta.empty()) o.beta = parse_beta(a.beta);
  if (!a.remove_modes.empty()) std::tie(o.remove_modes_first, o.remove_modes_last) = parse_modes(a.remove_modes);
  if (a.no_atmosphere) o.atmosphere = false;
  o.validate();

  Progress progress(!a.quiet && isatty(STDERR_FILENO));
  SimulationControl control;
  control.progress = [&progress](long done, long total) { progress.update("", done, total); };
  control.checkpoint_path = a.checkpoint_path;
  SimulationResult result;
  const bool finished = run_interruptible(progress, [&](const std::atomic<bool>* cancel) {
    control.cancel = cancel;
    result = simulate(o, control);
  }, a.checkpoint_path.empty() ? "nothing written" : "finished bins are in " + a.checkpoint_path);
  if (!finished) return 130;

  if (!a.json_path.empty()) write_json_atomically(a.json_path, result_to_json(result));
  if (!a.csv_path.empty()) write_text_atomically(a.csv_path, result_to_csv(result));
  if (!a.paper_csv_path.empty()) write_text_atomically(a.paper_csv_path, result_to_paper_csv(result));
  if (!a.images_path.empty()) write_simulation_images(result, a.images_path);

  if (!a.quiet) {
    const int peak = result.separation_px;
    const int d = o.pupil_px;
    std::printf("pupilxt simulate: %ld realisations in %d bins, pupil %d px, grid %ld px%s, image %d px (%.1f s)\n",
                result.realisations, result.bins, d, result.propagation_grid,
                result.propagation_grid_forced ? " (forced)" : " (automatic)", result.image_grid,
                result.timing.total_wall);
    std::printf("  V2 at 0: %.6g   peak (f = %.3g): %.6g +- %.2g\n", result.v2[0], static_cast<double>(peak) / d,
                result.v2[peak], result.v2_stderr[peak]);
    for (double off : delta_v2_offsets()) {
      const long k = peak + std::lround(off * d);
      if (k >= static_cast<long>(result.v2.size())) continue;
      std::printf("  delta V2 at peak + %.1f: %.4e +- %.1e\n", off, result.v2[k], result.v2_stderr[k]);
    }
  }
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, ExitStatus& status) {
  auto args = std::make_shared<SimulateArguments>();
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate two-beam crosstalk (the paper's pipeline) and estimate V^2(f)");
  SimulationOptions& v = args->values;
  // An option bound to one SimulationOptions member; given on the command line, it overrides --config.
  auto number = [&](const std::string& flag, auto field, const std::string& help) {
    CLI::Option* opt = cmd->add_option(flag, v.*field, help);
    args->overrides.push_back({opt, [args, field](SimulationOptions& o) { o.*field = args->values.*field; }});
  };
  number("--alpha", &SimulationOptions::alpha, "D/r0, [0, 20] (default 9)");
  number("--delta", &SimulationOptions::delta, "diffraction 4 lambda z1/(pi d^2) of beam 1, [0, 1] (default 0.5)");
  number("--gamma", &SimulationOptions::gamma, "z1/z2: beam 2 propagates delta/gamma, [1, 3] (default 1)");
  number("--tiptilt", &SimulationOptions::tiptilt, "T: fraction of tip/tilt removed, [0, 1] (default 0)");
  number("--pinhole-radius", &SimulationOptions::pinhole_radius, "pinhole radius, lambda/d (default 1.22)");
  number("--separation", &SimulationOptions::separation, "beam separation, beam diameters (default 4, or beta if beta > 4)");
  number("--outer-scale", &SimulationOptions::outer_scale, "L0 in telescope diameters (default 58)");
  cmd->add_option("--beta", args->beta, "stop diameter / d, [1, 10] or inf (default 2)");
  cmd->add_option("--remove-modes", args->remove_modes, "also remove Noll modes i..j completely (e.g. 3..15)");
  CLI::Option* pinhole = cmd->add_flag("--pinhole", v.pinhole, "pinhole in the image plane");
  args->overrides.push_back({pinhole, [args](SimulationOptions& o) { o.pinhole = args->values.pinhole; }});
  cmd->add_flag("--no-atmosphere", args->no_atmosphere, "no phase screens: one deterministic realisation");
  number("--pupil-px", &SimulationOptions::pupil_px, "pupil diameter, px, [8, 1024] (default 120)");
  number("--propagation-grid", &SimulationOptions::propagation_grid, "force the propagation grid G, px (default: automatic)");
  number("--realisations", &SimulationOptions::realisations, "realisations (default 10000)");
  number("--bins", &SimulationOptions::bins, "bins of realisations, must divide --realisations (default 20)");
  number("--seed", &SimulationOptions::seed, "random seed (default 1)");
  number("--threads", &SimulationOptions::threads, "threads, 0 = all cores (results do not depend on it)");
  cmd->add_option("--json", args->json_path, "write the result as JSON (docs/simulate.md)");
  cmd->add_option("--csv", args->csv_path, "write spatial_frequency,v2,v2_stderr");
  cmd->add_option("--paper-csv", args->paper_csv_path, "write V per bin in the layout of the paper's curves");
  cmd->add_option("--config", args->config_path, "JSON file with the same keys as the JSON parameters");
  cmd->add_option("--checkpoint", args->checkpoint_path, "save finished bins here; rerun to resume");
  cmd->add_option("--save-images", args->images_path, "write FITS pictures of the first realisation and the curves here");
  cmd->add_flag("--quiet", args->quiet, "no progress bar or summary");
  cmd->callback([args, &status] { status.value = run_simulate(*args); });
}

}  // namespace pupilxt::cli
