#include "cli/evaluation_options.hpp"

#include <filesystem>
#include <limits>
#include <sstream>

#include "pupilxt/catalogue.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::cli {

namespace {
double parse_number(const std::string& text, const std::string& field, const std::string& accepted) {
  if (text == "inf" || text == "infinity") return std::numeric_limits<double>::infinity();
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw InputError(field, "'" + text + "' is not a number", accepted);
}
}  // namespace

void ConditionArguments::add_to(CLI::App& cmd) {
  Condition& c = values;
  given = {
      cmd.add_option("--alpha", c.alpha, "D/r0, [0, 20] (default 3.14)"),
      cmd.add_option("--beta", beta, "stop diameter / d, [1, 10] or inf (default 2)"),
      cmd.add_option("--delta", c.delta, "4 lambda z/(pi d^2) of the most propagated beam, [0, 1] (default 0.446)"),
      cmd.add_option("--gamma", c.gamma, "largest/smallest delta; beams alternate delta, delta/gamma (default 1.29)"),
      cmd.add_option("--deltas", deltas, "every beam's delta in position order, e.g. 0.446,0.345,0.4"),
      cmd.add_option("--tiptilt", c.tiptilt, "T: fraction of tip/tilt removed, [0, 1] (default 1)"),
      cmd.add_flag("--pinhole", c.pinhole, "pinhole in the image plane"),
      cmd.add_option("--pinhole-radius", c.pinhole_radius, "pinhole radius, lambda/d (default 1.22)"),
      cmd.add_option("--outer-scale", c.outer_scale, "L0 in telescope diameters (default 58)"),
      cmd.add_flag("--classical", classical, "no atmosphere, no propagation: the textbook MTF"),
      cmd.add_option("--gaussian-beam", gaussian_diameter,
                     "fibre-fed Gaussian beams of this 1/e^2 diameter (beam diameters); flat wavefront"),
  };
  cmd.add_option("--conditions", conditions_path, "JSON list of conditions (an envelope); results are the worst over it");
}

std::vector<Condition> ConditionArguments::envelope() const {
  if (!conditions_path.empty()) {
    for (const CLI::Option* o : given)
      if (o->count() > 0)
        throw InputError(o->get_name(), "cannot be combined with --conditions", "either condition flags or a file");
    return conditions_from_json(read_json_file(conditions_path), conditions_path);
  }
  Condition c = values;
  bool named_default = true;
  for (const CLI::Option* o : given)
    if (o->count() > 0) named_default = false;
  if (!named_default) c.name.clear();
  if (!beta.empty()) c.beta = parse_number(beta, "--beta", "[1, 10] or inf");
  if (!deltas.empty()) {
    c.deltas.clear();
    std::stringstream list(deltas);
    for (std::string item; std::getline(list, item, ',');)
      c.deltas.push_back(parse_number(item, "--deltas", "comma-separated numbers in [0, 1]"));
  }
  if (classical && gaussian_diameter > 0)
    throw InputError("--classical", "cannot be combined with --gaussian-beam", "one beam model");
  if (classical) c.model = BeamModel::classical;
  if (gaussian_diameter > 0) {
    c.model = BeamModel::gaussian;
    c.gaussian_diameter = gaussian_diameter;
  }
  return {c};
}

void EvaluateArguments::add_to(CLI::App& cmd, long default_realisations) {
  EvaluateOptions& o = values;
  o.realisations = default_realisations;
  cmd.add_option("--realisations", o.realisations, "realisations per condition")->capture_default_str();
  cmd.add_option("--bins", o.bins, "bins of realisations, must divide --realisations")->capture_default_str();
  cmd.add_option("--pupil-px", o.pupil_px, "pixels across a beam, [8, 1024]")->capture_default_str();
  cmd.add_option("--seed", o.seed, "random seed; results do not depend on --threads")->capture_default_str();
  cmd.add_option("--threads", o.threads, "threads, 0 = all cores")->capture_default_str();
  cmd.add_option("--image-grid", o.image_grid, "image sampling N px (0 = 5000 + length x pupil px)");
  cmd.add_option("--propagation-grid", o.propagation_grid, "force the propagation grid G, px (0 = automatic)");
}

Layout resolve_layout_on_any_grid(const std::string& argument, const std::string& field, std::string* name) {
  if (name) {
    name->clear();
    const bool is_file = std::filesystem::exists(argument);
    if (!is_file && argument.find(',') == std::string::npos) *name = argument;
  }
  const char* grids[] = {"1", "0.5", "0.25", "0.1", "0.05", "0.01"};
  for (const char* g : grids) {
    try {
      return resolve_layout(argument, Rational::parse(g, "--grid"), field);
    } catch (const InputError& e) {
      if (std::string(e.what()).find("grid") == std::string::npos || std::string(g) == "0.01") throw;
    }
  }
  throw InputError(field, "cannot be placed on a grid", "positions that are multiples of 0.01");
}

}  // namespace pupilxt::cli
