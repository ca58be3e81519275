// The _pupilxt extension module: exception translation, JSON conversion, the interruptible
// runner, and the parts of the bindings (layouts.cpp, physics.cpp, assign.cpp).
#include <chrono>
#include <deque>
#include <cmath>
#include <exception>
#include <thread>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/version.hpp"

namespace pupilxt::python {

namespace {

std::string type_name(const py::handle& object) {
  return py::str(py::type::of(object).attr("__name__")).cast<std::string>();
}

// The last component of a dotted field ("physical.legs.length_per_beam_m" -> "length_per_beam_m").
std::string leaf_key(const std::string& field) {
  const std::size_t dot = field.rfind('.');
  return dot == std::string::npos ? field : field.substr(dot + 1);
}

// The astropy unit a field's value is in. Keys carry their unit as a suffix (telescope_diameter_m,
// wavelength_um, diameter_mas, ...); a key without one is dimensionless (alpha, beta in beam
// diameters, the pinhole radius in lambda/d, grid steps in beam diameters).
std::string unit_of_field(const std::string& field) {
  static const std::pair<const char*, const char*> kSuffixes[] = {
      {"_um", "um"},   {"_nm", "nm"},         {"_mm", "mm"}, {"_m", "m"},     {"_mas", "mas"},
      {"_arcsec", "arcsec"}, {"_deg", "deg"}, {"_h", "hourangle"},  {"_ms", "ms"},  {"_s", "s"},
      {"_gib", "GiB"}, {"_hours", "hour"}};
  const std::string key = leaf_key(field);
  if (key == "hour_angles") return "hourangle";
  for (const auto& [suffix, unit] : kSuffixes) {
    const std::string s = suffix;
    if (key.size() > s.size() && key.compare(key.size() - s.size(), s.size(), s) == 0) return unit;
  }
  return "";
}

bool is_quantity(const py::handle& object) {
  return py::hasattr(object, "unit") && py::hasattr(object, "to_value") && py::hasattr(object, "value");
}

// An astropy Quantity as plain numbers in the field's unit; astropy's UnitConversionError (a
// ValueError) names the field when the unit is wrong. astropy is imported only when a Quantity
// comes in, so it is no dependency.
py::object quantity_value(const py::handle& quantity, const std::string& field) {
  const py::module_ units = py::module_::import("astropy.units");
  const std::string unit = unit_of_field(field);
  const py::object target = unit.empty() ? units.attr("dimensionless_unscaled") : units.attr("Unit")(unit);
  try {
    if (unit == "hourangle" && quantity.attr("unit").attr("is_equivalent")(units.attr("hour")).cast<bool>())
      return quantity.attr("to_value")(units.attr("hour"));
    return quantity.attr("to_value")(target);
  } catch (py::error_already_set& e) {
    if (!e.matches(units.attr("UnitConversionError"))) throw;
    const std::string message = field + ": " + py::str(e.value()).cast<std::string>() + " (accepted: a quantity in " +
                                (unit.empty() ? std::string("dimensionless units") : unit) + ")";
    PyErr_SetString(units.attr("UnitConversionError").ptr(), message.c_str());
    throw py::error_already_set();
  }
}

// numpy scalars and arrays (any dtype, 0-d included) as Python scalars and nested lists; anything
// else unchanged. An astropy Quantity is converted first (its tolist() would drop the unit).
py::object plain(const py::handle& object, const std::string& field) {
  if (is_quantity(object)) return plain(quantity_value(object, field), field);
  const bool builtin = PyLong_CheckExact(object.ptr()) || PyFloat_CheckExact(object.ptr()) || PyBool_Check(object.ptr()) ||
                       PyUnicode_Check(object.ptr()) || PyList_Check(object.ptr()) || PyTuple_Check(object.ptr()) ||
                       PyDict_Check(object.ptr()) || object.is_none();
  if (!builtin && py::hasattr(object, "tolist") && py::hasattr(object, "dtype")) return object.attr("tolist")();
  return py::reinterpret_borrow<py::object>(object);
}

// A Python integer as JSON: int64, else uint64 (seeds reach 2^64 - 1), else a double, so that a
// range check names the field rather than an overflow inside the converter.
nlohmann::json integer_json(const py::handle& integer) {
  int overflow = 0;
  const long long value = PyLong_AsLongLongAndOverflow(integer.ptr(), &overflow);
  if (overflow == 0) {
    if (value == -1 && PyErr_Occurred()) throw py::error_already_set();
    return value;
  }
  if (overflow > 0) {
    const unsigned long long unsigned_value = PyLong_AsUnsignedLongLong(integer.ptr());
    if (!PyErr_Occurred()) return unsigned_value;
    PyErr_Clear();
  }
  const double real = PyLong_AsDouble(integer.ptr());
  if (real == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    return overflow > 0 ? "inf" : "-inf";
  }
  return real;
}

nlohmann::json real_json(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

// An object that is neither int nor float but says it is one (fractions, decimals, user types):
// through operator.index or float(), the Python error kept when it refuses.
py::object number_of(const py::handle& object, const std::string& field) {
  if (PyIndex_Check(object.ptr()) && !PyFloat_Check(object.ptr())) {
    PyObject* index = PyNumber_Index(object.ptr());
    if (index) return py::reinterpret_steal<py::object>(index);
    PyErr_Clear();
  }
  if (py::hasattr(object, "__float__")) {
    PyObject* real = PyNumber_Float(object.ptr());
    if (!real) throw py::error_already_set();
    return py::reinterpret_steal<py::object>(real);
  }
  throw py::type_error(field + ": unsupported type " + type_name(object));
}

}  // namespace

py::object to_python(const nlohmann::json& document) {
  return py::module_::import("json").attr("loads")(document.dump());
}

// Python values as JSON, directly (no text round trip): +/-infinity as "inf"/"-inf", as pupilxt
// writes it; numpy scalars and arrays through their number / list forms, Quantities in the
// field's unit; anything else TypeError. Every C-API failure is checked: nothing crashes.
nlohmann::json from_python(const py::handle& given, const std::string& field) {
  const py::object object = plain(given, field);
  if (object.is_none()) return nullptr;
  if (PyBool_Check(object.ptr())) return object.cast<bool>();
  if (PyUnicode_Check(object.ptr())) return object.cast<std::string>();
  if (PyLong_Check(object.ptr())) return integer_json(object);
  if (PyFloat_Check(object.ptr())) return real_json(PyFloat_AsDouble(object.ptr()));
  if (PyDict_Check(object.ptr())) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(object)) {
      if (!PyUnicode_Check(key.ptr())) throw py::type_error(field + ": keys must be strings, got " + type_name(key));
      const std::string name = key.cast<std::string>();
      out[name] = from_python(value, field.empty() ? name : field + "." + name);  // "": a bag of keywords
    }
    return out;
  }
  if (PyList_Check(object.ptr()) || PyTuple_Check(object.ptr()) ||
      (PySequence_Check(object.ptr()) && !PyBytes_Check(object.ptr()) && !PyByteArray_Check(object.ptr()) &&
       !py::hasattr(object, "__float__") && !PyIndex_Check(object.ptr()))) {
    nlohmann::json out = nlohmann::json::array();
    for (const py::handle item : object) out.push_back(from_python(item, field));
    return out;
  }
  return from_python(number_of(object, field), field);
}

nlohmann::json keyword_from_python(const py::handle& given, const std::string& key, KeywordKind kind, bool none_keeps) {
  const py::object value = plain(given, key);  // numpy scalars, 0-d arrays, Quantities in the key's unit
  if (none_keeps && value.is_none()) return nullptr;
  const PyObject* v = value.ptr();
  const bool flag = PyBool_Check(v);
  if (kind == KeywordKind::flag && !flag) throw py::type_error(key + ": expected true or false, got " + type_name(given));
  const bool not_a_number = flag || value.is_none() || PyList_Check(v) || PyTuple_Check(v) || PyDict_Check(v) ||
                            PyBytes_Check(v) || (PyUnicode_Check(v) && kind != KeywordKind::real);
  if ((kind == KeywordKind::real || kind == KeywordKind::integer) && not_a_number)
    throw py::type_error(key + ": expected a number, got " + type_name(given));
  return from_python(value, key);
}

std::string decimal_text(const py::handle& given, const std::string& field, const std::string& grid) {
  const py::object value = plain(given, field);
  if (PyUnicode_Check(value.ptr())) return value.cast<std::string>();
  if (PyBool_Check(value.ptr()) || value.is_none() || PyList_Check(value.ptr()) || PyTuple_Check(value.ptr()) ||
      PyDict_Check(value.ptr()) || PyBytes_Check(value.ptr()))
    throw py::type_error(field + ": expected a number, got " + type_name(given));
  if (PyLong_Check(value.ptr())) return py::str(value).cast<std::string>();
  if (!PyFloat_Check(value.ptr())) return decimal_text(number_of(value, field), field, grid);
  const double x = PyFloat_AsDouble(value.ptr());
  if (!std::isfinite(x)) throw InputError(field, "is not finite", "a finite number");
  // A computed real (0.1 + 0.2) within 1e-9 beam diameters of a grid multiple is that multiple.
  Rational step{1, 100};  // the finest grid a layout is read on, when the given one is not a grid
  try {
    step = parse_grid_step(grid, field);
  } catch (const InputError&) {
  }
  const double steps = std::nearbyint(x / step.to_double());
  if (std::abs(steps) < 9e15 && std::abs(x - steps * step.to_double()) <= 1e-9)
    return steps_text(static_cast<std::int64_t>(steps), step);
  // Fixed notation of the shortest repr (Rational::parse takes no exponent).
  return py::str(py::module_::import("numpy").attr("format_float_positional")(x, py::arg("trim") = "-"))
      .cast<std::string>();
}

const char* kept(std::string text) {
  static std::deque<std::string> texts;
  return texts.emplace_back(std::move(text)).c_str();
}

void ProgressState::set(const std::string& stage, long d, long t) {
  std::lock_guard<std::mutex> lock(mutex);
  what = stage;
  done = d;
  total = t;
  changed = true;
}

std::unique_ptr<cluster::Communicator> attach(const std::optional<long long>& comm_handle) {
  return comm_handle ? cluster::Communicator::Attach(*comm_handle) : nullptr;
}

Control control_of(const std::atomic<bool>* cancel, ProgressState& state, const std::string& checkpoint,
                   const cluster::Communicator* processes) {
  Control control;
  control.communicator = processes;
  control.cancel = cancel;
  control.checkpoint_path = checkpoint;
  control.progress = [&state](const std::string& what, long done, long total) {
    state.set(what.empty() ? "realisations" : what, done, total);
  };
  return control;
}

void run_interruptible(const std::function<void(const std::atomic<bool>*, ProgressState&)>& work,
                       const py::object& progress) {
  std::atomic<bool> cancel{false};
  std::atomic<bool> finished{false};
  ProgressState state;
  std::exception_ptr failure;
  std::thread worker([&] {
    try {
      work(&cancel, state);
    } catch (...) {
      failure = std::current_exception();
    }
    finished = true;
  });
  auto forward = [&] {
    if (progress.is_none()) return;
    std::string what;
    long done = 0, total = 0;
    {
      std::lock_guard<std::mutex> lock(state.mutex);
      if (!state.changed) return;
      state.changed = false;
      what = state.what;
      done = state.done;
      total = state.total;
    }
    progress(what, done, total);
  };
  try {
    while (!finished) {
      {
        py::gil_scoped_release release;
        for (int i = 0; i < 20 && !finished; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      forward();
    }
  } catch (...) {
    cancel = true;
    {
      py::gil_scoped_release release;
      worker.join();
    }
    throw;  // KeyboardInterrupt (or the progress callable's own error)
  }
  worker.join();
  forward();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace pupilxt::python

PYBIND11_MODULE(_pupilxt, m) {
  namespace py = pybind11;
  m.doc() = "Compiled core of pupilxt (bindings of the C++ library); use the pupilxt package.";
  m.attr("__version__") = pupilxt::kVersion;
  py::register_exception_translator([](std::exception_ptr failure) {
    try {
      if (failure) std::rethrow_exception(failure);
    } catch (const pupilxt::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const pupilxt::OutputError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const pupilxt::ResourceError& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    } catch (const pupilxt::Interrupted& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const nlohmann::json::exception& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.def("_decimal", &pupilxt::python::decimal_text, py::arg("value"), py::arg("field"), py::arg("grid") = "0.01");
  m.def("_started_by_launcher", &pupilxt::cluster::started_by_launcher);
  m.def("_plain", [](const py::handle& value, const std::string& field) {
    return pupilxt::python::to_python(pupilxt::python::from_python(value, field));
  }, py::arg("value"), py::arg("field"));
  pupilxt::python::bind_layouts(m);
  pupilxt::python::bind_physics(m);
  pupilxt::python::bind_assign(m);
}
