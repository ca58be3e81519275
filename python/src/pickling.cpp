// Pickling of the results a user sends between processes (ProcessPoolExecutor, Dask, Ray): a
// SearchResult, CheckResult, SimulationResult, LayoutEvaluation, RankResult and AssignResult as
// tuples of their fields; JSON members (the query, an array, a target) as their text. A state's
// order is the pickle format: it is stated once, in one table of entries per struct (kLeakState,
// kSimulationState, ...) that both writes the state and reads it back (save_state, load_state), its
// plain member lists from python/attributes.json ("pickle_members", kReals<T>, kInts<T>);
// tests/python/pickles holds states older code wrote, which must keep loading. A state whose field count differs (a pickle of another version)
// is a ValueError. What does not travel: the engine configuration a run keeps for its image
// writers (a copy's images cannot be written), and a rank's search callbacks (progress, cancel,
// processes: the query records the search); every figure and document is the original's.
#include <algorithm>
#include <array>
#include <complex>
#include <tuple>
#include <type_traits>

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

// A state written and read from one list of entries, so that its order (the pickle format) is
// stated once: each entry is one element of the tuple, saved as save(value) and read back by
// load(value, element). An entry is a member as itself, a part of one (`piece`), a list of reals
// (`reals`), a list of structs (`list`), or a struct as its own state (`nested`).
template <class T, class M>
struct Member {
  M T::*member;
  py::object save(const T& v) const { return py::cast(v.*member); }
  void load(T& v, const py::handle& h) const { v.*member = h.cast<M>(); }
};
template <class T, class M>
Member<T, M> as_is(M T::*member) { return {member}; }

template <class T, class Save, class Load>
struct Codec {
  Save save_as;
  Load load_from;
  py::object save(const T& v) const {
    auto out = save_as(v);
    if constexpr (std::is_base_of_v<py::handle, decltype(out)>) return out;  // moved (C++20 implicit move)
    else return py::cast(std::move(out));
  }
  void load(T& v, const py::handle& h) const { load_from(v, h); }
};
template <class T, class Save, class Load>
Codec<T, Save, Load> codec(Save save, Load load) { return {save, load}; }

// `part(value)` is a reference into the value (a Rational's numerator, a nested struct's field).
template <class T, class Part>
auto piece(Part part) {
  return codec<T>([part](const T& v) { return py::cast(part(v)); },
                  [part](T& v, const py::handle& h) { auto& m = part(v); m = h.cast<std::remove_reference_t<decltype(m)>>(); });
}

template <class T, class M, std::size_t N>
auto reals(M T::* const (&members)[N]) {
  return codec<T>([&members](const T& v) { return reals_of(v, members); },
                  [&members](T& v, const py::handle& h) { set_reals(v, members, h); });
}

template <class T, class E, class State, class Restore>
auto list(std::vector<E> T::*member, State state, Restore restore) {
  return codec<T>([member, state](const T& v) { return list_of(v.*member, state); },
                  [member, restore](T& v, const py::handle& h) { v.*member = vector_of<E>(h, restore); });
}

template <class T, class... E>
py::tuple save_state(const T& v, const std::tuple<E...>& entries) {
  return std::apply([&v](const auto&... e) { return py::make_tuple(e.save(v)...); }, entries);
}
// The first s.size() entries from s: a state written before the later entries has fewer fields,
// and the value keeps its defaults for those.
template <class T, class... E>
void load_state(T& v, const std::tuple<E...>& entries, const py::tuple& s) {
  std::size_t k = 0;
  std::apply([&](const auto&... e) { ((k < s.size() ? (e.load(v, s[k]), ++k) : k), ...); }, entries);
}
template <class T, class... E>
T restored(const std::tuple<E...>& entries, const py::tuple& s) {
  T v;
  load_state(v, entries, s);
  return v;
}

// Entries of the value as one sub-tuple of the state; it reads back from `oldest` to all of its
// fields (a state written before the later ones has fewer), any other size is a ValueError.
template <class V, class... E>
void load_group(V& v, const std::tuple<E...>& entries, const py::handle& h, const char* type, std::size_t oldest) {
  const auto t = h.cast<py::tuple>();
  if (t.size() < oldest || t.size() > sizeof...(E))
    throw py::value_error(std::string("pickle: damaged ") + type + " state (a field count differs)");
  load_state(v, entries, t);
}
template <class T, class... E>
auto group(std::tuple<E...> entries, const char* type, std::size_t oldest = sizeof...(E)) {
  return codec<T>([entries](const T& v) { return save_state(v, entries); },
                  [entries, type, oldest](T& v, const py::handle& h) { load_group(v, entries, h, type, oldest); });
}
// A member struct as the sub-tuple of its own entries.
template <class T, class M, class... E>
auto nested(M T::*member, std::tuple<E...> entries, const char* type) {
  return codec<T>([member, entries](const T& v) { return save_state(v.*member, entries); },
                  [member, entries, type](T& v, const py::handle& h) { load_group(v.*member, entries, h, type, sizeof...(E)); });
}
// A JSON member as its text.
template <class T>
auto json_text(nlohmann::json T::*member) {
  return codec<T>([member](const T& v) { return (v.*member).dump(); },
                  [member](T& v, const py::handle& h) { v.*member = nlohmann::json::parse(h.cast<std::string>()); });
}
// A Rational member as two fields, numerator and denominator (spliced in with std::tuple_cat).
template <class T>
auto rational_fields(Rational T::*member) {
  return std::tuple{codec<T>([member](const T& v) { return (v.*member).numerator; },
                             [member](T& v, const py::handle& h) { (v.*member).numerator = h.cast<std::int64_t>(); }),
                    codec<T>([member](const T& v) { return (v.*member).denominator; },
                             [member](T& v, const py::handle& h) { (v.*member).denominator = h.cast<std::int64_t>(); })};
}

// A struct's plain member lists in its state (reals, ints), in python/attributes.json's order: the
// generated PickleOrder (bindings.hpp).
template <class T>
constexpr const auto& kReals = PickleOrder<T>::reals;
template <class T>
constexpr const auto& kInts = PickleOrder<T>::ints;

// A state of these entries, read back only from one of the same size.
template <class T, class... E>
T restored_exactly(const std::tuple<E...>& entries, const py::tuple& s, const char* type) {
  if (s.size() != sizeof...(E)) throw py::value_error(std::string("pickle: damaged ") + type + " state (a field count differs)");
  return restored<T>(entries, s);
}

const auto kLeakState = std::tuple{as_is(&TermLeak::beam_i), as_is(&TermLeak::beam_j), reals(kReals<TermLeak>)};
py::tuple leak_state(const TermLeak& t) { return save_state(t, kLeakState); }
TermLeak leak_from(const py::tuple& s) { return restored_exactly<TermLeak>(kLeakState, s, "TermLeak"); }

const auto kBaselineState = std::tuple{as_is(&BaselineCrosstalk::beam_i), as_is(&BaselineCrosstalk::beam_j),
                                       reals(kReals<BaselineCrosstalk>), list(&BaselineCrosstalk::baselines, leak_state, leak_from),
                                       list(&BaselineCrosstalk::mirrored, leak_state, leak_from)};
py::tuple baseline_state(const BaselineCrosstalk& b) { return save_state(b, kBaselineState); }
BaselineCrosstalk baseline_from(const py::tuple& s) {
  return restored_exactly<BaselineCrosstalk>(kBaselineState, s, "BaselineCrosstalk");
}

const auto kTriangleLeakState = std::tuple{as_is(&TriangleLeak::own), as_is(&TriangleLeak::term_u),
                                           as_is(&TriangleLeak::term_v), reals(kReals<TriangleLeak>)};
py::tuple triangle_leak_state(const TriangleLeak& l) { return save_state(l, kTriangleLeakState); }
TriangleLeak triangle_leak_from(const py::tuple& s) {
  return restored_exactly<TriangleLeak>(kTriangleLeakState, s, "TriangleLeak");
}

// Then the object terms (#23 item 3), four lists of reals, in triangle_state.
const auto kTriangleState = std::tuple{as_is(&TriangleClosure::beam_i),      as_is(&TriangleClosure::beam_j),
                                       as_is(&TriangleClosure::beam_k),      as_is(&TriangleClosure::independent),
                                       reals(kReals<TriangleClosure>), list(&TriangleClosure::leaks, triangle_leak_state, triangle_leak_from)};
py::tuple triangle_state(const TriangleClosure& t) {
  // object_terms and object_terms_per_bin (#23 item 3) as lists of reals: re, im, then the bins'
  std::vector<double> re, im, bins_re, bins_im;
  for (const auto& z : t.object_terms) re.push_back(z.real()), im.push_back(z.imag());
  for (const auto& bin : t.object_terms_per_bin)
    for (const auto& z : bin) bins_re.push_back(z.real()), bins_im.push_back(z.imag());
  py::list s(save_state(t, kTriangleState));
  for (const auto& terms : {re, im, bins_re, bins_im}) s.append(py::cast(terms));
  return py::tuple(s);
}
TriangleClosure triangle_from(const py::tuple& s) {
  if (s.size() != 6 && s.size() != 10) throw py::value_error("pickle: damaged TriangleClosure state (a field count differs)");
  TriangleClosure t;
  load_state(t, kTriangleState, s);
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

// The pixel detector's figures (docs/detector.md): total_error of an unpickled evaluation has them.
const auto kPixelNoiseState = std::tuple{as_is(&PixelNoise::pixels), as_is(&PixelNoise::frames), reals(kReals<PixelNoise>)};
py::tuple pixel_noise_state(const PixelNoise& p) { return save_state(p, kPixelNoiseState); }
PixelNoise pixel_noise_from(const py::tuple& s) { return restored_exactly<PixelNoise>(kPixelNoiseState, s, "PixelNoise"); }
const auto kPixelTriangleState = std::tuple{as_is(&PixelTriangle::beam_i), as_is(&PixelTriangle::beam_j),
                                            as_is(&PixelTriangle::beam_k), reals(kReals<PixelTriangle>)};
py::tuple pixel_triangle_state(const PixelTriangle& t) { return save_state(t, kPixelTriangleState); }
PixelTriangle pixel_triangle_from(const py::tuple& s) {
  return restored_exactly<PixelTriangle>(kPixelTriangleState, s, "PixelTriangle");
}

template <class T>
auto curve_field(std::vector<double> Curve::*member) {
  return codec<T>([member](const T& c) { return c.curve.*member; },
                  [member](T& c, const py::handle& h) { c.curve.*member = h.cast<std::vector<double>>(); });
}
// 10 fields before the closure phases (#23), 11 before the pixel detector (#24).
const auto kConditionEvaluationState = std::tuple{
    as_is(&ConditionEvaluation::condition), list(&ConditionEvaluation::baselines, baseline_state, baseline_from),
    curve_field<ConditionEvaluation>(&Curve::spatial_frequency), curve_field<ConditionEvaluation>(&Curve::v2),
    curve_field<ConditionEvaluation>(&Curve::v2_stderr), as_is(&ConditionEvaluation::realisations),
    as_is(&ConditionEvaluation::bins), as_is(&ConditionEvaluation::image_grid),
    as_is(&ConditionEvaluation::propagation_grid), as_is(&ConditionEvaluation::seconds),
    list(&ConditionEvaluation::triangles, triangle_state, triangle_from),
    list(&ConditionEvaluation::pixel_noise, pixel_noise_state, pixel_noise_from),
    list(&ConditionEvaluation::pixel_triangles, pixel_triangle_state, pixel_triangle_from)};
py::tuple condition_evaluation_state(const ConditionEvaluation& c) { return save_state(c, kConditionEvaluationState); }
ConditionEvaluation condition_evaluation_from(const py::tuple& s) {
  if (s.size() != 10 && s.size() != 11 && s.size() != 13)
    throw py::value_error("pickle: damaged ConditionEvaluation state (a field count differs)");
  return restored<ConditionEvaluation>(kConditionEvaluationState, s);
}

using Worst = LayoutEvaluation::Worst;
// 12 fields before the worst-condition triangles (#23).
const auto kEvaluationState = std::tuple{
    as_is(&LayoutEvaluation::name), as_is(&LayoutEvaluation::layout), as_is(&LayoutEvaluation::positions_px),
    as_is(&LayoutEvaluation::sampling), as_is(&LayoutEvaluation::curves), as_is(&LayoutEvaluation::object_visibility),
    list(&LayoutEvaluation::per_condition, condition_evaluation_state, condition_evaluation_from),
    list(&LayoutEvaluation::baselines, baseline_state, baseline_from), as_is(&LayoutEvaluation::baseline_condition),
    nested(&LayoutEvaluation::worst,
           std::tuple{as_is(&Worst::delta_v2), as_is(&Worst::delta_v2_stderr), as_is(&Worst::beam_i), as_is(&Worst::beam_j),
                      as_is(&Worst::spatial_frequency), as_is(&Worst::condition)},
           "LayoutEvaluation worst"),
    as_is(&LayoutEvaluation::method), as_is(&LayoutEvaluation::seconds),
    list(&LayoutEvaluation::triangles, triangle_state, triangle_from), as_is(&LayoutEvaluation::triangle_condition),
    piece<LayoutEvaluation>([](auto& e) -> auto& { return e.worst.triangle; })};
py::tuple evaluation_state(const LayoutEvaluation& e) { return save_state(e, kEvaluationState); }
LayoutEvaluation evaluation_from(const py::tuple& s) {
  if (s.size() != 12 && s.size() != 15) throw py::value_error("pickle: damaged LayoutEvaluation state");
  return restored<LayoutEvaluation>(kEvaluationState, s);
}

using SR = SimulationResult;
const auto kSimulationState = std::tuple{
    as_is(&SR::condition), as_is(&SR::sampling), as_is(&SR::separation),
    group<SR>(std::tuple{as_is(&SR::propagation_grid), as_is(&SR::propagation_grid_forced), as_is(&SR::propagation_grid_minimum),
                        as_is(&SR::screen_px), as_is(&SR::image_grid), as_is(&SR::separation_px), as_is(&SR::stop_px),
                        as_is(&SR::pinhole_px), as_is(&SR::pinhole_radius_px), as_is(&SR::separation_given),
                        as_is(&SR::separation_min), as_is(&SR::separation_max)},
             "SimulationResult grids", 9),  // 9: written before #19's separation given and range
    group<SR>(std::tuple{as_is(&SR::realisations), as_is(&SR::bins), as_is(&SR::bins_resumed)}, "SimulationResult run size"),
    as_is(&SR::spatial_frequency), as_is(&SR::v2), as_is(&SR::v2_stderr), as_is(&SR::v2_bins),
    codec<SR>([](const SR& r) { return reals_of(r.timing, kReals<SimulationTiming>); },
             [](SR& r, const py::handle& h) { set_reals(r.timing, kReals<SimulationTiming>, h); })};
py::tuple simulation_state(const SimulationResult& r) { return save_state(r, kSimulationState); }
SimulationResult simulation_from(const py::tuple& s) {
  return restored_exactly<SimulationResult>(kSimulationState, s, "SimulationResult");
}

const auto kSearchState = std::tuple_cat(
    std::tuple{json_text(&SearchResult::query), as_is(&SearchResult::beams)}, rational_fields(&SearchResult::grid_step),
    std::tuple{as_is(&SearchResult::optimal_length_in_steps), as_is(&SearchResult::proven), as_is(&SearchResult::layouts),
               as_is(&SearchResult::truncated_by_limit), as_is(&SearchResult::nodes),
               group<SearchResult>(std::tuple{as_is(&SearchResult::seconds), as_is(&SearchResult::serial_seconds),
                                              as_is(&SearchResult::threads), as_is(&SearchResult::processes)},
                                   "SearchResult timing")});
py::tuple search_state(const SearchResult& r) { return save_state(r, kSearchState); }
SearchResult search_from(const py::tuple& s) { return restored_exactly<SearchResult>(kSearchState, s, "SearchResult"); }

const auto kCheckState = std::tuple_cat(
    std::tuple{json_text(&CheckResult::query), as_is(&CheckResult::layout)}, rational_fields(&CheckResult::grid_step),
    std::tuple{nested(&CheckResult::limits,
                      std::tuple{as_is(&LayoutLimits::min_spacing_in_steps), as_is(&LayoutLimits::min_baseline_in_steps),
                                 as_is(&LayoutLimits::gap_in_steps)},
                      "CheckResult limits"),
               as_is(&CheckResult::violations), as_is(&CheckResult::optimal_length_in_steps)});
py::tuple check_state(const CheckResult& r) { return save_state(r, kCheckState); }
CheckResult check_from(const py::tuple& s) {  // a CheckResult has no default (a Layout has none)
  if (s.size() != std::tuple_size_v<decltype(kCheckState)>) throw py::value_error("pickle: damaged CheckResult state");
  CheckResult r{{}, s[1].cast<Layout>(), {}, {}, {}, {}};  // every field then read from the state
  load_state(r, kCheckState, s);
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

using AO = AssignOptions;
const auto kAssignOptionsState = std::tuple{
    codec<AO>([](const AO& o) { return o.array.to_json().dump(); },
              [](AO& o, const py::handle& h) { o.array = Array::from_json(nlohmann::json::parse(h.cast<std::string>()), "array"); }),
    as_is(&AO::telescopes),
    codec<AO>([](const AO& o) { return target_state(o.target); }, [](AO& o, const py::handle& h) { o.target = target_from(h); }),
    codec<AO>([](const AO& o) { return target_state(o.calibrator); },
              [](AO& o, const py::handle& h) { o.calibrator = target_from(h); }),
    codec<AO>([](const AO& o) { return static_cast<int>(o.metric); },
              [](AO& o, const py::handle& h) { o.metric = static_cast<AssignMetric>(h.cast<int>()); }),
    as_is(&AO::top), as_is(&AO::exhaustive_beams), as_is(&AO::restarts), as_is(&AO::seed), as_is(&AO::threads),
    as_is(&AO::spectral_resolution)};
py::tuple assign_options_state(const AssignOptions& o) { return save_state(o, kAssignOptionsState); }
AssignOptions assign_options_from(const py::handle& state) {
  return restored_exactly<AssignOptions>(kAssignOptionsState, state.cast<py::tuple>(), "AssignOptions");
}

py::tuple assignment_state(const Assignment& a) { return py::make_tuple(a.telescope_of_position, reals_of(a, kReals<Assignment>)); }
Assignment assignment_from(const py::tuple& state) {
  const py::tuple s = fields(state, 2, "Assignment");
  Assignment a;
  a.telescope_of_position = s[0].cast<std::vector<int>>();
  set_reals(a, kReals<Assignment>, s[1]);
  return a;
}

const auto kContributionState = std::tuple{as_is(&ErrorContribution::term), as_is(&ErrorContribution::position_i),
                                           as_is(&ErrorContribution::position_j), as_is(&ErrorContribution::error)};
py::tuple contribution_state(const ErrorContribution& c) { return save_state(c, kContributionState); }
ErrorContribution contribution_from(const py::tuple& state) {
  return restored_exactly<ErrorContribution>(kContributionState, state, "ErrorContribution");
}

const auto kCalibratedState = std::tuple{
    reals(kInts<CalibratedBaseline>), reals(kReals<CalibratedBaseline>),
    codec<CalibratedBaseline>([](const CalibratedBaseline& b) { return contribution_state(b.dominant); },
                              [](CalibratedBaseline& b, const py::handle& h) { b.dominant = contribution_from(h.cast<py::tuple>()); }),
    list(&CalibratedBaseline::contributions, contribution_state, contribution_from)};
py::tuple calibrated_state(const CalibratedBaseline& b) { return save_state(b, kCalibratedState); }
CalibratedBaseline calibrated_from(const py::tuple& state) {
  return restored_exactly<CalibratedBaseline>(kCalibratedState, state, "CalibratedBaseline");
}

const auto kFitState = std::tuple{as_is(&DiameterFit::fitted), reals(kReals<DiameterFit>)};
py::tuple fit_state(const DiameterFit& f) { return save_state(f, kFitState); }
DiameterFit fit_from(const py::handle& state) { return restored_exactly<DiameterFit>(kFitState, state.cast<py::tuple>(), "DiameterFit"); }

const auto kCalibratedTriangleState = std::tuple{reals(kInts<CalibratedTriangle>), reals(kReals<CalibratedTriangle>)};
py::tuple calibrated_triangle_state(const CalibratedTriangle& t) { return save_state(t, kCalibratedTriangleState); }
CalibratedTriangle calibrated_triangle_from(const py::tuple& state) {
  return restored_exactly<CalibratedTriangle>(kCalibratedTriangleState, state, "CalibratedTriangle");
}

const auto kSnapshotState = std::tuple{
    reals(kReals<Snapshot>), as_is(&Snapshot::condition), as_is(&Snapshot::worst_baseline),
    list(&Snapshot::baselines, calibrated_state, calibrated_from),
    codec<Snapshot>([](const Snapshot& s) { return fit_state(s.fit); }, [](Snapshot& s, const py::handle& h) { s.fit = fit_from(h); }),
    as_is(&Snapshot::worst_triangle), list(&Snapshot::triangles, calibrated_triangle_state, calibrated_triangle_from)};
py::tuple snapshot_state(const Snapshot& s) { return save_state(s, kSnapshotState); }
Snapshot snapshot_from(const py::tuple& state) { return restored_exactly<Snapshot>(kSnapshotState, state, "Snapshot"); }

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

using AR = AssignResult;
const auto kAssignState = std::tuple{
    codec<AR>([](const AR& r) { return assign_options_state(r.options); },
              [](AR& r, const py::handle& h) { r.options = assign_options_from(h); }),
    as_is(&AR::layout), as_is(&AR::layout_name), as_is(&AR::condition_labels), as_is(&AR::calibrator_conditions_differ),
    as_is(&AR::hour_angles_h), as_is(&AR::method), as_is(&AR::permutations), as_is(&AR::scored),
    list(&AR::ranking, assignment_state, assignment_from),
    codec<AR>([](const AR& r) { return detail_state(r.best); }, [](AR& r, const py::handle& h) { r.best = detail_from(h); }),
    codec<AR>([](const AR& r) { return detail_state(r.worst); }, [](AR& r, const py::handle& h) { r.worst = detail_from(h); }),
    codec<AR>([](const AR& r) { return tie_state(r.best_tie); }, [](AR& r, const py::handle& h) { r.best_tie = tie_from(h); }),
    codec<AR>([](const AR& r) { return tie_state(r.worst_tie); }, [](AR& r, const py::handle& h) { r.worst_tie = tie_from(h); }),
    list(&AR::evaluations, evaluation_state, evaluation_from),
    group<AR>(std::tuple{as_is(&AR::search_seconds), as_is(&AR::evaluation_seconds)}, "AssignResult timing"),
    codec<AR>(telescope_paths_state, set_telescope_paths)};
py::tuple assign_state(const AssignResult& r) { return save_state(r, kAssignState); }
AssignResult assign_from(const py::tuple& state) { return restored_exactly<AssignResult>(kAssignState, state, "AssignResult"); }

// The search's limits (its callbacks, cancel flag and processes belong to the run, not the result).
template <class T>
auto optional_rational(std::optional<Rational> T::*member) {
  return codec<T>([member](const T& v) { return rational_state(v.*member); },
                  [member](T& v, const py::handle& h) { v.*member = rational_from(h); });
}
const auto kSearchOptionsState = std::tuple_cat(
    std::tuple{as_is(&SearchOptions::beams)}, rational_fields(&SearchOptions::grid_step),
    std::tuple{optional_rational(&SearchOptions::min_spacing), optional_rational(&SearchOptions::min_baseline),
               optional_rational(&SearchOptions::gap), optional_rational(&SearchOptions::max_length),
               optional_rational(&SearchOptions::slack), as_is(&SearchOptions::limit), as_is(&SearchOptions::threads)});
py::tuple search_options_state(const SearchOptions& o) { return save_state(o, kSearchOptionsState); }
SearchOptions search_options_from(const py::handle& state) {
  return restored_exactly<SearchOptions>(kSearchOptionsState, state.cast<py::tuple>(), "SearchOptions");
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

using SC = ScreeningCurves;
const auto kCurvesState = std::tuple{
    as_is(&SC::condition),
    group<SC>(std::tuple{as_is(&SC::beams), as_is(&SC::pupil_px), as_is(&SC::image_grid), as_is(&SC::periodic)},
              "ScreeningCurves sizes"),
    as_is(&SC::pair_v2), as_is(&SC::pair_v2_stderr), as_is(&SC::dc_v2), as_is(&SC::dc_v2_stderr), as_is(&SC::realisations),
    as_is(&SC::seconds), as_is(&SC::from_cache), as_is(&SC::cache_file)};
py::tuple curves_state(const ScreeningCurves& c) { return save_state(c, kCurvesState); }
ScreeningCurves curves_from(const py::tuple& state) {
  return restored_exactly<ScreeningCurves>(kCurvesState, state, "ScreeningCurves");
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
