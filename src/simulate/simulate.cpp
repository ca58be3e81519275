// simulate(): options -> engine setup (grids, memory estimate) -> realisations in fixed chunks over
// OpenMP threads -> per-bin estimator -> mean and standard error; checkpoint/resume per bin.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <numbers>
#include <sstream>

#include <omp.h>
#include <unistd.h>

#include "pupilxt/io.hpp"
#include "pupilxt/simulate.hpp"
#include "pupilxt/version.hpp"
#include "images/curves.hpp"
#include "images/snapshot.hpp"
#include "engine/engine.hpp"
#include "engine/runner.hpp"

namespace pupilxt {

namespace {

struct Setup {
  engine::EngineConfig engine;
  long grid_minimum = 0;
  bool forced = false;
  int separation_px = 0;
  int threads = 1;
};

Setup make_setup(const SimulationOptions& o) {
  Setup s;
  auto& e = s.engine;
  const int d = o.pupil_px;
  const double sep = o.effective_separation();
  s.separation_px = static_cast<int>(std::lround(sep * d));
  e.pupil_px = d;
  e.atmosphere = o.atmosphere && o.alpha > 0;
  e.alpha = o.alpha;
  e.outer_scale_d = o.outer_scale;
  if (e.atmosphere) {
    const bool range = o.remove_modes_first > 0;
    for (int j = 2; j <= 3; ++j)
      if (o.tiptilt > 0 && !(range && j >= o.remove_modes_first && j <= o.remove_modes_last))
        e.modes.push_back({j, o.tiptilt});
    if (range)
      for (int j = o.remove_modes_first; j <= o.remove_modes_last; ++j) e.modes.push_back({j, 1.0});
  }
  e.stop = !is_infinite(o.beta);
  e.beta = e.stop ? o.beta : 0;
  const double lz1 = propagation::lambda_z_px2(o.delta, d);
  const double lz2 = propagation::lambda_z_px2(o.delta / o.gamma, d);
  e.beams = {{0, lz1}, {s.separation_px, lz2}};
  e.image_grid = 5000 + s.separation_px;
  const double reach = sep + (e.stop ? o.beta : 6.0) + 4.0;
  e.frequencies = std::max(e.image_grid / 2, static_cast<int>(std::ceil(reach * d)) + 1);
  e.pinhole = o.pinhole;
  e.pinhole_radius_px = o.pinhole_radius * e.image_grid / static_cast<double>(d);
  s.grid_minimum = engine::propagation_grid_bound(e);
  s.forced = o.propagation_grid > 0;
  e.grid = s.forced ? o.propagation_grid : engine::automatic_propagation_grid(e);
  s.threads = o.threads > 0 ? o.threads : std::max(1, omp_get_num_procs());
  return s;
}

void check_memory(const SimulationOptions& o, const Setup& s) {
  engine::check_memory(s.engine, s.threads, 8.0 * s.engine.frequencies * (o.bins + 64.0), o.memory_limit_gib,
                           o.propagation_grid > 0 ? "propagation_grid" : "memory");
}

nlohmann::json fingerprint(const SimulationOptions& o) {
  nlohmann::json j = o.to_json();
  j.erase("threads");
  j.erase("memory_limit_gib");
  return j;
}

}  // namespace

double SimulationOptions::effective_separation() const {
  if (separation > 0) return separation;
  return (!is_infinite(beta) && beta > 4) ? beta : 4.0;
}

void SimulationOptions::validate() const {
  check_range("alpha", alpha, 0, 20);
  if (!is_infinite(beta) && !(beta >= 1 && beta <= 10)) throw InputError("beta", "out of range", "[1, 10] or inf");
  check_range("delta", delta, 0, 1);
  check_range("gamma", gamma, 1, 3);
  check_range("tiptilt", tiptilt, 0, 1);
  if (remove_modes_first != 0 || remove_modes_last != 0) {
    if (remove_modes_first < 1 || remove_modes_last < remove_modes_first || remove_modes_last > 66)
      throw InputError("remove_modes", "must be Noll indices first..last", "1 <= first <= last <= 66");
  }
  check_range("pinhole_radius", pinhole_radius, 0.1, 10);
  const double min_sep = is_infinite(beta) ? 1.0 : std::max(1.0, beta);
  if (separation != 0) {
    if (!(separation >= min_sep && separation <= 50))
      throw InputError("separation", "out of range (beams may not overlap)", range_text(min_sep, 50) + " or 0 for the paper's default");
  }
  if (!(outer_scale > 0 && outer_scale <= 1e6)) throw InputError("outer_scale", "out of range", "(0, 1e6] telescope diameters");
  if (pupil_px < 8 || pupil_px > 1024) throw InputError("pupil_px", "out of range", "[8, 1024]");
  if (propagation_grid != 0 && (propagation_grid < 16 || propagation_grid > 2000000000L))
    throw InputError("propagation_grid", "out of range", "0 (automatic) or [16, 2e9] px");
  if (propagation_grid != 0 && !is_infinite(beta) && propagation_grid < beta * pupil_px)
    throw InputError("propagation_grid", "smaller than the stop", ">= beta * pupil_px");
  if (realisations < 1 || realisations > 1000000000L) throw InputError("realisations", "out of range", "[1, 1e9]");
  if (bins < 1 || bins > 100000) throw InputError("bins", "out of range", "[1, 100000]");
  if (atmosphere && realisations % bins != 0)
    throw InputError("bins", "does not divide realisations (" + std::to_string(realisations) + ")",
                     "a divisor of --realisations");
  if (threads < 0 || threads > 1024) throw InputError("threads", "out of range", "0 (all cores) or [1, 1024]");
  if (!(memory_limit_gib >= 0)) throw InputError("memory_limit_gib", "out of range", ">= 0");
}

nlohmann::json SimulationOptions::to_json() const {
  nlohmann::json j;
  j["alpha"] = alpha;
  if (is_infinite(beta)) j["beta"] = "inf"; else j["beta"] = beta;
  j["delta"] = delta;
  j["gamma"] = gamma;
  j["tiptilt"] = tiptilt;
  if (remove_modes_first > 0) j["remove_modes"] = {remove_modes_first, remove_modes_last};
  else j["remove_modes"] = nullptr;
  j["pinhole"] = pinhole;
  j["pinhole_radius"] = pinhole_radius;
  j["separation"] = effective_separation();
  j["atmosphere"] = atmosphere;
  j["outer_scale"] = outer_scale;
  j["pupil_px"] = pupil_px;
  j["propagation_grid"] = propagation_grid;
  j["realisations"] = realisations;
  j["bins"] = bins;
  j["seed"] = seed;
  j["threads"] = threads;
  j["memory_limit_gib"] = memory_limit_gib;
  return j;
}

SimulationOptions SimulationOptions::from_json(const nlohmann::json& j) { return from_json(j, SimulationOptions{}); }

SimulationOptions SimulationOptions::from_json(const nlohmann::json& j, SimulationOptions o) {
  if (!j.is_object()) throw InputError("config", "must be a JSON object", "{\"alpha\": 9, ...}");
  auto number = [&](const std::string& key, const nlohmann::json& v) -> double {
    if (v.is_number()) return v.get<double>();
    if (key == "beta" && v.is_string()) {
      const std::string s = v.get<std::string>();
      if (s == "inf" || s == "infinity" || s == "Inf") return std::numeric_limits<double>::infinity();
    }
    throw InputError(key, "must be a number", key == "beta" ? "[1, 10] or \"inf\"" : "a JSON number");
  };
  auto integer = [&](const std::string& key, const nlohmann::json& v) -> long long {
    if (!v.is_number_integer() && !v.is_number_unsigned()) throw InputError(key, "must be an integer", "a JSON integer");
    return v.get<long long>();
  };
  auto boolean = [&](const std::string& key, const nlohmann::json& v) -> bool {
    if (!v.is_boolean()) throw InputError(key, "must be true or false", "true, false");
    return v.get<bool>();
  };
  for (const auto& [key, v] : j.items()) {
    if (key == "alpha") o.alpha = number(key, v);
    else if (key == "beta") o.beta = number(key, v);
    else if (key == "delta") o.delta = number(key, v);
    else if (key == "gamma") o.gamma = number(key, v);
    else if (key == "tiptilt") o.tiptilt = number(key, v);
    else if (key == "remove_modes") {
      if (v.is_null()) { o.remove_modes_first = o.remove_modes_last = 0; }
      else if (v.is_array() && v.size() == 2) {
        o.remove_modes_first = static_cast<int>(integer(key, v[0]));
        o.remove_modes_last = static_cast<int>(integer(key, v[1]));
      } else throw InputError(key, "must be [first, last] or null", "[i, j] Noll indices");
    }
    else if (key == "pinhole") o.pinhole = boolean(key, v);
    else if (key == "pinhole_radius") o.pinhole_radius = number(key, v);
    else if (key == "separation") o.separation = number(key, v);
    else if (key == "atmosphere") o.atmosphere = boolean(key, v);
    else if (key == "outer_scale") o.outer_scale = number(key, v);
    else if (key == "pupil_px") o.pupil_px = static_cast<int>(integer(key, v));
    else if (key == "propagation_grid") o.propagation_grid = static_cast<long>(integer(key, v));
    else if (key == "realisations") o.realisations = static_cast<long>(integer(key, v));
    else if (key == "bins") o.bins = static_cast<int>(integer(key, v));
    else if (key == "seed") {
      if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
        throw InputError(key, "must be a non-negative integer", "[0, 2^64)");
      o.seed = v.get<std::uint64_t>();
    }
    else if (key == "threads") o.threads = static_cast<int>(integer(key, v));
    else if (key == "memory_limit_gib") o.memory_limit_gib = number(key, v);
    else
      throw InputError(key, "unknown configuration key",
                       "alpha, beta, delta, gamma, tiptilt, remove_modes, pinhole, pinhole_radius, separation, "
                       "atmosphere, outer_scale, pupil_px, propagation_grid, realisations, bins, seed, threads, "
                       "memory_limit_gib");
  }
  return o;
}

SimulationResult simulate(const SimulationOptions& options, const SimulationControl& control) {
  options.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  const Setup setup = make_setup(options);
  check_memory(options, setup);
  const engine::Engine engine(setup.engine);
  const int k_count = setup.engine.frequencies;
  const bool random = setup.engine.atmosphere;
  const long total = random ? options.realisations : 1;
  const int bin_count = random ? options.bins : 1;

  // Sums per realisation: |MTF(k)|^2 for every lag, then F.
  engine::RunPlan plan{total, bin_count, setup.threads, static_cast<std::size_t>(k_count) + 1};
  engine::RunControl run_control{control.progress, control.cancel, control.checkpoint_path,
                                     "pupilxt-simulate-checkpoint", fingerprint(options)};
  std::vector<engine::StageTimes> times(setup.threads);
  auto make_worker = [&]() -> engine::Accumulate {
    auto ws = std::shared_ptr<engine::Engine::Workspace>(engine.make_workspace().release(),
                                                             engine::Engine::WorkspaceDeleter{});
    auto mtf2 = std::make_shared<std::vector<double>>(k_count);
    engine::StageTimes* t = &times[omp_get_thread_num()];
    return [&engine, &options, ws, mtf2, t, k_count](long r, double* sums) {
      const double flux = engine.realise(options.seed, r, *ws, mtf2->data(), t);
      for (int k = 0; k < k_count; ++k) sums[k] += (*mtf2)[k];
      sums[k_count] += flux;
    };
  };
  const std::vector<engine::BinSums> bins = engine::run_realisations(plan, make_worker, run_control);

  SimulationResult result;
  result.options = options;
  result.propagation_grid = setup.engine.grid;
  result.propagation_grid_forced = setup.forced;
  result.propagation_grid_minimum = setup.grid_minimum;
  result.screen_px = engine.screen_px();
  result.image_grid = setup.engine.image_grid;
  result.separation_px = setup.separation_px;
  result.stop_px = setup.engine.stop ? 2 * engine.field_half() + 1 : 0;
  result.pinhole_radius_px = setup.engine.pinhole ? setup.engine.pinhole_radius_px : 0;
  result.pinhole_px = setup.engine.pinhole ? engine.combiner().pinhole_half() : 0;
  result.realisations = total;
  result.bins = bin_count;
  const double n2 = static_cast<double>(setup.engine.beams.size() * setup.engine.beams.size());
  result.spatial_frequency.resize(k_count);
  for (int k = 0; k < k_count; ++k) result.spatial_frequency[k] = static_cast<double>(k) / options.pupil_px;
  for (const auto& b : bins) {
    if (b.resumed) ++result.bins_resumed;
    std::vector<double> v(k_count);
    const double mean_f = b.sums[k_count] / b.realisations;
    for (int k = 0; k < k_count; ++k) v[k] = n2 * (b.sums[k] / b.realisations) / (mean_f * mean_f);
    result.v2_bins.push_back(std::move(v));
  }
  result.v2.assign(k_count, 0.0);
  result.v2_stderr.assign(k_count, 0.0);
  std::vector<double> column(bin_count);
  for (int k = 0; k < k_count; ++k) {
    for (int b = 0; b < bin_count; ++b) column[b] = result.v2_bins[b][k];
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
  const SimulationOptions& o = result.options;
  const Setup setup = make_setup(o);
  engine::EngineConfig config = setup.engine;
  config.grid = result.propagation_grid;
  const engine::Engine engine(config);
  const std::vector<images::FitsCard> cards = {
      {"ALPHA", o.alpha, "D / r0"},
      {"BETA", o.beta, "stop diameter / d (inf: no stop)"},
      {"DELTA", o.delta, "4 lambda z1 / (pi d^2), beam 0"},
      {"GAMMA", o.gamma, "beam 1 propagates delta / gamma"},
      {"TIPTILT", o.tiptilt, "fraction of tip/tilt removed"},
      {"L0_D", o.outer_scale, "outer scale / D"},
      {"SEPARATN", o.effective_separation(), "beam separation, beam diameters"},
      {"REALTOT", static_cast<long long>(result.realisations), "realisations in the curves"}};
  images::write_realisation_images(engine, o.seed, 0, directory, cards);
  images::write_curve_images(directory, 2, result.spatial_frequency, result.v2, cards);
}

}  // namespace pupilxt
