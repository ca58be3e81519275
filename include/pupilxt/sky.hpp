#pragma once
// The sky side of an observation: an interferometer's stations (the arrays/ catalogue), where a
// target is at each hour angle, the projected baselines (u, v) between stations, and a target's
// complex visibility on them (point source, uniform or power-law limb-darkened disk, binary).
// Units: metres on the ground (east, north, up), hours of hour angle, degrees of declination,
// milliarcseconds on the sky, micrometres of wavelength; radians only inside the formulas.
#include <complex>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/fields.hpp"

namespace pupilxt {

struct Station {
  std::string name;                        // e.g. "S1"
  double east_m = 0, north_m = 0, up_m = 0;  // from the array's reference point, local horizon frame
  // The light path from the station to the lab where the array's configuration gives it (CHARA:
  // ASPRO2's CHARA.xml): what assign's per-telescope propagation is made of (docs/assign.md).
  std::optional<double> delay_line_fixed_offset_m{};   // ASPRO2 delayLineFixedOffset
  std::vector<double> pop_optical_length_m{};          // [k]: the optical length through PoP k+1 (empty: not given)
  std::optional<int> default_pop{};                    // the PoP used (1-based; CHARA: telescopes.chara DEFPOP)
  std::optional<double> delay_line_max_throw_m{};      // the delay line's optical range [0, max] (ASPRO2 maximumThrow)
  static Table<Station> field_table();  // every field once: pupilxt/fields.hpp
};

struct Array {
  std::string key;                         // catalogue key (file name without .json), "" for a user file
  std::string name;                        // e.g. "CHARA Array"
  std::string reference;                   // where the coordinates come from
  double latitude_deg = 0;                 // geodetic, north positive
  double longitude_deg = 0;                // east positive
  double altitude_m = 0;                   // above the WGS84 ellipsoid
  double telescope_diameter_m = 1;
  // The beam's diameter from the telescope through the delay lines to the lab's beam reducer
  // (0: not given; then no per-telescope propagation).
  double light_path_beam_diameter_m = 0;
  std::vector<Station> stations;
  std::vector<std::string> default_telescopes;  // the stations used when none are named

  // Index of the station called `name`; InputError(field) listing the stations otherwise.
  int station_index(const std::string& name, const std::string& field) const;
  // The stations named (each once), or default_telescopes when `names` is empty.
  std::vector<int> telescopes(const std::vector<std::string>& names, const std::string& field) const;
  // Reads and validates one array document (keys as written by to_json); InputError(field.key).
  static Array from_json(const nlohmann::json& document, const std::string& field);
  nlohmann::json to_json() const;
  static Table<Array> field_table();  // every field once: pupilxt/fields.hpp
};

// Where the arrays/ catalogue lives: $PUPILXT_ARRAYS if set, else share/pupilxt/arrays found
// relative to the executable (resources.hpp).
std::filesystem::path arrays_directory();
// Every catalogue key, sorted.
std::vector<std::string> array_keys();
// An --array argument: a catalogue key ("chara", "mroi") or a path to a JSON file. InputError(field).
Array resolve_array(const std::string& argument, const std::string& field);
// The file an --array argument reads (a catalogue key's file, or the path); empty for "".
std::filesystem::path array_file(const std::string& argument);

// Geocentric (ITRF-like, WGS84) position of the array's reference point, metres, and a station's
// offset from it rotated into the same frame (OIFITS ARRAYX/Y/Z and STAXYZ).
std::vector<double> geocentric_position(const Array& array);
std::vector<double> geocentric_offset(const Array& array, const Station& station);

// The baseline from station a to station b (b - a) projected on the sky towards hour angle h and
// declination dec: u towards east, v towards north, metres (Thompson, Moran & Swenson, eq. 4.1).
struct ProjectedBaseline {
  double u_m = 0, v_m = 0, w_m = 0;
  double length_m() const;                 // sqrt(u^2 + v^2)
};
ProjectedBaseline project(const Array& array, const Station& a, const Station& b, double hour_angle_h,
                          double declination_deg);
double elevation_deg(const Array& array, double hour_angle_h, double declination_deg);

// Each telescope's delay-line throw at one pointing: the throws equalise the paths, station k's
// w_k (its position projected on the source direction, metres, relative to the first) plus its
// fixed path (delay_line_fixed_offset_m + its PoP's optical length, ASPRO2's model) plus its throw
// is the same for all: throw_k = C + w_k - fixed_k. C is centred in the range every delay line
// allows ([0, delay_line_max_throw_m]; no upper end where none is given), so that the throws are
// as far from both ends as the pointing lets them be; without any range the shortest throw is 0.
struct DelaySolution {
  std::vector<double> w_m, fixed_m, throw_m;   // per telescope, in the order asked
  std::vector<int> pop;                        // the PoP used (1-based; 0: the station has none)
  std::vector<bool> within;                    // throw_m inside [0, max] (true where no max is given)
  bool in_range = true;                        // every throw within its delay line's range
  // How much C may move with every throw in range (negative: how far the ranges miss; +inf where
  // no range is given).
  double slack_m = 0;
  double internal_m(std::size_t k) const { return fixed_m[k] + throw_m[k]; }   // fixed path + throw
};
// telescopes: station indices; pops: the PoP of each (1-based; empty: each station's default_pop, else 1).
DelaySolution delay_solution(const Array& array, const std::vector<int>& telescopes, double hour_angle_h,
                             double declination_deg, const std::vector<int>& pops = {});
// The PoPs for a night (one per telescope, 1-based; 0 where the station has none), as ASPRO2 picks
// them: the combination that keeps the most hour angles within every delay line's range, then the
// one with the largest smallest slack over the night, then the first met (PoP1 first, the first
// telescope's PoP varying fastest).
std::vector<int> best_pops(const Array& array, const std::vector<int>& telescopes, const std::vector<double>& hour_angles_h,
                           double declination_deg);

enum class TargetModel { point, uniform_disk, limb_darkened_disk, binary };

struct Target {
  std::string name = "target";
  TargetModel model = TargetModel::uniform_disk;
  double diameter_mas = 2;                 // the disk (binary: the primary's uniform disk; 0 = point)
  double limb_darkening = 0;               // power law I(mu) = mu^alpha: alpha, [0, 10]
  double separation_mas = 0;               // binary: the secondary's offset from the primary
  double position_angle_deg = 0;           // binary: east of north
  double flux_ratio = 1;                   // binary: secondary / primary, (0, 1e3]
  double secondary_diameter_mas = 0;       // binary: the secondary's uniform disk
  double right_ascension_h = 0;            // [0, 24): only for the times in OIFITS
  double declination_deg = 0;              // [-90, 90]
  double hour_angle_min_h = -2, hour_angle_max_h = 2;  // [-12, 12], min <= max
  int hour_angles = 5;                     // samples from min to max, [1, 1000] (1: min only)
  double min_elevation_deg = 20;           // [0, 90): hour angles where the target is lower are skipped
  std::vector<double> wavelengths_um{1.65};  // each in [0.3, 30]
  // Whether the caller stated the coordinates (a key read by set_from_json, or a flag): OIFITS
  // needs them stated, so that RAEP0 = DECEP0 = 0 is never written silently.
  bool right_ascension_given = false, declination_given = false;

  // One table of accepted ranges; InputError(prefix + key).
  void validate(const std::string& prefix = "target.") const;
  static Table<Target> field_table();  // every field once: pupilxt/fields.hpp
  // Keys of to_json; an unknown key is an error listing the accepted ones.
  void set_from_json(const nlohmann::json& object, const std::string& prefix = "target.");
  nlohmann::json to_json() const;
  // A short form for the command line: "point", "ud:D", "ld:D:ALPHA", "binary:SEP:PA:RATIO[:D1[:D2]]"
  // (D in mas, PA in degrees); the other fields keep their values. InputError(field).
  void set_model_from_text(const std::string& text, const std::string& field);
  // The hour-angle samples (hours) as --hour-angles gives them: "MIN:MAX:N", "MIN:MAX" (5 samples)
  // or one hour angle; InputError(field) otherwise.
  void set_hour_angles_from_text(const std::string& text, const std::string& field);
  // The hour-angle samples as a list of hours: ascending, evenly spaced (within 1e-9 h), taken as
  // min, max and count; InputError(field) for an empty, uneven or too long list.
  void set_hour_angles_from_list(const std::vector<double>& hours, const std::string& field);
  // InputError(field, "needs the target's ...") unless both coordinates were stated; `accepted`
  // says how the caller states them.
  void require_coordinates(const std::string& field, const std::string& accepted) const;

  // The object's complex visibility, normalised to 1 at zero spacing, on a projected baseline (u, v)
  // in metres at wavelength lambda (um). Binary phase: exp(-2 pi i (u x + v y) / lambda), x east, y north.
  std::complex<double> visibility(double u_m, double v_m, double wavelength_um) const;
  // The sampled hour angles, min to max.
  std::vector<double> hour_angle_grid_h() const;
};

const char* to_string(TargetModel model);

// The sampled hour angles at which the target is at least min_elevation_deg high; InputError
// ("target.hour_angle") when there is none (below the horizon, or the limit, throughout).
std::vector<double> observable_hour_angles(const Array& array, const Target& target);

}  // namespace pupilxt
