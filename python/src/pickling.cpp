// Pickling of the results a user sends between processes (ProcessPoolExecutor, Dask, Ray): a
// SearchResult, CheckResult, SimulationResult, LayoutEvaluation, RankResult and AssignResult as
// tuples of their fields, each number member listed once below; JSON members (the query, an
// array, a target) as their text. A state whose field count differs (a pickle of another version)
// is a ValueError. What does not travel: the engine configuration a run keeps for its image
// writers (a copy's images cannot be written), and a rank's search callbacks (progress, cancel,
// processes: the query records the search); every figure and document is the original's.
#include <algorithm>
#include <array>
#include <complex>

#include <pybind11/complex.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/check.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/search.hpp"
#include "pupilxt/simulate.hpp"

namespace pupilxt::python {

namespace {

template <class T, class M, std::size_t N>
py::list reals_of(const T& value, M T::* const (&members)[N]) {
  py::list out;
  for (M T::*member : members) out.append(value.*member);
  return out;
}

template <class T, class M, std::size_t N>
void set_reals(T& value, M T::* const (&members)[N], const py::handle& reals) {
  const auto list = reals.cast<std::vector<M>>();
  if (list.size() != N) throw py::value_error("pickle: damaged state (a field count differs)");
  for (std::size_t k = 0; k < N; ++k) value.*members[k] = list[k];
}

template <class T, class State>
py::list list_of(const std::vector<T>& values, State state) {
  py::list out;
  for (const T& v : values) out.append(state(v));
  return out;
}

template <class T, class Restore>
std::vector<T> vector_of(const py::handle& list, Restore restore) {
  std::vector<T> out;
  for (const py::handle item : list) out.push_back(restore(item.cast<py::tuple>()));
  return out;
}

double TermLeak::* const kLeakReals[] = {&TermLeak::centre, &TermLeak::offset, &TermLeak::delta_v2,
                                         &TermLeak::delta_v2_stderr};
double BaselineCrosstalk::* const kBaselineReals[] = {
    &BaselineCrosstalk::spatial_frequency,       &BaselineCrosstalk::v2_own,
    &BaselineCrosstalk::v2_own_stderr,           &BaselineCrosstalk::v2_measured,
    &BaselineCrosstalk::v2_measured_stderr,      &BaselineCrosstalk::delta_v2,
    &BaselineCrosstalk::delta_v2_stderr,         &BaselineCrosstalk::relative_delta_v2,
    &BaselineCrosstalk::dc,                      &BaselineCrosstalk::dc_stderr,
    &BaselineCrosstalk::v2_measured_direct,      &BaselineCrosstalk::v2_measured_direct_stderr,
    &BaselineCrosstalk::delta_v2_direct,         &BaselineCrosstalk::delta_v2_direct_stderr,
    &BaselineCrosstalk::interference,            &BaselineCrosstalk::interference_stderr};
double TriangleClosure::* const kTriangleReals[] = {
    &TriangleClosure::closure_phase_deg,        &TriangleClosure::closure_phase_stderr_deg,
    &TriangleClosure::closure_phase_bias_deg,   &TriangleClosure::closure_phase_bias_stderr_deg,
    &TriangleClosure::closure_phase_own_deg,    &TriangleClosure::closure_phase_own_stderr_deg,
    &TriangleClosure::t3_amplitude,             &TriangleClosure::t3_amplitude_stderr,
    &TriangleClosure::t3_amplitude_own,         &TriangleClosure::t3_amplitude_own_stderr,
    &TriangleClosure::t3_amplitude_bias,        &TriangleClosure::t3_amplitude_bias_stderr,
    &TriangleClosure::closure_phase_direct_deg, &TriangleClosure::closure_phase_direct_stderr_deg,
    &TriangleClosure::t3_amplitude_direct,      &TriangleClosure::t3_amplitude_direct_stderr,
    &TriangleClosure::closure_phase_bias_pairs_deg, &TriangleClosure::closure_phase_bias_pairs_stderr_deg,
    &TriangleClosure::t3_amplitude_bias_pairs,  &TriangleClosure::t3_amplitude_bias_pairs_stderr,
    &TriangleClosure::closure_phase_bias_direct_deg, &TriangleClosure::closure_phase_bias_direct_stderr_deg};
double TriangleLeak::* const kTriangleLeakReals[] = {
    &TriangleLeak::t3_real, &TriangleLeak::t3_imag, &TriangleLeak::closure_phase_deg, &TriangleLeak::closure_phase_stderr_deg,
    &TriangleLeak::t3_amplitude, &TriangleLeak::t3_amplitude_stderr};
// The pixel detector's figures (docs/detector.md): total_error of an unpickled evaluation has them.
double PixelNoise::* const kPixelNoiseReals[] = {
    &PixelNoise::photons_per_beam, &PixelNoise::transfer,      &PixelNoise::v2,
    &PixelNoise::v2_stderr,        &PixelNoise::v2_raw,        &PixelNoise::v2_noiseless,
    &PixelNoise::residual_bias,    &PixelNoise::residual_bias_stderr,
    &PixelNoise::sigma_v2_frame,   &PixelNoise::sigma_v2_frame_detector,
    &PixelNoise::sigma_v2_frame_closed, &PixelNoise::sigma_v2};
double PixelTriangle::* const kPixelTriangleReals[] = {
    &PixelTriangle::closure_phase_deg, &PixelTriangle::closure_phase_noiseless_deg, &PixelTriangle::residual_deg,
    &PixelTriangle::residual_stderr_deg, &PixelTriangle::sigma_closure_phase_deg,
    &PixelTriangle::sigma_t3_frame_detector, &PixelTriangle::sigma_t3_frame_closed};
double SimulationTiming::* const kTimingReals[] = {&SimulationTiming::screens, &SimulationTiming::propagation,
                                                   &SimulationTiming::combination, &SimulationTiming::total_wall};

py::tuple leak_state(const TermLeak& t) { return py::make_tuple(t.beam_i, t.beam_j, reals_of(t, kLeakReals)); }
TermLeak leak_from(const py::tuple& s) {
  TermLeak t;
  t.beam_i = s[0].cast<int>();
  t.beam_j = s[1].cast<int>();
  set_reals(t, kLeakReals, s[2]);
  return t;
}

py::tuple baseline_state(const BaselineCrosstalk& b) {
  return py::make_tuple(b.beam_i, b.beam_j, reals_of(b, kBaselineReals), list_of(b.baselines, leak_state),
                        list_of(b.mirrored, leak_state));
}
BaselineCrosstalk baseline_from(const py::tuple& s) {
  BaselineCrosstalk b;
  b.beam_i = s[0].cast<int>();
  b.beam_j = s[1].cast<int>();
  set_reals(b, kBaselineReals, s[2]);
  b.baselines = vector_of<TermLeak>(s[3], leak_from);
  b.mirrored = vector_of<TermLeak>(s[4], leak_from);
  return b;
}

py::tuple triangle_leak_state(const TriangleLeak& l) {
  return py::make_tuple(l.own, l.term_u, l.term_v, reals_of(l, kTriangleLeakReals));
}
TriangleLeak triangle_leak_from(const py::tuple& state) {
  const py::tuple s = state;
  if (s.size() != 4) throw py::value_error("pickle: damaged TriangleLeak state (a field count differs)");
  TriangleLeak l;
  l.own = s[0].cast<int>();
  l.term_u = s[1].cast<std::array<int, 3>>();
  l.term_v = s[2].cast<std::array<int, 3>>();
  set_reals(l, kTriangleLeakReals, s[3]);
  return l;
}

py::tuple triangle_state(const TriangleClosure& t) {
  // object_terms and object_terms_per_bin (#23 item 3) as lists of reals: re, im, then the bins'
  std::vector<double> re, im, bins_re, bins_im;
  for (const auto& z : t.object_terms) re.push_back(z.real()), im.push_back(z.imag());
  for (const auto& bin : t.object_terms_per_bin)
    for (const auto& z : bin) bins_re.push_back(z.real()), bins_im.push_back(z.imag());
  return py::make_tuple(t.beam_i, t.beam_j, t.beam_k, t.independent, reals_of(t, kTriangleReals),
                        list_of(t.leaks, triangle_leak_state), re, im, bins_re, bins_im);
}
TriangleClosure triangle_from(const py::tuple& s) {
  TriangleClosure t;
  t.beam_i = s[0].cast<int>();
  t.beam_j = s[1].cast<int>();
  t.beam_k = s[2].cast<int>();
  t.independent = s[3].cast<bool>();
  set_reals(t, kTriangleReals, s[4]);
  t.leaks = vector_of<TriangleLeak>(s[5], triangle_leak_from);
  if (s.size() > 9) {
    const auto re = s[6].cast<std::vector<double>>(), im = s[7].cast<std::vector<double>>();
    const auto bins_re = s[8].cast<std::vector<double>>(), bins_im = s[9].cast<std::vector<double>>();
    if (re.size() != im.size() || bins_re.size() != bins_im.size() || (re.empty() ? !bins_re.empty() : bins_re.size() % re.size()))
      throw py::value_error("a pickled triangle's object terms differ in length");
    for (std::size_t g = 0; g < re.size(); ++g) t.object_terms.emplace_back(re[g], im[g]);
    for (std::size_t k = 0; k < bins_re.size(); ++k) {
      if (k % re.size() == 0) t.object_terms_per_bin.emplace_back();
      t.object_terms_per_bin.back().emplace_back(bins_re[k], bins_im[k]);
    }
  }
  return t;
}

py::tuple pixel_noise_state(const PixelNoise& p) { return py::make_tuple(p.pixels, p.frames, reals_of(p, kPixelNoiseReals)); }
PixelNoise pixel_noise_from(const py::tuple& s) {
  PixelNoise p;
  p.pixels = s[0].cast<int>();
  p.frames = s[1].cast<long>();
  set_reals(p, kPixelNoiseReals, s[2]);
  return p;
}
py::tuple pixel_triangle_state(const PixelTriangle& t) {
  return py::make_tuple(t.beam_i, t.beam_j, t.beam_k, reals_of(t, kPixelTriangleReals));
}
PixelTriangle pixel_triangle_from(const py::tuple& s) {
  PixelTriangle t;
  t.beam_i = s[0].cast<int>();
  t.beam_j = s[1].cast<int>();
  t.beam_k = s[2].cast<int>();
  set_reals(t, kPixelTriangleReals, s[3]);
  return t;
}

py::tuple condition_evaluation_state(const ConditionEvaluation& c) {
  return py::make_tuple(c.condition, list_of(c.baselines, baseline_state), c.curve.spatial_frequency, c.curve.v2,
                        c.curve.v2_stderr, c.realisations, c.bins, c.image_grid, c.propagation_grid, c.seconds,
                        list_of(c.triangles, triangle_state), list_of(c.pixel_noise, pixel_noise_state),
                        list_of(c.pixel_triangles, pixel_triangle_state));
}
ConditionEvaluation condition_evaluation_from(const py::tuple& s) {
  ConditionEvaluation c;
  c.condition = s[0].cast<Condition>();
  c.baselines = vector_of<BaselineCrosstalk>(s[1], baseline_from);
  c.curve.spatial_frequency = s[2].cast<std::vector<double>>();
  c.curve.v2 = s[3].cast<std::vector<double>>();
  c.curve.v2_stderr = s[4].cast<std::vector<double>>();
  c.realisations = s[5].cast<long>();
  c.bins = s[6].cast<int>();
  c.image_grid = s[7].cast<int>();
  c.propagation_grid = s[8].cast<long>();
  c.seconds = s[9].cast<double>();
  if (s.size() > 10) c.triangles = vector_of<TriangleClosure>(s[10], triangle_from);  // #23: closure phases
  if (s.size() > 12) {  // #24: the pixel detector's (states pickled before it have 11 fields)
    c.pixel_noise = vector_of<PixelNoise>(s[11], pixel_noise_from);
    c.pixel_triangles = vector_of<PixelTriangle>(s[12], pixel_triangle_from);
  }
  return c;
}

py::tuple evaluation_state(const LayoutEvaluation& e) {
  const auto& w = e.worst;
  return py::make_tuple(e.name, e.layout, e.positions_px, e.sampling, e.curves, e.object_visibility,
                        list_of(e.per_condition, condition_evaluation_state), list_of(e.baselines, baseline_state),
                        e.baseline_condition,
                        py::make_tuple(w.delta_v2, w.delta_v2_stderr, w.beam_i, w.beam_j, w.spatial_frequency, w.condition),
                        e.method, e.seconds, list_of(e.triangles, triangle_state), e.triangle_condition, w.triangle);
}
LayoutEvaluation evaluation_from(const py::tuple& s) {
  if (s.size() != 12 && s.size() != 15) throw py::value_error("pickle: damaged LayoutEvaluation state");
  LayoutEvaluation e;
  e.name = s[0].cast<std::string>();
  e.layout = s[1].cast<Layout>();
  e.positions_px = s[2].cast<std::vector<int>>();
  e.sampling = s[3].cast<Sampling>();
  e.curves = s[4].cast<bool>();
  e.object_visibility = s[5].cast<std::vector<std::complex<double>>>();
  e.per_condition = vector_of<ConditionEvaluation>(s[6], condition_evaluation_from);
  e.baselines = vector_of<BaselineCrosstalk>(s[7], baseline_from);
  e.baseline_condition = s[8].cast<std::vector<int>>();
  const auto w = s[9].cast<py::tuple>();
  e.worst = {w[0].cast<double>(), w[1].cast<double>(), w[2].cast<int>(),
             w[3].cast<int>(),    w[4].cast<double>(), w[5].cast<int>()};
  e.method = s[10].cast<std::string>();
  e.seconds = s[11].cast<double>();
  if (s.size() == 15) {  // #23: the worst-condition triangles
    e.triangles = vector_of<TriangleClosure>(s[12], triangle_from);
    e.triangle_condition = s[13].cast<std::vector<int>>();
    e.worst.triangle = s[14].cast<int>();
  }
  return e;
}

py::tuple simulation_state(const SimulationResult& r) {
  return py::make_tuple(
      r.condition, r.sampling, r.separation,
      py::make_tuple(r.propagation_grid, r.propagation_grid_forced, r.propagation_grid_minimum, r.screen_px,
                     r.image_grid, r.separation_px, r.stop_px, r.pinhole_px, r.pinhole_radius_px, r.separation_given,
                     r.separation_min, r.separation_max),
      py::make_tuple(r.realisations, r.bins, r.bins_resumed), r.spatial_frequency, r.v2, r.v2_stderr, r.v2_bins,
      reals_of(r.timing, kTimingReals));
}
SimulationResult simulation_from(const py::tuple& s) {
  if (s.size() != 10) throw py::value_error("pickle: damaged SimulationResult state");
  SimulationResult r;
  r.condition = s[0].cast<Condition>();
  r.sampling = s[1].cast<Sampling>();
  r.separation = s[2].cast<double>();
  const auto g = s[3].cast<py::tuple>();
  r.propagation_grid = g[0].cast<long>();
  r.propagation_grid_forced = g[1].cast<bool>();
  r.propagation_grid_minimum = g[2].cast<long>();
  r.screen_px = g[3].cast<int>();
  r.image_grid = g[4].cast<int>();
  r.separation_px = g[5].cast<int>();
  r.stop_px = g[6].cast<int>();
  r.pinhole_px = g[7].cast<int>();
  r.pinhole_radius_px = g[8].cast<double>();
  if (g.size() >= 12) {  // #19: the separation given and the range accepted
    r.separation_given = g[9].cast<double>();
    r.separation_min = g[10].cast<double>();
    r.separation_max = g[11].cast<double>();
  }
  const auto n = s[4].cast<py::tuple>();
  r.realisations = n[0].cast<long>();
  r.bins = n[1].cast<int>();
  r.bins_resumed = n[2].cast<int>();
  r.spatial_frequency = s[5].cast<std::vector<double>>();
  r.v2 = s[6].cast<std::vector<double>>();
  r.v2_stderr = s[7].cast<std::vector<double>>();
  r.v2_bins = s[8].cast<std::vector<std::vector<double>>>();
  set_reals(r.timing, kTimingReals, s[9]);
  return r;
}

py::tuple search_state(const SearchResult& r) {
  return py::make_tuple(r.query.dump(), r.beams, r.grid_step.numerator, r.grid_step.denominator,
                        r.optimal_length_in_steps, r.proven, r.layouts, r.truncated_by_limit, r.nodes,
                        py::make_tuple(r.seconds, r.serial_seconds, r.threads, r.processes));
}
SearchResult search_from(const py::tuple& s) {
  if (s.size() != 10) throw py::value_error("pickle: damaged SearchResult state");
  SearchResult r;
  r.query = nlohmann::json::parse(s[0].cast<std::string>());
  r.beams = s[1].cast<int>();
  r.grid_step = {s[2].cast<std::int64_t>(), s[3].cast<std::int64_t>()};
  r.optimal_length_in_steps = s[4].cast<std::int64_t>();
  r.proven = s[5].cast<bool>();
  r.layouts = s[6].cast<std::vector<Layout>>();
  r.truncated_by_limit = s[7].cast<bool>();
  r.nodes = s[8].cast<std::uint64_t>();
  const auto t = s[9].cast<py::tuple>();
  r.seconds = t[0].cast<double>();
  r.serial_seconds = t[1].cast<double>();
  r.threads = t[2].cast<int>();
  r.processes = t[3].cast<int>();
  return r;
}

py::tuple check_state(const CheckResult& r) {
  return py::make_tuple(r.query.dump(), r.layout, r.grid_step.numerator, r.grid_step.denominator,
                        py::make_tuple(r.limits.min_spacing_in_steps, r.limits.min_baseline_in_steps, r.limits.gap_in_steps),
                        r.violations, r.optimal_length_in_steps);
}
CheckResult check_from(const py::tuple& s) {
  if (s.size() != 7) throw py::value_error("pickle: damaged CheckResult state");
  CheckResult r{nlohmann::json::parse(s[0].cast<std::string>()), s[1].cast<Layout>(),
                Rational{s[2].cast<std::int64_t>(), s[3].cast<std::int64_t>()}, {}, {}, {}};
  const auto l = s[4].cast<py::tuple>();
  r.limits = {l[0].cast<std::int64_t>(), l[1].cast<std::int64_t>(), l[2].cast<std::int64_t>()};
  r.violations = s[5].cast<std::vector<std::string>>();
  r.optimal_length_in_steps = s[6].cast<std::optional<std::int64_t>>();
  return r;
}

// A state tuple of `size` fields, else ValueError (a damaged pickle, or one of another version).
py::tuple fields(const py::handle& state, std::size_t size, const char* type) {
  const auto t = state.cast<py::tuple>();
  if (t.size() != size) throw py::value_error(std::string("pickle: damaged ") + type + " state (a field count differs)");
  return t;
}

py::object rational_state(const std::optional<Rational>& r) {
  return r ? py::object(py::make_tuple(r->numerator, r->denominator)) : py::object(py::none());
}
std::optional<Rational> rational_from(const py::handle& s) {
  if (s.is_none()) return std::nullopt;
  const auto t = s.cast<py::tuple>();
  return Rational{t[0].cast<std::int64_t>(), t[1].cast<std::int64_t>()};
}

// A target as its document plus what to_json does not say: which coordinates were stated.
py::tuple target_state(const Target& t) { return py::make_tuple(t.to_json().dump(), t.right_ascension_given, t.declination_given); }
Target target_from(const py::handle& state) {
  const py::tuple s = fields(state, 3, "Target");
  Target t;
  t.set_from_json(nlohmann::json::parse(s[0].cast<std::string>()), "target.");
  t.right_ascension_given = s[1].cast<bool>();
  t.declination_given = s[2].cast<bool>();
  return t;
}

py::tuple assign_options_state(const AssignOptions& o) {
  return py::make_tuple(o.array.to_json().dump(), o.telescopes, target_state(o.target), target_state(o.calibrator),
                        static_cast<int>(o.metric), o.top, o.exhaustive_beams, o.restarts, o.seed, o.threads,
                        o.spectral_resolution);
}
AssignOptions assign_options_from(const py::handle& state) {
  const py::tuple s = fields(state, 11, "AssignOptions");
  AssignOptions o;
  o.array = Array::from_json(nlohmann::json::parse(s[0].cast<std::string>()), "array");
  o.telescopes = s[1].cast<std::vector<int>>();
  o.target = target_from(s[2]);
  o.calibrator = target_from(s[3]);
  o.metric = static_cast<AssignMetric>(s[4].cast<int>());
  o.top = s[5].cast<int>();
  o.exhaustive_beams = s[6].cast<int>();
  o.restarts = s[7].cast<int>();
  o.seed = s[8].cast<std::uint64_t>();
  o.threads = s[9].cast<int>();
  o.spectral_resolution = s[10].cast<double>();
  return o;
}

double Assignment::* const kAssignmentReals[] = {&Assignment::score, &Assignment::worst_error,
                                                 &Assignment::worst_relative_error, &Assignment::worst_bias_mas,
                                                 &Assignment::worst_closure_phase_error_deg};
py::tuple assignment_state(const Assignment& a) { return py::make_tuple(a.telescope_of_position, reals_of(a, kAssignmentReals)); }
Assignment assignment_from(const py::tuple& state) {
  const py::tuple s = fields(state, 2, "Assignment");
  Assignment a;
  a.telescope_of_position = s[0].cast<std::vector<int>>();
  set_reals(a, kAssignmentReals, s[1]);
  return a;
}

py::tuple contribution_state(const ErrorContribution& c) { return py::make_tuple(c.term, c.position_i, c.position_j, c.error); }
ErrorContribution contribution_from(const py::tuple& state) {
  const py::tuple s = fields(state, 4, "ErrorContribution");
  return {s[0].cast<std::string>(), s[1].cast<int>(), s[2].cast<int>(), s[3].cast<double>()};
}

int CalibratedBaseline::* const kCalibratedInts[] = {&CalibratedBaseline::position_i, &CalibratedBaseline::position_j,
                                                     &CalibratedBaseline::telescope_i, &CalibratedBaseline::telescope_j};
double CalibratedBaseline::* const kCalibratedReals[] = {
    &CalibratedBaseline::spatial_frequency,  &CalibratedBaseline::u_m,
    &CalibratedBaseline::v_m,                &CalibratedBaseline::sky_baseline_m,
    &CalibratedBaseline::v2_true,            &CalibratedBaseline::v2_measured,
    &CalibratedBaseline::v2_measured_stderr, &CalibratedBaseline::v2_calibrator,
    &CalibratedBaseline::v2_calibrator_true, &CalibratedBaseline::v2_calibrated,
    &CalibratedBaseline::v2_calibrated_stderr, &CalibratedBaseline::error,
    &CalibratedBaseline::relative_error};
py::tuple calibrated_state(const CalibratedBaseline& b) {
  return py::make_tuple(reals_of(b, kCalibratedInts), reals_of(b, kCalibratedReals), contribution_state(b.dominant),
                        list_of(b.contributions, contribution_state));
}
CalibratedBaseline calibrated_from(const py::tuple& state) {
  const py::tuple s = fields(state, 4, "CalibratedBaseline");
  CalibratedBaseline b;
  set_reals(b, kCalibratedInts, s[0]);
  set_reals(b, kCalibratedReals, s[1]);
  b.dominant = contribution_from(s[2].cast<py::tuple>());
  b.contributions = vector_of<ErrorContribution>(s[3], contribution_from);
  return b;
}

double DiameterFit::* const kFitReals[] = {&DiameterFit::diameter_mas, &DiameterFit::bias_mas, &DiameterFit::bias_percent,
                                           &DiameterFit::rms_residual};
py::tuple fit_state(const DiameterFit& f) { return py::make_tuple(f.fitted, reals_of(f, kFitReals)); }
DiameterFit fit_from(const py::handle& state) {
  const py::tuple s = fields(state, 2, "DiameterFit");
  DiameterFit f;
  f.fitted = s[0].cast<bool>();
  set_reals(f, kFitReals, s[1]);
  return f;
}

int CalibratedTriangle::* const kTriangleInts[] = {
    &CalibratedTriangle::position_i,  &CalibratedTriangle::position_j,  &CalibratedTriangle::position_k,
    &CalibratedTriangle::telescope_i, &CalibratedTriangle::telescope_j, &CalibratedTriangle::telescope_k};
double CalibratedTriangle::* const kCalibratedTriangleReals[] = {
    &CalibratedTriangle::u1_m, &CalibratedTriangle::v1_m, &CalibratedTriangle::u2_m, &CalibratedTriangle::v2_m,
    &CalibratedTriangle::longest_baseline_m, &CalibratedTriangle::t3_amplitude_true,
    &CalibratedTriangle::closure_phase_true_deg, &CalibratedTriangle::t3_amplitude_measured,
    &CalibratedTriangle::closure_phase_measured_deg, &CalibratedTriangle::closure_phase_calibrator_deg,
    &CalibratedTriangle::t3_amplitude_calibrated, &CalibratedTriangle::closure_phase_calibrated_deg,
    &CalibratedTriangle::t3_amplitude_calibrated_stderr, &CalibratedTriangle::closure_phase_calibrated_stderr_deg,
    &CalibratedTriangle::closure_phase_error_deg, &CalibratedTriangle::t3_amplitude_relative_error};
py::tuple calibrated_triangle_state(const CalibratedTriangle& t) {
  std::vector<int> ints;
  for (auto m : kTriangleInts) ints.push_back(t.*m);
  return py::make_tuple(ints, reals_of(t, kCalibratedTriangleReals));
}
CalibratedTriangle calibrated_triangle_from(const py::tuple& state) {
  const py::tuple s = fields(state, 2, "CalibratedTriangle");
  CalibratedTriangle t;
  const auto ints = s[0].cast<std::vector<int>>();
  if (ints.size() != std::size(kTriangleInts)) throw py::value_error("pickle: damaged CalibratedTriangle state");
  for (std::size_t k = 0; k < ints.size(); ++k) t.*kTriangleInts[k] = ints[k];
  set_reals(t, kCalibratedTriangleReals, s[1]);
  return t;
}

double Snapshot::* const kSnapshotReals[] = {&Snapshot::hour_angle_h, &Snapshot::wavelength_um, &Snapshot::elevation_deg,
                                             &Snapshot::linearised_bias_mas, &Snapshot::worst_error,
                                             &Snapshot::worst_closure_phase_error_deg};
py::tuple snapshot_state(const Snapshot& s) {
  return py::make_tuple(reals_of(s, kSnapshotReals), s.condition, s.worst_baseline, list_of(s.baselines, calibrated_state),
                        fit_state(s.fit), s.worst_triangle, list_of(s.triangles, calibrated_triangle_state));
}
Snapshot snapshot_from(const py::tuple& state) {
  const py::tuple s = fields(state, 7, "Snapshot");
  Snapshot snapshot;
  set_reals(snapshot, kSnapshotReals, s[0]);
  snapshot.condition = s[1].cast<int>();
  snapshot.worst_baseline = s[2].cast<int>();
  snapshot.baselines = vector_of<CalibratedBaseline>(s[3], calibrated_from);
  snapshot.fit = fit_from(s[4]);
  snapshot.worst_triangle = s[5].cast<int>();
  snapshot.triangles = vector_of<CalibratedTriangle>(s[6], calibrated_triangle_from);
  return snapshot;
}

py::tuple detail_state(const AssignmentDetail& d) {
  return py::make_tuple(assignment_state(d.assignment), list_of(d.snapshots, snapshot_state), fit_state(d.night_fit));
}
AssignmentDetail detail_from(const py::handle& state) {
  const py::tuple s = fields(state, 3, "AssignmentDetail");
  return {assignment_from(s[0].cast<py::tuple>()), vector_of<Snapshot>(s[1], snapshot_from), fit_from(s[2])};
}

py::tuple tie_state(const AssignResult::Tie& t) { return py::make_tuple(t.tied, t.decided_by); }
AssignResult::Tie tie_from(const py::handle& state) {
  const py::tuple s = fields(state, 2, "Tie");
  return {s[0].cast<long long>(), s[1].cast<std::string>()};
}

// Per-telescope propagation's part of an AssignResult (#22): its options, the snapshots' delay
// lines and deltas, the envelope and sampling asked for.
py::tuple path_snapshot_state(const TelescopePathSnapshot& p) {
  std::vector<int> within(p.delays.within.begin(), p.delays.within.end());
  return py::make_tuple(p.hour_angle_h, p.wavelength_um, p.delays.w_m, p.delays.fixed_m, p.delays.throw_m, p.delays.pop,
                        within, p.delays.in_range, p.delays.slack_m, p.path_m, p.delta, p.simulated);
}
TelescopePathSnapshot path_snapshot_from(const py::tuple& state) {
  const py::tuple s = fields(state, 12, "TelescopePathSnapshot");
  TelescopePathSnapshot p;
  p.hour_angle_h = s[0].cast<double>(), p.wavelength_um = s[1].cast<double>();
  p.delays.w_m = s[2].cast<std::vector<double>>(), p.delays.fixed_m = s[3].cast<std::vector<double>>();
  p.delays.throw_m = s[4].cast<std::vector<double>>(), p.delays.pop = s[5].cast<std::vector<int>>();
  for (int w : s[6].cast<std::vector<int>>()) p.delays.within.push_back(w != 0);
  p.delays.in_range = s[7].cast<bool>(), p.delays.slack_m = s[8].cast<double>();
  p.path_m = s[9].cast<std::vector<double>>(), p.delta = s[10].cast<std::vector<double>>();
  p.simulated = s[11].cast<bool>();
  return p;
}
py::tuple telescope_paths_state(const AssignResult& r) {
  return py::make_tuple(fields::write(TelescopePathOptions::field_table(), r.options.paths).dump(), r.per_telescope_delta,
                        list_of(r.telescope_paths, path_snapshot_state), r.delta_engine_runs, r.delta_seconds, r.envelope,
                        r.calibrator_envelope, r.sampling);
}
void set_telescope_paths(AssignResult& r, const py::handle& state) {
  const py::tuple s = fields(state, 8, "AssignResult telescope paths");
  const nlohmann::json options = nlohmann::json::parse(s[0].cast<std::string>());
  for (const Field<TelescopePathOptions>& f : TelescopePathOptions::field_table())
    if (options.contains(f.key)) fields::read(f, r.options.paths, options.at(f.key), f.key);
  r.per_telescope_delta = s[1].cast<bool>();
  r.telescope_paths = vector_of<TelescopePathSnapshot>(s[2], path_snapshot_from);
  r.delta_engine_runs = s[3].cast<long>();
  r.delta_seconds = s[4].cast<double>();
  r.envelope = s[5].cast<std::vector<Condition>>();
  r.calibrator_envelope = s[6].cast<std::vector<Condition>>();
  r.sampling = s[7].cast<Sampling>();
}

py::tuple assign_state(const AssignResult& r) {
  return py::make_tuple(assign_options_state(r.options), r.layout, r.layout_name, r.condition_labels,
                        r.calibrator_conditions_differ, r.hour_angles_h, r.method, r.permutations, r.scored,
                        list_of(r.ranking, assignment_state), detail_state(r.best), detail_state(r.worst),
                        tie_state(r.best_tie), tie_state(r.worst_tie), list_of(r.evaluations, evaluation_state),
                        py::make_tuple(r.search_seconds, r.evaluation_seconds), telescope_paths_state(r));
}
AssignResult assign_from(const py::tuple& state) {
  const py::tuple s = fields(state, 17, "AssignResult");
  AssignResult r;
  r.options = assign_options_from(s[0]);
  r.layout = s[1].cast<Layout>();
  r.layout_name = s[2].cast<std::string>();
  r.condition_labels = s[3].cast<std::vector<std::string>>();
  r.calibrator_conditions_differ = s[4].cast<bool>();
  r.hour_angles_h = s[5].cast<std::vector<double>>();
  r.method = s[6].cast<std::string>();
  r.permutations = s[7].cast<long long>();
  r.scored = s[8].cast<long long>();
  r.ranking = vector_of<Assignment>(s[9], assignment_from);
  r.best = detail_from(s[10]);
  r.worst = detail_from(s[11]);
  r.best_tie = tie_from(s[12]);
  r.worst_tie = tie_from(s[13]);
  r.evaluations = vector_of<LayoutEvaluation>(s[14], evaluation_from);
  const py::tuple t = fields(s[15], 2, "AssignResult timing");
  r.search_seconds = t[0].cast<double>();
  r.evaluation_seconds = t[1].cast<double>();
  set_telescope_paths(r, s[16]);
  return r;
}

// The search's limits (its callbacks, cancel flag and processes belong to the run, not the result).
py::tuple search_options_state(const SearchOptions& o) {
  return py::make_tuple(o.beams, o.grid_step.numerator, o.grid_step.denominator, rational_state(o.min_spacing),
                        rational_state(o.min_baseline), rational_state(o.gap), rational_state(o.max_length),
                        rational_state(o.slack), o.limit, o.threads);
}
SearchOptions search_options_from(const py::handle& state) {
  const py::tuple s = fields(state, 10, "SearchOptions");
  SearchOptions o;
  o.beams = s[0].cast<int>();
  o.grid_step = {s[1].cast<std::int64_t>(), s[2].cast<std::int64_t>()};
  o.min_spacing = rational_from(s[3]);
  o.min_baseline = rational_from(s[4]);
  o.gap = rational_from(s[5]);
  o.max_length = rational_from(s[6]);
  o.slack = rational_from(s[7]);
  o.limit = s[8].cast<std::optional<std::int64_t>>();
  o.threads = s[9].cast<int>();
  return o;
}

py::tuple rank_options_state(const RankOptions& o) {
  // The closure-phase metric and the detector (docs/detector.md) last: states written before them
  // have 9 fields.
  const py::object detector = o.detector ? py::object(py::str(o.detector->to_json().dump())) : py::object(py::none());
  return py::make_tuple(search_options_state(o.search), o.candidates, o.candidate_names, o.envelope, o.sampling, o.top,
                        o.verify, o.cache_directory,
                        o.assignment ? py::object(assign_options_state(*o.assignment)) : py::object(py::none()),
                        static_cast<int>(o.metric), py::make_tuple(detector, o.rank_by_total_error, o.magnitudes));
}
RankOptions rank_options_from(const py::handle& state) {
  const auto t = state.cast<py::tuple>();
  const py::tuple s = fields(state, t.size() == 9 ? 9 : 11, "RankOptions");
  RankOptions o;
  o.search = search_options_from(s[0]);
  o.candidates = s[1].cast<std::vector<Layout>>();
  o.candidate_names = s[2].cast<std::vector<std::string>>();
  o.envelope = s[3].cast<std::vector<Condition>>();
  o.sampling = s[4].cast<Sampling>();
  o.top = s[5].cast<int>();
  o.verify = s[6].cast<int>();
  o.cache_directory = s[7].cast<std::string>();
  if (!s[8].is_none()) o.assignment = assign_options_from(s[8]);
  if (s.size() == 11) {
    o.metric = static_cast<RankMetric>(std::clamp(s[9].cast<int>(), 0, 2));
    const py::tuple d = fields(s[10], 3, "RankOptions detector");
    if (!d[0].is_none()) o.detector = Detector::from_json(nlohmann::json::parse(d[0].cast<std::string>()), "detector");
    o.rank_by_total_error = d[1].cast<bool>();
    o.magnitudes = d[2].cast<std::vector<double>>();
  }
  return o;
}

py::tuple curves_state(const ScreeningCurves& c) {
  return py::make_tuple(c.condition, py::make_tuple(c.beams, c.pupil_px, c.image_grid, c.periodic), c.pair_v2,
                        c.pair_v2_stderr, c.dc_v2, c.dc_v2_stderr, c.realisations, c.seconds, c.from_cache, c.cache_file);
}
ScreeningCurves curves_from(const py::tuple& state) {
  const py::tuple s = fields(state, 10, "ScreeningCurves");
  ScreeningCurves c;
  c.condition = s[0].cast<Condition>();
  const py::tuple sizes = fields(s[1], 4, "ScreeningCurves sizes");
  c.beams = sizes[0].cast<int>();
  c.pupil_px = sizes[1].cast<int>();
  c.image_grid = sizes[2].cast<int>();
  c.periodic = sizes[3].cast<bool>();
  c.pair_v2 = s[2].cast<std::vector<std::vector<double>>>();
  c.pair_v2_stderr = s[3].cast<std::vector<std::vector<double>>>();
  c.dc_v2 = s[4].cast<std::vector<double>>();
  c.dc_v2_stderr = s[5].cast<std::vector<double>>();
  c.realisations = s[6].cast<long>();
  c.seconds = s[7].cast<double>();
  c.from_cache = s[8].cast<bool>();
  c.cache_file = s[9].cast<std::string>();
  return c;
}

py::tuple ranked_state(const RankedLayout& r) {
  return py::make_tuple(evaluation_state(r.evaluation), r.screened_worst_delta_v2, r.rank, r.verified,
                        r.assignment ? py::object(assign_state(*r.assignment)) : py::object(py::none()),
                        r.screened_worst_closure_phase_bias_deg);
}
RankedLayout ranked_from(const py::tuple& state) {
  const auto t = state.cast<py::tuple>();
  const py::tuple s = fields(state, t.size() == 5 ? 5 : 6, "RankedLayout");  // 5: written before the closure metric
  RankedLayout r{evaluation_from(s[0].cast<py::tuple>()), s[1].cast<double>(), s.size() == 6 ? s[5].cast<double>() : 0.0,
                 s[2].cast<int>(), s[3].cast<bool>(), std::nullopt, std::nullopt};
  if (!s[4].is_none()) r.assignment = assign_from(s[4].cast<py::tuple>());
  return r;
}

py::tuple summary_state(const CandidateSummary& c) {
  py::list noise;  // with a detector (states written before it have 7 fields, before the closure metric 8,
                   // before the next-worst tie-break 11)
  for (const CandidateNoise& n : c.noise)
    noise.append(py::make_tuple(n.magnitude, n.worst_total_error, n.worst_sigma_v2, n.worst_beam_i, n.worst_beam_j));
  return py::make_tuple(c.layout, c.worst_delta_v2, c.assignment_score, c.worst_beam_i, c.worst_beam_j, c.rank, c.verified,
                        noise, c.worst_closure_phase_bias_deg, c.worst_triangle, c.pareto_layer, c.next_worst_delta_v2);
}
// A state written before the next-worst tie-break (7, 8 or 11 fields) reads with next_worst_delta_v2 = 0.
CandidateSummary summary_from(const py::tuple& state) {
  const std::size_t size = state.size();
  const py::tuple s = fields(state, size <= 8 || size == 11 ? size : 12, "CandidateSummary");
  if (s.size() < 7) throw py::value_error("pickle: damaged CandidateSummary state (a field count differs)");
  CandidateSummary c;
  c.layout = s[0].cast<Layout>();
  c.worst_delta_v2 = s[1].cast<double>();
  c.assignment_score = s[2].cast<double>();
  c.worst_beam_i = s[3].cast<int>();
  c.worst_beam_j = s[4].cast<int>();
  c.rank = s[5].cast<int>();
  c.verified = s[6].cast<bool>();
  if (s.size() >= 8)
    for (const py::handle item : s[7].cast<py::list>()) {
      const py::tuple n = fields(item, 5, "CandidateNoise");
      c.noise.push_back({n[0].cast<double>(), n[1].cast<double>(), n[2].cast<double>(), n[3].cast<int>(), n[4].cast<int>()});
    }
  if (s.size() >= 11) {
    c.worst_closure_phase_bias_deg = s[8].cast<double>();
    c.worst_triangle = s[9].cast<std::array<int, 3>>();
    c.pareto_layer = s[10].cast<int>();
  }
  if (s.size() == 12) c.next_worst_delta_v2 = s[11].cast<double>();
  return c;
}

py::tuple rank_state(const RankResult& r) {
  return py::make_tuple(rank_options_state(r.options), r.query.dump(), r.min_length_in_steps, r.max_length_in_steps,
                        list_of(r.curves, curves_state), list_of(r.ranking, ranked_state), list_of(r.all, summary_state),
                        r.pareto, py::make_tuple(r.screening_seconds, r.verification_seconds, r.search_seconds),
                        r.pareto_noise, r.winners);  // states written before the detector have 9 fields
}
RankResult rank_from(const py::tuple& state) {
  const py::tuple s = fields(state, state.size() == 9 ? 9 : 11, "RankResult");
  RankResult r;
  r.options = rank_options_from(s[0]);
  r.query = nlohmann::json::parse(s[1].cast<std::string>());
  r.min_length_in_steps = s[2].cast<std::int64_t>();
  r.max_length_in_steps = s[3].cast<std::int64_t>();
  r.curves = vector_of<ScreeningCurves>(s[4], curves_from);
  r.ranking = vector_of<RankedLayout>(s[5], ranked_from);
  r.all = vector_of<CandidateSummary>(s[6], summary_from);
  r.pareto = s[7].cast<std::vector<int>>();
  const py::tuple t = fields(s[8], 3, "RankResult timing");
  r.screening_seconds = t[0].cast<double>();
  r.verification_seconds = t[1].cast<double>();
  r.search_seconds = t[2].cast<double>();
  if (s.size() == 11) {
    r.pareto_noise = s[9].cast<std::vector<int>>();
    r.winners = s[10].cast<std::vector<int>>();
  }
  // The ranking's per-baseline detector figures follow from the evaluation and the detector alone.
  if (r.options.detector)
    for (RankedLayout& ranked : r.ranking) ranked.error = layout_error(ranked.evaluation, *r.options.detector);
  return r;
}


}  // namespace

void add_search_pickling(py::class_<SearchResult>& search, py::class_<CheckResult>& check) {
  search.def(py::pickle(&search_state, &search_from));
  check.def(py::pickle(&check_state, &check_from));
}

void add_result_pickling(py::class_<SimulationResult>& simulation, py::class_<LayoutEvaluation>& evaluation) {
  simulation.def(py::pickle(&simulation_state, &simulation_from));
  evaluation.def(py::pickle(&evaluation_state, &evaluation_from));
}

void add_rank_pickling(py::class_<RankResult>& rank) { rank.def(py::pickle(&rank_state, &rank_from)); }

void add_assign_pickling(py::class_<AssignResult>& assign) { assign.def(py::pickle(&assign_state, &assign_from)); }

}  // namespace pupilxt::python
