// Conditions (dimensionless, or physical through the conditions module) and evaluation options:
// defaults, validation with one-line errors, JSON in and out.
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "pupilxt/conditions.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {


const char* model_name(BeamModel m) {
  switch (m) {
    case BeamModel::classical: return "classical";
    case BeamModel::gaussian: return "gaussian";
    default: return "atmosphere";
  }
}

double number(const nlohmann::json& v, const std::string& field) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "inf" || s == "infinity") return std::numeric_limits<double>::infinity();
  }
  throw InputError(field, "must be a number", "a JSON number");
}

bool boolean(const nlohmann::json& v, const std::string& field) {
  if (!v.is_boolean()) throw InputError(field, "must be true or false", "true, false");
  return v.get<bool>();
}

// The "physical" object: the conditions module gives alpha and every beam's delta.
void apply_physical(Condition& c, const nlohmann::json& v, const std::string& field) {
  const DimensionlessConditions d = to_dimensionless(physical_conditions_from_json(v, field));
  c.alpha = d.alpha;
  c.delta = d.largest_delta;
  c.gamma = d.gamma;
  if (d.deltas.size() > 1) c.deltas = d.deltas;
}

}  // namespace

Condition Condition::mroi_worst_case() {
  Condition c;
  c.name = "MROI worst case";
  return c;
}

std::vector<double> Condition::beam_deltas(int beams) const {
  if (model == BeamModel::classical) return std::vector<double>(beams, 0.0);
  if (!deltas.empty()) return deltas;
  std::vector<double> out(beams);
  for (int j = 0; j < beams; ++j) out[j] = j % 2 == 0 ? delta : delta / gamma;
  return out;
}

void Condition::validate(int beams, const std::string& field) const {
  const std::string f = field + ".";
  check_range(f + "alpha", alpha, 0, 20);
  if (!is_infinite(beta) && !(beta >= 1 && beta <= 10)) throw InputError(f + "beta", "out of range", "[1, 10] or inf");
  check_range(f + "delta", delta, 0, 1);
  if (deltas.empty()) check_range(f + "gamma", gamma, 1, 3);
  if (!deltas.empty() && static_cast<int>(deltas.size()) != beams)
    throw InputError(f + "deltas", "has " + std::to_string(deltas.size()) + " values for " + std::to_string(beams) + " beams",
                     "one delta per beam, in position order");
  for (double d : deltas) check_range(f + "deltas", d, 0, 1);
  check_range(f + "tiptilt", tiptilt, 0, 1);
  check_range(f + "pinhole_radius", pinhole_radius, 0.1, 10);
  if (!(gaussian_diameter > 0.1 && gaussian_diameter <= 4))
    throw InputError(f + "gaussian_diameter", "out of range", "(0.1, 4] beam diameters");
  if (!(outer_scale > 0 && outer_scale <= 1e6)) throw InputError(f + "outer_scale", "out of range", "(0, 1e6]");
}

std::string Condition::label() const {
  if (!name.empty()) return name;
  std::ostringstream s;
  s << model_name(model);
  if (model == BeamModel::atmosphere) s << " alpha " << alpha;
  s << " beta " << beta;
  if (model != BeamModel::classical) {
    if (deltas.empty()) s << " delta " << delta << " gamma " << gamma;
    else s << " deltas " << deltas.size();
  }
  if (model == BeamModel::atmosphere) s << " T " << tiptilt;
  if (pinhole) s << " pinhole " << pinhole_radius;
  return s.str();
}

nlohmann::json Condition::to_json(int beams) const {
  nlohmann::json j;
  j["name"] = label();
  j["mode"] = model_name(model);
  j["alpha"] = model == BeamModel::atmosphere ? nlohmann::json(alpha) : nlohmann::json(nullptr);
  if (is_infinite(beta)) j["beta"] = "inf"; else j["beta"] = beta;
  j["deltas"] = beam_deltas(beams);
  j["delta"] = delta;
  j["gamma"] = gamma;
  j["tiptilt"] = tiptilt;
  j["pinhole"] = pinhole;
  j["pinhole_radius"] = pinhole_radius;
  j["gaussian_diameter"] = model == BeamModel::gaussian ? nlohmann::json(gaussian_diameter) : nlohmann::json(nullptr);
  j["outer_scale"] = outer_scale;
  return j;
}

Condition Condition::from_json(const nlohmann::json& doc, const std::string& field) {
  if (!doc.is_object()) throw InputError(field, "must be a JSON object", "{\"alpha\": 3.14, \"beta\": 2, ...}");
  Condition c;
  c.name.clear();
  bool has_deltas = false;
  for (const auto& [key, v] : doc.items()) {
    const std::string f = field + "." + key;
    if (key == "name") {
      if (!v.is_string()) throw InputError(f, "must be a string", "text");
      c.name = v.get<std::string>();
    } else if (key == "mode") {
      const std::string m = v.is_string() ? v.get<std::string>() : "";
      if (m == "atmosphere") c.model = BeamModel::atmosphere;
      else if (m == "classical") c.model = BeamModel::classical;
      else if (m == "gaussian") c.model = BeamModel::gaussian;
      else throw InputError(f, "unknown beam model", "atmosphere, classical, gaussian");
    } else if (key == "alpha") {
      if (!v.is_null()) c.alpha = number(v, f);
    } else if (key == "beta") c.beta = number(v, f);
    else if (key == "delta") c.delta = number(v, f);
    else if (key == "gamma") c.gamma = number(v, f);
    else if (key == "deltas") {
      if (!v.is_array() || v.empty()) throw InputError(f, "must be a non-empty list of numbers", "[0.446, 0.345, ...]");
      c.deltas.clear();
      for (const auto& x : v) c.deltas.push_back(number(x, f));
      has_deltas = true;
    } else if (key == "tiptilt") c.tiptilt = number(v, f);
    else if (key == "pinhole") c.pinhole = boolean(v, f);
    else if (key == "pinhole_radius") c.pinhole_radius = number(v, f);
    else if (key == "gaussian_diameter") {
      if (!v.is_null()) c.gaussian_diameter = number(v, f);
    } else if (key == "outer_scale") c.outer_scale = number(v, f);
    else if (key == "physical") apply_physical(c, v, f);
    else
      throw InputError(f, "unknown condition key",
                       "name, mode, alpha, beta, delta, gamma, deltas, tiptilt, pinhole, pinhole_radius, "
                       "gaussian_diameter, outer_scale, physical");
  }
  // A list of per-beam deltas defines delta and gamma too.
  if (has_deltas) {
    double lo = c.deltas[0], hi = c.deltas[0];
    for (double d : c.deltas) lo = std::min(lo, d), hi = std::max(hi, d);
    c.delta = hi;
    c.gamma = lo > 0 ? hi / lo : 1.0;  // descriptive only: the deltas are what is simulated
  }
  return c;
}

std::vector<Condition> conditions_from_json(const nlohmann::json& doc, const std::string& field) {
  const nlohmann::json* list = &doc;
  if (doc.is_object() && doc.contains("conditions")) list = &doc.at("conditions");
  std::vector<Condition> out;
  if (list->is_object() && list != &doc) throw InputError(field, "\"conditions\" must be a list", "[{...}, ...]");
  if (list->is_object()) {
    out.push_back(Condition::from_json(*list, field));
    return out;
  }
  if (!list->is_array() || list->empty())
    throw InputError(field, "must be a non-empty list of conditions", "[{\"alpha\": 3.14, \"beta\": 2, ...}, ...]");
  for (std::size_t i = 0; i < list->size(); ++i)
    out.push_back(Condition::from_json((*list)[i], field + "[" + std::to_string(i) + "]"));
  return out;
}

void EvaluateOptions::validate() const {
  if (realisations < 1 || realisations > 1000000000L) throw InputError("realisations", "out of range", "[1, 1e9]");
  if (bins < 1 || bins > 100000) throw InputError("bins", "out of range", "[1, 100000]");
  if (realisations % bins != 0)
    throw InputError("bins", "does not divide realisations (" + std::to_string(realisations) + ")",
                     "a divisor of --realisations");
  if (pupil_px < 8 || pupil_px > 1024) throw InputError("pupil_px", "out of range", "[8, 1024]");
  if (image_grid != 0 && (image_grid < 64 || image_grid > 1000000))
    throw InputError("image_grid", "out of range", "0 (5000 + L d) or [64, 1e6] px");
  if (propagation_grid != 0 && (propagation_grid < 16 || propagation_grid > 2000000000L))
    throw InputError("propagation_grid", "out of range", "0 (automatic) or [16, 2e9] px");
  if (threads < 0 || threads > 1024) throw InputError("threads", "out of range", "0 (all cores) or [1, 1024]");
  if (!(memory_limit_gib >= 0)) throw InputError("memory_limit_gib", "out of range", ">= 0");
}

nlohmann::json EvaluateOptions::to_json() const {
  return {{"realisations", realisations}, {"bins", bins},     {"pupil_px", pupil_px},
          {"seed", seed},                 {"image_grid", image_grid}, {"propagation_grid", propagation_grid}};
}

}  // namespace pupilxt
