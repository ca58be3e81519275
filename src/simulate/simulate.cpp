// simulate(): the two-beam case of the engine and its lowering -> realisations in fixed chunks over
// OpenMP threads -> the paper's estimator per bin over the whole MTF -> mean and standard error;
// checkpoint/resume per bin.
#include <chrono>
#include <cmath>
#include <memory>

#include <omp.h>

#include "engine/lowering.hpp"
#include "engine/runner.hpp"
#include "images/curves.hpp"
#include "images/snapshot.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/simulate.hpp"

namespace pupilxt {

namespace {

nlohmann::json fingerprint(const Condition& c, const Sampling& s, double separation) {
  return {{"condition", c.to_json(2)}, {"sampling", s.numbers_key()}, {"separation", separation}};
}

// Per bin: V^2(k) = n^2 <|MTF(k)|^2> / <F>^2 from the sums of |MTF(k)|^2 (k < count) and F.
std::vector<double> bin_v2(const engine::BinSums& b, int count) {
  std::vector<double> v(count);
  const double mean_f = b.sums[count] / b.realisations;
  for (int k = 0; k < count; ++k) v[k] = 4.0 * (b.sums[k] / b.realisations) / (mean_f * mean_f);
  return v;
}

// Why a checkpointed bin cannot come from this estimator, or "": with F = MTF(0) in every
// exposure, F > 0, |MTF(k)| <= F and Cauchy-Schwarz give V^2(0) in [4, 4N] and V^2(k) <= 4N
// for a bin of N realisations (with room for the float transforms' rounding).
std::string implausible_bin(const engine::BinSums& b, int count) {
  constexpr double kRounding = 1e-3;
  if (!(b.sums[count] > 0)) return "a bin whose flux is not positive";
  for (int k = 0; k < count; ++k)
    if (!(b.sums[k] >= 0)) return "a bin with a negative |MTF|^2";
  const std::vector<double> v = bin_v2(b, count);
  const double most = 4.0 * static_cast<double>(b.realisations) * (1 + kRounding);
  for (const double x : v)
    if (!(x <= most)) return "a bin whose V^2 exceeds 4 x its realisations";
  if (!(v[0] >= 4.0 * (1 - kRounding))) return "a bin whose V^2 at 0 is below 4";
  return "";
}

}  // namespace

SimulationResult simulate(const Condition& condition, const Sampling& sampling, double separation,
                          const Control& control) {
  condition.validate(2, "");
  sampling.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  const engine::TwoBeamSeparation two_beams = engine::two_beam_separation(condition, sampling, separation);
  const int sep_px = two_beams.px;
  const auto config = std::make_shared<const engine::EngineConfig>(engine::engine_config({0, sep_px}, condition, sampling));
  const int k_count = config->frequencies;
  // Sums per realisation: |MTF(k)|^2 for every lag, then F.
  const engine::RunPlan plan = engine::RunPlan::of(sampling, engine::is_random(condition), k_count + 1, 8.0 * k_count);
  const std::unique_ptr<engine::Engine> engine = engine::make_engine(*config, plan);
  engine::RunControl run_control;
  if (control.progress) run_control.progress = [&control](long done, long total) { control.progress("", done, total); };
  run_control.cancel = control.cancel;
  run_control.checkpoint_path = control.checkpoint_path;
  run_control.checkpoint_is_cache = control.checkpoint_is_cache;
  run_control.checkpoint_format = "pupilxt-simulate-checkpoint";
  run_control.fingerprint = fingerprint(condition, sampling, separation);
  run_control.communicator = control.communicator;
  run_control.implausible = [k_count](const engine::BinSums& b) { return implausible_bin(b, k_count); };
  std::vector<engine::StageTimes> times(plan.threads);
  auto make_worker = [&]() -> engine::Accumulate {
    auto mtf2 = std::make_shared<std::vector<double>>(k_count);
    engine::StageTimes* t = &times[omp_get_thread_num()];
    return [&engine, &sampling, mtf2, t, k_count](long r, engine::Engine::Workspace& work, double* sums) {
      const double flux = engine->realise(sampling.seed, r, work, mtf2->data(), t);
      for (int k = 0; k < k_count; ++k) sums[k] += (*mtf2)[k];
      sums[k_count] += flux;
    };
  };
  const std::vector<engine::BinSums> bins = engine::run_realisations(*engine, plan, make_worker, run_control);

  SimulationResult result;
  result.condition = condition;
  result.sampling = sampling;
  result.separation = two_beams.used;
  result.separation_given = two_beams.given;
  result.separation_min = two_beams.accepted.lo;
  result.separation_max = two_beams.accepted.hi;
  result.engine = config;
  result.propagation_grid = config->grid;
  result.propagation_grid_forced = config->grid_given > 0;
  result.propagation_grid_minimum = config->grid_bound;
  result.screen_px = engine->screen_px();
  result.image_grid = config->image_grid;
  result.separation_px = sep_px;
  result.stop_px = config->stop ? 2 * config->field_half + 1 : 0;
  result.pinhole_radius_px = config->pinhole ? config->pinhole_radius_px : 0;
  result.pinhole_px = config->pinhole_half_px;
  result.realisations = plan.realisations;
  result.bins = plan.bins;
  result.spatial_frequency.resize(k_count);
  for (int k = 0; k < k_count; ++k) result.spatial_frequency[k] = static_cast<double>(k) / sampling.pupil_px;
  for (const auto& b : bins) {
    if (b.resumed) ++result.bins_resumed;
    result.v2_bins.push_back(bin_v2(b, k_count));
  }
  result.v2.assign(k_count, 0.0);
  result.v2_stderr.assign(k_count, 0.0);
  std::vector<double> column(plan.bins);
  for (int k = 0; k < k_count; ++k) {
    for (int b = 0; b < plan.bins; ++b) column[b] = result.v2_bins[b][k];
    const engine::MeanError m = engine::mean_and_error(column);
    result.v2[k] = m.mean;
    result.v2_stderr[k] = m.standard_error;
  }
  for (const auto& t : times) {
    result.timing.screens += t.screens;
    result.timing.propagation += t.propagation;
    result.timing.combination += t.combination;
  }
  result.timing.total_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

void write_simulation_images(const SimulationResult& result, const std::string& directory) {
  const Condition& c = result.condition;
  const engine::Engine engine(*result.engine);
  std::vector<images::FitsCard> cards = images::condition_cards(c, 2);
  cards.push_back({"SEPARATN", result.separation, "beam separation, beam diameters"});
  cards.push_back({"REALTOT", static_cast<long long>(result.realisations), "realisations in the curves"});
  images::write_realisation_images(engine, result.sampling.seed, 0, directory, cards);
  images::write_curve_images(directory, 2, result.spatial_frequency, result.v2, cards);
}

SimulationResult run(const SimulateOptions& options, const Control& control) {
  return simulate(options.condition, options.sampling, options.separation, control);
}

}  // namespace pupilxt
