// Condition: presets, the validation table, labels, JSON in and out (the keys are the field names).
#include <algorithm>
#include <cmath>
#include <sstream>

#include "pupilxt/conditions.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {

bool without_deltas(const Condition& c) { return c.deltas.empty(); }

// Every field of a Condition, once: the JSON keys are the member names.
constexpr Field<Condition> kConditionFields[] = {
    {"name", &Condition::name, {}, "label for reports; \"\" = described by its parameters", "", false, ""},
    {"mode", {}, {}, "beam model: atmosphere (top-hat beams through Von Karman screens), classical (no atmosphere, "
     "no propagation: the textbook MTF) or gaussian (fibre-fed beams, flat wavefront)",
     R"({"enum": ["atmosphere", "classical", "gaussian"], "default": "atmosphere"})", false, ""},
    {"alpha", &Condition::alpha, {.lo = 0, .hi = 20}, "D / r0 (D: telescope diameter); 0 = no phase screens", "", true},
    {"beta", &Condition::beta, {.lo = 1, .hi = 10, .special = kInfinity, .special_text = "no stop"},
     "stop diameter in beam diameters d"},
    {"delta", &Condition::delta, {.lo = 0, .hi = 1}, "4 lambda z / (pi d^2) of the most propagated beam"},
    {"gamma", &Condition::gamma, {.lo = 1, .hi = 3}, "largest / smallest delta; beams alternate delta, delta/gamma",
     "", false, nullptr, &without_deltas},
    {"deltas", &Condition::deltas, {.lo = 0, .hi = 1}, "every beam's delta in position order (sets delta and gamma)"},
    {"tiptilt", &Condition::tiptilt, {.lo = 0, .hi = 1}, "T: fraction of the fitted tip/tilt amplitude removed"},
    {"remove_modes", {}, {}, "Noll modes [first, last] removed completely (null = none)",
     R"({"anyOf": [{"type": "null"}, {"type": "array", "minItems": 2, "maxItems": 2,
         "items": {"type": "integer", "minimum": 1, "maximum": 66}}]})", false, nullptr},
    {"pinhole", &Condition::pinhole, {}, "pinhole spatial filter in the image plane"},
    {"pinhole_radius", &Condition::pinhole_radius, {.lo = 0.1, .hi = 10, .unit = "lambda/d"},
     "pinhole radius (1.22 = first Airy null of one beam)"},
    {"gaussian_diameter", &Condition::gaussian_diameter, {.lo = 0.1, .hi = 4, .lo_open = true, .unit = "beam diameters"},
     "gaussian model: 1/e^2 intensity diameter", "", true, ""},
    {"outer_scale", &Condition::outer_scale, {.lo = 0, .hi = 1e6, .lo_open = true, .unit = "telescope diameters"},
     "L0 / D, the outer scale of the turbulence"},
    {"physical", {}, {}, "physical units, converted (alpha and every beam's delta): see PhysicalConditions",
     R"({"$ref": "#/$defs/physical_conditions"})", false, ""},
};

// The "physical" object: the conditions module gives alpha and every beam's delta.
void apply_physical(Condition& c, const nlohmann::json& v, const std::string& field) {
  const DimensionlessConditions d = to_dimensionless(physical_conditions_from_json(v, field));
  c.alpha = d.alpha;
  c.delta = d.largest_delta;
  // gamma is infinite when a beam has delta 0 and another not; the deltas (2 beams or more) carry it.
  if (std::isfinite(d.gamma)) c.gamma = d.gamma;
  if (d.deltas.size() > 1) c.deltas = d.deltas;
}

// Every physics member, the name left out: what a preset's name stands for.
nlohmann::json physics_of(const Condition& c) {
  nlohmann::json j = fields::write(Condition::field_table(), c);
  j.erase("name");
  j["mode"] = beam_model_name(c.mode);
  j["remove_modes"] = {c.remove_modes_first, c.remove_modes_last};
  return j;
}

BeamModel beam_model_from_json(const nlohmann::json& v, const std::string& field) {
  const std::string m = v.is_string() ? v.get<std::string>() : "";
  for (BeamModel model : {BeamModel::atmosphere, BeamModel::classical, BeamModel::gaussian})
    if (m == beam_model_name(model)) return model;
  throw InputError(field, "unknown beam model", "atmosphere, classical, gaussian");
}

}  // namespace

const char* beam_model_name(BeamModel m) {
  switch (m) {
    case BeamModel::classical: return "classical";
    case BeamModel::gaussian: return "gaussian";
    default: return "atmosphere";
  }
}

Condition Condition::mroi_worst_case() {
  Condition c;
  c.name = "MROI worst case";
  return c;
}

Condition Condition::paper_two_beam() {
  Condition c;
  c.alpha = 9.0;
  c.delta = 0.5;
  c.gamma = 1.0;
  c.tiptilt = 0.0;
  return c;
}

bool Condition::has_stop() const { return !is_infinite(beta); }

std::vector<double> Condition::beam_deltas(int beams) const {
  if (mode == BeamModel::classical) return std::vector<double>(beams, 0.0);
  if (!deltas.empty()) return deltas;
  std::vector<double> out(beams);
  for (int j = 0; j < beams; ++j) out[j] = j % 2 == 0 ? delta : delta / gamma;
  return out;
}

Table<Condition> Condition::field_table() { return kConditionFields; }

void Condition::validate(int beams, const std::string& prefix) const {
  fields::check(field_table(), *this, prefix);
  if (!deltas.empty() && static_cast<int>(deltas.size()) != beams)
    throw InputError(prefix + "deltas",
                     "has " + std::to_string(deltas.size()) + " values for " + std::to_string(beams) + " beams",
                     "one delta per beam, in position order");
  if ((remove_modes_first != 0 || remove_modes_last != 0) &&
      (remove_modes_first < 1 || remove_modes_last < remove_modes_first || remove_modes_last > 66))
    throw InputError(prefix + "remove_modes", "must be Noll indices first..last", "1 <= first <= last <= 66");
}

std::string Condition::label() const {
  // A preset's name describes the preset only: once its physics changed (a Python attribute, a
  // config key, a flag), the condition is described by its parameters.
  const Condition preset = mroi_worst_case();
  if (!name.empty() && (name != preset.name || physics_of(*this) == physics_of(preset))) return name;
  std::ostringstream s;
  s << beam_model_name(mode);
  if (mode == BeamModel::atmosphere) s << " alpha " << alpha;
  s << " beta " << beta;
  if (mode != BeamModel::classical) {
    if (deltas.empty()) s << " delta " << delta << " gamma " << gamma;
    else s << " deltas " << deltas.size();
  }
  if (mode == BeamModel::atmosphere) s << " T " << tiptilt;
  if (mode == BeamModel::atmosphere && remove_modes_first > 0)
    s << " modes " << remove_modes_first << ".." << remove_modes_last;
  if (pinhole) s << " pinhole " << pinhole_radius;
  return s.str();
}

nlohmann::json Condition::to_json(int beams) const {
  nlohmann::json j = fields::write(field_table(), *this);
  // What the run used: the label, every beam's delta, and null where the model has no such value.
  j["name"] = label();
  j["mode"] = beam_model_name(mode);
  if (mode != BeamModel::atmosphere) j["alpha"] = nullptr;
  j["deltas"] = beam_deltas(beams);
  j["remove_modes"] = remove_modes_first > 0 ? nlohmann::json{remove_modes_first, remove_modes_last} : nlohmann::json(nullptr);
  if (mode != BeamModel::gaussian) j["gaussian_diameter"] = nullptr;
  return j;
}

std::string Condition::json_keys() { return fields::keys(field_table()); }

bool Condition::set_from_json(const std::string& key, const nlohmann::json& v, const std::string& f) {
  const Field<Condition>* field = fields::find(field_table(), key);
  if (!field) return false;
  if (fields::read(*field, *this, v, f)) {
    if (key == "deltas") {
      // A list of per-beam deltas defines delta and gamma too (descriptive: the deltas are simulated).
      const auto [lo, hi] = std::minmax_element(deltas.begin(), deltas.end());
      delta = *hi;
      gamma = *lo > 0 ? *hi / *lo : 1.0;
    }
    return true;
  }
  if (key == "mode") {
    mode = beam_model_from_json(v, f);
  } else if (key == "remove_modes") {
    if (v.is_null()) {
      remove_modes_first = remove_modes_last = 0;
    } else if (v.is_array() && v.size() == 2) {
      remove_modes_first = static_cast<int>(integer_from_json(v[0], f, 1, 66));
      remove_modes_last = static_cast<int>(integer_from_json(v[1], f, 1, 66));
    } else {
      throw InputError(f, "must be [first, last] or null", "[i, j] Noll indices");
    }
  } else {
    apply_physical(*this, v, f);  // "physical"
  }
  return true;
}

void Condition::check_physical_alone(const nlohmann::json& doc, const std::string& field) {
  if (!doc.is_object() || !doc.contains("physical")) return;
  for (const char* key : {"alpha", "delta", "gamma", "deltas"})
    if (doc.contains(key))
      throw InputError(field + key, "is given together with \"physical\", which sets it",
                       "either \"physical\" or alpha/delta/gamma/deltas, not both");
}

Condition Condition::from_json(const nlohmann::json& doc, const std::string& field) {
  if (!doc.is_object()) throw InputError(field, "must be a JSON object", "{\"alpha\": 3.14, \"beta\": 2, ...}");
  check_physical_alone(doc, field + ".");
  Condition c;
  for (const auto& [key, v] : doc.items())
    if (!c.set_from_json(key, v, field + "." + key)) throw InputError(field + "." + key, "unknown condition key", json_keys());
  return c;
}

std::vector<Condition> conditions_from_json(const nlohmann::json& doc, const std::string& field) {
  const nlohmann::json* list = &doc;
  if (doc.is_object() && doc.contains("conditions")) list = &doc.at("conditions");
  std::vector<Condition> out;
  if (list->is_object() && list != &doc) throw InputError(field, "\"conditions\" must be a list", "[{...}, ...]");
  // An empty object would silently be the default condition: an envelope names what it sets.
  const auto one = [&](const nlohmann::json& entry, const std::string& name) {
    if (entry.is_object() && entry.empty())
      throw InputError(name, "is an empty object", std::string("a condition with at least one key: ") + Condition::json_keys());
    return Condition::from_json(entry, name);
  };
  if (list->is_object()) {
    out.push_back(one(*list, field));
    return out;
  }
  if (!list->is_array() || list->empty())
    throw InputError(field + (list != &doc ? ".conditions" : ""), "must be a non-empty list of conditions",
                     "[{\"alpha\": 3.14, \"beta\": 2, ...}, ...]");
  for (std::size_t i = 0; i < list->size(); ++i) out.push_back(one((*list)[i], field + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace pupilxt
