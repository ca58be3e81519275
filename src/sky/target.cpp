// Targets of the sky module: the model and its one range table, JSON in and out, the command-line
// short form, the complex visibility of each model, and the hour angles at which it is observable.
#include <cmath>
#include <sstream>

#include "pupilxt/io.hpp"
#include "pupilxt/sky.hpp"
#include "rules.hpp"

namespace pupilxt {

namespace {


constexpr const char* kModelNames = "point, uniform_disk, limb_darkened_disk, binary";
constexpr const char* kModelFormsText = "point, ud:D, ld:D:ALPHA, binary:SEP:PA:RATIO[:D1[:D2]] (D, SEP in mas; PA in deg)";
constexpr int kMaxHourAngles = 1000;
constexpr std::size_t kMaxWavelengths = 1000;
constexpr const char* kWavelengthsAccepted = "1 to 1000 wavelengths, each in [0.3, 30] um";
// Hour angles x wavelengths: every sample is a calibrated V^2 per baseline, kept and written (JSON,
// OIFITS). Measured at 100 x 100 on a 3-beam layout: 14 s, 448 MB, a 65 MB JSON; each grows with
// the product, so the product is bounded (1000 x 1000 would be 4 hours and 45 GB).
constexpr std::size_t kMaxObservationSamples = 10000;
constexpr double kRadiansPerMas = sky::kRadiansPerDegree / 3.6e6;
constexpr const char* kHourAnglesAccepted =
    "a count in [1, 1000] (from hour_angle_min_h to hour_angle_max_h), \"MIN:MAX[:N]\" or one hour angle, or a list of "
    "ascending, evenly spaced hour angles; hours in [-12, 12]";
constexpr double kHourAngleTolerance_h = 1e-9;

constexpr double kMinWavelength_um = 0.3, kMaxWavelength_um = 30;

// Every field of a target, once. The wavelengths' count and the hour-angle order follow in validate().
constexpr Field<Target> kTargetFields[] = {
    {"name", &Target::name, {}, "the target's name (OIFITS TARGET)"},
    {"model", {}, {}, "point, uniform_disk, limb_darkened_disk or binary",
     R"({"enum": ["point", "uniform_disk", "limb_darkened_disk", "binary"], "default": "uniform_disk"})"},
    {"diameter_mas", &Target::diameter_mas, {.lo = 0, .hi = 1e4, .unit = "mas"},
     "the disk's diameter (binary: the primary's uniform disk; 0 = point)"},
    {"limb_darkening", &Target::limb_darkening, {.lo = 0, .hi = 10}, "power law I(mu) = mu^alpha: alpha"},
    {"separation_mas", &Target::separation_mas, {.lo = 0, .hi = 1e6, .unit = "mas"}, "binary: the secondary's offset"},
    {"position_angle_deg", &Target::position_angle_deg, {.lo = -360, .hi = 360, .unit = "deg"}, "binary: east of north"},
    {"flux_ratio", &Target::flux_ratio, {.lo = 0, .hi = 1e3, .lo_open = true}, "binary: secondary / primary"},
    {"secondary_diameter_mas", &Target::secondary_diameter_mas, {.lo = 0, .hi = 1e4, .unit = "mas"},
     "binary: the secondary's uniform disk"},
    {"right_ascension_h", &Target::right_ascension_h, {.lo = 0, .hi = 24, .hi_open = true, .unit = "h"},
     "right ascension (only for the times in OIFITS)"},
    {"declination_deg", &Target::declination_deg, {.lo = -90, .hi = 90, .unit = "deg"}, "declination"},
    {"hour_angle_min_h", &Target::hour_angle_min_h, {.lo = -12, .hi = 12, .unit = "h"}, "first hour angle"},
    {"hour_angle_max_h", &Target::hour_angle_max_h, {.lo = -12, .hi = 12, .unit = "h"}, "last hour angle (>= the first)"},
    {"hour_angles", &Target::hour_angles, {.lo = 1, .hi = kMaxHourAngles},
     "hour angles: a count of samples from the first to the last (1: the first only), the text MIN:MAX[:N], or a list "
     "of ascending, evenly spaced hours",
     R"({"anyOf": [{"type": "integer", "minimum": 1, "maximum": 1000}, {"type": "string"},
         {"type": "array", "minItems": 1, "maxItems": 1000, "items": {"type": "number", "minimum": -12, "maximum": 12}}]})"},
    {"min_elevation_deg", &Target::min_elevation_deg, {.lo = 0, .hi = 90, .hi_open = true, .unit = "deg"},
     "hour angles where the target is lower are skipped"},
    {"wavelengths_um", &Target::wavelengths_um, {.lo = kMinWavelength_um, .hi = kMaxWavelength_um, .unit = "um"},
     "the wavelengths (1 to 1000)"},
};

constexpr TargetModel kModels[] = {TargetModel::point, TargetModel::uniform_disk, TargetModel::limb_darkened_disk,
                                   TargetModel::binary};

// The short forms of set_model_from_text: name, model, how many numbers follow.
struct ModelForm {
  const char* name;
  TargetModel model;
  std::size_t min_numbers, max_numbers;
};
constexpr ModelForm kModelForms[] = {{"point", TargetModel::point, 0, 0},
                                     {"ud", TargetModel::uniform_disk, 1, 1},
                                     {"ld", TargetModel::limb_darkened_disk, 2, 2},
                                     {"binary", TargetModel::binary, 3, 5}};

TargetModel model_from_json(const nlohmann::json& value, const std::string& field) {
  const std::string name = value.is_string() ? value.get<std::string>() : "";
  for (TargetModel model : kModels)
    if (name == to_string(model)) return model;
  throw InputError(field, "unknown target model", kModelNames);
}

// "a:b::c" -> {"a", "b", "", "c"}: empty parts are kept so that "ud:2:" is refused, not read as "ud:2".
std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts{""};
  for (char c : text) {
    if (c == separator) parts.emplace_back();
    else parts.back() += c;
  }
  return parts;
}

// The visibility of a disk of intensity I(mu) = mu^alpha (Hestroffer 1997, A&A 327, 199, eq. 6):
// V(x) = Gamma(nu + 1) (2/x)^nu J_nu(x), nu = alpha/2 + 1, x = pi theta B / lambda. alpha = 0 is
// the uniform disk 2 J1(x)/x.
double power_law_disk(double x, double alpha) {
  const double nu = alpha / 2.0 + 1.0;
  // Below x = 1 the closed form divides small numbers (and overflows (2/x)^nu as x -> 0): sum the
  // series Gamma(nu+1) sum_k (-x^2/4)^k / (k! Gamma(nu+k+1)) instead, whose terms fall at least
  // 8-fold each step there.
  if (x < 1.0) {
    double term = 1.0, sum = 1.0;
    for (int k = 1; k < 30 && std::abs(term) > 1e-18; ++k) {
      term *= -x * x / 4.0 / (k * (nu + k));
      sum += term;
    }
    return sum;
  }
  return std::tgamma(nu + 1.0) * std::pow(2.0 / x, nu) * std::cyl_bessel_j(nu, x);
}

// x = pi theta B / lambda for a disk of diameter theta.
double disk_argument(double diameter_mas, double baseline_m, double wavelength_m) {
  return std::numbers::pi * diameter_mas * kRadiansPerMas * baseline_m / wavelength_m;
}

}  // namespace

const char* to_string(TargetModel model) {
  switch (model) {
    case TargetModel::point: return "point";
    case TargetModel::limb_darkened_disk: return "limb_darkened_disk";
    case TargetModel::binary: return "binary";
    default: return "uniform_disk";
  }
}

Table<Target> Target::field_table() { return kTargetFields; }

void Target::validate(const std::string& prefix) const {
  fields::check(field_table(), *this, prefix);
  const bool disk = model == TargetModel::uniform_disk || model == TargetModel::limb_darkened_disk;
  if (disk && diameter_mas == 0)
    throw InputError(prefix + "diameter_mas", std::string("is 0 for a ") + to_string(model),
                     "(0, 10000] mas; a source of no size is the model \"point\"");
  if (hour_angle_min_h > hour_angle_max_h)
    throw InputError(prefix + "hour_angle_min_h", "is after hour_angle_max_h", "hour_angle_min_h <= hour_angle_max_h");
  if (wavelengths_um.empty() || wavelengths_um.size() > kMaxWavelengths)
    throw InputError(prefix + "wavelengths_um", "has " + std::to_string(wavelengths_um.size()) + " values", kWavelengthsAccepted);
  const std::size_t samples = static_cast<std::size_t>(hour_angles) * wavelengths_um.size();
  if (samples > kMaxObservationSamples)
    throw InputError(prefix + "hour_angles", std::to_string(hour_angles) + " hour angles x " +
                                                 std::to_string(wavelengths_um.size()) + " wavelengths is " +
                                                 std::to_string(samples) + " samples",
                     "hour_angles x wavelengths <= " + std::to_string(kMaxObservationSamples));
}

namespace {

// "hour_angles": a count (from hour_angle_min_h to hour_angle_max_h), the --hour-angles text or a
// list of hours; the last two state the range themselves, so they exclude the range keys.
void hour_angles_from_json(Target& t, const nlohmann::json& value, const nlohmann::json& object, const std::string& field) {
  if (value.is_number()) {
    t.hour_angles = static_cast<int>(integer_from_json(value, field, 1, kMaxHourAngles));
    return;
  }
  if (!value.is_string() && !value.is_array()) throw InputError(field, "must be a count, a text or a list", kHourAnglesAccepted);
  if (object.contains("hour_angle_min_h") || object.contains("hour_angle_max_h"))
    throw InputError(field, "as a text or list states the range, which excludes hour_angle_min_h and hour_angle_max_h",
                     "a count with hour_angle_min_h and hour_angle_max_h, or the text or list alone");
  if (value.is_string()) return t.set_hour_angles_from_text(value.get<std::string>(), field);
  std::vector<double> hours;
  for (const auto& item : value) hours.push_back(real_from_json(item, field, kHourAnglesAccepted));
  t.set_hour_angles_from_list(hours, field);
}

}  // namespace

void Target::set_from_json(const nlohmann::json& object, const std::string& prefix) {
  // The object itself is named by the prefix without its dot ("target." -> "target").
  const std::string whole = prefix.ends_with('.') ? prefix.substr(0, prefix.size() - 1) : prefix;
  if (!object.is_object())
    throw InputError(whole.empty() ? "target" : whole, "must be a JSON object", fields::keys(field_table()));
  for (const auto& [key, v] : object.items()) {
    const std::string f = prefix + key;
    if (key == "hour_angles") {
      hour_angles_from_json(*this, v, object, f);
      continue;
    }
    const Field<Target>* entry = fields::find(field_table(), key);
    if (!entry) throw InputError(f, "unknown target key", fields::keys(field_table()));
    if (!fields::read(*entry, *this, v, f)) model = model_from_json(v, f);  // "model"
    right_ascension_given = right_ascension_given || key == "right_ascension_h";
    declination_given = declination_given || key == "declination_deg";
  }
  // A disk model without its diameter took the default 2 mas silently (issue #21).
  const bool disk = model == TargetModel::uniform_disk || model == TargetModel::limb_darkened_disk;
  if (disk && object.contains("model") && !object.contains("diameter_mas"))
    throw InputError(prefix + "diameter_mas", std::string("is missing for the model ") + to_string(model),
                     "the disk's diameter in mas, (0, 10000]");
}

void Target::set_hour_angles_from_text(const std::string& text, const std::string& field) {
  const std::string accepted = "MIN:MAX[:N] or one hour angle, hours in [-12, 12]";
  const std::vector<std::string> parts = split(text, ':');
  if (text.empty() || parts.size() > 3) throw InputError(field, "cannot read '" + text + "'", accepted);
  const double first = parse_real(parts[0], field, accepted);
  const double last = parts.size() > 1 ? parse_real(parts[1], field, accepted) : first;
  int count = parts.size() == 1 ? 1 : 5;
  if (parts.size() == 3) {
    const double n = parse_real(parts[2], field, accepted);
    if (!(n >= 1 && n <= kMaxHourAngles) || n != std::floor(n)) throw InputError(field, "N must be an integer in [1, 1000]", accepted);
    count = static_cast<int>(n);
  }
  hour_angle_min_h = first;
  hour_angle_max_h = last;
  hour_angles = count;
}

void Target::set_hour_angles_from_list(const std::vector<double>& hours, const std::string& field) {
  if (hours.empty() || hours.size() > static_cast<std::size_t>(kMaxHourAngles))
    throw InputError(field, "has " + std::to_string(hours.size()) + " hour angles", kHourAnglesAccepted);
  const double step_h = hours.size() > 1 ? (hours.back() - hours.front()) / static_cast<double>(hours.size() - 1) : 0;
  for (std::size_t k = 0; k < hours.size(); ++k) {
    if (!std::isfinite(hours[k])) throw InputError(field, "holds " + number_text(hours[k]), kHourAnglesAccepted);
    if (k > 0 && !(hours[k] > hours[k - 1]))
      throw InputError(field, "is not ascending at " + number_text(hours[k]) + " h", kHourAnglesAccepted);
    if (std::abs(hours[k] - (hours.front() + static_cast<double>(k) * step_h)) > kHourAngleTolerance_h)
      throw InputError(field, "is not evenly spaced at " + number_text(hours[k]) + " h", kHourAnglesAccepted);
  }
  hour_angle_min_h = hours.front();
  hour_angle_max_h = hours.back();
  hour_angles = static_cast<int>(hours.size());
}

void Target::require_coordinates(const std::string& field, const std::string& accepted) const {
  if (right_ascension_given && declination_given) return;
  throw InputError(field,
                   std::string("needs the target's ") +
                       (right_ascension_given ? "declination" : declination_given ? "right ascension" : "coordinates"),
                   accepted);
}

nlohmann::json Target::to_json() const {
  nlohmann::json j = fields::write(field_table(), *this);
  j["model"] = to_string(model);
  return j;
}

void Target::set_model_from_text(const std::string& text, const std::string& field) {
  const std::vector<std::string> parts = split(text, ':');
  const std::size_t count = parts.size() - 1;  // the numbers after the form's name
  const ModelForm* form = nullptr;
  for (const ModelForm& f : kModelForms)
    if (parts.front() == f.name && count >= f.min_numbers && count <= f.max_numbers) form = &f;
  if (!form) throw InputError(field, "'" + text + "' is not a target model", kModelFormsText);
  // Every number is read before any field changes: a bad one leaves the target as it was.
  std::vector<double> n;
  for (std::size_t i = 1; i < parts.size(); ++i) n.push_back(parse_real(parts[i], field, kModelFormsText));
  model = form->model;
  if (model == TargetModel::uniform_disk || model == TargetModel::limb_darkened_disk) diameter_mas = n[0];
  if (model == TargetModel::limb_darkened_disk) limb_darkening = n[1];
  if (model != TargetModel::binary) return;
  separation_mas = n[0];
  position_angle_deg = n[1];
  flux_ratio = n[2];
  if (count > 3) diameter_mas = n[3];
  if (count > 4) secondary_diameter_mas = n[4];
}

// Binary: V = (V1 + f V2 exp(-2 pi i (u dx + v dy) / lambda)) / (1 + f), the secondary at
// dx = rho sin(PA) east, dy = rho cos(PA) north of the primary, both uniform disks.
std::complex<double> Target::visibility(double u_m, double v_m, double wavelength_um) const {
  const double wavelength_m = wavelength_um * 1e-6;
  const double baseline_m = std::hypot(u_m, v_m);
  const auto disk = [&](double diameter, double alpha) {
    return power_law_disk(disk_argument(diameter, baseline_m, wavelength_m), alpha);
  };
  switch (model) {
    case TargetModel::point: return 1.0;
    case TargetModel::uniform_disk: return disk(diameter_mas, 0.0);
    case TargetModel::limb_darkened_disk: return disk(diameter_mas, limb_darkening);
    case TargetModel::binary: break;
  }
  const double pa = position_angle_deg * sky::kRadiansPerDegree;
  const double dx = separation_mas * kRadiansPerMas * std::sin(pa), dy = separation_mas * kRadiansPerMas * std::cos(pa);
  const double phase = -2.0 * std::numbers::pi * (u_m * dx + v_m * dy) / wavelength_m;
  const std::complex<double> secondary = flux_ratio * disk(secondary_diameter_mas, 0.0) * std::polar(1.0, phase);
  return (disk(diameter_mas, 0.0) + secondary) / (1.0 + flux_ratio);
}

std::vector<double> Target::hour_angle_grid_h() const {
  if (hour_angles <= 1) return {hour_angle_min_h};
  std::vector<double> grid;
  const double step_h = (hour_angle_max_h - hour_angle_min_h) / (hour_angles - 1);
  for (int i = 0; i < hour_angles - 1; ++i) grid.push_back(hour_angle_min_h + i * step_h);
  grid.push_back(hour_angle_max_h);  // exactly, not min + (n-1) step rounded
  return grid;
}

std::vector<double> observable_hour_angles(const Array& array, const Target& target) {
  std::vector<double> observable;
  for (double h : target.hour_angle_grid_h())
    if (elevation_deg(array, h, target.declination_deg) >= target.min_elevation_deg) observable.push_back(h);
  if (!observable.empty()) return observable;
  std::ostringstream problem;
  problem << "the target (dec " << target.declination_deg << " deg) is below " << target.min_elevation_deg
          << " deg elevation at " << array.name << " for every hour angle in [" << target.hour_angle_min_h << ", "
          << target.hour_angle_max_h << "] h";
  throw InputError("target.hour_angle", problem.str(),
                   "a declination and hour-angle range where it rises above min_elevation_deg");
}

}  // namespace pupilxt
