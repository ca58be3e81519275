// The _pupilxt extension module: exception translation, JSON conversion, the interruptible
// runner, and the parts of the bindings (layouts.cpp, physics.cpp, assign.cpp).
#include <chrono>
#include <cmath>
#include <exception>
#include <thread>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/version.hpp"

namespace pupilxt::python {

py::object to_python(const nlohmann::json& document) {
  return py::module_::import("json").attr("loads")(document.dump());
}

// Python values as JSON, directly (no text round trip): +/-infinity as "inf"/"-inf", as pupilxt
// writes it; numpy scalars and arrays through their number / list forms; anything else TypeError.
nlohmann::json from_python(const py::handle& object, const std::string& field) {
  if (object.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(object)) return object.cast<bool>();
  if (py::isinstance<py::str>(object)) return object.cast<std::string>();
  if (PyLong_Check(object.ptr()) || (PyIndex_Check(object.ptr()) && !PyFloat_Check(object.ptr())))
    return py::reinterpret_steal<py::int_>(PyNumber_Index(object.ptr())).cast<long long>();
  if (PyFloat_Check(object.ptr()) || (py::hasattr(object, "__float__") && !py::hasattr(object, "__len__"))) {
    const double x = py::float_(py::reinterpret_borrow<py::object>(object)).cast<double>();
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    return x;
  }
  if (py::isinstance<py::dict>(object)) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(object))
      out[py::str(key).cast<std::string>()] = from_python(value, field + "." + py::str(key).cast<std::string>());
    return out;
  }
  if (py::hasattr(object, "tolist") && !py::isinstance<py::list>(object))
    return from_python(object.attr("tolist")(), field);
  if (py::isinstance<py::list>(object) || py::isinstance<py::tuple>(object)) {
    nlohmann::json out = nlohmann::json::array();
    for (const py::handle item : object) out.push_back(from_python(item, field));
    return out;
  }
  throw py::type_error(field + ": unsupported type " + std::string(py::str(py::type::of(object).attr("__name__"))));
}

std::string decimal_text(const py::handle& value, const std::string& field) {
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::bool_>(value) || !(PyIndex_Check(value.ptr()) || PyFloat_Check(value.ptr()) ||
                                             py::hasattr(value, "__float__")))
    throw py::type_error(field + ": expected a number, got " + std::string(py::str(py::type::of(value).attr("__name__"))));
  if (PyIndex_Check(value.ptr())) return py::str(py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()))).cast<std::string>();
  const double x = value.cast<double>();
  // Fixed notation of the shortest repr (Rational::parse takes no exponent).
  return py::str(py::module_::import("numpy").attr("format_float_positional")(x, py::arg("trim") = "-"))
      .cast<std::string>();
}

void ProgressState::set(const std::string& stage, long d, long t) {
  std::lock_guard<std::mutex> lock(mutex);
  what = stage;
  done = d;
  total = t;
  changed = true;
}

EvaluateControl evaluate_control(const std::atomic<bool>* cancel, ProgressState& state, const std::string& checkpoint) {
  EvaluateControl control;
  control.cancel = cancel;
  control.checkpoint_path = checkpoint;
  control.progress = [&state](const std::string& what, long done, long total) { state.set(what, done, total); };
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
  m.def("_decimal", &pupilxt::python::decimal_text, py::arg("value"), py::arg("field"));
  pupilxt::python::bind_layouts(m);
  pupilxt::python::bind_physics(m);
  pupilxt::python::bind_assign(m);
}
