// rank_layouts(): candidates (search or list) -> screening curves per condition (cached) ->
// screened worst delta V^2 of every candidate -> the best `verify` re-run by the full evaluation
// with independent realisations, until the best `verify` after re-sorting are all verified ->
// ranking, Pareto front of length against worst crosstalk.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <tuple>
#include <utility>

#include "engine/lowering.hpp"
#include "evaluate/control.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"
#include "rank/cache.hpp"
#include "rank/noise.hpp"

namespace pupilxt {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double largest_stop(const std::vector<Condition>& envelope) {
  double beta = 1;
  for (const auto& c : envelope)
    if (c.has_stop()) beta = std::max(beta, c.beta);
  return beta;
}

// beta rounded up to whole grid steps.
std::int64_t steps_at_least(double beta, const Rational& step) {
  return static_cast<std::int64_t>(std::ceil(beta / step.to_double() - 1e-9));
}

Rational in_beam_diameters(std::int64_t steps, const Rational& step) { return {steps * step.numerator, step.denominator}; }

struct Candidates {
  std::vector<Layout> layouts;
  std::int64_t shortest_px = 0, longest_px = 0;  // lengths at the sampling's pupil_px
  nlohmann::json query;
  double seconds = 0;
};

Candidates searched_candidates(const RankOptions& o, const EvaluateControl& control) {
  const auto t0 = std::chrono::steady_clock::now();
  SearchOptions s = o.search;
  s.communicator = control.communicator;
  s.memory_limit_gib = o.sampling.memory_limit_gib;  // one memory rule for the listing and the engine
  const Rational step = s.grid_step;
  const double beta = largest_stop(o.envelope);
  const std::int64_t spacing = steps_at_least(beta, step);
  if (s.min_spacing && s.min_spacing->to_double() + 1e-9 < beta)
    throw InputError("min_spacing", "is below the stop diameter beta = " + Rational::from_double(beta, "beta").to_string(),
                     ">= the largest beta of the conditions");
  if (!s.min_spacing) s.min_spacing = in_beam_diameters(spacing, step);
  Candidates c;
  if (!s.max_length && !s.slack) {
    // Up to the shortest crosstalk-resilient layout: every MTF term at least beta from the next.
    SearchOptions resilient = s;
    const std::int64_t gap = std::max(steps_at_least(beta, step), s.gap ? steps_of(*s.gap, step, "gap") : 1);
    resilient.gap = in_beam_diameters(gap, step);
    resilient.progress = nullptr;
    s.max_length = in_beam_diameters(optimal_length_in_steps(resilient), step);
  }
  const SearchResult summary = search_layouts(s);
  c.layouts = summary.layouts;
  c.query = summary.query;  // the search as run: the stop's spacing and the resilient length filled in
  c.query["candidates_file"] = nullptr;
  c.seconds = seconds_since(t0);
  return c;
}

Candidates given_candidates(const RankOptions& o) {
  Candidates c;
  c.layouts = o.candidates;
  std::map<std::vector<double>, std::size_t> seen;  // positions -> the first candidate with them
  for (std::size_t i = 0; i < c.layouts.size(); ++i) {
    if (c.layouts[i].beam_count() != c.layouts[0].beam_count())
      throw InputError("candidates[" + std::to_string(i) + "]", "has a different number of beams",
                       std::to_string(c.layouts[0].beam_count()) + " beams like the first candidate");
    check_layout_for(c.layouts[i], o.envelope, "candidates[" + std::to_string(i) + "]");
    // A layout twice would be ranked twice, #1 and #2 (issue #21).
    const auto [first, fresh] = seen.emplace(c.layouts[i].positions_in_beam_diameters(), i);
    if (!fresh)
      throw InputError("candidates[" + std::to_string(i) + "]",
                       "is the same layout as candidates[" + std::to_string(first->second) + "]", "each layout once");
  }
  c.query = {{"beams", c.layouts[0].beam_count()}, {"candidates", c.layouts.size()}};
  return c;
}

std::int64_t length_px(const Layout& l, int pupil_px) { return positions_in_pixels(l, pupil_px).back(); }

// A candidate's ranking value and what breaks its ties before the next-worst baseline: (score, 0)
// for delta V^2, the total error and assignments; (worst |closure-phase bias|, worst delta V^2);
// (Pareto layer, worst delta V^2).
using RankKey = std::pair<double, double>;

// Best first: the key, then the next-worst baseline's delta V^2, then the shorter layout, then the marks.
bool better(const RankKey& a_worst, double a_next, const Layout& a, const RankKey& b_worst, double b_next,
            const Layout& b) {
  if (a_worst != b_worst) return a_worst < b_worst;
  if (a_next != b_next) return a_next < b_next;
  if (a.length_in_beam_diameters() != b.length_in_beam_diameters())
    return a.length_in_beam_diameters() < b.length_in_beam_diameters();
  return a.positions_in_beam_diameters() < b.positions_in_beam_diameters();
}

// Whether a is at least as good as b in length, worst delta V^2 and worst closure-phase bias, and
// better in one.
bool dominates(const CandidateSummary& a, const CandidateSummary& b) {
  const double la = a.layout.length_in_beam_diameters(), lb = b.layout.length_in_beam_diameters();
  const bool no_worse = la <= lb && a.worst_delta_v2 <= b.worst_delta_v2 &&
                        a.worst_closure_phase_bias_deg <= b.worst_closure_phase_bias_deg;
  return no_worse && (la < lb || a.worst_delta_v2 < b.worst_delta_v2 ||
                      a.worst_closure_phase_bias_deg < b.worst_closure_phase_bias_deg);
}

// Length against the metric's crosstalk figure (delta V^2 or closure-phase bias), shortest first;
// for `both` every candidate no other dominates in the three (dominates()), by length.
std::vector<int> pareto_front(const std::vector<CandidateSummary>& all, RankMetric metric) {
  std::vector<int> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  auto value = [metric](const CandidateSummary& c) {
    return metric == RankMetric::closure_phase ? c.worst_closure_phase_bias_deg : c.worst_delta_v2;
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const double la = all[a].layout.length_in_beam_diameters(), lb = all[b].layout.length_in_beam_diameters();
    return la != lb ? la < lb : value(all[a]) < value(all[b]);
  });
  std::vector<int> front;
  if (metric == RankMetric::both) {
    for (int i : order)
      if (std::none_of(all.begin(), all.end(), [&](const CandidateSummary& other) { return dominates(other, all[i]); }))
        front.push_back(i);
    return front;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int i : order)
    if (value(all[i]) < best) {
      if (!front.empty() && all[front.back()].layout.length_in_beam_diameters() == all[i].layout.length_in_beam_diameters())
        continue;  // the same length: only its best candidate
      front.push_back(i);
      best = value(all[i]);
    }
  return front;
}

// The Pareto layers of points (x, y), both smaller better: layer 1 is dominated by none, layer
// L + 1 only by points of layers <= L. By x (then y), each point joins the first layer whose
// smallest y so far exceeds its y (those minima rise with the layer): O(N log N).
std::vector<int> pareto_layers(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<int> order(x.size()), layer(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return x[a] != x[b] ? x[a] < x[b] : y[a] < y[b]; });
  std::vector<double> lowest;  // per layer, its smallest y so far
  for (int i : order) {
    const auto at = std::upper_bound(lowest.begin(), lowest.end(), y[i]);
    const std::size_t l = static_cast<std::size_t>(at - lowest.begin());  // (a point equal to another goes below it)
    if (l == lowest.size()) lowest.push_back(y[i]);
    else lowest[l] = y[i];
    layer[i] = static_cast<int>(l) + 1;
  }
  return layer;
}

}  // namespace

void candidates_from_json(const nlohmann::json& doc, const std::string& path, RankOptions& o) {
  const nlohmann::json* list = &doc;
  if (doc.is_object() && doc.contains("layouts")) list = &doc.at("layouts");
  if (!list->is_array() || list->empty())
    throw InputError(path, "must be a non-empty list of layouts", "[{\"positions\": [0, 3, 9, 11, 16]}, \"mroi-fourier\", ...]");
  for (std::size_t i = 0; i < list->size(); ++i) {
    const std::string field = path + "[" + std::to_string(i) + "]";
    const nlohmann::json& item = (*list)[i];
    std::string name;
    if (item.is_string()) {
      o.candidates.push_back(resolve_layout_on_any_grid(item.get<std::string>(), field, &name));
    } else {
      const nlohmann::json& layout = item.contains("layout") ? item.at("layout") : item;
      o.candidates.push_back(layout_from_json(layout, Rational{1, 2}, field));
      if (layout.contains("name") && layout.at("name").is_string()) name = layout.at("name").get<std::string>();
    }
    o.candidate_names.push_back(name);
  }
}

namespace {

// The rank verb's own fields, once (the search, conditions, sampling and assignment have theirs).
constexpr Field<RankOptions> kRankFields[] = {
    {"top", &RankOptions::top, {.lo = 1, .hi = 100000}, "layouts listed in full"},
    {"verify", &RankOptions::verify, {.lo = 0, .hi = 1000}, "best screened layouts verified by the full simulation"},
    {"cache_directory", &RankOptions::cache_directory, {}, "the screening cache's folder (shared by runs)", "", false, "--cache"},
    // An enum, read and written by its owner; the command line shares --metric with the assignment's.
    {"metric", {}, {}, "what point-source candidates are ranked by: the worst delta V^2, the worst |closure-phase bias| "
     "over triangles and conditions, or both (Pareto layers of the two; the front in length and both)",
     R"({"enum": ["delta_v2", "closure_phase", "both"], "default": "delta_v2"})", false, ""},
};

constexpr const char* kMetricNames[] = {"delta_v2", "closure_phase", "both"};

}  // namespace

Table<RankOptions> RankOptions::field_table() { return kRankFields; }

const char* to_string(RankMetric metric) { return kMetricNames[static_cast<int>(metric)]; }

RankMetric rank_metric_of(const std::string& text, const std::string& field) {
  std::string key = text;
  std::replace(key.begin(), key.end(), '-', '_');
  for (int m = 0; m < 3; ++m)
    if (key == kMetricNames[m]) return static_cast<RankMetric>(m);
  throw InputError(field, "'" + text + "' is not a ranking metric", "delta_v2, closure_phase or both");
}

namespace {

// Whether `parse` accepts what was typed (it throws InputError otherwise).
template <class Parse>
bool parses(const Parse& parse) {
  try {
    parse();
    return true;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace

void RankOptions::set_metric(const std::string& text) {
  if (assignment) {
    assignment->metric = assign_metric_from_text(text.empty() ? "absolute" : text, "metric");
    return;
  }
  if (text.empty()) return;
  // closure-phase is both a ranking and an assignment metric: without an observation, the ranking's.
  if (!parses([&] { rank_metric_of(text, "metric"); }) && parses([&] { assign_metric_from_text(text, "metric"); }))
    throw InputError("metric", "'" + text + "' scores an assignment and is given without an observation",
                     "delta-v2, closure-phase or both; absolute, relative or bias with an array and a target");
  metric = rank_metric_of(text, "metric");
}

void open_cache_directory(const std::string& folder, const cluster::Communicator& processes) {
  if (folder.empty() || !processes.is_root()) return;
  std::error_code error;
  if (std::filesystem::exists(folder, error) && !std::filesystem::is_directory(folder, error))
    throw InputError("cache_directory", folder + " is a file, not a folder", "a folder (created if missing)");
  create_folders(folder, "cache folder");
}

void RankOptions::validate() const {
  fields::check(field_table(), *this, "");
  if (envelope.empty()) throw InputError("conditions", "is empty", "at least one condition");
  sampling.validate();
  if (candidates.empty()) search.validate();
  if (assignment) {
    assignment->validate(candidates.empty() ? search.beams : candidates[0].beam_count());
    (void)observable_hour_angles(assignment->array, assignment->target);
  }
  rank::validate_noise_options(*this);
  if (assignment && metric != RankMetric::delta_v2)
    throw InputError("metric", std::string(to_string(metric)) + " ranks point-source layouts, not assignments",
                     "delta_v2 with an assignment (its own metric decides)");
  if (rank_by_total_error && metric != RankMetric::delta_v2)
    throw InputError("metric", std::string(to_string(metric)) + " cannot be combined with a ranking by the total error",
                     "delta_v2 with a magnitude (the total error decides), or no magnitude");
}

namespace {

// Indices of the candidates, best first by `worst` (ties: the next-worst baseline, shorter, then by marks).
std::vector<int> ranked_order(const std::vector<RankKey>& worst, const std::vector<double>& next,
                              const std::vector<Layout>& layouts) {
  std::vector<int> order(worst.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return better(worst[a], next[a], layouts[a], worst[b], next[b], layouts[b]); });
  return order;
}

// The second-largest point-source delta V^2 over the baselines (each at its worst condition);
// -inf with one baseline, so that it never decides.
double next_worst_delta_v2(const LayoutEvaluation& e) {
  std::vector<double> v;
  for (const auto& b : e.baselines) v.push_back(b.delta_v2);
  if (v.size() < 2) return -std::numeric_limits<double>::infinity();
  std::partial_sort(v.begin(), v.begin() + 2, v.end(), std::greater<>());
  return v[1];
}

// The full evaluation of one candidate with independent realisations (seed + 1) on the same grids;
// its finished bins stay in the cache folder, so an interrupted rank resumes them.
LayoutEvaluation verify_candidate(const Layout& layout, const RankOptions& o, const Sampling& eval,
                                  const EvaluateControl& control, const std::string& stage) {
  Sampling options = eval;
  options.seed = eval.seed + 1;
  EvaluateControl c = control;
  if (!o.cache_directory.empty()) {
    nlohmann::json key{{"positions", layout.positions_in_beam_diameters()}, {"sampling", options.numbers_key()}};
    for (const auto& condition : o.envelope) key["conditions"].push_back(condition.to_json(layout.beam_count()));
    c.checkpoint_path = rank::cache_file_name(o.cache_directory, "verify", key);
    c.checkpoint_is_cache = true;  // a damaged entry is simulated again (docs/evaluate.md)
  }
  if (control.progress)
    c.progress = [&](const std::string& what, long done, long total) { control.progress(stage + " " + what, done, total); };
  return evaluate_layout(layout, o.envelope, options, c);
}

// The best assignment of a screened or verified evaluation (docs/assign.md); with per-telescope
// propagation (deltas.enabled) its V^2 scored from the telescopes' curves instead of its leaks.
AssignResult best_assignment(const LayoutEvaluation& e, const TelescopeDeltas& deltas, const AssignOptions& options,
                             int top) {
  AssignOptions o = options;
  o.top = top;
  std::vector<LeakMatrix> leaks;
  for (const auto& c : e.per_condition) leaks.push_back(LeakMatrix::from(c));
  if (deltas.enabled) return search_assignments(e.layout, deltas, o, nullptr, leaks);   // its closure phases per position
  return search_assignments(e.layout, leaks, {}, o);
}

// The worst |closure-phase bias| of an evaluation (screened or verified) and its triangle.
std::pair<double, std::array<int, 3>> worst_closure(const LayoutEvaluation& e) {
  if (e.worst.triangle < 0) return {0.0, {0, 0, 0}};
  const TriangleClosure& t = e.triangles[static_cast<std::size_t>(e.worst.triangle)];
  return {std::abs(t.closure_phase_bias_deg), {t.beam_i, t.beam_j, t.beam_k}};
}

// The ranking keys of every candidate from its current figures (verified, else screened).
std::vector<RankKey> rank_keys(RankMetric metric, const std::vector<double>& score, const std::vector<double>& v2,
                               const std::vector<double>& closure) {
  std::vector<RankKey> keys(score.size());
  const std::vector<int> layer = metric == RankMetric::both ? pareto_layers(v2, closure) : std::vector<int>{};
  for (std::size_t i = 0; i < keys.size(); ++i)
    keys[i] = metric == RankMetric::delta_v2        ? RankKey{score[i], 0.0}
              : metric == RankMetric::closure_phase ? RankKey{closure[i], v2[i]}
                                                    : RankKey{layer[i], v2[i]};
  return keys;
}

// The ranking value of an evaluation (`noise` its rank::candidate_noise).
double ranking_score(const LayoutEvaluation& e, const std::vector<CandidateNoise>& noise, const RankOptions& o,
                     const TelescopeDeltas& deltas) {
  if (o.assignment) return best_assignment(e, deltas, *o.assignment, 1).best.assignment.score;
  return o.rank_by_total_error ? noise.front().worst_total_error : e.worst.delta_v2;
}

// The candidate with the smallest worst total error at scored magnitude k (ties as the ranking's).
int magnitude_winner(const std::vector<std::vector<CandidateNoise>>& noise, std::size_t k, const std::vector<double>& next,
                     const std::vector<Layout>& layouts) {
  std::vector<double> total;
  for (const auto& n : noise) total.push_back(n[k].worst_total_error);
  return ranked_order(rank_keys(RankMetric::delta_v2, total, total, total), next, layouts).front();
}

// The candidates whose figures must be verified: the best `count` of `order`, and with a detector
// the winner at each of its magnitudes (noise[i][k]: candidate i at scored magnitude k).
std::vector<int> unverified_heads(const std::vector<int>& order, int count,
                                  const std::vector<std::vector<CandidateNoise>>& noise,
                                  const std::vector<double>& next, const std::vector<Layout>& layouts,
                                  const std::vector<std::optional<LayoutEvaluation>>& verified) {
  std::vector<int> heads(order.begin(), order.begin() + count);
  const std::size_t magnitudes = noise.empty() ? 0 : noise[0].size();
  for (std::size_t k = 1; k < magnitudes; ++k) heads.push_back(magnitude_winner(noise, k, next, layouts));
  std::vector<int> pending;
  for (const int i : heads)
    if (!verified[i] && std::find(pending.begin(), pending.end(), i) == pending.end()) pending.push_back(i);
  return pending;
}

// One candidate's figures (trivially copyable: cluster::map_items sends them as bytes).
struct Screened {
  LayoutEvaluation::Worst worst;
  double score;   // the ranking value: the best assignment's score, the worst total error or delta V^2
  double next;    // the tie-break: the next-worst baseline's delta V^2
  double closure = 0;                    // the worst |closure-phase bias|, deg (closure metrics)
  std::array<int, 3> triangle{0, 0, 0};  // its triangle
};
// The same with its noise at every scored magnitude (with a detector only: without one the records
// stay as small as they were).
struct ScreenedNoise {
  Screened screened;
  rank::NoiseRecord noise;
};

// The figures of an evaluation (screened or verified) with its noise (rank::candidate_noise).
Screened figures_of(const LayoutEvaluation& e, const std::vector<CandidateNoise>& noise, const RankOptions& o,
                    const TelescopeDeltas& deltas) {
  const auto [bias, triangle] = worst_closure(e);
  return {e.worst, ranking_score(e, noise, o, deltas), next_worst_delta_v2(e), bias, triangle};
}

// Every candidate's current figures (verified, else screened), by candidate.
struct Standing {
  std::vector<Screened> screened;                     // as screened (the report's screened figures)
  std::vector<double> score, next, v2, closure;
  std::vector<std::array<int, 3>> triangle;
  std::vector<std::vector<CandidateNoise>> noise;     // empty lists without a detector
  std::vector<std::optional<LayoutEvaluation>> verified;

  explicit Standing(std::size_t count)
      : score(count), next(count), v2(count), closure(count), triangle(count), noise(count), verified(count) {}
  void set(std::size_t i, const Screened& s, std::vector<CandidateNoise> n) {
    score[i] = s.score, next[i] = s.next, v2[i] = s.worst.delta_v2, closure[i] = s.closure, triangle[i] = s.triangle;
    noise[i] = std::move(n);
  }
  std::vector<int> order(RankMetric metric, const std::vector<Layout>& layouts) const {
    return ranked_order(rank_keys(metric, score, v2, closure), next, layouts);
  }
};

// What rank's steps share: the options, the candidates, the one sampling of screening and
// verification (one image grid), the observation's per-telescope curves, the detail needed.
struct RankRun {
  const RankOptions& o;
  const EvaluateControl& control;
  const std::vector<Layout>& layouts;
  Sampling eval;
  TelescopeDeltas deltas;
  bool observed = false;  // with an observation the per-term detail of every candidate (its leaks)
  bool closure = false;   // the triangles' screening model too
};

// One pass over the candidates (dealt to the processes): each screened once, its ranking value
// and, with a detector, its noise at every scored magnitude from the same screened evaluation.
Standing screen_candidates(const RankRun& run, const std::vector<ScreeningCurves>& curves) {
  const std::size_t count = run.layouts.size();
  Standing st(count);
  const cluster::Communicator& processes = cluster::or_single(run.control.communicator);
  auto screen = [&](std::size_t i) { return screen_layout(run.layouts[i], curves, run.eval, run.observed, run.closure); };
  if (run.o.detector) {
    const std::vector<ScreenedNoise> records = cluster::map_items<ScreenedNoise>(processes, count, [&](std::size_t i) {
      const LayoutEvaluation e = screen(i);
      const rank::NoiseRecord noise = rank::noise_record(e, run.o);
      return ScreenedNoise{figures_of(e, noise.values(), run.o, run.deltas), noise};
    });
    for (const ScreenedNoise& r : records) st.screened.push_back(r.screened);
    for (std::size_t i = 0; i < count; ++i) st.set(i, records[i].screened, records[i].noise.values());
  } else {
    st.screened = cluster::map_items<Screened>(processes, count,
                                               [&](std::size_t i) { return figures_of(screen(i), {}, run.o, run.deltas); });
    for (std::size_t i = 0; i < count; ++i) st.set(i, st.screened[i], {});
  }
  return st;
}

// The best `verify` (and each magnitude's winner) verified by the full evaluation, again until
// those of the current order are all verified: a verified figure can be worse than the screened
// one (screening misses what the full simulation holds), so a verified candidate may fall below
// screened ones; each round verifies at least one more, so it ends. Returns the final order.
std::vector<int> verify_best(const RankRun& run, Standing& st) {
  const RankOptions& o = run.o;
  std::vector<int> order = st.order(o.metric, run.layouts);
  const int to_verify = std::min<int>(o.verify, static_cast<int>(order.size()));
  for (int done = 0;;) {
    const std::vector<int> pending = unverified_heads(order, to_verify, st.noise, st.next, run.layouts, st.verified);
    if (pending.empty()) return order;
    for (const int i : pending) {
      const std::string stage = "verifying " + std::to_string(++done) + "/" + std::to_string(std::max(done, to_verify));
      st.verified[i] = verify_candidate(run.layouts[i], o, run.eval, run.control, stage);
      std::vector<CandidateNoise> noise = rank::candidate_noise(*st.verified[i], o);
      const Screened figures = figures_of(*st.verified[i], noise, o, run.deltas);
      st.set(i, figures, std::move(noise));
    }
    order = st.order(o.metric, run.layouts);
  }
}

// The query: the candidates as asked, top, verify, metric and the observation; their lengths.
nlohmann::json rank_query(const RankOptions& o, const Candidates& candidates, int pupil_px) {
  nlohmann::json query = candidates.query;
  query["top"] = o.top;
  query["verify"] = o.verify;
  query["metric"] = to_string(o.metric);
  if (o.assignment) {
    std::vector<std::string> telescopes;
    for (int t : o.assignment->telescopes) telescopes.push_back(o.assignment->array.stations[t].name);
    query["observation"] = {{"array", o.assignment->array.key.empty() ? o.assignment->array.name : o.assignment->array.key},
                            {"telescopes", telescopes},
                            {"target", o.assignment->target.to_json()},
                            {"calibrator", o.assignment->calibrator.to_json()},
                            {"metric", to_string(o.assignment->metric)},
                            {"telescope_paths", fields::write(TelescopePathOptions::field_table(), o.assignment->paths)}};
  }
  query["min_length"] = static_cast<double>(candidates.shortest_px) / pupil_px;
  query["max_length"] = static_cast<double>(candidates.longest_px) / pupil_px;
  return query;
}

// r.all (every candidate by rank), r.ranking (the best `top` in full), the Pareto fronts and the
// magnitudes' winners.
void rank_entries(const RankRun& run, const Standing& st, const std::vector<int>& order, RankResult& r) {
  const RankOptions& o = run.o;
  const std::vector<int> layer = o.metric == RankMetric::both ? pareto_layers(st.v2, st.closure)
                                                              : std::vector<int>(run.layouts.size(), 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const int i = order[k];
    const int rank = static_cast<int>(k) + 1;
    const std::optional<LayoutEvaluation>& verified = st.verified[i];
    const LayoutEvaluation::Worst& w = verified ? verified->worst : st.screened[i].worst;
    r.all.push_back({run.layouts[i], w.delta_v2, run.observed ? st.score[i] : 0.0, st.closure[i], st.triangle[i],
                     layer[i], w.beam_i, w.beam_j, rank, verified.has_value(), st.noise[i], st.next[i]});
    if (static_cast<int>(k) >= o.top) continue;
    LayoutEvaluation e = verified ? *verified : screen_layout(run.layouts[i], r.curves, run.eval, true, run.closure);
    if (i < static_cast<int>(o.candidate_names.size())) e.name = o.candidate_names[i];
    RankedLayout ranked{std::move(e), st.screened[i].worst.delta_v2, st.screened[i].closure, rank, verified.has_value(),
                        std::nullopt, std::nullopt};
    if (run.observed) ranked.assignment = best_assignment(ranked.evaluation, run.deltas, *o.assignment, o.assignment->top);
    if (o.detector) ranked.error = layout_error(ranked.evaluation, *o.detector);
    r.ranking.push_back(std::move(ranked));
  }
  r.pareto = pareto_front(r.all, o.metric);
  r.pareto_noise = rank::pareto_noise_front(r.all);
  std::vector<int> position(order.size());  // candidate -> its place in r.all
  for (std::size_t k = 0; k < order.size(); ++k) position[order[k]] = static_cast<int>(k);
  for (std::size_t m = 1; m < rank::scored_magnitudes(o).size(); ++m)
    r.winners.push_back(position[magnitude_winner(st.noise, m, st.next, run.layouts)]);
}

}  // namespace

RankResult rank_layouts(const RankOptions& o, const Control& run_control) {
  const EvaluateControl control{run_control};
  o.validate();
  open_cache_directory(o.cache_directory, cluster::or_single(control.communicator));
  RankResult r;
  r.options = o;
  const int beams = o.candidates.empty() ? o.search.beams : o.candidates[0].beam_count();
  for (std::size_t c = 0; c < o.envelope.size(); ++c)
    o.envelope[c].validate(beams, o.envelope.size() == 1 ? "condition." : "conditions[" + std::to_string(c) + "].");
  Candidates candidates = o.candidates.empty() ? searched_candidates(o, control) : given_candidates(o);
  const std::vector<Layout>& layouts = candidates.layouts;
  if (layouts.empty()) throw InputError("candidates", "none satisfy the constraints", "a wider search");
  const int d = o.sampling.pupil_px;
  candidates.longest_px = 0, candidates.shortest_px = length_px(layouts[0], d);
  for (const auto& l : layouts) {
    candidates.longest_px = std::max(candidates.longest_px, length_px(l, d));
    candidates.shortest_px = std::min(candidates.shortest_px, length_px(l, d));
  }
  r.query = rank_query(o, candidates, d);
  r.search_seconds = candidates.seconds;
  const std::int64_t longest = candidates.longest_px;
  // One image grid for every candidate, so screened and verified figures share the pinhole pixels.
  RankRun run{o, control, layouts, o.sampling, {}, o.assignment.has_value(), o.metric != RankMetric::delta_v2};
  run.eval.image_grid = engine::image_grid(run.eval, static_cast<int>(longest));

  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& condition : o.envelope)
    r.curves.push_back(screening_curves(condition, run.eval, {beams, 2 * longest, o.cache_directory}, control));
  // Per-telescope propagation (docs/assign.md): the telescopes' curves per snapshot, once for every
  // candidate; each candidate's best assignment is scored from them, verified or not.
  if (run.observed) {
    AssignOptions a = *o.assignment;
    if (a.telescopes.empty()) a.telescopes = a.array.telescopes({}, "telescopes");
    run.deltas = telescope_deltas(a, o.envelope, {}, run.eval, 2 * longest, run.eval.image_grid, control);
  }
  Standing standing = screen_candidates(run, r.curves);
  r.screening_seconds = seconds_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  const std::vector<int> order = verify_best(run, standing);
  r.verification_seconds = seconds_since(t1);
  rank_entries(run, standing, order, r);
  return r;
}

RankResult run(const RankOptions& options, const Control& control) {
  RankOptions o = options;
  o.search.threads = o.sampling.threads;  // one thread count for the whole run
  if (o.assignment) {
    o.assignment->seed = o.sampling.seed;   // the local search's starts
    o.assignment->threads = o.sampling.threads;
  }
  return rank_layouts(o, control);
}

}  // namespace pupilxt
