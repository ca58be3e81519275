// Bindings of assign (which telescope feeds which pupil position, ranked by the calibrated error on
// a resolved target) and of the calibrated figures of one assignment from an evaluation.
// Units: V^2 dimensionless, diameters in mas, baselines in metres, hour angles in hours.
#include <filesystem>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/oifits.hpp"

namespace pupilxt::python {

namespace {

// A target as --target reads it: a short form ("ud:2"), a JSON file, or an object of target keys
// (whose "model" may also be a short form with its numbers: {"model": "ud:2", "declination_deg": 30}).
Target target_of(const nlohmann::json& value, const std::string& field) {
  Target t;
  if (value.is_string()) {
    const std::string text = value.get<std::string>();
    if (text.find('/') != std::string::npos || std::filesystem::path(text).extension() == ".json")
      t.set_from_json(read_json_file(text), "target.");
    else t.set_model_from_text(text, field);
    return t;
  }
  nlohmann::json keys = value;
  if (keys.is_object() && keys.contains("model") && keys["model"].is_string() &&
      keys["model"].get<std::string>().find(':') != std::string::npos) {
    t.set_model_from_text(keys["model"].get<std::string>(), "target.model");
    keys.erase("model");
  }
  t.set_from_json(keys, "target.");
  return t;
}

// evaluate --array/--target's "calibrated" section: telescope k on position k (per telescope: the
// telescopes' stacked simulations, interruptible, with progress).
EvaluationCalibration calibrated_of(const LayoutEvaluation& evaluation, const AssignOptions& o, const py::object& progress) {
  EvaluationCalibration result;
  run_interruptible([&](const std::atomic<bool>* cancel, ProgressState& state) {
    result = calibrate_evaluation(evaluation, o, control_of(cancel, state));
  }, progress);
  return result;
}

// What --oifits writes for `detail` (atomically): the times on `date` at the target's right
// ascension (`ra_h` when given), EFF_BAND from the spectral resolution (`resolution` when given).
// Errors name the keyword; the target's coordinates must have been stated, as on the command line.
void write_detail_oifits(const std::string& path, const AssignmentDetail& detail, AssignOptions o, const std::string& date,
                         const std::optional<double>& ra_h, const std::optional<double>& resolution) {
  (void)mjd_at_midnight(date, "date");
  if (ra_h) {
    o.target.right_ascension_h = *ra_h;
    o.target.right_ascension_given = true;
    o.target.validate("");
  }
  if (resolution) {
    o.spectral_resolution = *resolution;
    fields::check_one(*fields::find(AssignOptions::field_table(), "spectral_resolution"), o, "resolution");
  }
  o.target.require_coordinates("write_oifits", "right_ascension_h= (hours, [0, 24)) or the target's right_ascension_h, "
                                               "and the target's declination_deg");
  write_oifits(path, oifits_of(detail, o, date));
}

py::list names_of(const Array& array, const std::vector<int>& stations) {
  py::list out;
  for (int s : stations) out.append(array.stations.at(static_cast<std::size_t>(s)).name);
  return out;
}

}  // namespace

AssignOptions observation_of(const py::object& observation) {
  const nlohmann::json o = py::isinstance<py::str>(observation) ? nlohmann::json::parse(observation.cast<std::string>())
                                                                : from_python(observation, "");  // its keys are the keywords
  AssignOptions options;
  const nlohmann::json& array = o.at("array");
  if (!array.is_object() && !array.is_string()) throw py::type_error("array: expected a name, a file or a dict, got " + array.dump());
  options.array = array.is_object() ? Array::from_json(array, "array") : resolve_array(array.get<std::string>(), "array");
  std::vector<std::string> names;
  for (const auto& t : o.value("telescopes", nlohmann::json::array())) {
    if (!t.is_string()) throw py::type_error("telescopes: expected station names, got " + t.dump());
    names.push_back(t.get<std::string>());
  }
  options.telescopes = options.array.telescopes(names, "telescopes");
  options.target = target_of(o.at("target"), "target");
  options.target.validate("target.");
  if (o.contains("calibrator") && !o["calibrator"].is_null()) {
    options.calibrator = target_of(o["calibrator"], "calibrator");
    options.calibrator.name = "calibrator";
  }
  // paths: the TelescopePathOptions table's keys (per-telescope propagation), read by the table.
  if (o.contains("paths") && !o["paths"].is_null()) options.paths = TelescopePathOptions::from_json(o["paths"], "paths.");
  return options;
}

void bind_assign(py::module_& m) {
  py::class_<AssignResult> assign(m, "AssignResult",
                                  "Telescope-to-position assignments ranked by calibrated error; V^2, mas, metres, hours.");
  bind_attributes(assign, {
      {"best_telescopes", py::cpp_function([](const AssignResult& r) {
         return names_of(r.options.array, r.best.assignment.telescope_of_position); })},
      {"worst_telescopes", py::cpp_function([](const AssignResult& r) {
         return names_of(r.options.array, r.worst.assignment.telescope_of_position); })},
      {"best_worst_error", py::cpp_function([](const AssignResult& r) { return r.best.assignment.worst_error; })},
      {"worst_worst_error", py::cpp_function([](const AssignResult& r) { return r.worst.assignment.worst_error; })},
      {"hour_angles_h", py::cpp_function([](const AssignResult& r) {
         return py::array_t<double>(static_cast<py::ssize_t>(r.hour_angles_h.size()), r.hour_angles_h.data()); })}});
  add_report(assign, "assign", ": the best and worst assignments");
  add_assign_pickling(assign);

  // AssignResult.write_oifits and LayoutEvaluation.write_oifits (python/pupilxt/__init__.py).
  m.def("_assign_oifits", [](const AssignResult& r, const std::string& path, const std::string& date,
                             const std::optional<double>& ra_h, const std::optional<double>& resolution) {
    write_detail_oifits(path, r.best, r.options, date, ra_h, resolution);
  });
  m.def("_evaluation_oifits", [](const LayoutEvaluation& evaluation, const py::object& observation, const std::string& path,
                                 const std::string& date, const std::optional<double>& ra_h,
                                 const std::optional<double>& resolution, const py::object& progress) {
    const AssignOptions o = observation_of(observation);
    write_detail_oifits(path, calibrated_of(evaluation, o, progress).detail, o, date, ra_h, resolution);
  });

  // The telescope-path table's keys with their help, for the docstrings of the functions taking paths=.
  std::string keys;
  for (const Field<TelescopePathOptions>& f : TelescopePathOptions::field_table())
    keys += std::string("        ``") + f.key + "``: " + fields::help(f, TelescopePathOptions{}) + "\n";
  m.attr("_telescope_path_keys") = keys;

  m.def("_assign",
        [](const Layout& layout, const std::vector<Condition>& envelope, const std::vector<Condition>& calibrator_envelope,
           const std::string& calibrator_alpha_factor, const Sampling& sampling, const py::object& observation,
           const std::string& metric, int top, int exhaustive_beams, int restarts, const std::string& name,
           const std::string& checkpoint, const py::object& progress, const std::optional<long long>& comm) {
          AssignTelescopesOptions o{layout, name, envelope, calibrator_envelope, calibrator_alpha_factor, sampling,
                                    observation_of(observation)};
          o.assignment.metric = assign_metric_from_text(metric);
          o.assignment.top = top;
          o.assignment.exhaustive_beams = exhaustive_beams;
          o.assignment.restarts = restarts;
          (void)o.calibrator(), (void)o.observation();  // checked here, before the worker thread
          return run_verb<AssignResult>(o, progress, comm, checkpoint);
        });

  m.def("_object_band_error", [](const BandError& band, const py::object& observation) {
    return to_python(object_band_error(band, observation_of(observation)).to_json());
  });
  m.def("_calibrate", [](const LayoutEvaluation& evaluation, const py::object& observation, const py::object& progress) {
    return to_python(calibrated_of(evaluation, observation_of(observation), progress).to_json());
  });
}

}  // namespace pupilxt::python
