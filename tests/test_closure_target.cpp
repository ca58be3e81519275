// Closure phases on a resolved target (#23 item 3): the piston-averaged triple product split by the
// object's factor of each closing combination of terms, so that a point-source run predicts any
// object's; the calibrated closure phase of a binary (no crosstalk: the object's to rounding; with
// crosstalk: the full simulation of the object, calibrated by the point source's); the
// closure-phase metric of the search; OI_T3 in the OIFITS description.
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include <doctest/doctest.h>

#include "evaluate/control.hpp"
#include "evaluate/bispectrum.hpp"
#include "evaluate_fixtures.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/evaluate.hpp"

using namespace pupilxt;
using namespace pupilxt::testing;
using cdouble = std::complex<double>;

namespace {

// A binary (3 mas, flux ratio 0.4, the primary a 0.5 mas disk) seen by `beams` (3 or 4) stations no
// three of which are on one line, at transit, in one channel of the H band: a closure-phase signal
// of tens of degrees.
AssignOptions binary_on_stations(int beams = 3) {
  AssignOptions o;
  o.array.name = "test stations";
  o.array.latitude_deg = 30;
  o.array.stations = {{"A", 0, 0, 0}, {"B", 40, 0, 0}, {"C", 10, 60, 0}, {"D", 70, 45, 0}};
  o.array.default_telescopes = {"A", "B", "C", "D"};
  o.array.stations.resize(static_cast<std::size_t>(beams));
  o.array.default_telescopes.resize(static_cast<std::size_t>(beams));
  for (int k = 0; k < beams; ++k) o.telescopes.push_back(k);
  o.target.model = TargetModel::binary;
  o.target.separation_mas = 3;
  o.target.position_angle_deg = 40;
  o.target.flux_ratio = 0.4;
  o.target.diameter_mas = 0.5;
  o.target.declination_deg = 30;
  o.target.hour_angle_min_h = 0, o.target.hour_angle_max_h = 0, o.target.hour_angles = 1;
  o.target.wavelengths_um = {1.65};
  o.threads = 1;
  return o;
}

// The object's visibility per pair of positions (i < j, Combiner order) with telescope k on position k.
std::vector<cdouble> binary_visibilities(const AssignOptions& o) {
  std::vector<cdouble> v;
  const int n = static_cast<int>(o.telescopes.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const auto uv = project(o.array, o.array.stations[o.telescopes[i]], o.array.stations[o.telescopes[j]], 0.0,
                              o.target.declination_deg);
      v.push_back(o.target.visibility(uv.u_m, uv.v_m, o.target.wavelengths_um[0]));
    }
  return v;
}

AssignmentDetail calibrated(const ConditionEvaluation& point, const AssignOptions& o) {
  return calibrate_assignment({LeakMatrix::from(point)}, {}, o, o.telescopes, {0.0});
}

EvaluateControl with_object_terms() {
  EvaluateControl c;
  c.curves = false;
  c.object_terms = true;
  return c;
}

}  // namespace

TEST_CASE("closure target: the object groups of random terms add up to the triple product of any object (1e-12)") {
  const int n = 4;
  const std::size_t lags = 4;
  std::vector<cdouble> terms(static_cast<std::size_t>(n) * n * lags);
  std::mt19937_64 random(7);
  std::normal_distribution<double> g;
  for (auto& x : terms) x = cdouble(g(random), g(random));
  const auto triangles = evaluate::triangles_of(n, {1, 2, 3, 1, 2, 3});   // every peak leaked into by every term
  const evaluate::ObjectGroups groups(n);
  REQUIRE(groups.count == 1 + 6 + 2 * 4);
  std::vector<double> sums(2 * groups.count * triangles.size(), 0.0);
  evaluate::accumulate_object_terms({terms.data(), lags, n, nullptr}, triangles, groups, sums.data());
  std::vector<cdouble> object;
  for (int p = 0; p < 6; ++p) object.emplace_back(g(random), g(random));
  const std::vector<cdouble> one(6, cdouble(1, 0));
  for (const std::vector<cdouble>* v : {&one, static_cast<const std::vector<cdouble>*>(&object)}) {
    const auto weights = triple_product_weights(n, *v);
    REQUIRE(weights.size() == groups.count);
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      cdouble predicted(0, 0);
      for (std::size_t k = 0; k < groups.count; ++k)
        predicted += cdouble(sums[2 * (t * groups.count + k)], sums[2 * (t * groups.count + k) + 1]) * weights[k];
      const cdouble simulated = evaluate::triple_products({terms.data(), lags, n, v}, triangles[t]).averaged;
      CAPTURE(t);
      CHECK(std::abs(predicted - simulated) <= 1e-12 * std::abs(simulated));
    }
  }
}

TEST_CASE("closure target: with no crosstalk a binary's calibrated closure phase is its own to rounding") {
  const AssignOptions o = binary_on_stations();
  const auto e = evaluate_layout(layout_of("0,2,6"), {classical(false)}, small_options(), with_object_terms());
  REQUIRE(e.per_condition[0].triangles.size() == 1);
  REQUIRE(e.per_condition[0].triangles[0].object_terms.size() == 1 + 3 + 2);
  const AssignmentDetail d = calibrated(e.per_condition[0], o);
  REQUIRE(d.snapshots.size() == 1);
  REQUIRE(d.snapshots[0].triangles.size() == 1);
  const CalibratedTriangle& t = d.snapshots[0].triangles[0];
  const auto v = binary_visibilities(o);
  const cdouble truth = v[0] * v[2] * std::conj(v[1]);   // V_01 V_12 conj(V_02)
  CHECK(std::abs(std::arg(truth)) > 10 * std::numbers::pi / 180);   // a closure-phase signal
  CHECK(t.closure_phase_true_deg == doctest::Approx(std::arg(truth) * 180 / std::numbers::pi).epsilon(1e-12));
  CHECK(std::abs(t.closure_phase_error_deg) < 1e-9);
  CHECK(std::abs(t.t3_amplitude_relative_error) < 1e-9);
  CHECK(d.assignment.worst_closure_phase_error_deg == std::abs(t.closure_phase_error_deg));
  CHECK(t.telescope_k == 2);
  CHECK(t.longest_baseline_m == doctest::Approx(std::hypot(30.0, 60.0)).epsilon(1e-9));   // B-C, the target at the zenith
}

// Leaks of baseline terms that close with one own term carry the triangle's own T, as the own terms
// do, and divide out (0,2,6 and 0,2,5: an error of 0 to rounding, as 0,2,5,9); what does not is a
// DC or mirrored leak (|V_p|^2) or a pair of leaks closing around another triangle (its T), which
// 0,3,9,11 has.
TEST_CASE("closure target: with crosstalk the calibrated error is the full simulation of the binary calibrated by the point source's") {
  AssignOptions o = binary_on_stations(4);
  o.target.separation_mas = 1.2;   // resolved on these baselines, |V| well away from 0
  Condition c = Condition::mroi_worst_case();
  const Layout layout = layout_of("0,3,9,11");
  const Sampling s = small_options(40, 16);
  const auto point = evaluate_layout(layout, {c}, s, with_object_terms());
  EvaluateControl object_control;
  object_control.curves = false;
  object_control.object_visibility = binary_visibilities(o);
  const auto object = evaluate_layout(layout, {c}, s, object_control);
  const AssignmentDetail d = calibrated(point.per_condition[0], o);
  REQUIRE(d.snapshots[0].triangles.size() == 4);
  double worst = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    CAPTURE(k);
    const CalibratedTriangle& t = d.snapshots[0].triangles[k];
    const double measured = object.per_condition[0].triangles[k].closure_phase_deg;
    const double point_phase = point.per_condition[0].triangles[k].closure_phase_deg;
    const double expected = std::remainder(measured - point_phase - t.closure_phase_true_deg, 360.0);
    CHECK(std::abs(t.closure_phase_measured_deg - measured) < 1e-9);
    CHECK(std::abs(t.closure_phase_calibrator_deg - point_phase) < 1e-9);
    CHECK(std::abs(t.closure_phase_error_deg - expected) < 1e-9);
    CHECK(t.closure_phase_calibrated_stderr_deg < 10);
    worst = std::max(worst, std::abs(t.closure_phase_error_deg));
  }
  CHECK(worst > 1e-6);
  CHECK(d.assignment.worst_closure_phase_error_deg == worst);
}

TEST_CASE("closure target: the closure-phase metric ranks by the worst calibrated closure-phase error") {
  AssignOptions o = binary_on_stations(4);
  o.metric = AssignMetric::closure_phase;
  o.target.separation_mas = 1.2;
  o.top = 24;
  const auto e = evaluate_layout(layout_of("0,3,9,11"), {Condition::mroi_worst_case()}, small_options(40, 16), with_object_terms());
  const std::vector<LeakMatrix> leaks{LeakMatrix::from(e.per_condition[0])};
  const AssignResult r = search_assignments(e.layout, leaks, {}, o);
  REQUIRE(r.ranking.size() == 24);
  for (std::size_t k = 1; k < r.ranking.size(); ++k) CHECK(r.ranking[k - 1].score <= r.ranking[k].score);
  // The search's figures are the detail's (one formula).
  CHECK(r.best.assignment.worst_closure_phase_error_deg == r.ranking.front().score);
  CHECK(r.worst.assignment.worst_closure_phase_error_deg == r.ranking.back().score);
  CHECK(r.best.assignment.worst_closure_phase_error_deg > 0);
  const auto j = r.to_json();
  CHECK(j["ranking"][0]["worst_closure_phase_error_deg"] == r.ranking.front().score);
  CHECK(j["best"]["snapshots"][0]["triangles"].size() == 4);
  CHECK(r.best.assignment.worst_closure_phase_error_deg < r.worst.assignment.worst_closure_phase_error_deg);
  // Without the closure terms the metric is refused, naming it.
  std::vector<LeakMatrix> bare = leaks;
  bare[0].triangles.clear();
  CHECK_THROWS_WITH_AS(search_assignments(e.layout, bare, {}, o), doctest::Contains("metric"), InputError);
}

TEST_CASE("closure target: the OIFITS description has OI_T3 beside OI_VIS2, row per triangle and hour angle") {
  AssignOptions o = binary_on_stations();
  o.target.hour_angle_min_h = -1, o.target.hour_angle_max_h = 1, o.target.hour_angles = 3;
  o.target.wavelengths_um = {1.55, 1.65};
  o.target.right_ascension_h = 5;
  const auto e = evaluate_layout(layout_of("0,2,6"), {Condition::mroi_worst_case()}, small_options(40, 16), with_object_terms());
  const AssignmentDetail d = calibrate_assignment({LeakMatrix::from(e.per_condition[0])}, {}, o, o.telescopes, {-1.0, 0.0, 1.0});
  const OifitsFile f = oifits_of(d, o, "2027-01-01");
  REQUIRE(f.t3.size() == 2);
  CHECK(f.t3[0].insname == "PUPILXT");
  CHECK(f.t3[1].insname == "PUPILXT_TRUE");
  REQUIRE(f.t3[0].records.size() == 3);   // 1 triangle x 3 hour angles
  for (std::size_t h = 0; h < 3; ++h) {
    const OifitsT3Record& r = f.t3[0].records[h];
    REQUIRE(r.t3phi_deg.size() == 2);
    for (std::size_t w = 0; w < 2; ++w) {
      CHECK(r.t3phi_deg[w] == d.snapshots[h * 2 + w].triangles[0].closure_phase_calibrated_deg);
      CHECK(f.t3[1].records[h].t3phi_deg[w] == d.snapshots[h * 2 + w].triangles[0].closure_phase_true_deg);
      CHECK(r.t3phi_err_deg[w] >= kT3PhiErrFloor);
    }
    CHECK(r.mjd == f.vis2[0].records[h * 3].mjd);
    CHECK(r.u1_m == d.snapshots[h * 2].triangles[0].u1_m);
  }
  CHECK(f.t3phi_err_floor == kT3PhiErrFloor);
  // A triangle naming one station twice is refused before anything is written.
  OifitsFile bad = f;
  bad.t3[0].records[0].station_c = bad.t3[0].records[0].station_a;
  CHECK_THROWS_WITH_AS((void)oifits_bytes("x.fits", bad), doctest::Contains("station"), InputError);
}
