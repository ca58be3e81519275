// Bindings of Condition, Sampling, the physical-units conversion, simulate, evaluate and rank.
// Units: positions and spatial frequencies in beam diameters d, the pinhole radius in lambda/d,
// alpha = D / r0 with D the telescope diameter.
#include <deque>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/sampling.hpp"
#include "pupilxt/simulate.hpp"

namespace pupilxt::python {

namespace {

// A read-only numpy view of a result's own data: no copy, and `owner` (the Python result) is kept
// alive as the array's base.
py::array_t<double> view_of(const std::vector<double>& values, const py::handle& owner) {
  py::array_t<double> view(static_cast<py::ssize_t>(values.size()), values.data(), owner);
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

// A property of `Owner` that is one of its vectors, as a read-only view.
template <class Owner>
auto vector_view(std::vector<double> Owner::*member) {
  return [member](const py::object& self) { return view_of(self.cast<const Owner&>().*member, self); };
}

// Per condition, the measured V^2 curve over spatial frequency (beam diameters), read-only views.
py::list curves_of(const py::object& self) {
  py::list out;
  for (const ConditionEvaluation& c : self.cast<const LayoutEvaluation&>().per_condition) {
    py::dict curve;
    curve["condition"] = c.condition.label();
    curve["spatial_frequency"] = view_of(c.curve.spatial_frequency, self);
    curve["v2"] = view_of(c.curve.v2, self);
    curve["v2_stderr"] = view_of(c.curve.v2_stderr, self);
    out.append(curve);
  }
  return out;
}

py::array_t<double> matrix_of(const std::vector<std::vector<double>>& rows) {
  const py::ssize_t n = static_cast<py::ssize_t>(rows.size());
  const py::ssize_t k = n ? static_cast<py::ssize_t>(rows[0].size()) : 0;
  py::array_t<double> out({n, k});
  auto view = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i)
    for (py::ssize_t j = 0; j < k; ++j) view(i, j) = rows[i][j];
  return out;
}

// A per-baseline column of an evaluation as a read-only numpy view: one member of every
// BaselineCrosstalk, strided over the vector (no copy; the evaluation is the array's base).
auto column_view(double BaselineCrosstalk::*member) {
  return [member](const py::object& self) {
    const auto& baselines = self.cast<const LayoutEvaluation&>().baselines;
    static const std::vector<double> kNone;
    if (baselines.empty()) return view_of(kNone, self);
    py::array_t<double> view({static_cast<py::ssize_t>(baselines.size())},
                             {static_cast<py::ssize_t>(sizeof(BaselineCrosstalk))}, &(baselines.front().*member), self);
    py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return view;
  };
}

// LayoutEvaluation's per-baseline columns: each attribute and the BaselineCrosstalk member it views.
const std::pair<const char*, double BaselineCrosstalk::*> kEvaluationColumns[] = {
    {"spatial_frequency", &BaselineCrosstalk::spatial_frequency}, {"v2_own", &BaselineCrosstalk::v2_own},
    {"v2_measured", &BaselineCrosstalk::v2_measured},             {"delta_v2", &BaselineCrosstalk::delta_v2},
    {"delta_v2_stderr", &BaselineCrosstalk::delta_v2_stderr},     {"dc", &BaselineCrosstalk::dc}};

// The worst baseline as a dict: delta_v2, delta_v2_stderr, beams, spatial_frequency, condition.
py::dict worst_of(const LayoutEvaluation& e) {
  py::dict w;
  w["delta_v2"] = e.worst.delta_v2;
  w["delta_v2_stderr"] = e.worst.delta_v2_stderr;
  w["beams"] = py::make_tuple(e.worst.beam_i, e.worst.beam_j);
  w["spatial_frequency"] = e.worst.spatial_frequency;
  w["condition"] = e.worst.condition;
  return w;
}

// The breakdown by leak as arrays [triangle, pair] (every triangle has its 6n - 9 pairs in one
// order): the own peak (0 f_ij, 1 f_jk, 2 f_ik), the terms [triangle, pair, peak, (u, v)] (u = -1:
// DC), the contributions. Empty arrays for a screened evaluation without triangles.
py::dict leak_breakdown_of(const std::vector<TriangleClosure>& t) {
  const py::ssize_t count = static_cast<py::ssize_t>(t.size());
  const py::ssize_t pairs = t.empty() ? 0 : static_cast<py::ssize_t>(t[0].leaks.size());
  py::array_t<int> own({count, pairs}), terms({count, pairs, py::ssize_t{3}, py::ssize_t{2}});
  auto o = own.mutable_unchecked<2>();
  auto m = terms.mutable_unchecked<4>();
  for (py::ssize_t i = 0; i < count; ++i)
    for (py::ssize_t l = 0; l < pairs; ++l) {
      const TriangleLeak& x = t[i].leaks.at(static_cast<std::size_t>(l));
      o(i, l) = x.own;
      for (int p = 0; p < 3; ++p) m(i, l, p, 0) = x.term_u[p], m(i, l, p, 1) = x.term_v[p];
    }
  py::dict out;
  out["own"] = own;
  out["terms"] = terms;
  for (const auto& [name, member] : ArrayColumns<TriangleLeak>::columns) {
    py::array_t<double> column({count, pairs});
    auto c = column.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < count; ++i)
      for (py::ssize_t l = 0; l < pairs; ++l) c(i, l) = t[i].leaks[static_cast<std::size_t>(l)].*member;
    out[name] = column;
  }
  return out;
}

// Per triangle (worst condition), its figures as numpy arrays (copies: a few values each).
py::dict triangles_of(const LayoutEvaluation& e) {
  const std::vector<TriangleClosure>& t = e.triangles;
  const py::ssize_t count = static_cast<py::ssize_t>(t.size());
  py::array_t<int> beams({count, py::ssize_t{3}});
  py::array_t<bool> independent(count);
  auto b = beams.mutable_unchecked<2>();
  auto in = independent.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < count; ++i) {
    b(i, 0) = t[i].beam_i, b(i, 1) = t[i].beam_j, b(i, 2) = t[i].beam_k;
    in(i) = t[i].independent;
  }
  py::dict out;
  out["beams"] = beams;
  out["independent"] = independent;
  out["condition"] = py::array_t<int>(count, e.triangle_condition.data());
  for (const auto& [name, member] : ArrayColumns<TriangleClosure>::columns) {
    py::array_t<double> column(count);
    auto c = column.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < count; ++i) c(i) = t[i].*member;
    out[name] = column;
  }
  out["leak"] = leak_breakdown_of(t);
  return out;
}

// Condition keyword arguments: the JSON keys (Condition::json_keys), plus remove_modes_first/last.
Condition condition_from_kwargs(const py::dict& kwargs) {
  Condition c;
  read_keywords(kwargs, Condition::field_table(), [&](const std::string& key, const nlohmann::json& value) {
    if (key == "remove_modes_first" || key == "remove_modes_last") {
      if (!value.is_number_integer()) throw py::type_error(key + ": must be an int");
      (key == "remove_modes_first" ? c.remove_modes_first : c.remove_modes_last) =
          static_cast<int>(integer_from_json(value, key, 0, 66));
    } else if (!c.set_from_json(key, value, key)) {
      throw InputError(key, "unknown condition key", std::string(Condition::json_keys()) + ", remove_modes_first, remove_modes_last");
    }
  });
  c.validate(std::max<int>(2, static_cast<int>(c.deltas.size())), "");
  return c;
}

Sampling sampling_from_kwargs(const py::dict& kwargs) {
  Sampling s;
  read_keywords(kwargs, Sampling::field_table(), [&](const std::string& key, const nlohmann::json& value) {
    if (!s.set_from_json(key, value, key)) throw InputError(key, "unknown sampling key", Sampling::json_keys());
  });
  s.validate("");
  return s;
}

// Every field as stored, as keyword arguments: Condition(**state) rebuilds it. to_json writes what
// a run used instead (the label as the name, per-beam deltas from delta and gamma, no alpha outside
// the atmosphere model), which would not round-trip. Pickling, ==, hash and repr read this.
nlohmann::json condition_state(const Condition& c) {
  nlohmann::json j = c.to_json(2);
  j["name"] = c.name;
  j["alpha"] = c.alpha;
  j["gaussian_diameter"] = c.gaussian_diameter;
  j["deltas"] = c.deltas;
  if (c.deltas.empty()) j.erase("deltas");  // none given: delta and gamma decide (as Condition() has it)
  j.erase("remove_modes");
  j["remove_modes_first"] = c.remove_modes_first;
  j["remove_modes_last"] = c.remove_modes_last;
  return j;
}

// Value semantics for a bound type from its state (a JSON document): pickling and deepcopy
// through it, == on it, a hash of its text, and a repr of keyword arguments that rebuild it.
template <class T, class State, class Make>
void value_semantics(py::class_<T>& type, const char* repr_name, State state, Make make) {
  type.def(py::pickle([state](const T& v) { return py::dict(to_python(state(v))); },
                      [make](const py::dict& d) { return make(d); }))
      .def("__eq__", [state](const T& a, const T& b) { return state(a) == state(b); }, py::is_operator())
      .def("__hash__", [state](const T& v) { return static_cast<py::ssize_t>(std::hash<std::string>{}(state(v).dump())); })
      .def("__repr__", [state, repr_name](const T& v) {
        std::string text = std::string("pupilxt.") + repr_name + "(";
        bool first = true;
        const nlohmann::json fields = state(v);
        for (const auto& [key, value] : fields.items()) {
          text += (first ? "" : ", ") + key + "=" + py::repr(to_python(value)).template cast<std::string>();
          first = false;
        }
        return text + ")";
      });
}

// "Condition(**fields): ...", then one line a field: key=default and the table's help (its range
// and unit), the words the CLI's --help and the docs' tables show too.
template <class Owner>
const char* class_doc(const std::string& head, Table<Owner> table, const std::string& tail) {
  std::string doc = head + "\n\n";
  for (const Field<Owner>& f : table) {
    const nlohmann::json d = fields::default_of(f, Owner{});
    std::string entry = std::string(f.key) + (d.is_null() ? "" : "=" + py::repr(to_python(d)).template cast<std::string>());
    entry.resize(std::max<std::size_t>(entry.size() + 1, 25), ' ');
    doc += "  " + entry + fields::help(f, Owner{}) + "\n";
  }
  return kept(doc + tail);
}

// Every plain field of the table as a read-write attribute whose docstring is the table's help.
template <class Owner>
void bind_fields(py::class_<Owner>& type, Table<Owner> table) {
  for (const Field<Owner>& f : table)
    std::visit([&](auto member) {
      if constexpr (!std::is_same_v<decltype(member), std::monostate>)
        type.def_readwrite(f.key, member, kept(fields::help(f, Owner{})));
    }, f.member);
}

// A list of a rank's candidates (CandidateSummary) named by their indices into `all`.
auto candidates_at(std::vector<int> RankResult::*indices) {
  return [indices](const RankResult& r) {
    py::list out;
    for (int i : r.*indices) out.append(py::cast(r.all.at(static_cast<std::size_t>(i))));
    return out;
  };
}

Detector detector_from_kwargs(const py::dict& kwargs) {
  nlohmann::json document = nlohmann::json::object();
  read_keywords(kwargs, Detector::field_table(),
                [&](const std::string& key, const nlohmann::json& value) { document[key] = value; });
  return Detector::from_json(document, "");
}

// A per-baseline column of a TotalError as a numpy array (a copy: a few values).
template <class Get>
auto error_column(Get get) {
  return [get](const LayoutError& e) {
    py::array_t<double> out(static_cast<py::ssize_t>(e.baselines.size()));
    auto v = out.mutable_unchecked<1>();
    for (std::size_t b = 0; b < e.baselines.size(); ++b) v(static_cast<py::ssize_t>(b)) = get(e.baselines[b]);
    return out;
  };
}

// (beam_i, beam_j) per baseline of an evaluation or a total error, in the order of its arrays.
template <class Owner>
py::list beam_pairs_of(const Owner& owner) {
  py::list out;
  for (const auto& b : owner.baselines) out.append(py::make_tuple(b.beam_i, b.beam_j));
  return out;
}

// TotalError: the attributes of python/attributes.json; the per-baseline columns (numpy arrays in
// evaluation order) by name and one baseline's figure.
void bind_total_error(py::module_& m) {
  py::class_<LayoutError> total(m, "TotalError",
                                "Bias and detection noise of an evaluation's baselines (numpy arrays, evaluation order).");
  Getters getters{
      {"beam_pairs", py::cpp_function(&beam_pairs_of<LayoutError>)},
      {"pixels", py::cpp_function([](const LayoutError& e) { return e.baselines.empty() ? 0 : e.baselines[0].noise.pixels; })},
      {"worst_total_error", py::cpp_function(&LayoutError::worst_total)}};
  struct Column {
    const char* name;
    double (*figure)(const BaselineError&);
  };
  static constexpr Column kColumns[] = {
      {"spatial_frequency", [](const BaselineError& b) { return b.noise.spatial_frequency; }},
      {"v2", [](const BaselineError& b) { return b.noise.v2; }},
      {"bias", [](const BaselineError& b) { return b.bias; }},
      {"sigma_v2", [](const BaselineError& b) { return b.noise.sigma_v2; }},
      {"sigma_v2_frame", [](const BaselineError& b) { return b.noise.sigma_v2_frame; }},
      {"total_error", [](const BaselineError& b) { return b.total; }},
      {"crossover_magnitude", [](const BaselineError& b) { return b.crossover_magnitude; }},
      {"photon_bias_removed", [](const BaselineError& b) { return b.noise.photon_bias; }},
      {"read_bias_removed", [](const BaselineError& b) { return b.noise.read_bias; }}};
  for (const Column& c : kColumns) getters[c.name] = py::cpp_function(error_column(c.figure));
  bind_attributes(total, std::move(getters));
  total.def("brief_report", &LayoutError::brief_report, "What `pupilxt evaluate --magnitude` prints after the baselines.")
      .def("to_json", [](const LayoutError& e) { return to_python(e.to_json()); }, "evaluate's \"detector\" section.");
}

// The detector (docs/detector.md): Detector(**fields), the total error of an evaluation
// (TotalError, numpy columns per baseline) and the band's.
void bind_detector(py::module_& m) {
  py::class_<Detector> detector(
      m, "Detector",
      class_doc("A detector and an observation (photons, pixels, read noise; docs/detector.md).\n\n"
                "Detector(**fields): every keyword is a field; left out, the MIRC-X-like defaults:",
                Detector::field_table(), "A bad value raises ValueError naming the field and the accepted range."));
  bind_fields(detector, Detector::field_table());
  detector.def(py::init([](const py::kwargs& kwargs) { return detector_from_kwargs(kwargs); }))
      .def_property("band", [](const Detector& d) { return std::string(band_zero_point(d.band).name); },
                    [](Detector& d, const std::string& name) { d.band = band_from_name(name, "band"); },
                    kept(fields::help(*fields::find(Detector::field_table(), "band"), Detector{})))
      .def("photons_per_frame_per_telescope", &Detector::photons_per_frame_per_telescope,
           "Photo-electrons per frame from one telescope in one spectral channel.")
      .def("frames_per_observation", &Detector::frames_per_observation, "Frames averaged over the observation (at least 1).")
      .def("channel_wavelengths_um", &Detector::channel_wavelengths_um, "The channels' centres across the band, um.")
      .def("pixels", &Detector::pixels, py::arg("longest_baseline_d"),
           "Pixels read along the fringes for a layout whose longest baseline is this many beam diameters.")
      .def("validate", [](const Detector& d) { d.validate(""); }, "Raise ValueError naming the first field out of its range.")
      .def("to_json", [](const Detector& d) { return to_python(d.to_json()); }, "Every field as a dict (Detector(**d) rebuilds it).");
  value_semantics(detector, "Detector", [](const Detector& d) { return d.to_json(); }, detector_from_kwargs);

  bind_total_error(m);
  m.def("_total_error", [](const LayoutEvaluation& e, const Detector& d) { return layout_error(e, d); });
  m.def("_detector_from_dict", [](const py::dict& fields, const std::string& field) {
    return Detector::from_json(from_python(fields, field), field);
  });
}


// The descriptions: the beam model, Condition and Sampling (from their tables), the conditions' readers.
void bind_descriptions(py::module_& m) {
  py::enum_<BeamModel>(m, "BeamModel")
      .value("atmosphere", BeamModel::atmosphere)
      .value("classical", BeamModel::classical)
      .value("gaussian", BeamModel::gaussian);

  py::class_<Condition> condition(
      m, "Condition",
      class_doc("One observing condition (the physics of a run).\n\nCondition(**fields): every keyword is a field; "
                "fields left out keep the defaults, the paper's\nMROI worst case (section 4.1), no pinhole "
                "(remove_modes may also be given as remove_modes_first/_last):",
                Condition::field_table(), "A bad value raises ValueError naming the field and the accepted range."));
  bind_fields(condition, Condition::field_table());
  condition.def(py::init([](const py::kwargs& kwargs) { return condition_from_kwargs(kwargs); }))
      .def_static("mroi_worst_case", &Condition::mroi_worst_case,
                  "The paper's MROI worst case (alpha 3.14, beta 2, delta 0.446, gamma 1.29, T 1, no pinhole).")
      .def_static("paper_two_beam", &Condition::paper_two_beam,
                  "The paper's two-beam reference (alpha 9, beta 2, delta 0.5, gamma 1, T 0): simulate's default.")
      .def_property("mode", [](const Condition& c) { return std::string(beam_model_name(c.mode)); },
                    [](Condition& c, const py::object& v) { c.set_from_json("mode", from_python(v, "mode"), "mode"); },
                    kept(fields::help(*fields::find(Condition::field_table(), "mode"), Condition{})))
      .def_readwrite("remove_modes_first", &Condition::remove_modes_first, "first Noll mode removed (0: none), [1, 66]")
      .def_readwrite("remove_modes_last", &Condition::remove_modes_last, "last Noll mode removed, [first, 66]")
      .def("validate", &Condition::validate, py::arg("beams") = 2, py::arg("prefix") = "",
           "Raise ValueError naming the first field out of its range, for a run of `beams` beams.")
      .def("label", &Condition::label, "The name, or a label made from the values (\"atmosphere alpha 3.14 beta 2 ...\").")
      .def("to_json", [](const Condition& c, const std::optional<int>& beams) {
             return to_python(c.to_json(beams ? *beams : std::max<int>(2, static_cast<int>(c.deltas.size()))));
           }, py::arg("beams") = py::none(),
           "The document a run writes for this condition for `beams` beams (None: its deltas' count, at least 2).");
  value_semantics(condition, "Condition", condition_state, condition_from_kwargs);

  m.def("_condition_from_json", [](const py::object& document, const std::string& field) {
    return Condition::from_json(from_python(document, field), field);
  });
  m.def("_conditions_document", [](const py::object& physical) {
    return to_python(run(physical_conditions_from_json(from_python(physical, "physical"), "physical")).to_json());
  });

  py::class_<Sampling> sampling(m, "Sampling",
                                class_doc<Sampling>("How finely and how long a condition is simulated (no physics).\n\n"
                                                    "Sampling(**fields), defaults:",
                                                    Sampling::field_table(),
                                                    "A bad value raises ValueError naming the field and the accepted range."));
  bind_fields(sampling, Sampling::field_table());
  sampling.def(py::init([](const py::kwargs& kwargs) { return sampling_from_kwargs(kwargs); }))
      .def_readwrite("seed", &Sampling::seed, kept(fields::help(*fields::find(Sampling::field_table(), "seed"), Sampling{}) + ", [0, 2^64 - 1]"))
      .def("validate", &Sampling::validate, py::arg("prefix") = "", "Raise ValueError naming the first field out of its range.")
      .def("to_json", [](const Sampling& s) { return to_python(s.to_json()); }, "Every field as a dict (Sampling(**d) rebuilds it).");
  value_semantics(sampling, "Sampling", [](const Sampling& s) { return s.to_json(); }, sampling_from_kwargs);
}

// simulate: its result and the call.
py::class_<SimulationResult> bind_simulate(py::module_& m) {
  py::class_<SimulationResult> simulation(m, "SimulationResult", "Two-beam V^2 curves; spatial frequency in beam diameters.");
  bind_attributes(simulation,
                  {{"spatial_frequency", py::cpp_function(vector_view(&SimulationResult::spatial_frequency))},
                   {"v2", py::cpp_function(vector_view(&SimulationResult::v2))},
                   {"v2_stderr", py::cpp_function(vector_view(&SimulationResult::v2_stderr))},
                   {"v2_bins", py::cpp_function([](const SimulationResult& r) { return matrix_of(r.v2_bins); })},
                   {"wall_seconds", py::cpp_function([](const SimulationResult& r) { return r.timing.total_wall; })}});
  simulation.def("to_csv", &SimulationResult::to_csv, "spatial_frequency,v2,v2_stderr as CSV text (what --csv writes).");
  add_report(simulation, "simulate", ": run size, grids, V^2, delta V^2");

  m.def("_simulate",
        [](const Condition& condition, const Sampling& sampling, double separation, const py::object& progress,
           const std::optional<long long>& comm) {
          return run_verb<SimulationResult>(SimulateOptions{condition, sampling, separation}, progress, comm);
        });
  return simulation;
}

// evaluate: the leaks, the baselines, the result and the call.
// A baseline's figures and the leaks that make its delta V^2.
void bind_baselines(py::module_& m) {
  py::class_<TermLeak> leak(m, "TermLeak", "One MTF term's leak onto a baseline's peak; positions in beam diameters.");
  bind_attributes(leak);
  py::class_<BaselineCrosstalk> baseline(m, "BaselineCrosstalk",
                                         "Figures at one baseline's peak and the leaks that make its delta V^2.");
  bind_attributes(baseline);
  baseline.def("to_json", [](const BaselineCrosstalk& b) { return to_python(b.to_json()); },
               "The baseline as evaluate's JSON writes it.");
}

py::class_<LayoutEvaluation> bind_evaluate(py::module_& m) {
  bind_baselines(m);
  py::class_<LayoutEvaluation> evaluation(m, "LayoutEvaluation",
                                          "Crosstalk of a layout, worst case over the conditions; per-baseline arrays.");
  Getters getters{{"beam_pairs", py::cpp_function(&beam_pairs_of<LayoutEvaluation>)},
                  {"worst", py::cpp_function(&worst_of)},
                  {"curves", py::cpp_function(&curves_of)},
                  {"triangles", py::cpp_function(&triangles_of)}};
  for (const auto& [name, member] : kEvaluationColumns) getters[name] = py::cpp_function(column_view(member));
  bind_attributes(evaluation, std::move(getters));
  add_report(evaluation, "evaluate", ": a table of the baselines and the worst");

  m.def("_evaluate",
        [](const Layout& layout, const std::vector<Condition>& envelope, const Sampling& sampling, bool curves,
           const std::string& name, const std::string& checkpoint, const py::object& progress,
           const std::optional<long long>& comm, bool closure_terms, const std::optional<Detector>& pixel_detector) {
          return run_verb<LayoutEvaluation>(EvaluateOptions{layout, name, envelope, sampling, curves, closure_terms, pixel_detector},
                                            progress, comm, checkpoint);
        });
  return evaluation;
}

// The band (evaluate --channels, docs/detector.md): every channel's evaluation and total error.
void bind_band(py::module_& m) {
  py::class_<ChannelError> channel(m, "ChannelError", "One spectral channel of a band: its physics, evaluation and total error.");
  bind_attributes(channel);
  py::class_<BandError> band(m, "BandError", "Every channel of the detector's band with its own physics; per baseline the worst channel.");
  bind_attributes(band, {{"worst_channel", py::cpp_function([](const BandError& b) {
                            return py::array_t<int>(static_cast<py::ssize_t>(b.worst_channel.size()), b.worst_channel.data());
                          })}});
  band.def("brief_report", &BandError::brief_report, "What `pupilxt evaluate --magnitude M --channels` prints for the band.")
      .def("to_json", [](const BandError& b) { return to_python(b.to_json()); }, "evaluate's \"detector\".\"band\" section.");
  m.def("_band_error",
        [](const Layout& layout, const std::vector<Condition>& envelope, const Sampling& sampling, const Detector& detector,
           const py::object& physical, const std::optional<Detector>& pixel_detector, const py::object& progress,
           const std::optional<long long>& comm) {
          BandOptions o;
          o.evaluation.layout = layout;
          o.evaluation.envelope = envelope;
          o.evaluation.sampling = sampling;
          o.evaluation.pixel_detector = pixel_detector;
          o.detector = detector;
          if (py::isinstance<py::str>(physical)) {  // a `conditions --config` file, as evaluate --physical
            const std::string path = physical.cast<std::string>();
            o.physical = physical_conditions_from_json(read_json_file(path), path);
          } else if (!physical.is_none()) {
            o.physical = physical_conditions_from_json(from_python(physical, "physical"), "physical");
          }
          return run_verb<BandError>(o, progress, comm);
        });
}

// A rank's candidates and its ranked layouts.
void bind_rank_entries(py::module_& m) {
  py::class_<CandidateSummary> candidate(m, "CandidateSummary", "One candidate of a rank: its layout and worst delta V^2.");
  const auto noise = [](double CandidateNoise::*figure) {
    return py::cpp_function([figure](const CandidateSummary& c) { return c.noise.empty() ? std::nan("") : c.noise[0].*figure; });
  };
  bind_attributes(candidate,
                  {{"worst_beams", py::cpp_function([](const CandidateSummary& c) { return py::make_tuple(c.worst_beam_i, c.worst_beam_j); })},
                   {"worst_total_error", noise(&CandidateNoise::worst_total_error)},
                   {"worst_sigma_v2", noise(&CandidateNoise::worst_sigma_v2)},
                   {"total_error_at_magnitudes", py::cpp_function([](const CandidateSummary& c) {
                      std::vector<double> totals;
                      for (std::size_t k = 1; k < c.noise.size(); ++k) totals.push_back(c.noise[k].worst_total_error);
                      return py::array_t<double>(static_cast<py::ssize_t>(totals.size()), totals.data());
                    })},
                   {"worst_triangle", py::cpp_function([](const CandidateSummary& c) {
                      return py::make_tuple(c.worst_triangle[0], c.worst_triangle[1], c.worst_triangle[2]);
                    })}});
  py::class_<RankedLayout> ranked(m, "RankedLayout", "One of the best candidates of a rank, with its evaluation.");
  bind_attributes(ranked);
}

void bind_rank(py::module_& m) {
  bind_rank_entries(m);
  py::class_<RankResult> rank(m, "RankResult", "Candidates ranked by worst delta V^2; lengths in beam diameters.");
  bind_attributes(rank, {{"pareto", py::cpp_function(candidates_at(&RankResult::pareto))},
                         {"pareto_noise", py::cpp_function(candidates_at(&RankResult::pareto_noise))},
                         {"winners", py::cpp_function(candidates_at(&RankResult::winners))},
                         {"magnitudes", py::cpp_function([](const RankResult& r) {
                            return py::array_t<double>(static_cast<py::ssize_t>(r.options.magnitudes.size()),
                                                       r.options.magnitudes.data());
                          })}});
  add_report(rank, "rank", ": the ranking and the Pareto front");
  add_rank_pickling(rank);

  m.def("_rank",
        [](int beams, const std::string& grid, const Decimal& min_spacing, const Decimal& min_baseline,
           const Decimal& gap, const Decimal& max_length, const Decimal& slack,
           const std::vector<Layout>& candidates, const std::vector<std::string>& names,
           const std::vector<Condition>& envelope, const Sampling& sampling, int top, int verify,
           const std::optional<std::string>& cache, const std::optional<Detector>& detector,
           const std::vector<double>& magnitudes, const std::string& metric, const py::object& observation,
           const py::object& progress, const std::optional<long long>& comm) {
          RankOptions o;
          if (detector || !magnitudes.empty()) o.detector = detector ? *detector : Detector{};
          o.rank_by_total_error = detector.has_value();
          o.magnitudes = magnitudes;
          if (!observation.is_none()) {   // ranked by the best assignment (rank --array), metric the assignment's
            if (detector || !magnitudes.empty())
              throw InputError(detector ? "detector" : "magnitudes", "is given with array/target",
                               "one of them: the total error is a point source's, the assignment's score its own");
            o.assignment = observation_of(observation);
          }
          o.set_metric(o.assignment && metric == "delta_v2" ? "absolute" : metric);
          o.search = search_options(beams, grid, min_spacing, min_baseline, gap, max_length, slack);
          o.candidates = candidates;
          o.candidate_names = names;
          o.envelope = envelope;
          o.sampling = sampling;
          o.top = top;
          o.verify = verify;
          o.cache_directory = cache_directory_of(cache.has_value(), cache.value_or(""));
          return run_verb<RankResult>(o, progress, comm);
        });
}

}  // namespace

void bind_physics(py::module_& m) {
  bind_descriptions(m);
  bind_detector(m);
  py::class_<SimulationResult> simulation = bind_simulate(m);
  py::class_<LayoutEvaluation> evaluation = bind_evaluate(m);
  add_result_pickling(simulation, evaluation);
  bind_band(m);
  bind_rank(m);
}

}  // namespace pupilxt::python
