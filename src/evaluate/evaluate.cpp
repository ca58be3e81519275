// The full n-beam evaluation of one layout: per condition, one engine with every beam at its
// position, the MTF terms resolved at every baseline's peak, per-bin estimators of the measured
// V^2, the own term's V^2 and every other term's leak, then the worst over the envelope.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <memory>
#include <sstream>

#include "engine/lowering.hpp"
#include "engine/runner.hpp"
#include "evaluate/bispectrum.hpp"
#include "evaluate/control.hpp"
#include "evaluate/pixels.hpp"
#include "images/curves.hpp"
#include "images/snapshot.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/version.hpp"

namespace pupilxt {

namespace {

using cdouble = std::complex<double>;

// Where each baseline's figures sit in the per-realisation sums: [F piston-averaged, F direct],
// then per baseline [|X|^2 direct, |X_dc|^2, then |X_t|^2 for every fringe term t = 2p (baseline
// term) and 2p + 1 (mirror)], then the curve, then the triangles' triple products (bispectrum.hpp),
// then the pixel detector's (pixels.hpp; none without it, so the sums are as before).
struct SumLayout {
  int beams = 0, pairs = 0, baselines = 0, curve = 0, triangles = 0;
  std::size_t triangle_sums = 0;   // evaluate::triangle_sum_count: triple products, then closing leak pairs
  std::size_t object_groups = 0;   // per triangle, when EvaluateControl::object_terms (bispectrum.hpp)
  std::size_t pixel = 0;           // the pixel detector's sums (EvaluateControl::pixel_detector)
  std::size_t block() const { return 2 + 2 * static_cast<std::size_t>(pairs); }
  std::size_t base(int b) const { return 2 + b * block(); }
  std::size_t curve_base() const { return 2 + baselines * block(); }
  std::size_t triangle_base() const { return curve_base() + curve; }
  std::size_t object_base() const { return triangle_base() + triangle_sums; }
  std::size_t pixel_base() const { return object_base() + 2 * object_groups * triangles; }
  std::size_t width() const { return pixel_base() + pixel; }
};

// Why a checkpointed bin cannot come from these sums, or "": both fluxes are positive and differ
// by no more than the fringe terms' leak into lag 0 (a factor n^2 to spare), every other sum adds
// squared moduli (>= 0) and none exceeds n^2 F^2 for the bin's flux sum F (a term is at most the
// flux of its beams; n^2 to spare). With the curve, |MTF(0)|^2 = F^2 in each exposure, so by
// Cauchy-Schwarz its sum is at least F^2 / N: V^2(0) >= n^2 (room for the float transforms).
std::string implausible_bin(const engine::BinSums& b, const SumLayout& layout) {
  const double n2 = static_cast<double>(layout.beams) * layout.beams;
  if (!(b.sums[0] > 0 && b.sums[1] > 0)) return "a bin whose flux is not positive";
  if (!(b.sums[0] <= n2 * b.sums[1] && b.sums[1] <= n2 * b.sums[0])) return "a bin whose two fluxes disagree";
  const double f = std::max(b.sums[0], b.sums[1]), most = n2 * f * f;
  for (std::size_t i = 2; i < layout.triangle_base(); ++i)
    if (!(b.sums[i] >= 0 && b.sums[i] <= most)) return "a bin whose squared modulus is negative or beyond n^2 F^2";
  const double least = (1 - 1e-3) * b.sums[1] * b.sums[1] / static_cast<double>(b.realisations);
  if (layout.curve > 0 && !(b.sums[layout.curve_base()] >= least)) return "a bin whose V^2 at 0 is below n^2";
  for (std::size_t i = layout.pixel_base(); i < layout.width(); ++i)
    if (!std::isfinite(b.sums[i])) return "a bin whose pixel-detector sum is not finite";
  return evaluate::implausible_triangles(b, layout.triangle_base(), layout.pixel_base() - layout.triangle_base(), layout.beams);
}

struct ProbePlan {
  std::vector<Baseline> baselines;  // sorted by separation
  std::vector<int> pair;            // pair index of each baseline
  std::vector<int> term_lags;       // lags the combiner resolves
  std::vector<int> probe;           // per baseline: its index in term_lags

  // Per pair (Combiner::pair_index order): the term-lag index of its baseline's peak.
  std::vector<std::size_t> probe_of_pair() const {
    std::vector<std::size_t> out(pair.size());
    for (std::size_t b = 0; b < pair.size(); ++b) out[static_cast<std::size_t>(pair[b])] = static_cast<std::size_t>(probe[b]);
    return out;
  }
};

ProbePlan probe_plan(const Layout& layout, const std::vector<int>& px, bool all_lags, int frequencies) {
  ProbePlan p;
  p.baselines = layout.baselines();
  const int n = layout.beam_count();
  if (all_lags) {
    for (int k = 0; k < frequencies; ++k) p.term_lags.push_back(k);
  } else {
    p.term_lags.push_back(0);
  }
  for (const auto& b : p.baselines) {
    p.pair.push_back(combination::Combiner::pair_index(b.beam_i, b.beam_j, n));
    const int lag = px[b.beam_j] - px[b.beam_i];
    if (all_lags) {
      p.probe.push_back(lag);
    } else {
      p.probe.push_back(static_cast<int>(p.term_lags.size()));
      p.term_lags.push_back(lag);
    }
  }
  return p;
}

// One realisation's contribution to the sums. A resolved object (`object`: its visibility per
// pair; empty = a point source) weights each fringe term as the image does, w_p for pair p's
// baseline term and conj(w_p) for its mirror, and the direct sum is the simulated slice itself.
void accumulate_terms(const cdouble* terms, std::size_t q_count, double flux, bool random, const ProbePlan& plan,
                      const SumLayout& layout, const double* mtf2, const std::vector<cdouble>& object, double* sums) {
  const int n = layout.beams;
  const evaluate::TermView view{terms, q_count, n, &object};
  auto term = [&view](int t, std::size_t q) { return view.at(t, q); };
  auto dc_at = [&](std::size_t q) {
    cdouble dc(0, 0);
    for (int b = 0; b < n; ++b) dc += term(b, q);
    return dc;
  };
  auto fringe_power = [&](std::size_t q) {
    double p = 0;
    for (int t = n; t < n * n; ++t) p += std::norm(term(t, q));
    return p;
  };
  auto fringe_sum = [&](std::size_t q) {
    cdouble s(0, 0);
    for (int t = n; t < n * n; ++t) s += term(t, q);
    return s;
  };
  // The expectation over uniformly random beam pistons: distinct terms carry distinct piston
  // combinations, so they add in power and F is the DC term's value.
  sums[0] += dc_at(0).real();
  sums[1] += random ? flux : dc_at(0).real();
  for (int b = 0; b < layout.baselines; ++b) {
    const std::size_t q = static_cast<std::size_t>(plan.probe[b]);
    double* block = sums + layout.base(b);
    const cdouble dc = dc_at(q);
    if (random)
      block[0] += object.empty() ? std::norm(dc + fringe_sum(q)) : mtf2[plan.term_lags[q]];
    else
      block[0] += std::norm(dc) + fringe_power(q);
    block[1] += std::norm(dc);
    for (int t = n; t < n * n; ++t) block[2 + (t - n)] += std::norm(term(t, q));
  }
  double* curve = sums + layout.curve_base();
  for (int k = 0; k < layout.curve; ++k)
    curve[k] += random ? mtf2[k] : std::norm(dc_at(static_cast<std::size_t>(k))) + fringe_power(static_cast<std::size_t>(k));
}

using engine::bin_norm;
using engine::over_bins;

std::vector<BaselineCrosstalk> baseline_figures(const std::vector<engine::BinSums>& bins, const ProbePlan& plan,
                                                const SumLayout& layout, const Layout& geometry) {
  const int n = layout.beams;
  auto v2 = [&](std::size_t index) {
    return over_bins(bins, [&, index](const engine::BinSums& b) { return b.sums[index] * bin_norm(b, 0, n); });
  };
  std::vector<Baseline> by_pair(geometry.baselines().size());
  for (const auto& p : geometry.baselines()) by_pair[combination::Combiner::pair_index(p.beam_i, p.beam_j, n)] = p;
  std::vector<BaselineCrosstalk> out;
  for (int b = 0; b < layout.baselines; ++b) {
    const std::size_t base = layout.base(b);
    const std::size_t own = base + 2 + 2 * static_cast<std::size_t>(plan.pair[b]);
    const std::size_t end = base + layout.block();
    auto leaks_in_bin = [&](const engine::BinSums& s) {
      double sum = s.sums[base + 1];
      for (std::size_t t = base + 2; t < end; ++t)
        if (t != own) sum += s.sums[t];
      return sum * bin_norm(s, 0, n);
    };
    BaselineCrosstalk x;
    x.beam_i = plan.baselines[b].beam_i;
    x.beam_j = plan.baselines[b].beam_j;
    x.spatial_frequency = geometry.to_beam_diameters(plan.baselines[b].separation_in_steps);
    const auto own_v2 = v2(own), dc = v2(base + 1);
    const auto delta = over_bins(bins, leaks_in_bin);
    const auto measured = over_bins(bins, [&](const engine::BinSums& s) { return leaks_in_bin(s) + s.sums[own] * bin_norm(s, 0, n); });
    const auto direct = over_bins(bins, [&](const engine::BinSums& s) { return s.sums[base] * bin_norm(s, 1, n); });
    const auto delta_direct = over_bins(bins, [&](const engine::BinSums& s) { return (s.sums[base] - s.sums[own]) * bin_norm(s, 1, n); });
    const auto interference = over_bins(bins, [&](const engine::BinSums& s) {
      return (s.sums[base] - s.sums[own]) * bin_norm(s, 1, n) - leaks_in_bin(s);
    });
    x.v2_own = own_v2.mean, x.v2_own_stderr = own_v2.standard_error;
    x.v2_measured = measured.mean, x.v2_measured_stderr = measured.standard_error;
    x.delta_v2 = delta.mean, x.delta_v2_stderr = delta.standard_error;
    x.v2_measured_direct = direct.mean, x.v2_measured_direct_stderr = direct.standard_error;
    x.delta_v2_direct = delta_direct.mean, x.delta_v2_direct_stderr = delta_direct.standard_error;
    x.interference = interference.mean, x.interference_stderr = interference.standard_error;
    x.relative_delta_v2 = x.v2_own != 0 ? x.delta_v2 / x.v2_own : 0;
    x.dc = dc.mean, x.dc_stderr = dc.standard_error;
    for (int p = 0; p < layout.pairs; ++p)
      for (int mirror = 0; mirror < 2; ++mirror) {
        const std::size_t index = base + 2 + 2 * static_cast<std::size_t>(p) + mirror;
        if (index == own) continue;
        const auto leak = v2(index);
        const double centre = geometry.to_beam_diameters(by_pair[p].separation_in_steps) * (mirror ? -1 : 1);
        (mirror ? x.mirrored : x.baselines)
            .push_back({by_pair[p].beam_i, by_pair[p].beam_j, centre, centre - x.spatial_frequency, leak.mean,
                        leak.standard_error});
      }
    auto larger = [](const TermLeak& a, const TermLeak& b) { return a.delta_v2 > b.delta_v2; };
    std::stable_sort(x.baselines.begin(), x.baselines.end(), larger);
    std::stable_sort(x.mirrored.begin(), x.mirrored.end(), larger);
    out.push_back(std::move(x));
  }
  return out;
}

Curve curve_figures(const std::vector<engine::BinSums>& bins, const SumLayout& layout, int pupil_px) {
  Curve c;
  for (int k = 0; k < layout.curve; ++k) {
    const std::size_t index = layout.curve_base() + k;
    const auto m = over_bins(bins, [&](const engine::BinSums& b) { return b.sums[index] * bin_norm(b, 1, layout.beams); });
    c.spatial_frequency.push_back(static_cast<double>(k) / pupil_px);
    c.v2.push_back(m.mean);
    c.v2_stderr.push_back(m.standard_error);
  }
  return c;
}

nlohmann::json fingerprint(const Layout& layout, const std::vector<int>& px, const Condition& c, const Sampling& s,
                           int image_grid, bool curves, const std::vector<cdouble>& object, std::size_t object_groups,
                           const evaluate::PixelStage* pixels, int pixel_channel) {
  nlohmann::json f = {{"positions_px", px}, {"condition", c.to_json(layout.beam_count())}, {"sampling", s.numbers_key()},
                      {"image_grid", image_grid}, {"curves", curves}, {"version", kVersion}};
  if (!object.empty()) f["object_visibility"] = object_visibility_json(object);  // point-source checkpoints as before
  // Sums of three or more beams hold the triangles' triple products since #23 and their closing
  // pairs of leaks since its breakdown: a checkpoint written before them (another layout of sums)
  // is refused as written for different parameters.
  if (layout.beam_count() >= 3) {
    f["triangle_sums"] = static_cast<int>(evaluate::kTriangleSums);
    f["triangle_leak_pair_sums"] = 2;
  }
  if (object_groups > 0) f["object_groups"] = object_groups;   // the object-resolved triple products
  // The pixel detector's sums follow the others: a checkpoint with them is refused without, and
  // one without them with a detector (the key's absence is the older fingerprint).
  if (pixels) f["pixel_detector"] = {{"detector", pixels->detector().to_json()}, {"channel", pixel_channel}};
  return f;
}

// The pixel detector of a random condition (EvaluateControl::pixel_detector), or none.
std::unique_ptr<const evaluate::PixelStage> pixel_stage(const Layout& layout, const ProbePlan& plan, bool random,
                                                        const engine::EngineConfig& config, const EvaluateControl& control) {
  if (!random || !control.pixel_detector) return nullptr;
  std::vector<double> baselines;
  for (const auto& b : plan.baselines) baselines.push_back(layout.to_beam_diameters(b.separation_in_steps));
  const int n = layout.beam_count();
  std::vector<std::size_t> of_pair(plan.pair.size());  // pair index -> baseline index
  for (std::size_t b = 0; b < plan.pair.size(); ++b) of_pair[static_cast<std::size_t>(plan.pair[b])] = b;
  auto baseline = [&](int i, int j) { return of_pair[static_cast<std::size_t>(combination::Combiner::pair_index(i, j, n))]; };
  std::vector<evaluate::PixelTriangleSpec> triangles;  // lexicographic, as the closure figures
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) triangles.push_back({i, j, k, baseline(i, j), baseline(j, k), baseline(i, k)});
  return std::make_unique<const evaluate::PixelStage>(*control.pixel_detector, n, baselines, layout.length_in_beam_diameters(),
                                                      config.pupil_px, config.frequencies, control.pixel_channel,
                                                      std::move(triangles));
}

// The run's control: progress, cancel, its checkpoint and what a checkpoint must match.
engine::RunControl run_control(const EvaluateControl& control, const std::string& stage, const std::string& checkpoint,
                               const SumLayout& sums) {
  engine::RunControl rc;
  if (control.progress) rc.progress = [&control, stage](long done, long all) { control.progress(stage, done, all); };
  rc.cancel = control.cancel;
  rc.checkpoint_path = checkpoint;
  rc.checkpoint_is_cache = control.checkpoint_is_cache;
  rc.checkpoint_format = "pupilxt-evaluate-checkpoint";
  rc.communicator = control.communicator;
  rc.implausible = [sums](const engine::BinSums& b) { return implausible_bin(b, sums); };
  return rc;
}

ConditionEvaluation evaluate_condition(const Layout& layout, const std::vector<int>& px, const Condition& condition,
                                       const Sampling& s, const EvaluateControl& control, const std::string& stage,
                                       const std::string& checkpoint) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool random = engine::is_random(condition);
  engine::EngineConfig lowered = engine::engine_config(px, condition, s);
  const ProbePlan plan = probe_plan(layout, px, !random, lowered.frequencies);
  lowered.term_lags = plan.term_lags;
  lowered.pair_weights = control.object_visibility;
  const auto config = std::make_shared<const engine::EngineConfig>(std::move(lowered));
  const std::size_t q_count = plan.term_lags.size();
  const int n = layout.beam_count();
  const std::vector<evaluate::Triangle> triangles = evaluate::triangles_of(n, plan.probe_of_pair());
  const evaluate::ObjectGroups groups(n);
  const bool object_terms = control.object_terms && control.object_visibility.empty() && !triangles.empty();
  const auto pixels = pixel_stage(layout, plan, random, *config, control);
  SumLayout sums{n, n * (n - 1) / 2, static_cast<int>(plan.baselines.size()), control.curves ? config->frequencies : 0,
                 static_cast<int>(triangles.size()), evaluate::triangle_sum_count(triangles), object_terms ? groups.count : 0,
                 pixels ? pixels->sum_count() : 0};
  const std::size_t slice_count = pixels ? static_cast<std::size_t>(config->frequencies) : 0;
  const double terms_bytes = 16.0 * static_cast<double>(q_count) * n * n + 16.0 * static_cast<double>(slice_count);
  const engine::RunPlan run = engine::RunPlan::of(s, random, sums.width(), terms_bytes);
  const std::unique_ptr<engine::Engine> engine = engine::make_engine(*config, run);
  engine::RunControl rc = run_control(control, stage, checkpoint, sums);
  rc.fingerprint = fingerprint(layout, px, condition, s, config->image_grid, control.curves, control.object_visibility,
                               sums.object_groups, pixels.get(), control.pixel_channel);
  const std::vector<cdouble>& object = control.object_visibility;
  const bool need_mtf = random && (control.curves || !object.empty());
  auto make_worker = [&]() -> engine::Accumulate {
    auto terms = std::make_shared<std::vector<cdouble>>(q_count * n * n);
    auto mtf2 = std::make_shared<std::vector<double>>(need_mtf ? config->frequencies : 0);
    auto slice = std::make_shared<std::vector<cdouble>>(slice_count);
    auto frame = std::make_shared<std::pair<std::vector<double>, std::vector<double>>>();  // mean, counts
    return [&, terms, mtf2, slice, frame](long r, engine::Engine::Workspace& work, double* sums_out) {
      const double flux = engine->realise(s.seed, r, work,
                                          {need_mtf ? mtf2->data() : nullptr, terms->data(), pixels ? slice->data() : nullptr});
      accumulate_terms(terms->data(), q_count, flux, random, plan, sums, mtf2->data(), object, sums_out);
      evaluate::accumulate_triangles({terms->data(), q_count, n, &object}, triangles, sums_out + sums.triangle_base());
      if (object_terms) evaluate::accumulate_object_terms({terms->data(), q_count, n, &object}, triangles, groups, sums_out + sums.object_base());
      if (pixels) pixels->accumulate(slice->data(), s.seed, r, frame->first, frame->second, sums_out + sums.pixel_base());
    };
  };
  const auto bins = engine::run_realisations(*engine, run, make_worker, rc);
  ConditionEvaluation e;
  e.condition = condition;
  e.baselines = baseline_figures(bins, plan, sums, layout);
  if (control.curves) e.curve = curve_figures(bins, sums, s.pupil_px);
  e.triangles = evaluate::closure_figures(bins, sums.triangle_base(), triangles, n);
  if (object_terms) evaluate::object_terms(bins, sums.object_base(), groups, e.triangles);
  if (pixels) {
    std::vector<std::size_t> direct;
    for (int b = 0; b < sums.baselines; ++b) direct.push_back(sums.base(b));
    e.pixel_noise = pixels->figures(bins, sums.pixel_base(), direct, 1);
    e.pixel_triangles = pixels->triangle_figures(bins, sums.pixel_base());
  }
  e.realisations = run.realisations;
  e.bins = run.bins;
  e.image_grid = config->image_grid;
  e.propagation_grid = config->grid;
  e.engine = config;
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

}  // namespace

std::vector<int> positions_in_pixels(const Layout& layout, int pupil_px) {
  std::vector<int> px;
  const Rational& step = layout.grid_step();
  for (std::int64_t m : layout.marks_in_steps()) {
    const std::int64_t scaled = m * step.numerator * pupil_px;
    if (scaled % step.denominator != 0)
      throw InputError("pupil_px", "puts a beam between two pixels (grid step " + step.to_string() + ")",
                       "a pupil size that makes every position a whole number of pixels");
    px.push_back(static_cast<int>(scaled / step.denominator));
  }
  return px;
}

void check_layout_for(const Layout& layout, const std::vector<Condition>& envelope, const std::string& field) {
  if (const auto r = layout.first_redundancy()) throw InputError(field, describe(*r, layout), "a non-redundant layout");
  const auto marks = layout.marks_in_steps();
  for (std::size_t c = 0; c < envelope.size(); ++c) {
    const double beta = envelope[c].has_stop() ? envelope[c].beta : 1.0;  // beams are d wide
    for (std::size_t j = 1; j < marks.size(); ++j) {
      const double spacing = layout.to_beam_diameters(marks[j] - marks[j - 1]);
      if (spacing + 1e-9 < beta) {
        std::ostringstream msg;
        msg << "beams " << j - 1 << " and " << j << " are " << spacing << " beam diameters apart, closer than the stop"
            << " diameter beta = " << beta << " of condition '" << envelope[c].label() << "'";
        throw InputError(field, msg.str(), "adjacent spacings >= beta (>= 1 without a stop)");
      }
    }
  }
}

namespace {

// Per triangle the condition with the largest |closure-phase bias|, and the worst triangle.
void summarise_worst_triangles(LayoutEvaluation& e) {
  e.triangles.clear();
  e.triangle_condition.clear();
  auto size = [](const TriangleClosure& t) { return std::abs(t.closure_phase_bias_deg); };
  const std::size_t count = e.per_condition[0].triangles.size();
  for (const auto& c : e.per_condition)
    if (c.triangles.size() != count) return;  // not simulated alike (a screened condition has none)
  for (std::size_t t = 0; t < count; ++t) {
    int worst = 0;
    for (std::size_t c = 1; c < e.per_condition.size(); ++c)
      if (size(e.per_condition[c].triangles[t]) > size(e.per_condition[worst].triangles[t])) worst = static_cast<int>(c);
    e.triangles.push_back(e.per_condition[worst].triangles[t]);
    e.triangle_condition.push_back(worst);
    if (e.worst.triangle < 0 || size(e.triangles[t]) > size(e.triangles[e.worst.triangle])) e.worst.triangle = static_cast<int>(t);
  }
}

}  // namespace

void summarise_worst(LayoutEvaluation& e) {
  e.baselines.clear();
  e.baseline_condition.clear();
  if (e.per_condition.empty()) return;
  const std::size_t count = e.per_condition[0].baselines.size();
  for (std::size_t b = 0; b < count; ++b) {
    int worst = 0;
    for (std::size_t c = 1; c < e.per_condition.size(); ++c)
      if (e.per_condition[c].baselines[b].delta_v2 > e.per_condition[worst].baselines[b].delta_v2) worst = static_cast<int>(c);
    e.baselines.push_back(e.per_condition[worst].baselines[b]);
    e.baseline_condition.push_back(worst);
  }
  std::size_t w = 0;
  for (std::size_t b = 1; b < count; ++b)
    if (e.baselines[b].delta_v2 > e.baselines[w].delta_v2) w = b;
  const auto& x = e.baselines[w];
  e.worst = {x.delta_v2, x.delta_v2_stderr, x.beam_i, x.beam_j, x.spatial_frequency, e.baseline_condition[w]};
  summarise_worst_triangles(e);
}

LayoutEvaluation evaluate_layout(const Layout& layout, const std::vector<Condition>& envelope, const Sampling& s,
                                 const EvaluateControl& control, const std::string& name) {
  const auto t0 = std::chrono::steady_clock::now();
  s.validate();
  if (envelope.empty()) throw InputError("conditions", "is empty", "at least one condition");
  for (std::size_t c = 0; c < envelope.size(); ++c)
    envelope[c].validate(layout.beam_count(), envelope.size() == 1 ? "condition." : "conditions[" + std::to_string(c) + "].");
  check_layout_for(layout, envelope, "layout");
  const std::size_t pairs = static_cast<std::size_t>(layout.beam_count()) * (layout.beam_count() - 1) / 2;
  const auto& object = control.object_visibility;
  if (!object.empty() && object.size() != pairs)
    throw InputError("object_visibility", "has " + std::to_string(object.size()) + " values for " + std::to_string(pairs) +
                                              " pairs of pupil positions",
                     "one complex visibility per pair (0,1), (0,2), ..., (n-2,n-1), or none (a point source)");
  for (const cdouble& v : object)
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag()))
      throw InputError("object_visibility", "has a value that is not finite", "finite complex visibilities");
  LayoutEvaluation e;
  e.name = name;
  e.layout = layout;
  e.sampling = s;
  e.curves = control.curves;
  e.object_visibility = object;
  e.positions_px = positions_in_pixels(layout, s.pupil_px);
  for (std::size_t c = 0; c < envelope.size(); ++c) {
    const std::string stage = "condition " + std::to_string(c + 1) + "/" + std::to_string(envelope.size());
    const std::string checkpoint = control.checkpoint_path.empty() ? "" : condition_checkpoint_path(control.checkpoint_path, c);
    e.per_condition.push_back(evaluate_condition(layout, e.positions_px, envelope[c], s, control, stage, checkpoint));
  }
  summarise_worst(e);
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

LayoutEvaluation evaluate_layout(const Layout& layout, const std::vector<Condition>& envelope, const Sampling& s,
                                 const Control& control, const std::string& name) {
  return evaluate_layout(layout, envelope, s, EvaluateControl{control}, name);
}

LayoutEvaluation run(const EvaluateOptions& options, const Control& control) {
  EvaluateControl c{control};
  c.curves = options.curves;
  c.object_terms = options.object_terms;
  c.pixel_detector = options.pixel_detector;
  if (c.pixel_detector) c.pixel_detector->validate("pixel_detector.");  // a front end's own check may be absent (Python's attributes)
  return evaluate_layout(options.layout, options.envelope, options.sampling, c, options.name);
}

std::string condition_checkpoint_path(const std::string& path, std::size_t c) { return path + ".c" + std::to_string(c); }

void write_evaluation_images(const LayoutEvaluation& e, const std::string& directory) {
  std::ostringstream layout;
  for (double x : e.layout.positions_in_beam_diameters()) layout << (layout.tellp() > 0 ? " " : "") << x;
  for (std::size_t c = 0; c < e.per_condition.size(); ++c) {
    const ConditionEvaluation& ce = e.per_condition[c];
    if (!ce.engine) throw InputError("save_images", "the evaluation was screened, not simulated", "a verified evaluation");
    const engine::Engine engine(*ce.engine);
    std::vector<images::FitsCard> cards = images::condition_cards(ce.condition, e.layout.beam_count());
    cards.push_back({"LAYOUT", layout.str(), "beam positions, beam diameters"});
    cards.push_back({"REALTOT", static_cast<long long>(ce.realisations), "realisations in the curves"});
    const std::string dir = e.per_condition.size() == 1 ? directory : directory + "/condition-" + std::to_string(c);
    images::write_realisation_images(engine, e.sampling.seed, 0, dir, cards);
    images::write_curve_images(dir, e.layout.beam_count(), ce.curve.spatial_frequency, ce.curve.v2, cards);
  }
}

}  // namespace pupilxt
