// bench_evaluate: the figures issue 4 asks for. (1) Screening: seconds per candidate for 10,000
// six-beam candidates once the term curves exist (their one-off simulation time is printed too).
// (2) The full n-beam evaluation of the 5-beam 0,3,9,11,16 at the paper's size (120-px pupil,
// 10,000 realisations) with and without the pinhole. (3) How the full evaluation's cost per
// realisation grows with the number of beams (3, 5, 7). (4) With --closure: the bispectrum's share
// of the 5-beam evaluation (#23: at most 10 %), its per-realisation triple products timed alone on
// the same number of beams and lags against the full evaluation's seconds per realisation. (5) With
// --detector: the detector's share of the same evaluation (#24: at most 20 %): layout_error (every
// baseline's noise and its crossover bisection), rank's per-candidate score at 10 magnitudes, and
// the pixel detector (each realisation's image on the pixels with its noise) against none.
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "evaluate/control.hpp"
#include "evaluate/bispectrum.hpp"

#include "pupilxt/evaluate.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/sampling.hpp"
#include "pupilxt/search.hpp"

using namespace pupilxt;

namespace {

double seconds_of(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Condition mroi(bool pinhole) {
  Condition c = Condition::mroi_worst_case();
  c.pinhole = pinhole;
  return c;
}

std::vector<Layout> six_beam_candidates(std::size_t count) {
  SearchOptions s;
  s.beams = 6;
  s.min_spacing = Rational{2, 1};
  s.max_length = Rational{37, 1};
  auto layouts = search_layouts(s).layouts;
  if (layouts.size() > count) layouts.erase(layouts.begin() + static_cast<long>(count), layouts.end());
  return layouts;
}

// The triple products of every triangle of n beams, as evaluate forms them once per realisation.
double triangle_seconds_per_realisation(int n, long repeats) {
  const int pairs = n * (n - 1) / 2;
  std::vector<std::complex<double>> terms(static_cast<std::size_t>(n) * n * pairs);
  for (std::size_t i = 0; i < terms.size(); ++i) terms[i] = {std::sin(0.7 * i), std::cos(1.3 * i)};
  std::vector<std::size_t> probe(static_cast<std::size_t>(pairs));
  for (int p = 0; p < pairs; ++p) probe[static_cast<std::size_t>(p)] = static_cast<std::size_t>(p);
  const auto triangles = evaluate::triangles_of(n, probe);
  const std::vector<std::complex<double>> object;
  std::vector<double> sums(evaluate::triangle_sum_count(triangles));
  const double s = seconds_of([&] {
    for (long r = 0; r < repeats; ++r)
      evaluate::accumulate_triangles({terms.data(), static_cast<std::size_t>(pairs), n, &object}, triangles, sums.data());
  });
  std::printf("  (checksum %g)\n", sums[0]);
  return s / repeats;
}

void detector_cost(const Sampling& o) {
  const Layout l = Layout::parse("0,3,9,11,16", Rational{1, 1}, "layout");
  const LayoutEvaluation e = evaluate_layout(l, {mroi(false)}, o);
  const double full = e.seconds;
  const Detector d;
  const int repeats = 20;
  double checksum = 0;
  const double error_s = seconds_of([&] {
    for (int r = 0; r < repeats; ++r) checksum += layout_error(e, d).worst_total();
  }) / repeats;
  const double score_s = seconds_of([&] {
    for (int r = 0; r < repeats; ++r) checksum += layout_error(e, d, false).worst_total();
  }) / repeats;
  std::printf("detector of 0,3,9,11,16 (%d px): evaluate %.2f s (%ld realisations, pupil %d px, threads %d); "
              "layout_error %.2f ms (with the crossovers' bisection) = %.3f %% of it; one magnitude's score without "
              "crossovers %.3f ms (rank: per candidate per magnitude)  (checksum %g)\n",
              d.pixels(16), full, o.realisations, o.pupil_px, o.thread_count(), 1e3 * error_s, 100 * error_s / full,
              1e3 * score_s, checksum);
  std::fflush(stdout);
  // The pixel detector (each realisation's image binned, its noise drawn, every baseline's power
  // spectrum): the same evaluation with it, timed again without it beside it (the machine's load
  // drifts; the figure is the pair's ratio).
  EvaluateControl with;
  with.pixel_detector = d;
  with.pixel_detector->simulate_pixels = true;
  double plain = 0, pixel = 0;
  LayoutEvaluation p;
  for (int pass = 0; pass < 2; ++pass) {
    plain += seconds_of([&] { evaluate_layout(l, {mroi(false)}, o); });
    pixel += seconds_of([&] { p = evaluate_layout(l, {mroi(false)}, o, with); });
  }
  const LayoutError pe = layout_error(p, d);
  const nlohmann::json mc = pe.to_json()["monte_carlo_worst"];
  std::printf("pixel detector: evaluate %.2f s without, %.2f s with it (two passes each, interleaved): +%.2f %%; "
              "worst sigma(V^2) per observation %.3e simulated, %.3e closed form (baseline %d-%d)\n",
              plain / 2, pixel / 2, 100 * (pixel / plain - 1), mc["sigma_v2"].get<double>(),
              mc["sigma_v2_closed_form"].get<double>(), mc["beams"][0].get<int>(), mc["beams"][1].get<int>());
}

void closure_cost(const Sampling& o) {
  const Layout l = Layout::parse("0,3,9,11,16", Rational{1, 1}, "layout");
  const double triple = triangle_seconds_per_realisation(l.beam_count(), 200000);
  std::printf("bispectrum of 0,3,9,11,16 (10 triangles): %.2f us per realisation\n", 1e6 * triple);
  for (bool pinhole : {false, true}) {
    const double s = seconds_of([&] { evaluate_layout(l, {mroi(pinhole)}, o); });
    const double per = s / o.realisations;
    std::printf("  pinhole %-3s: evaluate %.2f ms per realisation (%ld realisations, pupil %d px, threads %d, %.1f s): "
                "bispectrum %.3f %% of its CPU time (%.3f %% of its wall time)\n",
                pinhole ? "on" : "off", 1e3 * per, o.realisations, o.pupil_px, o.thread_count(), s,
                100 * triple / per / o.thread_count(), 100 * triple / per);
  }
}

std::string positions_of(const Layout& l) {
  std::string t;
  for (double x : l.positions_in_beam_diameters()) t += (t.empty() ? "" : ",") + std::to_string(static_cast<long>(x));
  return t;
}

// rank by the worst delta V^2 and by the worst closure-phase bias (#23 item 4), the same candidates,
// no cache (each computes its curves, screens and verifies), each timed whole.
void rank_cost(const Sampling& o, int beams, const std::string& max_length, bool pinhole) {
  RankOptions r;
  r.search.beams = beams;
  r.search.max_length = Rational::from_double(std::stod(max_length), "max_length");
  r.envelope = {mroi(pinhole)};
  r.sampling = o;
  r.cache_directory = "";
  double seconds[3] = {0, 0, 0};
  const RankMetric metrics[3] = {RankMetric::delta_v2, RankMetric::closure_phase, RankMetric::both};
  for (int m = 0; m < 3; ++m) {
    r.metric = metrics[m];
    RankResult result;
    seconds[m] = seconds_of([&] { result = rank_layouts(r); });
    long verified = 0;
    for (const auto& c : result.all) verified += c.verified;
    std::printf("  rank --metric %-13s: %.2f s (%zu candidates; curves + screening %.2f s, verification %.2f s of %ld "
                "layouts); best %s\n",
                to_string(metrics[m]), seconds[m], result.all.size(), result.screening_seconds,
                result.verification_seconds, verified,
                result.ranking.empty() ? "-" : positions_of(result.ranking[0].evaluation.layout).c_str());
  }
  std::printf("  closure_phase / delta_v2: %.2fx; both / delta_v2: %.2fx\n", seconds[1] / seconds[0], seconds[2] / seconds[0]);
  // The screening alone, on the last run's curves: per candidate without and with the triangles' model.
  RankResult last;
  r.metric = RankMetric::delta_v2;
  r.verify = 0;
  last = rank_layouts(r);
  double screen[2] = {0, 0};
  for (int closure = 0; closure < 2; ++closure)
    screen[closure] = seconds_of([&] {
      for (const auto& c : last.all) screen_layout(c.layout, last.curves, o, false, closure == 1);
    });
  std::printf("  screening per candidate: %.1f us by delta V^2, %.1f us with the closure-phase model (%.2fx)\n",
              1e6 * screen[0] / last.all.size(), 1e6 * screen[1] / last.all.size(), screen[1] / screen[0]);
}

// (1) Seconds per screened candidate once the term curves exist, without and with the pinhole.
void screening_cost(const Sampling& o, std::size_t candidates, long curve_realisations) {
  const auto layouts = six_beam_candidates(candidates);
  std::int64_t longest = 0;
  for (const auto& l : layouts) longest = std::max(longest, l.length_in_steps());
  std::printf("screening %zu six-beam candidates (spacing >= 2, lengths up to %lld), pupil %d px\n", layouts.size(),
              static_cast<long long>(longest), o.pupil_px);
  for (bool pinhole : {false, true}) {
    Sampling c = o;
    c.realisations = curve_realisations;
    c.image_grid = static_cast<int>(5000 + longest * o.pupil_px);
    ScreeningCurves curves;
    const double curve_s = seconds_of([&] {
      curves = screening_curves(mroi(pinhole), c, {6, 2 * longest * o.pupil_px, ""});
    });
    double worst = 0;
    const double screen_s = seconds_of([&] {
      for (const auto& l : layouts) worst = std::max(worst, screen_layout(l, {curves}, c, false).worst.delta_v2);
    });
    std::printf("  pinhole %-3s: curves %6.1f s (%ld realisations, %d lags), screening %.3f s = %.1f us/candidate\n",
                pinhole ? "on" : "off", curve_s, curve_realisations, curves.lags(), screen_s,
                1e6 * screen_s / layouts.size());
  }
}

// (2) The full evaluation of the 5-beam layout at the paper's size, without and with the pinhole.
void full_cost(const Sampling& o) {
  std::printf("full evaluation of 0,3,9,11,16, MROI worst case, %ld realisations, pupil %d px, threads %d\n",
              o.realisations, o.pupil_px, o.threads);
  for (bool pinhole : {false, true}) {
    const Layout l = Layout::parse("0,3,9,11,16", Rational{1, 1}, "layout");
    const double s = seconds_of([&] { evaluate_layout(l, {mroi(pinhole)}, o); });
    std::printf("  pinhole %-3s: %.1f s\n", pinhole ? "on" : "off", s);
  }
}

// (3) The full evaluation's cost per realisation against the number of beams.
void growth_cost(const Sampling& o, long growth_realisations) {
  std::printf("cost per realisation against beams (%ld realisations each, MROI worst case)\n", growth_realisations);
  const std::vector<std::string> growth = {"0,2,6", "0,3,9,11,16", "0,2,8,20,36,46,50"};
  for (const auto& text : growth) {
    const Layout l = Layout::parse(text, Rational{1, 1}, "layout");
    Sampling g = o;
    g.realisations = growth_realisations;
    for (bool pinhole : {false, true}) {
      const double s = seconds_of([&] { evaluate_layout(l, {mroi(pinhole)}, g); });
      std::printf("  n = %d (%s), pinhole %-3s: %.2f ms per realisation (%.1f s for 10,000)\n", l.beam_count(),
                  text.c_str(), pinhole ? "on" : "off", 1e3 * s / g.realisations, s / g.realisations * 10000);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_evaluate: screening throughput and full n-beam evaluation cost"};
  Sampling o;  // the paper's size: 120-px pupil, 10,000 realisations in 20 bins, seed 1
  long curve_realisations = 2000, growth_realisations = 1000;
  std::size_t candidates = 10000;
  bool skip_full = false, closure_only = false;
  app.add_option("--threads", o.threads, "threads (0 = all cores)");
  app.add_option("--pupil-px", o.pupil_px, "pupil px")->capture_default_str();
  app.add_option("--realisations", o.realisations, "realisations of the full evaluation")->capture_default_str();
  app.add_option("--curve-realisations", curve_realisations, "realisations of the screening curves")->capture_default_str();
  app.add_option("--growth-realisations", growth_realisations, "realisations per beam count")->capture_default_str();
  app.add_option("--candidates", candidates, "six-beam candidates screened")->capture_default_str();
  app.add_flag("--skip-full", skip_full, "skip the 10,000-realisation full evaluations");
  app.add_flag("--closure", closure_only, "only the bispectrum's share of the 5-beam evaluation (#23)");
  bool detector_only = false;
  app.add_flag("--detector", detector_only, "only the detector's share of the 5-beam evaluation (#24)");
  bool rank_only = false, rank_pinhole = false;
  int rank_beams = 5;
  std::string rank_length = "20";
  app.add_flag("--rank", rank_only, "only rank's cost by delta V^2 against by closure phase (#23)");
  app.add_option("--rank-beams", rank_beams, "beams of --rank's candidates")->capture_default_str();
  app.add_option("--rank-max-length", rank_length, "their largest length, beam diameters")->capture_default_str();
  app.add_flag("--rank-pinhole", rank_pinhole, "--rank with the pinhole");
  CLI11_PARSE(app, argc, argv);
  if (closure_only) {
    closure_cost(o);
    return 0;
  }
  if (detector_only) {
    detector_cost(o);
    return 0;
  }
  if (rank_only) {
    std::printf("rank of %d-beam candidates up to %s d, MROI worst case %s, %ld realisations, pupil %d px, threads %d\n",
                rank_beams, rank_length.c_str(), rank_pinhole ? "with pinhole" : "no pinhole", o.realisations, o.pupil_px,
                o.thread_count());
    rank_cost(o, rank_beams, rank_length, rank_pinhole);
    return 0;
  }

  screening_cost(o, candidates, curve_realisations);
  if (!skip_full) full_cost(o);
  growth_cost(o, growth_realisations);
  return 0;
}
