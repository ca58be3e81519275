// Arrays of the sky module: the arrays/ catalogue, an array document read and checked, the
// geocentric frame of OIFITS, and the projection of a ground baseline on the sky.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "pupilxt/io.hpp"
#include "pupilxt/resources.hpp"
#include "pupilxt/sky.hpp"
#include "rules.hpp"

namespace pupilxt {

namespace {

using sky::kRadiansPerDegree;
using sky::kRadiansPerHour;

// A light path inside an array is metres to hundreds of metres; a kilometre is a typing error.
constexpr double kMaxLightPath_m = 1e3;
constexpr std::size_t kMaxPops = 16;
constexpr std::size_t kMaxStations = 64;
// Beyond a thousand kilometres a "station" is a typing error, not a ground baseline.
constexpr double kMaxOffset_m = 1e6;

// Every field of an array and of a station, once. Altitude: from below sea level (-1 km) to above
// any site (10 km); a station beyond a thousand kilometres is a typing error, not a ground baseline.
constexpr Field<Array> kArrayFields[] = {
    {"key", &Array::key, {}, "catalogue key (the file name without .json); may be left out"},
    {"name", &Array::name, {}, "the array's name, e.g. CHARA Array", "", false, nullptr, nullptr, true},
    {"reference", &Array::reference, {}, "where the coordinates come from; may be left out"},
    {"latitude_deg", &Array::latitude_deg, {.lo = -90, .hi = 90, .unit = "deg"}, "geodetic latitude, north positive", "", false, nullptr, nullptr, true},
    {"longitude_deg", &Array::longitude_deg, {.lo = -180, .hi = 180, .unit = "deg"}, "longitude, east positive", "", false, nullptr, nullptr, true},
    {"altitude_m", &Array::altitude_m, {.lo = -1e3, .hi = 1e4, .unit = "m"}, "altitude above the WGS84 ellipsoid", "", false, nullptr, nullptr, true},
    {"telescope_diameter_m", &Array::telescope_diameter_m, {.lo = 0, .hi = 100, .lo_open = true, .unit = "m"},
     "the telescopes' diameter", "", false, nullptr, nullptr, true},
    {"light_path_beam_diameter_m", &Array::light_path_beam_diameter_m, {.lo = 0, .hi = 10, .unit = "m"},
     "the beam's diameter from the telescopes through the delay lines (0: not given, no per-telescope propagation)"},
    {"default_telescopes", {}, {}, "the stations used when none are named (2 or more)",
     R"({"type": "array", "minItems": 2, "items": {"type": "string"}})", false, nullptr, nullptr, true},
    {"stations", {}, {}, "the stations (2 to 64)",
     R"({"type": "array", "minItems": 2, "maxItems": 64, "items": {"$ref": "#/$defs/station"}})", false, nullptr, nullptr,
     true},
};
constexpr Field<Station> kStationFields[] = {
    {"name", &Station::name, {}, "the station's name, e.g. S1", "", false, nullptr, nullptr, true},
    {"east_m", &Station::east_m, {.lo = -kMaxOffset_m, .hi = kMaxOffset_m, .unit = "m"}, "east of the reference point", "", false, nullptr, nullptr, true},
    {"north_m", &Station::north_m, {.lo = -kMaxOffset_m, .hi = kMaxOffset_m, .unit = "m"}, "north of the reference point", "", false, nullptr, nullptr, true},
    {"up_m", &Station::up_m, {.lo = -kMaxOffset_m, .hi = kMaxOffset_m, .unit = "m"}, "above the reference point", "", false, nullptr, nullptr, true},
    {"delay_line_fixed_offset_m", {}, {.lo = -kMaxLightPath_m, .hi = kMaxLightPath_m, .unit = "m"},
     "the fixed light path from the station to the lab (ASPRO2 delayLineFixedOffset); may be left out",
     R"({"type": "number", "minimum": -1000, "maximum": 1000})"},
    {"pop_optical_length_m", {}, {.lo = -kMaxLightPath_m, .hi = kMaxLightPath_m, .unit = "m"},
     "the optical length through each PoP (1 to 16); may be left out",
     R"({"type": "array", "minItems": 1, "maxItems": 16, "items": {"type": "number", "minimum": -1000, "maximum": 1000}})"},
    {"default_pop", {}, {.lo = 1, .hi = 16}, "the PoP in use, 1-based (telescopes.chara DEFPOP); may be left out",
     R"({"type": "integer", "minimum": 1, "maximum": 16})"},
    {"delay_line_max_throw_m", {}, {.lo = 0, .hi = kMaxLightPath_m, .lo_open = true, .unit = "m"},
     "the delay line's optical range, from 0 to this (ASPRO2 maximumThrow); may be left out",
     R"({"type": "number", "exclusiveMinimum": 0, "maximum": 1000})"},
};

const Range& light_path_range() { return kStationFields[4].range; }

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

double light_path_from_json(const nlohmann::json& value, const std::string& field) {
  const double metres = real_from_json(value, field, light_path_range().text());
  light_path_range().check(field, metres);
  return metres;
}

std::vector<double> pops_from_json(const nlohmann::json& value, const std::string& field) {
  if (!value.is_array() || value.empty() || value.size() > kMaxPops)
    throw InputError(field, "must be a list of 1 to 16 optical lengths", "[PoP1_m, PoP2_m, ...], each " + light_path_range().text());
  std::vector<double> lengths;
  for (std::size_t k = 0; k < value.size(); ++k) lengths.push_back(light_path_from_json(value[k], field + "[" + std::to_string(k) + "]"));
  return lengths;
}

int pop_from_json(const nlohmann::json& value, const std::string& field) {
  const Range& range = kStationFields[6].range;
  if (!value.is_number_integer()) throw InputError(field, "must be an integer", range.text());
  const int pop = value.get<int>();
  range.check(field, pop);
  return pop;
}

double max_throw_from_json(const nlohmann::json& value, const std::string& field) {
  const Range& range = kStationFields[7].range;
  const double metres = real_from_json(value, field, range.text());
  range.check(field, metres);
  return metres;
}

Station station_from_json(const nlohmann::json& value, const std::string& field) {
  const std::string keys = fields::keys<Station>(kStationFields);
  if (!value.is_object()) throw InputError(field, "must be a JSON object", "a station with " + keys);
  Station station;
  for (const auto& [key, v] : value.items()) {
    const Field<Station>* f = fields::find<Station>(kStationFields, key);
    if (!f) throw InputError(field + "." + key, "unknown station key", keys);
    if (fields::read(*f, station, v, field + "." + key)) continue;
    if (key == "delay_line_fixed_offset_m") station.delay_line_fixed_offset_m = light_path_from_json(v, field + "." + key);
    else if (key == "pop_optical_length_m") station.pop_optical_length_m = pops_from_json(v, field + "." + key);
    else if (key == "default_pop") station.default_pop = pop_from_json(v, field + "." + key);
    else station.delay_line_max_throw_m = max_throw_from_json(v, field + "." + key);
  }
  fields::check_required<Station>(kStationFields, value, field);
  return station;
}

std::vector<Station> stations_from_json(const nlohmann::json& value, const std::string& field) {
  if (!value.is_array()) throw InputError(field, "must be a list of stations", "[{\"name\": \"S1\", \"east_m\": 0, ...}, ...]");
  std::vector<Station> stations;
  for (std::size_t i = 0; i < value.size(); ++i)
    stations.push_back(station_from_json(value[i], field + "[" + std::to_string(i) + "]"));
  return stations;
}

std::vector<std::string> names_from_json(const nlohmann::json& value, const std::string& field) {
  if (!value.is_array()) throw InputError(field, "must be a list of station names", "[\"S1\", \"S2\", ...]");
  std::vector<std::string> names;
  for (const auto& item : value) names.push_back(sky::text_from_json(item, field));
  return names;
}

void read_array_key(Array& array, const std::string& key, const nlohmann::json& v, const std::string& field) {
  const std::string f = field + "." + key;
  const Field<Array>* entry = fields::find<Array>(kArrayFields, key);
  if (!entry) throw InputError(f, "unknown array key", fields::keys<Array>(kArrayFields));
  if (fields::read(*entry, array, v, f)) return;
  if (key == "stations") array.stations = stations_from_json(v, f);
  else array.default_telescopes = names_from_json(v, f);
}

void validate_stations(const std::vector<Station>& stations, const std::string& field) {
  if (stations.size() < 2 || stations.size() > kMaxStations)
    throw InputError(field, "has " + std::to_string(stations.size()) + " stations", "2 to 64 stations");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < stations.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (stations[i].name.empty()) throw InputError(f + ".name", "is empty", "a station name such as S1");
    if (!seen.insert(stations[i].name).second)
      throw InputError(f + ".name", "'" + stations[i].name + "' names two stations", "each station name once");
    fields::check<Station>(kStationFields, stations[i], f + ".");
    if (stations[i].default_pop && *stations[i].default_pop > static_cast<int>(std::max<std::size_t>(1, stations[i].pop_optical_length_m.size())))
      throw InputError(f + ".default_pop", std::to_string(*stations[i].default_pop) + " is not one of its PoPs",
                       "1 to the number of pop_optical_length_m entries");
    // Two telescopes at one place give a baseline of length 0 (issue #21: it was accepted).
    for (std::size_t j = 0; j < i; ++j)
      if (stations[j].east_m == stations[i].east_m && stations[j].north_m == stations[i].north_m &&
          stations[j].up_m == stations[i].up_m)
        throw InputError(f, "is at the same place as " + field + "[" + std::to_string(j) + "]",
                         "each station at its own position");
  }
}

void validate_array(const Array& array, const std::string& field) {
  fields::check<Array>(kArrayFields, array, field + ".");
  if (array.name.empty()) throw InputError(field + ".name", "is empty", "the array's name");
  validate_stations(array.stations, field + ".stations");
  const std::string defaults = field + ".default_telescopes";
  if (array.default_telescopes.size() < 2) throw InputError(defaults, "names fewer than 2 stations", "2 or more of its stations");
  array.telescopes(array.default_telescopes, defaults);  // each an existing station, once
}

// A baseline in the local horizon frame (east, north, up) rotated into the local equatorial frame
// (X towards the meridian on the equator, Y east, Z towards the pole): Thompson, Moran & Swenson
// section 4.1, with the baseline's elevation and azimuth written out as its components.
struct Equatorial {
  double x, y, z;
};
Equatorial to_equatorial(double east, double north, double up, double latitude_deg) {
  const double phi = latitude_deg * kRadiansPerDegree;
  return {-std::sin(phi) * north + std::cos(phi) * up, east, std::cos(phi) * north + std::sin(phi) * up};
}

}  // namespace

int Array::station_index(const std::string& station, const std::string& field) const {
  for (std::size_t i = 0; i < stations.size(); ++i)
    if (stations[i].name == station) return static_cast<int>(i);
  std::vector<std::string> names;
  for (const auto& s : stations) names.push_back(s.name);
  throw InputError(field, "no station '" + station + "' at " + name, "one of " + joined(names));
}

std::vector<int> Array::telescopes(const std::vector<std::string>& names, const std::string& field) const {
  const std::vector<std::string>& chosen = names.empty() ? default_telescopes : names;
  std::vector<int> indices;
  for (const auto& station : chosen) {
    const int index = station_index(station, field);
    if (std::find(indices.begin(), indices.end(), index) != indices.end())
      throw InputError(field, "station '" + station + "' is named twice", "each station once");
    indices.push_back(index);
  }
  return indices;
}

Table<Station> Station::field_table() { return kStationFields; }
Table<Array> Array::field_table() { return kArrayFields; }

Array Array::from_json(const nlohmann::json& document, const std::string& field) {
  if (!document.is_object()) throw InputError(field, "must be a JSON object", "an array with " + fields::keys<Array>(kArrayFields));
  Array array;
  for (const auto& [key, v] : document.items()) read_array_key(array, key, v, field);
  fields::check_required<Array>(kArrayFields, document, field);
  validate_array(array, field);
  return array;
}

nlohmann::json Array::to_json() const {
  nlohmann::json stations_json = nlohmann::json::array();
  for (const auto& s : stations) {
    nlohmann::json station = fields::write<Station>(kStationFields, s);
    if (s.delay_line_fixed_offset_m) station["delay_line_fixed_offset_m"] = *s.delay_line_fixed_offset_m;
    if (!s.pop_optical_length_m.empty()) station["pop_optical_length_m"] = s.pop_optical_length_m;
    if (s.default_pop) station["default_pop"] = *s.default_pop;
    if (s.delay_line_max_throw_m) station["delay_line_max_throw_m"] = *s.delay_line_max_throw_m;
    stations_json.push_back(station);
  }
  nlohmann::json j = fields::write<Array>(kArrayFields, *this);
  j["default_telescopes"] = default_telescopes;
  j["stations"] = stations_json;
  // A user file has no catalogue key; writing "" would read back as a key.
  if (key.empty()) j.erase("key");
  return j;
}

std::filesystem::path arrays_directory() { return resources::directory("arrays", "PUPILXT_ARRAYS"); }

std::vector<std::string> array_keys() {
  const auto directory = arrays_directory();
  std::error_code ignored;
  if (!std::filesystem::is_directory(directory, ignored))
    throw InputError("PUPILXT_ARRAYS", directory.string() + " is not a folder", "set PUPILXT_ARRAYS to the arrays/ folder");
  std::vector<std::string> keys;
  for (const auto& item : std::filesystem::directory_iterator(directory))
    if (item.path().extension() == ".json") keys.push_back(item.path().stem().string());
  std::sort(keys.begin(), keys.end());
  return keys;
}

namespace {
// A path is what the user named: "a/b" or "x.json" never resolves inside the catalogue folder.
bool names_a_path(const std::string& argument) {
  return argument.find('/') != std::string::npos || argument.ends_with(".json");
}
}  // namespace

std::filesystem::path array_file(const std::string& argument) {
  if (argument.empty()) return {};
  return names_a_path(argument) ? std::filesystem::path(argument) : arrays_directory() / (argument + ".json");
}

Array resolve_array(const std::string& argument, const std::string& field) {
  std::error_code ignored;
  if (names_a_path(argument)) {
    if (!std::filesystem::is_regular_file(argument, ignored))
      throw InputError(field, "'" + argument + "' is not a file", "an existing array JSON file, or a catalogue key");
    return Array::from_json(read_json_file(argument), argument);
  }
  const auto keys = array_keys();
  if (!std::binary_search(keys.begin(), keys.end(), argument))
    throw InputError(field, "'" + argument + "' is not a catalogue array", "a path to a JSON file, or one of " + joined(keys));
  const auto file = array_file(argument);
  Array array = Array::from_json(read_json_file(file), file.string());
  array.key = argument;
  return array;
}

// WGS84 geodetic to Earth-centred Earth-fixed coordinates (e.g. Hofmann-Wellenhof et al., GNSS, eq. 2.19).
std::vector<double> geocentric_position(const Array& array) {
  constexpr double kSemiMajorAxis_m = 6378137.0;
  constexpr double kFlattening = 1.0 / 298.257223563;
  constexpr double kEccentricitySquared = kFlattening * (2.0 - kFlattening);
  const double lat = array.latitude_deg * kRadiansPerDegree;
  const double lon = array.longitude_deg * kRadiansPerDegree;
  // The radius of curvature in the prime vertical.
  const double n_m = kSemiMajorAxis_m / std::sqrt(1.0 - kEccentricitySquared * std::sin(lat) * std::sin(lat));
  const double h_m = array.altitude_m;
  return {(n_m + h_m) * std::cos(lat) * std::cos(lon), (n_m + h_m) * std::cos(lat) * std::sin(lon),
          (n_m * (1.0 - kEccentricitySquared) + h_m) * std::sin(lat)};
}

// The station's east, north and up unit vectors written in ECEF axes, weighted by its offsets.
std::vector<double> geocentric_offset(const Array& array, const Station& station) {
  const double lat = array.latitude_deg * kRadiansPerDegree;
  const double lon = array.longitude_deg * kRadiansPerDegree;
  const double e = station.east_m, n = station.north_m, u = station.up_m;
  return {-std::sin(lon) * e - std::sin(lat) * std::cos(lon) * n + std::cos(lat) * std::cos(lon) * u,
          std::cos(lon) * e - std::sin(lat) * std::sin(lon) * n + std::cos(lat) * std::sin(lon) * u,
          std::cos(lat) * n + std::sin(lat) * u};
}

double ProjectedBaseline::length_m() const { return std::hypot(u_m, v_m); }

// Thompson, Moran & Swenson, Interferometry and Synthesis in Radio Astronomy, eq. 4.1: (u, v, w)
// from the equatorial baseline (X, Y, Z) at hour angle H and declination dec; w points to the source.
ProjectedBaseline project(const Array& array, const Station& a, const Station& b, double hour_angle_h,
                          double declination_deg) {
  const Equatorial q = to_equatorial(b.east_m - a.east_m, b.north_m - a.north_m, b.up_m - a.up_m, array.latitude_deg);
  const double h = hour_angle_h * kRadiansPerHour;
  const double dec = declination_deg * kRadiansPerDegree;
  return {std::sin(h) * q.x + std::cos(h) * q.y,
          -std::sin(dec) * std::cos(h) * q.x + std::sin(dec) * std::sin(h) * q.y + std::cos(dec) * q.z,
          std::cos(dec) * std::cos(h) * q.x - std::cos(dec) * std::sin(h) * q.y + std::sin(dec) * q.z};
}

// sin(el) = sin(phi) sin(dec) + cos(phi) cos(dec) cos(H) (spherical astronomy, e.g. Smart ch. II).
double elevation_deg(const Array& array, double hour_angle_h, double declination_deg) {
  const double phi = array.latitude_deg * kRadiansPerDegree;
  const double dec = declination_deg * kRadiansPerDegree;
  const double h = hour_angle_h * kRadiansPerHour;
  const double sine = std::sin(phi) * std::sin(dec) + std::cos(phi) * std::cos(dec) * std::cos(h);
  // Rounding can take the sine a hair beyond 1 at the zenith.
  return std::asin(std::clamp(sine, -1.0, 1.0)) / kRadiansPerDegree;
}

}  // namespace pupilxt

namespace pupilxt {

DelaySolution delay_solution(const Array& array, const std::vector<int>& telescopes, double hour_angle_h,
                             double declination_deg, const std::vector<int>& pops) {
  DelaySolution d;
  const Station& first = array.stations.at(static_cast<std::size_t>(telescopes.at(0)));
  // C must satisfy 0 <= C + w_k - fixed_k <= max_k for every k: C in [lo, hi].
  double lo = -kInfinity, hi = kInfinity;
  for (std::size_t k = 0; k < telescopes.size(); ++k) {
    const Station& s = array.stations.at(static_cast<std::size_t>(telescopes[k]));
    const int pop = !pops.empty() ? pops.at(k) : s.default_pop.value_or(s.pop_optical_length_m.empty() ? 0 : 1);
    const double through_pop = pop > 0 && static_cast<std::size_t>(pop) <= s.pop_optical_length_m.size()
                                   ? s.pop_optical_length_m[static_cast<std::size_t>(pop - 1)] : 0.0;
    d.pop.push_back(pop);
    d.w_m.push_back(project(array, first, s, hour_angle_h, declination_deg).w_m);
    d.fixed_m.push_back(s.delay_line_fixed_offset_m.value_or(0.0) + through_pop);
    lo = std::max(lo, d.fixed_m[k] - d.w_m[k]);
    if (s.delay_line_max_throw_m) hi = std::min(hi, d.fixed_m[k] - d.w_m[k] + *s.delay_line_max_throw_m);
  }
  const double c = std::isfinite(hi) ? 0.5 * (lo + hi) : lo;
  d.slack_m = hi - lo;
  for (std::size_t k = 0; k < telescopes.size(); ++k) {
    const Station& s = array.stations[static_cast<std::size_t>(telescopes[k])];
    d.throw_m.push_back(c + d.w_m[k] - d.fixed_m[k]);
    // A micrometre of rounding at either end is inside.
    const bool inside = d.throw_m[k] >= -1e-6 && (!s.delay_line_max_throw_m || d.throw_m[k] <= *s.delay_line_max_throw_m + 1e-6);
    d.within.push_back(inside);
    d.in_range = d.in_range && inside;
  }
  return d;
}

std::vector<int> best_pops(const Array& array, const std::vector<int>& telescopes, const std::vector<double>& hour_angles_h,
                           double declination_deg) {
  std::vector<int> counts, pops;
  for (int t : telescopes) {
    const int n = static_cast<int>(array.stations.at(static_cast<std::size_t>(t)).pop_optical_length_m.size());
    counts.push_back(n);
    pops.push_back(n > 0 ? 1 : 0);
  }
  std::vector<int> best = pops;
  int best_inside = -1;
  double best_slack = -kInfinity;
  for (;;) {
    int inside = 0;
    double slack = kInfinity;
    for (double h : hour_angles_h) {
      const DelaySolution d = delay_solution(array, telescopes, h, declination_deg, pops);
      inside += d.in_range ? 1 : 0;
      slack = std::min(slack, d.slack_m);
    }
    if (inside > best_inside || (inside == best_inside && slack > best_slack)) best = pops, best_inside = inside, best_slack = slack;
    // The next combination (odometer over the stations that have PoPs).
    std::size_t k = 0;
    while (k < pops.size() && (counts[k] == 0 || pops[k] == counts[k])) {
      if (counts[k] > 0) pops[k] = 1;
      ++k;
    }
    if (k == pops.size()) return best;
    ++pops[k];
  }
}

}  // namespace pupilxt
