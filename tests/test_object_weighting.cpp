// A resolved object: the combiner weights each pair's interference by the object's visibility
// where it forms the slice (or the pinhole image), and the evaluation's figures follow from the
// point-source breakdown (docs/evaluate.md, "Resolved objects").
#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <vector>

#include <doctest/doctest.h>

#include "evaluate/control.hpp"
#include "engine/lowering.hpp"
#include "evaluate_fixtures.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"

using namespace pupilxt;
using namespace pupilxt::testing;

namespace {

using cdouble = std::complex<double>;

// Four beams at 0, 2, 5 and 8 beam diameters of a 16-px pupil, lowered from a condition with three
// propagations: without a stop pair (0,3) shares its delta (a direct pair) and every other pair has
// a relative propagation. Every lag below 200 px resolved.
engine::EngineConfig four_beams(bool pinhole, bool stop) {
  Condition c = Condition::mroi_worst_case();
  c.alpha = 4;
  c.beta = stop ? 2 : std::numeric_limits<double>::infinity();
  c.deltas = {0.4, 0.2, 0.3, 0.4};
  c.pinhole = pinhole;
  Sampling s;
  s.pupil_px = 16;
  s.image_grid = 5080;
  engine::LoweringRequest request;
  request.frequencies = 200;
  for (int k = 0; k < request.frequencies; ++k) request.term_lags.push_back(k);
  return engine::engine_config({0, 32, 80, 128}, c, s, request);
}

std::vector<cdouble> random_weights(int pairs, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<cdouble> w;
  for (int p = 0; p < pairs; ++p) w.emplace_back(u(rng), u(rng));
  return w;
}

// Worst |weighted slice - |sum_t w_t X_t|^2| over the lags, relative to |sum|^2 (floored at 1e-6 F^2,
// where the slice has nothing), for two realisations. The unweighted engine's terms must equal the
// weighted engine's (the terms stay the instrument's).
double worst_weighting_error(bool pinhole, bool stop) {
  engine::EngineConfig plain = four_beams(pinhole, stop);
  engine::EngineConfig object = plain;
  const int n = 4;
  object.pair_weights = random_weights(n * (n - 1) / 2, pinhole * 2 + stop);
  const engine::Engine point_engine(plain), object_engine(object);
  auto ws_point = point_engine.make_workspace();
  auto ws_object = object_engine.make_workspace();
  const std::size_t q_count = plain.term_lags.size();
  std::vector<double> mtf2(plain.frequencies), mtf2_point(plain.frequencies);
  std::vector<cdouble> terms(n * n * q_count), terms_point(n * n * q_count);
  double worst = 0;
  for (long r = 0; r < 2; ++r) {
    object_engine.realise(3, r, *ws_object, {mtf2.data(), terms.data()});
    point_engine.realise(3, r, *ws_point, {mtf2_point.data(), terms_point.data()});
    CHECK(terms == terms_point);
    const double f2 = mtf2[0];
    for (std::size_t q = 0; q < q_count; ++q) {
      cdouble sum(0, 0);
      for (int t = 0; t < n * n; ++t) {
        cdouble w(1, 0);
        if (t >= n) {
          const cdouble wp = object.pair_weights[(t - n) / 2];
          w = (t - n) % 2 ? std::conj(wp) : wp;
        }
        sum += w * terms[t * q_count + q];
      }
      const double want = std::norm(sum);
      worst = std::max(worst, std::abs(mtf2[plain.term_lags[q]] - want) / std::max(want, 1e-6 * f2));
    }
  }
  return worst;
}

Condition worst_case(bool pinhole) {
  Condition c = Condition::mroi_worst_case();
  c.pinhole = pinhole;
  return c;
}

// Relative difference, floored at `scale`.
double relative(double a, double b, double scale) { return std::abs(a - b) / std::max({std::abs(a), std::abs(b), scale}); }

// The synthetic object of the consistency check: a uniform disc, off-axis, V = 2 J1(x)/x e^{i phi}
// with x = 3.0 s / 16 and phi = 0.4 s for a pair s beam diameters apart (x <= 3.0: inside the
// first null at 3.83, V^2 from 0.97 at s = 2 down to 0.05 at s = 16).
std::vector<cdouble> disc_object(const Layout& layout) {
  std::vector<cdouble> v(layout.baselines().size());
  for (const Baseline& b : layout.baselines()) {
    const double s = layout.to_beam_diameters(b.separation_in_steps), x = 3.0 * s / 16;
    v[combination::Combiner::pair_index(b.beam_i, b.beam_j, layout.beam_count())] =
        std::polar(2 * std::cyl_bessel_j(1.0, x) / x, 0.4 * s);
  }
  return v;
}

double norm_of_pair(const std::vector<cdouble>& v, int i, int j, int n) { return std::norm(v[combination::Combiner::pair_index(i, j, n)]); }

// model_b = v2_own |V_b|^2 + dc + sum over the other terms of leak |V_pair|^2, from a point source
// (the assign module's model).
std::vector<double> model_of(const LayoutEvaluation& point, const std::vector<cdouble>& v, int n) {
  return object_measured_v2(LeakMatrix::from(point.per_condition[0]),
                            [&](int i, int j) { return norm_of_pair(v, i, j, n); });
}

void check_same(const LayoutEvaluation& a, const LayoutEvaluation& b, double direct_tolerance) {
  REQUIRE(a.baselines.size() == b.baselines.size());
  for (std::size_t i = 0; i < a.baselines.size(); ++i) {
    const auto &x = a.baselines[i], &y = b.baselines[i];
    const double scale = x.v2_measured;
    CHECK(relative(x.v2_own, y.v2_own, 0) < 1e-12);
    CHECK(relative(x.v2_measured, y.v2_measured, 0) < 1e-12);
    CHECK(relative(x.dc, y.dc, 1e-300) < 1e-12);
    CHECK(relative(x.delta_v2, y.delta_v2, 1e-12 * scale) < 1e-12);
    REQUIRE(x.baselines.size() == y.baselines.size());
    for (std::size_t t = 0; t < x.baselines.size(); ++t) CHECK(relative(x.baselines[t].delta_v2, y.baselines[t].delta_v2, 1e-300) < 1e-12);
    for (std::size_t t = 0; t < x.mirrored.size(); ++t) CHECK(relative(x.mirrored[t].delta_v2, y.mirrored[t].delta_v2, 1e-300) < 1e-12);
    CHECK(relative(x.v2_measured_direct, y.v2_measured_direct, 0) < direct_tolerance);
    CHECK(relative(x.delta_v2_direct, y.delta_v2_direct, scale) < direct_tolerance);
  }
  const auto &ca = a.per_condition[0].curve.v2, &cb = b.per_condition[0].curve.v2;
  REQUIRE(ca.size() == cb.size());
  double worst = 0;
  for (std::size_t k = 0; k < ca.size(); ++k) worst = std::max(worst, relative(ca[k], cb[k], 1e-6 * ca[0]));
  CHECK(worst < direct_tolerance);
}

}  // namespace

TEST_CASE("object: the weighted slice is sum_t w_t X_t of the unweighted terms (pinhole or none, stop or none)") {
  CHECK(worst_weighting_error(false, true) < 1e-9);
  CHECK(worst_weighting_error(false, false) < 1e-9);  // beta = inf: relative-propagation pairs and a direct one
  CHECK(worst_weighting_error(true, true) < 1e-9);
  CHECK(worst_weighting_error(true, false) < 1e-9);
}

TEST_CASE("object: the combiner refuses pair weights of the wrong count") {
  engine::EngineConfig c = four_beams(false, true);
  c.pair_weights = random_weights(5, 1);
  CHECK_THROWS_AS(engine::Engine{c}, std::invalid_argument);
}

TEST_CASE("object: all weights 1 is the point source; all weights 0 leaves only the DC term") {
  const Layout layout = layout_of("0,2,6");
  const Sampling o = small_options(40, 24);
  for (bool pinhole : {false, true}) {
    CAPTURE(pinhole);
    const auto point = evaluate_layout(layout, {worst_case(pinhole)}, o);
    EvaluateControl ones;
    ones.object_visibility.assign(3, cdouble(1, 0));
    const auto unit = evaluate_layout(layout, {worst_case(pinhole)}, o, ones);
    // Without a pinhole the slice is the same sums; the point source's pinhole image is formed in
    // float, the object's in double (so that it is sum_t w_t X_t to rounding): the direct figures
    // and the curve agree to float accuracy there, the piston-averaged ones exactly.
    check_same(point, unit, pinhole ? 1e-5 : 1e-12);
    CHECK(!point.to_json()["query"].contains("object_visibility"));
    CHECK(unit.to_json()["query"]["object_visibility"] == nlohmann::json::parse("[[1.0,0.0],[1.0,0.0],[1.0,0.0]]"));
    EvaluateControl zeros;
    zeros.object_visibility.assign(3, cdouble(0, 0));
    const auto dark = evaluate_layout(layout, {worst_case(pinhole)}, o, zeros);
    for (const auto& b : dark.baselines) {
      CHECK(b.v2_own == 0.0);
      CHECK(b.v2_measured == b.dc);
      for (const auto& t : b.baselines) CHECK(t.delta_v2 == 0.0);
      for (const auto& t : b.mirrored) CHECK(t.delta_v2 == 0.0);
      CHECK(relative(b.v2_measured_direct, b.dc, 1e-12 * point.baselines[0].v2_own) < 1e-9);
    }
  }
  // A deterministic condition (classical beams) with weights 1: the same terms added in power.
  EvaluateControl ones;
  ones.object_visibility.assign(3, cdouble(1, 0));
  check_same(evaluate_layout(layout, {classical(true)}, o), evaluate_layout(layout, {classical(true)}, o, ones), 1e-12);
}

namespace {

// 0,3,9,11,16 in the MROI worst case at 24 px: the disc object (V^2 0.97 .. 0.05, no null). One test
// case per pinhole setting, so that the sanitizer run's shards can take them apart (the longest
// cases there).
void check_object_is_weighted_breakdown(bool pinhole) {
  const Layout layout = layout_of("0,3,9,11,16");
  const int n = layout.beam_count();
  const std::vector<cdouble> v = disc_object(layout);
  REQUIRE(v.size() == 10);
  Sampling o = small_options(240, 24);
  o.bins = 8;
  EvaluateControl control;
  control.curves = false;
  const auto point = evaluate_layout(layout, {worst_case(pinhole)}, o, control);
  EvaluateControl weighted = control;
  weighted.object_visibility = v;
  const auto object = evaluate_layout(layout, {worst_case(pinhole)}, o, weighted);
  REQUIRE(object.baselines.size() == point.baselines.size());
  for (std::size_t b = 0; b < point.baselines.size(); ++b) {
    const auto& x = object.baselines[b];
    CAPTURE(x.spatial_frequency);
    const double model = model_of(point, v, n)[b];
    // The piston average is the same algebra: each term weighted once.
    CHECK(relative(x.v2_measured, model, 0) < 1e-9);
    // The literal simulation: 3 combined standard errors or 10 %.
    const double se = std::hypot(x.v2_measured_direct_stderr, x.v2_measured_stderr);
    CHECK(std::abs(x.v2_measured_direct - model) <= std::max(3 * se, 0.1 * model));
  }
}

}  // namespace

TEST_CASE("object: a resolved object's direct V^2 is the point-source breakdown weighted by |V|^2 (no pinhole)") {
  check_object_is_weighted_breakdown(false);
}

TEST_CASE("object: a resolved object's direct V^2 is the point-source breakdown weighted by |V|^2 (pinhole)") {
  check_object_is_weighted_breakdown(true);
}

TEST_CASE("object: object_visibility of the wrong size is an InputError naming it") {
  EvaluateControl control;
  control.object_visibility.assign(2, cdouble(1, 0));
  try {
    evaluate_layout(layout_of("0,2,6"), {classical(false)}, small_options(), control);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.field() == "object_visibility");
  }
  control.object_visibility = {{1, 0}, {0.5, 0}, {std::nan(""), 0}};
  CHECK_THROWS_AS(evaluate_layout(layout_of("0,2,6"), {classical(false)}, small_options(), control), InputError);
}
