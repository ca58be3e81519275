#include "pupilxt/detector.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {

constexpr double kPlanck = 6.62607015e-34;  // J s (exact, SI 2019)
constexpr double kJansky = 1e-26;           // W m^-2 Hz^-1

// Cohen, Wheaton & Megeath 2003, AJ 126, 1090, Table 2 (2MASS): lambda_iso, bandwidth, F_nu(0 mag).
constexpr BandZeroPoint kBands[] = {
    {Band::J, "J", 1.235, 0.162, 1594.0},
    {Band::H, "H", 1.662, 0.251, 1024.0},
    {Band::K, "K", 2.159, 0.262, 666.7},
};

}  // namespace

const BandZeroPoint& band_zero_point(Band band) {
  for (const auto& entry : kBands)
    if (entry.band == band) return entry;
  return kBands[1];
}

Band band_from_name(const std::string& name, const std::string& field) {
  std::string upper;
  for (char c : name) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (upper == "KS") upper = "K";
  for (const auto& entry : kBands)
    if (upper == entry.name) return entry.band;
  throw InputError(field, "is \"" + name + "\"", "J, H or K (2MASS zero points, Cohen et al. 2003)");
}

namespace {

// Every field of the detector, once (an open lower end where zero is meaningless). The resolution
// has no flag of its own: evaluate's --resolution (the observation's channels) sets it.
constexpr Field<Detector> kDetectorFields[] = {
    {"magnitude", &Detector::magnitude, {.lo = -5, .hi = 25, .unit = "mag"}, "the target's magnitude in the band"},
    {"band", {}, {}, "J, H or K (2MASS zero points, Cohen et al. 2003)", R"({"enum": ["J", "H", "K"], "default": "H"})"},
    {"resolution", &Detector::resolution, {.lo = 1, .hi = 1e5}, "R = lambda / channel bandwidth", "", false, ""},
    {"throughput", &Detector::throughput, {.lo = 0, .hi = 1, .lo_open = true}, "star to detected electron, per telescope"},
    {"read_noise_e", &Detector::read_noise_e, {.lo = 0, .hi = 1000, .unit = "e- rms"}, "read noise per pixel per frame",
     "", false, "--read-noise"},
    {"frame_time_ms", &Detector::frame_time_ms, {.lo = 0.01, .hi = 1e5, .unit = "ms"}, "one short exposure", "", false,
     "--frame-time"},
    {"observation_time_s", &Detector::observation_time_s, {.lo = 0, .hi = 1e6, .lo_open = true, .unit = "s"},
     "frames averaged over this time (at least one frame)", "", false, "--observation-time"},
    {"telescope_diameter_m", &Detector::telescope_diameter_m, {.lo = 0.01, .hi = 100, .unit = "m"},
     "collecting diameter (CHARA: 1 m)", "", false, "--telescope-diameter"},
    {"pixels_per_fringe", &Detector::pixels_per_fringe, {.lo = 2, .hi = 100},
     "pixels per fringe period of the longest baseline (2 = Nyquist)"},
    {"window_lambda_over_d", &Detector::window_lambda_over_d, {.lo = 0.5, .hi = 100, .unit = "lambda/d"},
     "full width of the read window along the fringes (3: the Airy core, 2.44, plus a margin)", "", false, "--window"},
    {"excess_noise", &Detector::excess_noise, {.lo = 1, .hi = 10},
     "the camera's excess noise factor F: photon variance times F^2 (an e-APD's avalanche gain; 1 = photon counter)"},
    {"simulate_pixels", &Detector::simulate_pixels, {},
     "evaluate: bin each realisation's image onto the pixels and draw the noise per pixel per frame (Monte-Carlo V^2)",
     "", false, "--pixel-detector"},
};

void check_frames(const Detector& d, const std::string& name) {
  if (d.observation_time_s < d.frame_time_ms * 1e-3) throw InputError(name, "is shorter than one frame", "at least the frame time");
}

}  // namespace

Table<Detector> Detector::field_table() { return kDetectorFields; }

void Detector::validate(const std::string& prefix) const {
  fields::check(field_table(), *this, prefix);
  check_frames(*this, prefix + "observation_time_s");
}

double Detector::photons_per_frame_per_telescope() const {
  // Photons per second per m^2 per Hz are F_nu / (h nu); a channel of width lambda/R spans
  // c / (lambda R) Hz, so the channel's photon rate is F_nu / (h R) whatever lambda (flat F_nu).
  const double flux_nu = band_zero_point(band).zero_point_jy * kJansky * std::pow(10.0, -0.4 * magnitude);
  const double area_m2 = std::numbers::pi / 4 * telescope_diameter_m * telescope_diameter_m;
  return flux_nu / (kPlanck * resolution) * area_m2 * throughput * frame_time_ms * 1e-3;
}

long Detector::frames_per_observation() const {
  return std::max(1L, static_cast<long>(std::floor(observation_time_s / (frame_time_ms * 1e-3) + 1e-9)));
}

std::vector<double> Detector::channel_wavelengths_um() const {
  const auto& b = band_zero_point(band);
  const int channels = std::max(1, static_cast<int>(std::lround(resolution * b.bandwidth_um / b.wavelength_um)));
  const double width = b.bandwidth_um / channels;
  std::vector<double> centres;
  for (int k = 0; k < channels; ++k) centres.push_back(b.wavelength_um - b.bandwidth_um / 2 + (k + 0.5) * width);
  return centres;
}

int Detector::pixels(double longest_baseline_d) const {
  return static_cast<int>(std::ceil(window_lambda_over_d * longest_baseline_d * pixels_per_fringe - 1e-9));
}

double Detector::cycles_per_pixel(double baseline_d, double longest_baseline_d) const {
  return baseline_d / (longest_baseline_d * pixels_per_fringe);
}

Detector Detector::from_json(const nlohmann::json& j, const std::string& field) {
  if (!j.is_object()) throw InputError(field, "must be a JSON object", "{\"magnitude\": 6, \"read_noise_e\": 0.7, ...}");
  Detector d;
  for (const auto& [key, value] : j.items()) {
    const Field<Detector>* f = fields::find(field_table(), key);
    const std::string name = field.empty() ? key : field + "." + key;
    if (!f) throw InputError(name, "unknown detector key", fields::keys(field_table()));
    if (key == "band") {
      if (!value.is_string()) throw InputError(name, "must be a string", "J, H or K");
      d.band = band_from_name(value.get<std::string>(), name);
    } else {
      fields::read(*f, d, value, name);
    }
  }
  d.validate(field.empty() ? "" : field + ".");
  return d;
}

nlohmann::json Detector::to_json() const {
  nlohmann::json j = fields::write(field_table(), *this);
  j["band"] = band_zero_point(band).name;
  return j;
}

}  // namespace pupilxt
