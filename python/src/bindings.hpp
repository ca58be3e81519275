#pragma once
// Shared helpers of the _pupilxt extension: JSON <-> Python objects, Rationals from Python
// decimal text, the interruptible runner of long calls (GIL released, Ctrl-C polled), and the
// result classes' attributes and pickle orders as python/attributes.json states them.
#include <atomic>
#include <map>
#include <memory>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

#include "pupilxt/assign.hpp"
#include "pupilxt/cluster.hpp"
#include "pupilxt/check.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/layout.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/search.hpp"
#include "pupilxt/simulate.hpp"

namespace pupilxt::python {

namespace py = pybind11;

// Through the json module: shortest round-trip doubles, so the numbers are exactly the library's.
py::object to_python(const nlohmann::json& document);
nlohmann::json from_python(const py::handle& object, const std::string& field);

// The one reader of a table-driven keyword (Condition, Sampling, Detector): the value as
// from_python reads it (Python and numpy scalars, 0-d arrays, astropy Quantities converted from the
// key's unit), refused with a TypeError naming the keyword when the field's kind says otherwise: a
// real (a number, or the text "inf" the library reads), an integer (a number), a flag (true or
// false); `any` leaves the check to the owner's reader (names, lists, objects). None passes where
// the field keeps its value on a null (`none_keeps`).
enum class KeywordKind { any, real, integer, flag };
nlohmann::json keyword_from_python(const py::handle& value, const std::string& key, KeywordKind kind, bool none_keeps);

// The kind of a table's field: its member's type, or a member-less field's schema type.
template <class Owner>
KeywordKind keyword_kind(const Field<Owner>* f) {
  if (!f) return KeywordKind::any;
  static constexpr KeywordKind kKinds[] = {KeywordKind::any,  KeywordKind::real, KeywordKind::integer,
                                           KeywordKind::integer, KeywordKind::flag, KeywordKind::any, KeywordKind::any};
  if (f->member.index() != 0 || !*f->schema) return kKinds[f->member.index()];
  const nlohmann::json type = nlohmann::json::parse(f->schema).value("type", nlohmann::json());
  return type == "integer" ? KeywordKind::integer : type == "number" ? KeywordKind::real : KeywordKind::any;
}

// Keyword arguments onto a parameter set through that one reader: `read(key, value)` takes each
// (the owner's JSON reader: ranges, member-less fields, "unknown key").
template <class Owner, class Read>
void read_keywords(const py::dict& kwargs, Table<Owner> table, Read read) {
  for (const auto& [key_handle, value] : kwargs) {
    const std::string key = py::cast<std::string>(key_handle);
    const Field<Owner>* f = fields::find(table, key);
    read(key, keyword_from_python(value, key, keyword_kind(f), f && f->null_keeps));
  }
}

// A Python number (int, float, numpy scalar, dimensionless Quantity) or decimal string as the
// decimal text Rational::parse reads; a real within 1e-9 of a multiple of `grid` (decimal text,
// beam diameters) is that multiple. TypeError for anything else (bool included).
std::string decimal_text(const py::handle& value, const std::string& field, const std::string& grid = "0.01");

// A docstring made at run time, kept as long as the module.
const char* kept(std::string text);

// A result's brief_report() and to_json() with their docstrings: what `pupilxt <verb>` prints
// (`prints` says what) and the document `pupilxt <verb> --json` writes.
template <class Result>
void add_report(py::class_<Result>& type, const std::string& verb, const std::string& prints) {
  type.def("brief_report", &Result::brief_report, kept("What `pupilxt " + verb + "` prints" + prints + "."))
      .def("to_json", [](const Result& r) { return to_python(r.to_json()); },
           kept("The document `pupilxt " + verb + " --json` writes."));
}

// Progress as the worker reports it; the calling thread (holding the GIL) forwards it to Python.
struct ProgressState {
  std::mutex mutex;
  std::string what;
  long done = 0, total = 0;
  bool changed = false;
  void set(const std::string& stage, long d, long t);
};

// Runs work(cancel, progress) in a worker thread with the GIL released; every 0.1 s the calling
// thread takes the GIL, forwards progress to `progress` (a Python callable or None) and checks
// signals: a KeyboardInterrupt sets the cancel flag, waits for the worker (the library throws
// Interrupted) and raises KeyboardInterrupt. Library exceptions are rethrown here.
void run_interruptible(const std::function<void(const std::atomic<bool>*, ProgressState&)>& work,
                       const py::object& progress);

// The processes of a call: those of an mpi4py communicator, by its Fortran handle (comm.py2f()),
// or none (nullptr: this process alone).
std::unique_ptr<cluster::Communicator> attach(const std::optional<long long>& comm_handle);

// The Control of a verb run inside run_interruptible: its cancel flag, progress into `state` (a
// one-stage run's stage "" as "realisations"), the checkpoint path ("" = none) and the processes
// (nullptr: this one alone).
Control control_of(const std::atomic<bool>* cancel, ProgressState& state, const std::string& checkpoint = "",
                   const cluster::Communicator* processes = nullptr);

// The tail of every long verb, said once: the library's front door run(options, control) in
// run_interruptible, with `progress` (a callable or None), the processes of `comm` and the
// checkpoint; the GIL released while it runs.
template <class Result, class Options>
Result run_verb(const Options& options, const py::object& progress, const std::optional<long long>& comm,
                const std::string& checkpoint = "") {
  Result result;
  const auto processes = attach(comm);
  run_interruptible([&](const std::atomic<bool>* cancel, ProgressState& state) {
    result = run(options, control_of(cancel, state, checkpoint, processes.get()));
  }, progress);
  return result;
}

// The observation {"array", "telescopes", "target", "calibrator", "paths"} (a dict or its JSON
// text, python/pupilxt/__init__.py's _observation); errors name the command line's flags.
AssignOptions observation_of(const py::object& observation);

// An optional limit as the decimal text the user gave (None: unset).
using Decimal = std::optional<std::string>;
// The search's options as the command line's limit flags give them (InputError names the flag).
SearchOptions search_options(int beams, const std::string& grid, const Decimal& min_spacing,
                             const Decimal& min_baseline, const Decimal& gap, const Decimal& max_length,
                             const Decimal& slack);

// Pickling (and so deepcopy) of the results users send between processes (pickling.cpp).
void add_result_pickling(py::class_<SimulationResult>& simulation, py::class_<LayoutEvaluation>& evaluation);
void add_search_pickling(py::class_<SearchResult>& search, py::class_<CheckResult>& check);
void add_rank_pickling(py::class_<RankResult>& rank);
void add_assign_pickling(py::class_<AssignResult>& assign);

// The result classes' attributes, said once in python/attributes.json: the build writes from it
// (cmake/attributes.cmake) an `Attributes<Struct>` per class, its `entries` in the data file's
// order, each a plain member or a computed one, with its docstring; an `ArrayColumns<Struct>` per
// struct a dict of numpy arrays shows column by column (`columns`: key and member); and a
// `PickleOrder<Struct>` per struct whose pickle state holds plain member lists (`reals`, `ints`:
// the format's order).
template <class T, class M>
struct PlainAttribute {
  const char* name;
  M T::*member;
  const char* doc;
};
struct ComputedAttribute {
  const char* name;
  const char* doc;
};
template <class T, class M>
constexpr PlainAttribute<T, M> plain(const char* name, M T::*member, const char* doc) { return {name, member, doc}; }
constexpr ComputedAttribute computed(const char* name, const char* doc) { return {name, doc}; }
template <class T>
struct Attributes;
template <class T>
struct PickleOrder;
template <class T>
struct ArrayColumns;

#include "attributes.inc"

// The getters of a class's computed attributes, by name (the data file gives their docstrings).
using Getters = std::map<std::string, py::cpp_function>;

template <class T, class M>
void bind_attribute(py::class_<T>& type, const PlainAttribute<T, M>& a, Getters&) {
  type.def_readonly(a.name, a.member, a.doc);
}
template <class T>
void bind_attribute(py::class_<T>& type, const ComputedAttribute& a, Getters& getters) {
  const auto getter = getters.find(a.name);
  if (getter == getters.end())
    throw std::logic_error(std::string("python/attributes.json: ") + Attributes<T>::kPythonName + "." + a.name +
                           " is computed, and the binding gives no getter for it");
  type.def_property_readonly(a.name, getter->second, py::return_value_policy::reference_internal, a.doc);
  getters.erase(getter);
}

// Every attribute of T's class, read-only, in the data file's order: a plain member as itself, a
// computed one by its getter. A getter the data file does not name fails the import, as a computed
// attribute without a getter does: the two cannot drift apart.
template <class T>
void bind_attributes(py::class_<T>& type, Getters getters = {}) {
  std::apply([&](const auto&... a) { (bind_attribute(type, a, getters), ...); }, Attributes<T>::entries);
  if (!getters.empty())
    throw std::logic_error(std::string("python/attributes.json: ") + Attributes<T>::kPythonName + " has no attribute " +
                           getters.begin()->first + ", which the binding gives a getter for");
}

void bind_layouts(py::module_& m);
void bind_physics(py::module_& m);
void bind_assign(py::module_& m);

}  // namespace pupilxt::python
