// The assign verb's options and its one entry point: the point-source breakdowns of the layout
// (evaluate), then the search over assignments.
#include <algorithm>
#include <chrono>
#include <set>

#include "assign/internal.hpp"
#include "engine/lowering.hpp"
#include "evaluate/control.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {

// The assign verb's own fields, once (the array, target and calibrator have their own tables).
constexpr Field<AssignOptions> kAssignFields[] = {
    {"metric", {}, {}, "what an assignment is scored by: the worst calibrated V^2 error over baselines, hour angles "
     "and wavelengths (absolute_error), that error over the target's V^2 (relative_error), or the uniform-disk "
     "diameter's bias (diameter_bias), or the worst calibrated closure-phase error over triangles (closure_phase)",
     R"({"enum": ["absolute_error", "relative_error", "diameter_bias", "closure_phase"], "default": "absolute_error"})", false, "--metric"},
    {"top", &AssignOptions::top, {.lo = 1, .hi = 1000}, "assignments listed"},
    {"exhaustive_beams", &AssignOptions::exhaustive_beams, {.lo = 2, .hi = 10},
     "n! assignments tried exhaustively up to this many beams, else a local search"},
    {"restarts", &AssignOptions::restarts, {.lo = 2, .hi = 100000}, "local search: random starts, each descended by swaps"},
    {"seed", {}, {}, "of the local search's starts", R"({"type": "integer", "minimum": 0, "default": 1})"},
    {"threads", &AssignOptions::threads, kThreadsRange, "threads of the search; never changes a result bit"},
    {"spectral_resolution", &AssignOptions::spectral_resolution, {.lo = 1, .hi = 1e6},
     "lambda / delta-lambda of each channel (the OIFITS EFF_BAND; each channel is simulated at its wavelength)",
     "", false, "--resolution"},
};

// The calibrator's turbulence relative to the target's: alpha x factor.
constexpr Range kCalibratorAlphaFactor{.lo = 0.1, .hi = 10};

// The telescopes' curves for `layout` (offsets up to twice its length, its evaluation's image grid).
TelescopeDeltas layout_deltas(const Layout& layout, const AssignOptions& o, const std::vector<Condition>& envelope,
                              const std::vector<Condition>& calibrator_envelope, const Sampling& sampling,
                              const Control& control) {
  const long longest_px = positions_in_pixels(layout, sampling.pupil_px).back();
  const int grid = engine::image_grid(sampling, static_cast<int>(longest_px));
  return telescope_deltas(o, envelope, calibrator_envelope, sampling, 2 * longest_px, grid, control);
}

std::vector<LeakMatrix> leaks_of(const LayoutEvaluation& evaluation) {
  std::vector<LeakMatrix> leaks;
  for (const auto& c : evaluation.per_condition) leaks.push_back(LeakMatrix::from(c));
  return leaks;
}

}  // namespace

Table<AssignOptions> AssignOptions::field_table() { return kAssignFields; }

std::vector<Condition> calibrator_conditions(const std::vector<Condition>& envelope, const std::string& alpha_factor) {
  const double factor = parse_real(alpha_factor, "calibrator_alpha_factor", kCalibratorAlphaFactor.text());
  kCalibratorAlphaFactor.check("calibrator_alpha_factor", factor);
  std::vector<Condition> out = envelope;
  for (auto& c : out) {
    c.alpha *= factor;
    c.name = (c.name.empty() ? "" : c.name + ", ") + "calibrator alpha x " + alpha_factor;
  }
  return out;
}

const char* to_string(AssignMetric metric) {
  switch (metric) {
    case AssignMetric::relative_error: return "relative_error";
    case AssignMetric::diameter_bias: return "diameter_bias";
    case AssignMetric::closure_phase: return "closure_phase";
    case AssignMetric::absolute_error: break;
  }
  return "absolute_error";
}

AssignMetric assign_metric_from_text(const std::string& text, const std::string& field) {
  struct Word {
    AssignMetric metric;
    const char* word;
  };
  for (const Word w : {Word{AssignMetric::absolute_error, "absolute"}, Word{AssignMetric::relative_error, "relative"},
                       Word{AssignMetric::diameter_bias, "bias"}, Word{AssignMetric::closure_phase, "closure-phase"}})
    if (text == w.word || text == to_string(w.metric)) return w.metric;
  throw InputError(field, "'" + text + "' is not a metric", "absolute, relative, bias or closure-phase");
}

Target AssignOptions::point_calibrator() {
  Target t;
  t.name = "calibrator";
  t.model = TargetModel::point;
  t.diameter_mas = 0;
  return t;
}

void AssignOptions::validate(int beams) const {
  const std::vector<int> chosen = telescopes.empty() ? array.telescopes({}, "telescopes") : telescopes;
  if (static_cast<int>(chosen.size()) != beams)
    throw InputError("telescopes", std::to_string(chosen.size()) + " telescopes for a layout of " + std::to_string(beams) + " beams",
                     "one telescope per beam (" + std::to_string(beams) + ")");
  std::set<int> distinct;
  for (int t : chosen) {
    if (t < 0 || t >= static_cast<int>(array.stations.size()))
      throw InputError("telescopes", "station index " + std::to_string(t) + " is not in the array", "stations of " + array.name);
    if (!distinct.insert(t).second)
      throw InputError("telescopes", "station " + array.stations[t].name + " is named twice", "distinct stations");
  }
  target.validate("target.");
  calibrator.validate("calibrator.");
  fields::check(field_table(), *this, "");
  paths.validate();
  if (metric == AssignMetric::diameter_bias && target.model != TargetModel::uniform_disk)
    throw InputError("metric", "diameter_bias needs a uniform-disk target, not " + std::string(pupilxt::to_string(target.model)),
                     "absolute_error or relative_error, or a uniform-disk target");
}

AssignResult assign_telescopes(const Layout& layout, const std::vector<Condition>& envelope,
                               const std::vector<Condition>& calibrator_envelope, const Sampling& sampling,
                               const AssignOptions& options, const Control& control,
                               const std::string& layout_name) {
  const auto t0 = std::chrono::steady_clock::now();
  AssignOptions o = options;
  if (o.telescopes.empty()) o.telescopes = o.array.telescopes({}, "telescopes");
  o.validate(layout.beam_count());
  (void)observable_hour_angles(o.array, o.target);  // before minutes of simulation
  const bool per_telescope = o.paths.per_telescope(o.array, o.telescopes);
  std::vector<LayoutEvaluation> evaluations;
  EvaluateControl target_control{control};
  target_control.curves = false;
  target_control.object_terms = true;   // the closure phases on the target (LeakMatrix::triangles)
  evaluations.push_back(evaluate_layout(layout, envelope, sampling, target_control, layout_name));
  if (!calibrator_envelope.empty()) {
    EvaluateControl calibrator_control = target_control;
    if (!control.checkpoint_path.empty()) calibrator_control.checkpoint_path = control.checkpoint_path + ".calibrator";
    evaluations.push_back(evaluate_layout(layout, calibrator_envelope, sampling, calibrator_control, layout_name));
  }
  const std::vector<LeakMatrix> target_leaks = leaks_of(evaluations[0]);
  const std::vector<LeakMatrix> calibrator_leaks = evaluations.size() > 1 ? leaks_of(evaluations[1]) : std::vector<LeakMatrix>{};
  double evaluation_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  AssignResult r;
  if (per_telescope) {
    // Each beam's delta is its telescope's: the stacked curves per snapshot score the assignments
    // (the evaluation above stays the layout's point-source figure at the condition's deltas, and
    // gives the closure phases: the stacked curves carry V^2 terms only).
    const TelescopeDeltas deltas = layout_deltas(layout, o, envelope, calibrator_envelope, sampling, control);
    r = search_assignments(layout, deltas, o, control.cancel, target_leaks, calibrator_leaks);
  } else {
    r = search_assignments(layout, target_leaks, calibrator_leaks, o, control.cancel);
  }
  r.layout_name = layout_name;
  for (const auto& c : envelope) r.condition_labels.push_back(c.label());
  r.evaluations = std::move(evaluations);
  r.envelope = envelope, r.calibrator_envelope = calibrator_envelope, r.sampling = sampling;
  r.evaluation_seconds = evaluation_seconds;
  return r;
}

EvaluationCalibration calibrate_evaluation(const LayoutEvaluation& evaluation, const AssignOptions& options,
                                           const Control& control) {
  EvaluationCalibration r;
  r.options = options;
  AssignOptions& o = r.options;
  if (o.telescopes.empty()) o.telescopes = o.array.telescopes({}, "telescopes");
  o.validate(evaluation.layout.beam_count());
  const std::vector<double> hour_angles = observable_hour_angles(o.array, o.target);
  const std::vector<LeakMatrix> leaks = leaks_of(evaluation);
  r.per_telescope_delta = o.paths.per_telescope(o.array, o.telescopes);
  if (!r.per_telescope_delta) {
    r.detail = calibrate_assignment(leaks, {}, o, o.telescopes, hour_angles);
    return r;
  }
  std::vector<Condition> envelope;
  for (const auto& c : evaluation.per_condition) envelope.push_back(c.condition);
  const TelescopeDeltas deltas = layout_deltas(evaluation.layout, o, envelope, {}, evaluation.sampling, control);
  const assign::TelescopeLeaks telescope_leaks(evaluation.layout, deltas);
  r.detail = assign::telescope_detail(telescope_leaks, assign::SkyTable(o, hour_angles), leaks, {}, o, o.telescopes, hour_angles);
  r.telescope_paths = deltas.snapshots;
  r.delta_engine_runs = deltas.engine_runs;
  r.delta_seconds = deltas.seconds;
  return r;
}

}  // namespace pupilxt
