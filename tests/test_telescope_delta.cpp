// Per-telescope propagation (#22 item 2): the delay lines equalise the paths at every pointing,
// a snapshot outside a delay line's range is flagged, each beam's delta is its telescope's and
// changes over the night, and a layout and its mirror fed in reverse score the same.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "evaluate/control.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/sky.hpp"

using namespace pupilxt;

namespace {

// Four stations on a north-south-east Y, with light paths: fixed offsets, two PoPs each and 60 m
// delay lines, 12.5 cm beams.
Array light_path_array() {
  Array a;
  a.name = "test array with light paths";
  a.latitude_deg = 34;
  a.light_path_beam_diameter_m = 0.125;
  a.stations = {{"A", 0, 0, 0}, {"B", 30, 40, 0}, {"C", -50, 60, 1}, {"D", 20, 110, -2}};
  const double fixed[4] = {0, 12, 31, -5};
  for (int k = 0; k < 4; ++k) {
    a.stations[k].delay_line_fixed_offset_m = fixed[k];
    a.stations[k].pop_optical_length_m = {0.0, 40.0};
    a.stations[k].delay_line_max_throw_m = 60.0;
  }
  a.default_telescopes = {"A", "B", "C", "D"};
  return a;
}

Sampling tiny() {
  Sampling s;
  s.pupil_px = 24;
  s.realisations = 100;
  s.bins = 4;
  s.threads = 1;
  return s;
}

AssignOptions observation(const Array& array, int hour_angles) {
  AssignOptions o;
  o.array = array;
  o.telescopes = {0, 1, 2, 3};
  o.target.model = TargetModel::uniform_disk;
  o.target.diameter_mas = 1.5;
  o.target.declination_deg = 20;
  o.target.hour_angle_min_h = -2, o.target.hour_angle_max_h = 2, o.target.hour_angles = hour_angles;
  o.target.wavelengths_um = {1.65};
  o.top = 24;   // every one of the 4! assignments listed
  o.threads = 1;
  return o;
}

std::string key(const std::vector<int>& telescopes) {
  std::string k;
  for (int t : telescopes) k += std::to_string(t) + ",";
  return k;
}

}  // namespace

TEST_CASE("telescope delta: the throws equalise the paths; a pointing beyond the delay lines is flagged") {
  const Array chara = resolve_array("chara", "--array");
  const std::vector<int> six = chara.telescopes({}, "telescopes");
  int flagged = 0;
  for (double h = -6; h <= 6; h += 0.5) {
    const DelaySolution d = delay_solution(chara, six, h, 30);
    bool inside = true;
    for (std::size_t k = 0; k < six.size(); ++k) {
      // w_k + fixed_k + ... : the throw minus w plus the fixed path is one constant for every telescope.
      CHECK(d.throw_m[k] - d.w_m[k] + d.fixed_m[k] == doctest::Approx(d.throw_m[0] - d.w_m[0] + d.fixed_m[0]).epsilon(1e-12));
      const double max = *chara.stations[six[k]].delay_line_max_throw_m;
      CHECK(d.within[k] == (d.throw_m[k] >= -1e-6 && d.throw_m[k] <= max + 1e-6));
      inside = inside && d.within[k];
      // The default PoPs of CHARA's file: every station's PoP optical length is then 0.
      CHECK(d.fixed_m[k] == *chara.stations[six[k]].delay_line_fixed_offset_m);
    }
    CHECK(d.in_range == inside);
    CHECK(d.in_range == (d.slack_m >= 0));
    flagged += d.in_range ? 0 : 1;
  }
  // 330 m of baseline against 91 m of delay line with the default PoPs: much of the night is out of range.
  CHECK(flagged > 0);
  // The PoPs chosen for a night keep at least as many hour angles in range as the default ones.
  const std::vector<double> night{-3, -2, -1, 0, 1, 2, 3};
  const std::vector<int> pops = best_pops(chara, six, night, 30);
  int chosen = 0, defaults = 0;
  for (double h : night) {
    chosen += delay_solution(chara, six, h, 30, pops).in_range ? 1 : 0;
    defaults += delay_solution(chara, six, h, 30).in_range ? 1 : 0;
  }
  CHECK(chosen >= defaults);
  CHECK(chosen > 0);
}

TEST_CASE("telescope delta: each beam's delta is its telescope's path over the legs, and changes over the night") {
  const AssignOptions o = observation(light_path_array(), 3);
  REQUIRE(o.paths.per_telescope(o.array, o.telescopes));
  const TelescopeDeltas d = telescope_deltas(o, {}, {}, tiny(), 0, 0);   // no condition: the paths only
  REQUIRE(d.snapshots.size() == 3);
  CHECK(d.engine_runs == 0);
  bool changes = false;
  for (const auto& s : d.snapshots)
    for (std::size_t k = 0; k < 4; ++k) {
      CHECK(s.path_m[k] == doctest::Approx(o.paths.common_path_m + s.delays.fixed_m[k] + s.delays.throw_m[k]).epsilon(1e-12));
      const double expected = propagation_delta(1.65, s.path_m[k], 0.125) +
                              propagation_delta(1.65, o.paths.compressed_path_m, o.paths.compressed_beam_diameter_m);
      CHECK(s.delta[k] == doctest::Approx(expected).epsilon(1e-12));
      changes = changes || std::abs(s.delta[k] - d.snapshots[0].delta[k]) > 1e-6;
    }
  CHECK(changes);
  // An array without light paths keeps the per-position deltas; asking for per_telescope is an error.
  AssignOptions plain = o;
  plain.array.light_path_beam_diameter_m = 0;
  CHECK_FALSE(plain.paths.per_telescope(plain.array, plain.telescopes));
  plain.paths.delta_model = "per_telescope";
  CHECK_THROWS_AS((void)plain.paths.per_telescope(plain.array, plain.telescopes), InputError);
  plain.paths.delta_model = "sideways";
  CHECK_THROWS_AS(plain.paths.validate(), InputError);
}

TEST_CASE("telescope delta: a layout and its mirror fed in reverse score the same") {
  // With per-position deltas they do not: the mirror puts each telescope on a position of other
  // delta (#22: up to 41 % apart). Per telescope, every term is its two telescopes' wherever it
  // sits, so the mirrored layout with the reversed assignment holds the same terms at the same
  // separations: the scores agree within the Monte-Carlo error (here exactly: one set of curves).
  const AssignOptions o = observation(light_path_array(), 2);
  const Layout layout({0, 2, 7, 10}, Rational{1, 1});
  const Layout mirror({0, 3, 8, 10}, Rational{1, 1});
  Condition c = Condition::mroi_worst_case();
  const long max_offset = 2 * 10 * tiny().pupil_px;
  const TelescopeDeltas d = telescope_deltas(o, {c}, {}, tiny(), max_offset, 5000 + 10 * tiny().pupil_px);
  CHECK(d.engine_runs == 2);
  const AssignResult a = search_assignments(layout, d, o);
  const AssignResult m = search_assignments(mirror, d, o);
  REQUIRE(a.ranking.size() == 24);
  REQUIRE(m.ranking.size() == 24);
  std::map<std::string, Assignment> mirrored;
  for (const auto& x : m.ranking) mirrored[key(x.telescope_of_position)] = x;
  for (const auto& x : a.ranking) {
    std::vector<int> reversed(x.telescope_of_position.rbegin(), x.telescope_of_position.rend());
    const Assignment& y = mirrored.at(key(reversed));
    CHECK(y.worst_error == doctest::Approx(x.worst_error).epsilon(1e-12));
    CHECK(y.worst_relative_error == doctest::Approx(x.worst_relative_error).epsilon(1e-12));
    CHECK(y.worst_bias_mas == doctest::Approx(x.worst_bias_mas).epsilon(1e-12));
  }
  CHECK(m.best.assignment.score == doctest::Approx(a.best.assignment.score).epsilon(1e-12));
  // The detail repeats the search's arithmetic.
  CHECK(a.best.assignment.worst_error == a.ranking.front().worst_error);
  CHECK(a.per_telescope_delta);
  CHECK(a.telescope_paths.size() == 2);
}

TEST_CASE("telescope delta: closure phases come from the per-position breakdown (the stacked curves have no triangles)") {
  // A binary, ranked by the worst calibrated closure-phase error: per telescope the V^2 figures
  // follow the telescopes' curves, the closure phases are the per-position evaluation's, so every
  // assignment's closure figure is the per-position search's exactly (one formula, the same terms).
  AssignOptions o = observation(light_path_array(), 1);
  o.target.model = TargetModel::binary;
  o.target.separation_mas = 3, o.target.position_angle_deg = 40, o.target.flux_ratio = 0.4, o.target.diameter_mas = 0.5;
  o.metric = AssignMetric::closure_phase;
  const Layout layout({0, 3, 9, 11}, Rational{1, 1});
  const Condition c = Condition::mroi_worst_case();
  Sampling s = tiny();
  s.realisations = 40;
  EvaluateControl terms;
  terms.object_terms = true;
  const std::vector<LeakMatrix> leaks{LeakMatrix::from(evaluate_layout(layout, {c}, s, terms).per_condition[0])};
  const TelescopeDeltas d = telescope_deltas(o, {c}, {}, s, 2 * 11 * s.pupil_px, 5000 + 11 * s.pupil_px);
  const AssignResult per_telescope = search_assignments(layout, d, o, nullptr, leaks);
  const AssignResult per_position = search_assignments(layout, leaks, {}, o);
  REQUIRE(per_telescope.ranking.size() == 24);
  std::map<std::string, double> closure;
  for (const auto& x : per_position.ranking) closure[key(x.telescope_of_position)] = x.worst_closure_phase_error_deg;
  for (const auto& x : per_telescope.ranking) CHECK(x.worst_closure_phase_error_deg == closure.at(key(x.telescope_of_position)));
  CHECK(per_telescope.best.assignment.worst_closure_phase_error_deg > 0);
  REQUIRE_FALSE(per_telescope.best.snapshots.empty());
  CHECK(per_telescope.best.snapshots[0].triangles.size() == 4);
  CHECK(per_telescope.to_json()["telescope_paths"]["closure_phase_delta_model"] == "per_position");
  // Without the per-position breakdown the metric is refused, naming it.
  CHECK_THROWS_WITH_AS(search_assignments(layout, d, o), doctest::Contains("metric"), InputError);
}

TEST_CASE("telescope delta: the catalogue's light paths are their sources' (CHARA.xml, telescopes.chara, MROI.xml)") {
  const Array chara = resolve_array("chara", "--array");
  CHECK(chara.light_path_beam_diameter_m == 0.125);
  const std::map<std::string, std::pair<int, double>> pops_and_throws{
      {"S1", {1, 91.48}}, {"S2", {2, 91.54}}, {"E1", {1, 91.28}}, {"E2", {3, 91.32}}, {"W1", {3, 91.54}}, {"W2", {5, 91.32}}};
  for (const auto& s : chara.stations) {
    const int pop = pops_and_throws.at(s.name).first;
    CHECK(s.default_pop == pop);
    CHECK(s.delay_line_max_throw_m == pops_and_throws.at(s.name).second);
    CHECK(s.pop_optical_length_m.at(static_cast<std::size_t>(pop - 1)) == 0.0);   // DEFPOP: the reference PoP
  }
  const Array mroi = resolve_array("mroi", "--array");
  CHECK(mroi.light_path_beam_diameter_m == 0.095);
  const std::map<std::string, double> fixed{{"W0", 0.0}, {"W1", 7.52}, {"W9", 200.32}, {"N9", 200.24}, {"S1", 8.56}, {"S9", 174.94}};
  for (const auto& s : mroi.stations) {
    CHECK(s.delay_line_max_throw_m == 380.0);
    CHECK(s.pop_optical_length_m.empty());
    if (fixed.count(s.name)) CHECK(*s.delay_line_fixed_offset_m == fixed.at(s.name));
  }
  // A default PoP the station does not have is an error naming it.
  nlohmann::json doc = chara.to_json();
  doc["stations"][0]["default_pop"] = 6;
  CHECK_THROWS_WITH_AS((void)Array::from_json(doc, "chara"), doctest::Contains("default_pop"), InputError);
  // Written back as read.
  CHECK(Array::from_json(chara.to_json(), "chara").to_json() == chara.to_json());
}

TEST_CASE("telescope delta: evaluate's calibrated section under per-telescope deltas is assign's score of that assignment") {
  // evaluate --array/--target and Python calibrate() use assign's delta rule: the same assignment
  // gets the same V^2 breakdown per snapshot (the telescopes' stacked curves), so the same figures.
  AssignOptions o = observation(light_path_array(), 2);
  const Layout layout({0, 2, 7, 10}, Rational{1, 1});
  const Condition c = Condition::mroi_worst_case();
  const AssignResult assigned = assign_telescopes(layout, {c}, {}, tiny(), o);
  REQUIRE(assigned.per_telescope_delta);
  EvaluateControl terms;
  terms.object_terms = true;
  const LayoutEvaluation evaluation = evaluate_layout(layout, {c}, tiny(), terms);
  // Each telescope keeps its screens whatever order the telescopes are listed in (they are stacked
  // in station order), so the assignment listed as evaluate's telescopes gets assign's curves.
  for (const Assignment* a : {&assigned.ranking.front(), &assigned.ranking.back(), &assigned.worst.assignment}) {
    o.telescopes = a->telescope_of_position;
    const EvaluationCalibration e = calibrate_evaluation(evaluation, o);
    REQUIRE(e.per_telescope_delta);
    CHECK(e.delta_engine_runs == 2);
    CHECK(e.detail.assignment.worst_error == a->worst_error);
    CHECK(e.detail.assignment.worst_relative_error == a->worst_relative_error);
    CHECK(e.detail.assignment.worst_bias_mas == a->worst_bias_mas);
  }
  o.telescopes = assigned.best.assignment.telescope_of_position;
  const EvaluationCalibration best = calibrate_evaluation(evaluation, o);
  CHECK(best.to_json()["snapshots"] == assigned.best.to_json(o.array)["snapshots"]);
  CHECK(best.to_json()["telescope_paths"]["engine_runs"] == 2);
  // The same telescopes' paths, listed by position (evaluate) or in the options' order (assign).
  // (The documents are kept: a range-for over a part of a temporary reads freed memory.)
  const nlohmann::json evaluated_json = best.to_json(), assigned_json = assigned.to_json();
  for (std::size_t s = 0; s < 2; ++s) {
    std::map<std::string, nlohmann::json> a, b;
    for (const auto& t : evaluated_json["telescope_paths"]["snapshots"][s]["telescopes"]) a[t["station"]] = t;
    for (const auto& t : assigned_json["telescope_paths"]["snapshots"][s]["telescopes"]) b[t["station"]] = t;
    CHECK(a == b);
  }
  // Per position it is the evaluation's own breakdown, as before #22 (no simulation).
  o.paths.delta_model = "per_position";
  const EvaluationCalibration plain = calibrate_evaluation(evaluation, o);
  CHECK_FALSE(plain.per_telescope_delta);
  CHECK(plain.delta_engine_runs == 0);
  CHECK(plain.to_json()["telescope_paths"].is_null());
  const std::vector<LeakMatrix> leaks{LeakMatrix::from(evaluation.per_condition[0])};
  const AssignmentDetail direct = calibrate_assignment(leaks, {}, o, o.telescopes, observable_hour_angles(o.array, o.target));
  CHECK(plain.detail.assignment.worst_error == direct.assignment.worst_error);
}

TEST_CASE("telescope delta: delta_snapshots simulates K hour angles, the full computation's there, linear between") {
  AssignOptions o = observation(light_path_array(), 5);   // -2, -1, 0, 1, 2 h
  const Condition c = Condition::mroi_worst_case();
  const long max_offset = 2 * 10 * tiny().pupil_px;
  const int grid = 5000 + 10 * tiny().pupil_px;
  const TelescopeDeltas full = telescope_deltas(o, {c}, {}, tiny(), max_offset, grid);
  o.paths.delta_snapshots = 3;   // -2, 0, +2 h simulated
  const TelescopeDeltas cheap = telescope_deltas(o, {c}, {}, tiny(), max_offset, grid);
  CHECK(full.engine_runs == 5);
  CHECK(cheap.engine_runs == 3);
  REQUIRE(cheap.snapshots.size() == 5);
  const bool simulated[5] = {true, false, true, false, true};
  for (std::size_t s = 0; s < 5; ++s) {
    CAPTURE(s);
    CHECK(cheap.snapshots[s].simulated == simulated[s]);
    CHECK(cheap.snapshots[s].delta == full.snapshots[s].delta);   // the paths are every snapshot's own
  }
  const auto& f = full.target[0];
  const auto& k = cheap.target[0];
  for (std::size_t p = 0; p < f[0].pair_v2.size(); ++p) {
    CAPTURE(p);
    CHECK(k[0].pair_v2[p] == f[0].pair_v2[p]);   // a simulated hour angle: the same run, bit for bit
    CHECK(k[4].pair_v2[p] == f[4].pair_v2[p]);
    for (std::size_t lag = 0; lag < f[0].pair_v2[p].size(); lag += 7) {
      CHECK(k[1].pair_v2[p][lag] == doctest::Approx(0.5 * (f[0].pair_v2[p][lag] + f[2].pair_v2[p][lag])).epsilon(1e-14));
      CHECK(k[3].dc_v2[lag] == doctest::Approx(0.5 * (f[2].dc_v2[lag] + f[4].dc_v2[lag])).epsilon(1e-14));
    }
  }
  // As many as the hour angles (or more) is the full computation; 1 is no interpolation.
  o.paths.delta_snapshots = 7;
  CHECK(telescope_deltas(o, {c}, {}, tiny(), max_offset, grid).engine_runs == 5);
  o.paths.delta_snapshots = 1;
  CHECK_THROWS_WITH_AS(o.paths.validate(), doctest::Contains("delta_snapshots"), InputError);
  // Read from the table's keys (Python's paths=), an unknown key named.
  const TelescopePathOptions read = TelescopePathOptions::from_json({{"delta_snapshots", 3}, {"common_path_m", 200}}, "paths.");
  CHECK(read.delta_snapshots == 3);
  CHECK(read.common_path_m == 200);
  CHECK(read.delta_model == "auto");
  CHECK_THROWS_WITH_AS((void)TelescopePathOptions::from_json({{"throw", 1}}, "paths."), doctest::Contains("paths.throw"), InputError);
}
