// Benchmark of assign's propagation-delta models (docs/assign.md, "Per-telescope propagation"):
// the cost of the per-position model (one layout evaluation), of per-telescope deltas (one
// stacked simulation per hour angle) and of the interpolated option (delta_snapshots = K: K
// simulations, the other hour angles interpolated), and what each gives: the best assignment,
// its worst calibrated error, and the interpolated option's error against the full computation.
//   bench_telescope_delta [--mirc-x] [--delta-snapshots K,...] [--pupil-px N] [--realisations N] [--bins N] [--threads T]
// Default: a small case (4 CHARA telescopes on 0,2,7,10, 32 px, 400 realisations, a few seconds).
// --mirc-x: the MIRC-X closing case of #22 (chara-mirc-x, the six telescopes, ud:2 at declination
// 30, hour angles -3:3:7, 1.65 um) at the default sampling (120 px, 10,000 realisations: about
// half an hour per option on 2 cores) unless the sampling flags say otherwise.
// Every option scores the same V^2 breakdowns' assignments exhaustively by the absolute error;
// the per-position evaluation is the layout's at the condition's deltas (no closure terms).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "evaluate/control.hpp"
#include "engine/lowering.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/io.hpp"

using namespace pupilxt;

namespace {

struct Case {
  Layout layout{{0, 1}, Rational{1, 1}};
  AssignOptions observation;
  Sampling sampling;
};

Case small_case() {
  Case c;
  c.layout = Layout({0, 2, 7, 10}, Rational{1, 1});
  c.observation.array = resolve_array("chara", "array");
  c.observation.telescopes = c.observation.array.telescopes({"S1", "E1", "W1", "W2"}, "telescopes");
  c.sampling.pupil_px = 32;
  c.sampling.realisations = 400;
  c.sampling.bins = 4;
  return c;
}

Case mirc_x_case() {
  Case c;
  c.layout = resolve_layout_on_any_grid("chara-mirc-x", "layout");
  c.observation.array = resolve_array("chara", "array");
  c.observation.telescopes = c.observation.array.telescopes({}, "telescopes");
  return c;
}

std::string names(const Array& array, const std::vector<int>& stations) {
  std::string out;
  for (int s : stations) out += (out.empty() ? "" : " ") + array.stations[s].name;
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string key(const std::vector<int>& telescopes) {
  std::string k;
  for (int t : telescopes) k += std::to_string(t) + ",";
  return k;
}

// The interpolated option against the full computation: the largest relative change of any
// assignment's score, where the full run's best lands in its ranking, and the largest change of
// the best assignment's calibrated V^2 over snapshots and baselines (beside the full run's largest
// standard error of it).
void compare(const AssignResult& full, const AssignResult& cheap) {
  std::map<std::string, double> score;
  for (const auto& a : full.ranking) score[key(a.telescope_of_position)] = a.score;
  double worst_relative = 0;
  int rank_of_full_best = -1;
  for (std::size_t k = 0; k < cheap.ranking.size(); ++k) {
    const auto& a = cheap.ranking[k];
    const double s = score.at(key(a.telescope_of_position));
    worst_relative = std::max(worst_relative, std::abs(a.score - s) / s);
    if (a.telescope_of_position == full.best.assignment.telescope_of_position) rank_of_full_best = static_cast<int>(k) + 1;
  }
  double v2_change = 0, largest_stderr = 0;
  const AssignmentDetail& f = full.best;
  // Snapshot by snapshot, when both pick the same best assignment (the details are of the best).
  if (cheap.best.assignment.telescope_of_position == f.assignment.telescope_of_position)
    for (std::size_t s = 0; s < f.snapshots.size(); ++s)
      for (std::size_t b = 0; b < f.snapshots[s].baselines.size(); ++b) {
        const auto& x = f.snapshots[s].baselines[b];
        const auto& y = cheap.best.snapshots[s].baselines[b];
        v2_change = std::max(v2_change, std::abs(y.v2_calibrated - x.v2_calibrated));
        largest_stderr = std::max(largest_stderr, x.v2_calibrated_stderr);
      }
  std::printf("    against the full computation: scores of all %zu assignments within %.2f %% (largest relative change); "
              "the full run's best ranks %d here\n", cheap.ranking.size(), 100 * worst_relative, rank_of_full_best);
  if (cheap.best.assignment.telescope_of_position == f.assignment.telescope_of_position)
    std::printf("    same best assignment; its calibrated V2 moves by at most %.3e (the full run's largest standard error: %.3e)\n",
                v2_change, largest_stderr);
  else
    std::printf("    a different best assignment (the full run's: %s)\n", names(full.options.array, f.assignment.telescope_of_position).c_str());
}

void report(const char* what, const AssignResult& r, double simulation_seconds, long runs) {
  const auto& b = r.best.assignment;
  std::printf("  %-28s %8.1f s (%ld simulations)  best %-24s worst error %.4e  worst assignment %.4e\n", what,
              simulation_seconds, runs, names(r.options.array, b.telescope_of_position).c_str(), b.worst_error,
              r.worst.assignment.worst_error);
}

std::vector<int> parse_counts(const char* text) {
  std::vector<int> out;
  std::string s = text;
  std::size_t from = 0;
  while (from <= s.size()) {
    const std::size_t comma = s.find(',', from);
    out.push_back(std::atoi(s.substr(from, comma == std::string::npos ? std::string::npos : comma - from).c_str()));
    if (comma == std::string::npos) break;
    from = comma + 1;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool mirc_x = false;
  std::vector<int> counts{2, 3, 4};
  int pupil_px = 0, bins = 0, threads = 0;
  long realisations = 0;
  for (int k = 1; k < argc; ++k) {
    const bool value = k + 1 < argc;
    if (!std::strcmp(argv[k], "--mirc-x")) mirc_x = true;
    else if (!std::strcmp(argv[k], "--delta-snapshots") && value) counts = parse_counts(argv[++k]);
    else if (!std::strcmp(argv[k], "--pupil-px") && value) pupil_px = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--realisations") && value) realisations = std::atol(argv[++k]);
    else if (!std::strcmp(argv[k], "--bins") && value) bins = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--threads") && value) threads = std::atoi(argv[++k]);
    else {
      std::fprintf(stderr, "usage: bench_telescope_delta [--mirc-x] [--delta-snapshots K,...] [--pupil-px N] "
                           "[--realisations N] [--bins N] [--threads T]\n");
      return 2;
    }
  }
  try {
    Case c = mirc_x ? mirc_x_case() : small_case();
    if (pupil_px) c.sampling.pupil_px = pupil_px;
    if (realisations) c.sampling.realisations = realisations;
    if (bins) c.sampling.bins = bins;
    c.sampling.threads = threads;
    AssignOptions& o = c.observation;
    o.target.set_model_from_text("ud:2", "target");
    o.target.declination_deg = 30;
    o.target.set_hour_angles_from_text("-3:3:7", "hour_angles");
    o.target.wavelengths_um = {1.65};
    o.top = 1000;   // every assignment ranked, to compare the options on all of them
    o.threads = threads;
    const std::vector<Condition> envelope{Condition::mroi_worst_case()};
    std::printf("%s: layout of %d beams, telescopes %s, ud:2 mas at declination 30, hour angles -3:3:7, 1.65 um; "
                "%d px, %ld realisations in %d bins, %d threads\n",
                mirc_x ? "MIRC-X case" : "small case", c.layout.beam_count(), names(o.array, o.telescopes).c_str(),
                c.sampling.pupil_px, c.sampling.realisations, c.sampling.bins, threads_used(threads));

    auto t0 = std::chrono::steady_clock::now();
    EvaluateControl control;
    control.curves = false;
    const LayoutEvaluation evaluation = evaluate_layout(c.layout, envelope, c.sampling, control);
    const double evaluation_seconds = seconds_since(t0);
    std::vector<LeakMatrix> leaks;
    for (const auto& x : evaluation.per_condition) leaks.push_back(LeakMatrix::from(x));
    o.paths.delta_model = "per_position";
    const AssignResult per_position = search_assignments(c.layout, leaks, {}, o);
    report("per position", per_position, evaluation_seconds, 1);

    o.paths.delta_model = "per_telescope";
    const long longest_px = positions_in_pixels(c.layout, c.sampling.pupil_px).back();
    const int grid = engine::image_grid(c.sampling, static_cast<int>(longest_px));
    const TelescopeDeltas full_deltas = telescope_deltas(o, envelope, {}, c.sampling, 2 * longest_px, grid);
    const AssignResult full = search_assignments(c.layout, full_deltas, o);
    report("per telescope (every HA)", full, full_deltas.seconds, full_deltas.engine_runs);
    std::printf("    best assignment's worst error: per telescope %.4e, per position %.4e (ratio %.3f)\n",
                full.best.assignment.worst_error, per_position.best.assignment.worst_error,
                full.best.assignment.worst_error / per_position.best.assignment.worst_error);

    for (int k : counts) {
      o.paths.delta_snapshots = k;
      o.paths.validate();
      const TelescopeDeltas deltas = telescope_deltas(o, envelope, {}, c.sampling, 2 * longest_px, grid);
      const AssignResult cheap = search_assignments(c.layout, deltas, o);
      const std::string label = "interpolated, K = " + std::to_string(k);
      report(label.c_str(), cheap, deltas.seconds, deltas.engine_runs);
      std::printf("    best assignment's worst error %.4e against the full computation's %.4e (%+.2f %%)\n",
                  cheap.best.assignment.worst_error, full.best.assignment.worst_error,
                  100 * (cheap.best.assignment.worst_error / full.best.assignment.worst_error - 1));
      compare(full, cheap);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_telescope_delta: %s\n", e.what());
    return 1;
  }
  return 0;
}
