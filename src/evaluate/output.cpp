// The evaluation's JSON (docs/evaluate.md) and its short text report.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "engine/engine.hpp"
#include "layout/heading.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {

// An estimate and its standard error, their keys spelled once: key + unit and key + "_stderr" +
// unit ("delta_v2", "delta_v2_stderr"; "closure_phase_deg", "closure_phase_stderr_deg").
void put_estimate(nlohmann::json& j, const std::string& key, double value, double error, const std::string& unit = "") {
  j[key + unit] = finite(value);
  j[key + "_stderr" + unit] = finite(error);
}

// Two estimates of one variant (`suffix`: "", "_bias", "_direct", ...) of an item `Owner`, the first
// written with the unit `first_unit`: closure_phase_bias_deg with t3_amplitude_bias.
template <class Owner>
struct EstimatePair {
  const char* suffix;
  double Owner::*first;
  double Owner::*first_error;
  double Owner::*second;
  double Owner::*second_error;
  void put(nlohmann::json& j, const Owner& x, const std::string& first_key, const std::string& second_key,
           const std::string& first_unit) const {
    put_estimate(j, first_key + suffix, x.*first, x.*first_error, first_unit);
    put_estimate(j, second_key + suffix, x.*second, x.*second_error);
  }
};

nlohmann::json leaks_json(const std::vector<TermLeak>& leaks) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& t : leaks) {
    nlohmann::json leak = {{"beams", {t.beam_i, t.beam_j}}, {"spatial_frequency", t.centre}, {"offset", t.offset}};
    put_estimate(leak, "delta_v2", t.delta_v2, t.delta_v2_stderr);
    list.push_back(leak);
  }
  return list;
}

const char* mode_of(const LayoutEvaluation& e) {
  return beam_model_name(e.per_condition.empty() ? BeamModel::atmosphere : e.per_condition[0].condition.mode);
}

}  // namespace

nlohmann::json object_visibility_json(const std::vector<std::complex<double>>& visibility) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& v : visibility) list.push_back({v.real(), v.imag()});
  return list;
}

nlohmann::json BaselineCrosstalk::to_json() const {
  const BaselineCrosstalk& x = *this;
  nlohmann::json leak = {{"baselines", leaks_json(x.baselines)}, {"mirrored", leaks_json(x.mirrored)}};
  put_estimate(leak, "dc", x.dc, x.dc_stderr);
  put_estimate(leak, "interference", x.interference, x.interference_stderr);
  nlohmann::json j = {{"beams", {x.beam_i, x.beam_j}}, {"spatial_frequency", x.spatial_frequency},
                      {"relative_delta_v2", finite(x.relative_delta_v2)}, {"leak", leak}};
  put_estimate(j, "v2_own", x.v2_own, x.v2_own_stderr);
  // The measured V^2 and its crosstalk, by the power spectrum ("") and by the direct estimator.
  using B = BaselineCrosstalk;
  static constexpr EstimatePair<B> kMeasured[] = {
      {"", &B::v2_measured, &B::v2_measured_stderr, &B::delta_v2, &B::delta_v2_stderr},
      {"_direct", &B::v2_measured_direct, &B::v2_measured_direct_stderr, &B::delta_v2_direct, &B::delta_v2_direct_stderr}};
  for (const EstimatePair<B>& e : kMeasured) e.put(j, x, "v2_measured", "delta_v2", "");
  return j;
}

namespace {

// A term of the breakdown by leak: the DC term, or a pair's baseline or mirrored term.
nlohmann::json term_json(int u, int v) {
  if (u < 0) return {{"term", "dc"}};
  return {{"term", u < v ? "baseline" : "mirrored"}, {"beams", {std::min(u, v), std::max(u, v)}}};
}

// The closing pairs of leaks, the largest share of the closure phase first: each names the peak
// keeping its own term and the two leaking terms with their peaks.
nlohmann::json leak_json(const TriangleClosure& x) {
  const int peak[3][2] = {{x.beam_i, x.beam_j}, {x.beam_j, x.beam_k}, {x.beam_i, x.beam_k}};
  std::vector<const TriangleLeak*> order;
  for (const auto& l : x.leaks) order.push_back(&l);
  std::stable_sort(order.begin(), order.end(), [](const TriangleLeak* a, const TriangleLeak* b) {
    return std::abs(a->closure_phase_deg) > std::abs(b->closure_phase_deg);
  });
  nlohmann::json pairs = nlohmann::json::array();
  for (const TriangleLeak* l : order) {
    nlohmann::json terms = nlohmann::json::array();
    for (int p = 0; p < 3; ++p) {
      if (p == l->own) continue;
      nlohmann::json t = term_json(l->term_u[p], l->term_v[p]);
      t["peak"] = {peak[p][0], peak[p][1]};
      terms.push_back(t);
    }
    nlohmann::json pair = {{"own", {peak[l->own][0], peak[l->own][1]}}, {"terms", terms},
                           {"t3", {finite(l->t3_real), finite(l->t3_imag)}}};
    put_estimate(pair, "closure_phase", l->closure_phase_deg, l->closure_phase_stderr_deg, "_deg");
    put_estimate(pair, "t3_amplitude", l->t3_amplitude, l->t3_amplitude_stderr);
    pairs.push_back(pair);
  }
  nlohmann::json j = {{"pairs", pairs},
                      {"closure_phase_bias_three_leaks_deg", finite(x.closure_phase_bias_deg - x.closure_phase_bias_pairs_deg)}};
  put_estimate(j, "closure_phase_bias_pairs", x.closure_phase_bias_pairs_deg, x.closure_phase_bias_pairs_stderr_deg, "_deg");
  put_estimate(j, "t3_amplitude_bias_pairs", x.t3_amplitude_bias_pairs, x.t3_amplitude_bias_pairs_stderr);
  put_estimate(j, "closure_phase_bias_direct", x.closure_phase_bias_direct_deg, x.closure_phase_bias_direct_stderr_deg, "_deg");
  return j;
}

}  // namespace

nlohmann::json TriangleClosure::to_json() const {
  const TriangleClosure& x = *this;
  nlohmann::json j = {{"beams", {x.beam_i, x.beam_j, x.beam_k}}, {"independent", x.independent}, {"leak", leak_json(x)}};
  // The closure phase (degrees) and the T3 amplitude, as measured (""), their bias, the crosstalk-free
  // value at the own peak, and by the direct estimator.
  using T = TriangleClosure;
  static constexpr EstimatePair<T> kVariants[] = {
      {"", &T::closure_phase_deg, &T::closure_phase_stderr_deg, &T::t3_amplitude, &T::t3_amplitude_stderr},
      {"_bias", &T::closure_phase_bias_deg, &T::closure_phase_bias_stderr_deg, &T::t3_amplitude_bias, &T::t3_amplitude_bias_stderr},
      {"_own", &T::closure_phase_own_deg, &T::closure_phase_own_stderr_deg, &T::t3_amplitude_own, &T::t3_amplitude_own_stderr},
      {"_direct", &T::closure_phase_direct_deg, &T::closure_phase_direct_stderr_deg, &T::t3_amplitude_direct,
       &T::t3_amplitude_direct_stderr}};
  for (const EstimatePair<T>& e : kVariants) e.put(j, x, "closure_phase", "t3_amplitude", "_deg");
  return j;
}

namespace {

// Per item (baseline or triangle) its worst condition's figures (the item's to_json, with
// "condition" its worst), and under "per_condition" each condition's own: `own(c, item)` with
// "condition" c.
template <class Item, class Own>
nlohmann::json per_condition_items(const std::vector<Item>& items, const std::vector<int>& worst, std::size_t conditions,
                                   const Own& own) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t t = 0; t < items.size(); ++t) {
    nlohmann::json x = items[t].to_json();
    x["condition"] = worst[t];
    nlohmann::json per = nlohmann::json::array();
    for (std::size_t c = 0; c < conditions; ++c) {
      nlohmann::json y = own(c, t);
      y["condition"] = c;
      per.push_back(y);
    }
    x["per_condition"] = per;
    list.push_back(x);
  }
  return list;
}

// Per triangle its worst condition's figures, and every condition's phase and bias.
nlohmann::json triangles_json(const LayoutEvaluation& e) {
  return per_condition_items(e.triangles, e.triangle_condition, e.per_condition.size(), [&](std::size_t c, std::size_t t) {
    const auto& y = e.per_condition[c].triangles[t];
    return nlohmann::json{{"closure_phase_deg", finite(y.closure_phase_deg)},
                          {"closure_phase_bias_deg", finite(y.closure_phase_bias_deg)},
                          {"closure_phase_bias_stderr_deg", finite(y.closure_phase_bias_stderr_deg)},
                          {"t3_amplitude", finite(y.t3_amplitude)}, {"t3_amplitude_bias", finite(y.t3_amplitude_bias)}};
  });
}

// Per baseline its worst condition's figures, and every condition's own V^2 and delta V^2.
nlohmann::json baselines_json(const LayoutEvaluation& e) {
  return per_condition_items(e.baselines, e.baseline_condition, e.per_condition.size(), [&](std::size_t c, std::size_t b) {
    const auto& y = e.per_condition[c].baselines[b];
    return nlohmann::json{{"v2_own", finite(y.v2_own)}, {"v2_measured", finite(y.v2_measured)},
                          {"delta_v2", finite(y.delta_v2)}, {"delta_v2_stderr", finite(y.delta_v2_stderr)}};
  });
}

// Beside each used value the given one (0 = automatic): the lowered plan's where the conditions
// were simulated, else (screened) the sampling's.
void given_values(const LayoutEvaluation& e, nlohmann::json& sim) {
  const engine::EngineConfig* plan = e.per_condition.empty() ? nullptr : e.per_condition[0].engine.get();
  sim["image_grid_given"] = plan ? plan->image_grid_given : e.sampling.image_grid;
  sim["propagation_grid_given"] = plan ? plan->grid_given : e.sampling.propagation_grid;
  sim["threads_given"] = plan ? plan->threads_given : e.sampling.threads;
}

}  // namespace

nlohmann::json LayoutEvaluation::to_json() const {
  const LayoutEvaluation& e = *this;
  const int n = e.layout.beam_count();
  nlohmann::json conditions = nlohmann::json::array();
  for (const auto& c : e.per_condition) conditions.push_back(c.condition.to_json(n));
  nlohmann::json query = {{"layout", e.layout.positions_in_beam_diameters()},
                          {"conditions", conditions},
                          {"sampling", e.sampling.to_json()},
                          {"curves", e.curves}};
  if (!e.object_visibility.empty()) query["object_visibility"] = object_visibility_json(e.object_visibility);
  nlohmann::json j = document_head("evaluate", query);
  nlohmann::json layout = pupilxt::to_json(e.layout);
  layout["name"] = e.name.empty() ? nlohmann::json(nullptr) : nlohmann::json(e.name);
  layout["positions_px"] = e.positions_px;
  j["layout"] = layout;
  j["conditions"] = conditions;  // as simulated: every beam's delta resolved
  nlohmann::json sim = {{"pupil_px", e.sampling.pupil_px},         {"seed", e.sampling.seed},
                        {"image_grid", e.sampling.image_grid},     {"realisations", e.sampling.realisations},
                        {"bins", e.sampling.bins}};
  sim["mode"] = mode_of(e);
  sim["method"] = e.method;
  sim["curves"] = e.curves;
  if (!e.per_condition.empty()) {
    sim["image_grid"] = e.per_condition[0].image_grid;
    sim["realisations"] = e.per_condition[0].realisations;
    sim["bins"] = e.per_condition[0].bins;
  }
  nlohmann::json grids = nlohmann::json::array();
  for (const auto& c : e.per_condition) grids.push_back(c.propagation_grid);
  sim["propagation_grid"] = grids;
  sim["seconds"] = e.seconds;
  sim["threads"] = e.sampling.thread_count();  // per process: the sampling's, "0 = all cores" resolved
  given_values(e, sim);
  j["simulation"] = sim;
  j["baselines"] = baselines_json(e);
  const auto& w = e.worst;
  j["worst"] = {{"delta_v2", finite(w.delta_v2)},
                {"delta_v2_stderr", finite(w.delta_v2_stderr)},
                {"beams", {w.beam_i, w.beam_j}},
                {"spatial_frequency", w.spatial_frequency},
                {"condition", w.condition},
                {"condition_name", e.per_condition.empty() ? "" : e.per_condition[w.condition].condition.label()}};
  j["triangles"] = triangles_json(e);
  if (w.triangle >= 0) {  // the triangle with the largest |closure-phase bias|
    const TriangleClosure& t = e.triangles[w.triangle];
    j["worst"]["closure_phase_bias_deg"] = finite(t.closure_phase_bias_deg);
    j["worst"]["closure_phase_bias_stderr_deg"] = finite(t.closure_phase_bias_stderr_deg);
    j["worst"]["triangle_beams"] = {t.beam_i, t.beam_j, t.beam_k};
    j["worst"]["triangle_condition"] = e.triangle_condition[w.triangle];
  }
  nlohmann::json curves = nlohmann::json::array();
  for (std::size_t c = 0; c < e.per_condition.size(); ++c) {
    const Curve& k = e.per_condition[c].curve;
    if (k.v2.empty()) continue;
    curves.push_back({{"condition", c}, {"spatial_frequency", k.spatial_frequency}, {"v2", k.v2}, {"v2_stderr", k.v2_stderr}});
  }
  j["curves"] = curves;
  return j;
}

std::string LayoutEvaluation::brief_report() const {
  std::ostringstream s;
  char line[256];
  s << layout_heading(layout, name) << ", length " << layout.length_in_beam_diameters() << ", " << method << "\n";
  for (std::size_t c = 0; c < per_condition.size(); ++c)
    s << "condition " << c << ": " << per_condition[c].condition.label() << " (" << per_condition[c].realisations
      << " realisations, " << per_condition[c].seconds << " s)\n";
  s << "  beams  freq    v2_own      v2_measured  delta_v2    +-stderr    dc          neighbours  mirrored    direct      cond\n";
  for (std::size_t b = 0; b < baselines.size(); ++b) {
    const auto& x = baselines[b];
    double neighbours = 0, mirrored_sum = 0;
    for (const auto& t : x.baselines) neighbours += t.delta_v2;
    for (const auto& t : x.mirrored) mirrored_sum += t.delta_v2;
    std::snprintf(line, sizeof line, "  %d-%d  %6.2f  %.4e  %.4e  %+.3e  %.2e  %+.3e  %+.3e  %+.3e  %+.3e  %d\n",
                  x.beam_i, x.beam_j, x.spatial_frequency, x.v2_own, x.v2_measured, x.delta_v2, x.delta_v2_stderr, x.dc,
                  neighbours, mirrored_sum, x.delta_v2_direct, baseline_condition.empty() ? 0 : baseline_condition[b]);
    s << line;
  }
  std::snprintf(line, sizeof line, "worst delta V2 %.4e +- %.1e on baseline %d-%d (f = %g) in condition %d\n",
                worst.delta_v2, worst.delta_v2_stderr, worst.beam_i, worst.beam_j, worst.spatial_frequency, worst.condition);
  s << line;
  if (worst.triangle >= 0) {
    const TriangleClosure& t = triangles[worst.triangle];
    std::snprintf(line, sizeof line,
                  "worst closure-phase bias %+.3e +- %.1e deg on triangle %d-%d-%d (closure phase %+.3e deg, T3 %.4e) in "
                  "condition %d\n",
                  t.closure_phase_bias_deg, t.closure_phase_bias_stderr_deg, t.beam_i, t.beam_j, t.beam_k,
                  t.closure_phase_deg, t.t3_amplitude, triangle_condition[worst.triangle]);
    s << line;
  }
  return s.str();
}

}  // namespace pupilxt
