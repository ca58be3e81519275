// Bindings of layouts, the catalogue, search and check. Lengths in beam diameters.
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/check.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/search.hpp"

namespace pupilxt::python {

namespace {

Rational grid_step(const std::string& text) { return parse_grid_step(text, "grid"); }

py::array_t<double> array_of(const std::vector<double>& values) {
  return py::array_t<double>(static_cast<py::ssize_t>(values.size()), values.data());
}

// (beam_i, beam_j, separation in beam diameters) for every pair of a layout, i < j.
py::list baselines_of(const Layout& l) {
  py::list out;
  for (const Baseline& b : l.baselines()) out.append(py::make_tuple(b.beam_i, b.beam_j, l.to_beam_diameters(b.separation_in_steps)));
  return out;
}

}  // namespace

SearchOptions search_options(int beams, const std::string& grid, const Decimal& min_spacing,
                             const Decimal& min_baseline, const Decimal& gap, const Decimal& max_length,
                             const Decimal& slack) {
  SearchOptions o;
  o.beams = beams;
  SearchLimitText{grid, min_spacing, min_baseline, gap, max_length, slack}.apply_to(o);
  return o;
}

namespace {

// Layout's value semantics: ==, hash, a repr that rebuilds it, pickling with its attributes.
void add_layout_values(py::class_<Layout>& layout) {
  layout
      .def(py::self == py::self)
      .def("__hash__", [](const Layout& l) { return py::hash(py::make_tuple(py::tuple(py::cast(l.marks_in_steps())), l.grid_step().numerator, l.grid_step().denominator)); })
      .def("__repr__", [](const py::object& self) {
        const Layout& l = self.cast<const Layout&>();
        std::string text = "pupilxt.Layout([";
        for (std::size_t k = 0; k < l.marks_in_steps().size(); ++k)
          text += (k ? ", " : "") + steps_text(l.marks_in_steps()[k], l.grid_step());
        text += "], grid=" + l.grid_step().to_string();
        const std::string name = py::str(py::getattr(self, "name", py::str(""))).cast<std::string>();
        return name.empty() ? text + ")" : text + ", name=" + py::repr(py::str(name)).cast<std::string>() + ")";
      })
      // Pickled as its marks, grid and attributes (the catalogue name): deepcopy and processes.
      .def(py::pickle(
          [](const py::object& self) {
            const Layout& l = self.cast<const Layout&>();
            return py::make_tuple(l.marks_in_steps(), l.grid_step().numerator, l.grid_step().denominator,
                                  self.attr("__dict__"));
          },
          [](const py::tuple& state) {
            if (state.size() != 4) throw py::value_error("Layout: damaged pickle state");
            Layout layout(state[0].cast<std::vector<std::int64_t>>(),
                          Rational{state[1].cast<std::int64_t>(), state[2].cast<std::int64_t>()});
            return std::make_pair(std::move(layout), state[3].cast<py::dict>());
          }));
}

// Layout: positions on an exact grid, its figures, value semantics; the catalogue's readers.
void bind_layout_type(py::module_& m) {
  py::class_<Layout> layout(m, "Layout", py::dynamic_attr(),
                    "Beam positions of a combiner, in beam diameters d, on a grid of rational step; first beam at 0.");
  layout.def(py::init([](const py::object& positions, const py::object& grid) {
             std::string text;
             const std::string grid_text = grid.is_none() ? "0.01" : decimal_text(grid, "grid");
             if (py::isinstance<py::str>(positions)) {
               text = positions.cast<std::string>();
             } else {
               for (const py::handle item : positions) {
                 if (py::isinstance<py::str>(item)) throw py::type_error("layout: positions must be numbers");
                 if (!text.empty()) text += ",";
                 text += decimal_text(item, "layout", grid_text);
               }
             }
             if (!grid.is_none()) return Layout::parse(text, grid_step(grid_text), "layout");
             return resolve_layout_on_any_grid(text, "layout");
           }),
           py::arg("positions"), py::kw_only(), py::arg("grid") = py::none(),
           "Layout(positions, grid=None): beam positions in beam diameters (a sequence of numbers or "
           "\"0,2,6\"), on a grid of `grid` beam diameters (None: the coarsest of 1, 0.5, 0.25, 0.1, "
           "0.05, 0.01 that holds them); shifted so that the first beam is at 0.")
      .def("mirrored", &Layout::mirrored, "The layout seen in a mirror (positions length - x).")
      .def("canonical", &Layout::canonical, "The one of the layout and its mirror that a search lists.")
      .def("to_json", [](const Layout& l) { return to_python(to_json(l)); },
           "The layout as pupilxt's JSON writes it: positions, grid, length, baselines (beam diameters).");
  const auto in_d = [](std::int64_t (Layout::*steps)() const) {
    return py::cpp_function([steps](const Layout& l) { return l.to_beam_diameters((l.*steps)()); });
  };
  bind_attributes(layout, {{"positions", py::cpp_function([](const Layout& l) { return array_of(l.positions_in_beam_diameters()); })},
                           {"marks", py::cpp_function(&Layout::marks_in_steps)},
                           {"grid", py::cpp_function([](const Layout& l) { return l.grid_step().to_double(); })},
                           {"beam_count", py::cpp_function(&Layout::beam_count)},
                           {"length", py::cpp_function(&Layout::length_in_beam_diameters)},
                           {"min_spacing", in_d(&Layout::min_spacing_in_steps)},
                           {"min_baseline", in_d(&Layout::min_baseline_in_steps)},
                           {"min_gap", in_d(&Layout::min_gap_in_steps)},
                           {"non_redundant", py::cpp_function(&Layout::is_non_redundant)},
                           {"baselines", py::cpp_function(&baselines_of)}});
  add_layout_values(layout);

  m.def("_layout_from_json", [](const py::object& document, const std::string& grid, const std::string& field) {
    return layout_from_json(from_python(document, field), grid_step(grid), field);
  });
  m.def("_resolve_layout", [](const std::string& argument, const py::object& grid, const std::string& field) {
    if (grid.is_none()) return resolve_layout_on_any_grid(argument, field);
    return resolve_layout(argument, grid_step(decimal_text(grid, "grid")), field);
  });
  m.def("_catalogue_key", &catalogue_key);
  m.def("_catalogue", [](const std::filesystem::path& directory) {
    py::list out;
    for (const CatalogueEntry& e : read_catalogue(directory)) {
      py::dict entry;
      entry["key"] = e.key;
      entry["name"] = e.name;
      entry["instrument"] = e.instrument;
      entry["reference"] = e.reference;
      entry["units"] = e.units;
      entry["file"] = e.file.string();
      entry["layout"] = py::cast(e.layout);
      out.append(entry);
    }
    return out;
  });
}

py::class_<SearchResult> bind_search(py::module_& m) {
  py::class_<SearchResult> search(m, "SearchResult", "The layouts a search found; lengths in beam diameters.");
  bind_attributes(search, {{"optimal_length", py::cpp_function(&SearchResult::optimal_length_in_beam_diameters)}});
  add_report(search, "search", ": length, proof, count, nodes, time");

  m.def("_search",
        [](int beams, const std::string& grid, const Decimal& min_spacing, const Decimal& min_baseline,
           const Decimal& gap, const Decimal& max_length, const Decimal& slack, std::optional<std::int64_t> limit,
           int threads) {
          SearchOptions o = search_options(beams, grid, min_spacing, min_baseline, gap, max_length, slack);
          o.limit = limit;
          o.threads = threads;
          o.validate();  // before the worker thread: the error is raised here
          return run_verb<SearchResult>(o, py::none(), std::nullopt);
        });
  return search;
}

py::class_<CheckResult> bind_check(py::module_& m) {
  py::class_<CheckResult> check(m, "CheckResult", "A proposed layout checked against the limits; lengths in beam diameters.");
  bind_attributes(check, {{"satisfied", py::cpp_function(&CheckResult::satisfied)},
                          {"optimal_length", py::cpp_function([](const CheckResult& r) -> std::optional<double> {
                             if (!r.optimal_length_in_steps) return std::nullopt;
                             return r.grid_step.to_double() * static_cast<double>(*r.optimal_length_in_steps);
                           })}});
  add_report(check, "check", "");

  m.def("_check",
        [](const std::string& layout_argument, const Layout* layout, const std::string& grid,
           const std::optional<std::string>& min_spacing, const std::optional<std::string>& min_baseline,
           const std::optional<std::string>& gap, const std::string& optimum, int threads) {
          const SearchLimitText limits{grid, min_spacing, min_baseline, gap, {}, {}};
          CheckOptions o;
          o.grid_step = limits.grid_step();
          o.limits = limits.limits_in_steps();
          o.optimum = optimum_search_of(optimum);
          o.threads = threads;
          o.layout = layout ? *layout : resolve_layout(layout_argument, o.grid_step, "layout");
          py::gil_scoped_release release;
          return run(o);
        },
        py::arg("layout_argument"), py::arg("layout").none(true), py::arg("grid"), py::arg("min_spacing"),
        py::arg("min_baseline"), py::arg("gap"), py::arg("optimum"), py::arg("threads"));
  return check;
}

}  // namespace

void bind_layouts(py::module_& m) {
  bind_layout_type(m);
  py::class_<SearchResult> search = bind_search(m);
  py::class_<CheckResult> check = bind_check(m);
  add_search_pickling(search, check);
}

}  // namespace pupilxt::python
