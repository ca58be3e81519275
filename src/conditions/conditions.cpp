#include "pupilxt/conditions.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>

#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {

constexpr double kReferenceWavelengthUm = 0.5;  // seeing is quoted at 0.5 µm
constexpr double kArcsecInRadians = std::numbers::pi / (180.0 * 3600.0);

bool seeing_from_fwhm(const PhysicalConditions& c) { return !(c.r0_at_500nm_m > 0); }

// Every field of the physical conditions and of a path leg, once (keys: snake case, units in them).
constexpr Field<PhysicalConditions> kPhysicalFields[] = {
    {"telescope_diameter_m", &PhysicalConditions::telescope_diameter_m, {.lo = 1e-3, .hi = 100, .unit = "m"},
     "D, the telescope (beam) diameter on the sky", "", false, "--telescope-diameter"},
    {"seeing_fwhm_arcsec", &PhysicalConditions::seeing_fwhm_arcsec, {.lo = 0.05, .hi = 10, .unit = "arcsec"},
     "seeing FWHM at 0.5 um at zenith (used when r0_at_500nm_m is 0)", "", false, "--seeing", &seeing_from_fwhm},
    {"r0_at_500nm_m", &PhysicalConditions::r0_at_500nm_m,
     {.lo = 1e-3, .hi = 10, .unit = "m", .special = 0, .special_text = "from the seeing"},
     "Fried parameter at 0.5 um at zenith (> 0: wins over the seeing)", "", false, "--r0"},
    {"seeing_factor", &PhysicalConditions::seeing_factor, {.lo = 0.5, .hi = 1.5},
     "FWHM = factor lambda / r0 (0.98 for Kolmogorov turbulence; the paper's MROI numbers use 1.0)"},
    {"wavelength_um", &PhysicalConditions::wavelength_um, {.lo = 0.3, .hi = 30, .unit = "um"}, "wavelength", "", false,
     "--wavelength"},
    {"zenith_angle_deg", &PhysicalConditions::zenith_angle_deg, {.lo = 0, .hi = 80, .unit = "deg"}, "zenith angle", "", false,
     "--zenith-angle"},
    {"legs", {}, {}, "the stretches of the beams' paths, each at one beam diameter",
     R"({"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/path_leg"}})", false, ""},
};
constexpr Field<PathLeg> kLegFields[] = {
    {"beam_diameter_m", &PathLeg::beam_diameter_m, {.lo = 1e-4, .hi = 10, .unit = "m"}, "the beam diameter on this leg"},
    {"length_per_beam_m", &PathLeg::length_per_beam_m, {.lo = 0, .hi = 1e5, .unit = "m"},
     "each beam's length on this leg (one entry: all beams alike)"},
};

// A JSON object read through `table`: every key must be one of its plain fields.
template <class Owner>
Owner read_object(Table<Owner> table, const nlohmann::json& document, const std::string& field, Owner owner) {
  if (!document.is_object()) throw InputError(field, "is not a JSON object", "an object with keys " + fields::keys(table));
  for (const auto& [key, value] : document.items()) {
    const Field<Owner>* f = fields::find(table, key);
    if (!f) throw InputError(field + "." + key, "is not a known key", fields::keys(table));
    fields::read(*f, owner, value, field + "." + key);
  }
  return owner;
}

double leg_length(const PathLeg& leg, int beam) {
  return leg.length_per_beam_m.size() == 1 ? leg.length_per_beam_m.front() : leg.length_per_beam_m.at(beam);
}

}  // namespace

PhysicalConditions PhysicalConditions::mroi_worst_case() {
  PhysicalConditions c;
  c.wavelength_um = 2.4;
  c.zenith_angle_deg = 60;
  c.legs = {{0.095, {560.8, 260.3}}, {0.013, {14.19}}};
  return c;
}

int PhysicalConditions::beam_count() const {
  std::size_t count = 1;
  for (const auto& leg : legs) count = std::max(count, leg.length_per_beam_m.size());
  return static_cast<int>(count);
}

Table<PhysicalConditions> PhysicalConditions::field_table() { return kPhysicalFields; }
Table<PathLeg> PathLeg::field_table() { return kLegFields; }

void PhysicalConditions::validate() const {
  fields::check(field_table(), *this, "");
  if (legs.empty()) throw InputError("legs", "is empty", "at least one path leg with a beam diameter and lengths");
  const std::size_t beams = static_cast<std::size_t>(beam_count());
  for (std::size_t k = 0; k < legs.size(); ++k) {
    const std::string field = "legs[" + std::to_string(k) + "].";
    fields::check(PathLeg::field_table(), legs[k], field);
    const auto& lengths = legs[k].length_per_beam_m;
    if (lengths.size() != 1 && lengths.size() != beams)
      throw InputError(field + "length_per_beam_m", "has " + std::to_string(lengths.size()) + " entries",
                       "1 (all beams alike) or " + std::to_string(beams) + " (one per beam)");
  }
}

double fried_parameter_m(const PhysicalConditions& conditions) {
  const double r0_reference = conditions.r0_at_500nm_m > 0
                                  ? conditions.r0_at_500nm_m
                                  : conditions.seeing_factor * kReferenceWavelengthUm * 1e-6 /
                                        (conditions.seeing_fwhm_arcsec * kArcsecInRadians);
  const double cos_zenith = std::cos(conditions.zenith_angle_deg * std::numbers::pi / 180.0);
  return r0_reference * std::pow(conditions.wavelength_um / kReferenceWavelengthUm, 6.0 / 5.0) *
         std::pow(cos_zenith, 3.0 / 5.0);
}

double propagation_delta(double wavelength_um, double length_m, double beam_diameter_m) {
  return 4.0 * wavelength_um * 1e-6 * length_m / (std::numbers::pi * beam_diameter_m * beam_diameter_m);
}

ConditionsResult run(const PhysicalConditions& options, const Control&) {
  options.validate();
  return {options, to_dimensionless(options)};
}

DimensionlessConditions to_dimensionless(const PhysicalConditions& conditions) {
  conditions.validate();
  DimensionlessConditions result;
  result.r0_m = fried_parameter_m(conditions);
  result.alpha = conditions.telescope_diameter_m / result.r0_m;
  const int beams = conditions.beam_count();
  result.deltas.assign(beams, 0.0);
  for (const auto& leg : conditions.legs) {
    std::vector<double> per_beam;
    for (int beam = 0; beam < beams; ++beam)
      per_beam.push_back(propagation_delta(conditions.wavelength_um, leg_length(leg, beam), leg.beam_diameter_m));
    for (int beam = 0; beam < beams; ++beam) result.deltas[beam] += per_beam[beam];
    result.delta_per_leg.push_back(per_beam);
  }
  const auto [smallest, largest] = std::minmax_element(result.deltas.begin(), result.deltas.end());
  result.smallest_delta = *smallest;
  result.largest_delta = *largest;
  // gamma is the ratio of the beams' deltas, not of their path lengths (the paper, section 4.1).
  // A beam with no propagation and another with some: the ratio is infinite, not 1 (issue #21).
  if (*smallest > 0) result.gamma = *largest / *smallest;
  else result.gamma = *largest > 0 ? std::numeric_limits<double>::infinity() : 1.0;
  return result;
}

nlohmann::json to_json(const DimensionlessConditions& conditions) {
  return {{"alpha", conditions.alpha},     {"r0_m", conditions.r0_m},
          {"deltas", conditions.deltas},   {"delta_per_leg", conditions.delta_per_leg},
          {"gamma", real_to_json(conditions.gamma)}, {"smallest_delta", conditions.smallest_delta},
          {"largest_delta", conditions.largest_delta}};
}

nlohmann::json to_json(const PhysicalConditions& c) {
  nlohmann::json j = fields::write(PhysicalConditions::field_table(), c);
  j["legs"] = nlohmann::json::array();
  for (const auto& leg : c.legs) j["legs"].push_back(fields::write(PathLeg::field_table(), leg));
  return j;
}

nlohmann::json conditions_document(const PhysicalConditions& physical, const DimensionlessConditions& result) {
  nlohmann::json document = document_head("conditions", to_json(physical));
  document["dimensionless"] = to_json(result);
  return document;
}

std::string brief_report(const PhysicalConditions& physical, const DimensionlessConditions& result) {
  std::ostringstream text;
  text << std::setprecision(4);
  text << "r0 at " << physical.wavelength_um << " um, " << physical.zenith_angle_deg << " deg from zenith: "
       << result.r0_m << " m\n"
       << "alpha = D/r0      " << result.alpha << "\n";
  for (std::size_t beam = 0; beam < result.deltas.size(); ++beam) {
    text << "delta beam " << beam + 1 << "      " << result.deltas[beam] << " =";
    for (std::size_t leg = 0; leg < result.delta_per_leg.size(); ++leg)
      text << (leg ? " + " : " ") << result.delta_per_leg[leg][beam];
    text << "  (per leg)\n";
  }
  text << "gamma             " << result.gamma << "  (largest delta / smallest delta)\n";
  return text.str();
}

PhysicalConditions physical_conditions_from_json(const nlohmann::json& document, const std::string& field) {
  PhysicalConditions conditions = read_object(PhysicalConditions::field_table(), document, field, PhysicalConditions{});
  if (document.contains("legs")) {
    const nlohmann::json& legs = document["legs"];
    if (!legs.is_array()) throw InputError(field + ".legs", "is not a list", "a list of path legs");
    for (std::size_t k = 0; k < legs.size(); ++k) {
      const std::string leg = field + ".legs[" + std::to_string(k) + "]";
      if (!legs[k].contains("beam_diameter_m") || !legs[k].contains("length_per_beam_m"))  // no default leg
        throw InputError(leg, "needs beam_diameter_m and length_per_beam_m", "{\"beam_diameter_m\": d, \"length_per_beam_m\": [z, ...]}");
      conditions.legs.push_back(read_object(PathLeg::field_table(), legs[k], leg, PathLeg{}));
    }
  }
  conditions.validate();
  return conditions;
}

}  // namespace pupilxt
