// The total error of a layout's baselines: evaluate's crosstalk bias beside the detector's noise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "pupilxt/evaluate.hpp"

namespace pupilxt {

LayoutError layout_error(const LayoutEvaluation& evaluation, const Detector& detector, bool crossovers) {
  detector.validate();
  LayoutError out;
  out.detector = detector;
  const int beams = evaluation.layout.beam_count();
  const double longest = evaluation.layout.length_in_beam_diameters();
  for (const auto& b : evaluation.baselines) {
    BaselineError e;
    e.beam_i = b.beam_i;
    e.beam_j = b.beam_j;
    e.bias = b.delta_v2;
    e.noise = baseline_noise(detector, beams, b.spatial_frequency, longest, b.v2_measured);
    e.total = std::hypot(e.bias, e.noise.sigma_v2);
    e.crossover_magnitude = crossovers ? crossover_magnitude(detector, beams, b.spatial_frequency, longest, b.v2_measured, e.bias)
                                       : std::nan("");
    if (e.total > (out.baselines.empty() ? -1 : out.baselines[out.worst].total))
      out.worst = static_cast<int>(out.baselines.size());
    out.baselines.push_back(e);
  }
  return out;
}

double LayoutError::largest_sigma() const {
  double sigma = 0;
  for (const auto& e : baselines) sigma = std::max(sigma, e.noise.sigma_v2);
  return sigma;
}

nlohmann::json LayoutError::to_json() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& e : baselines) {
    nlohmann::json row = pupilxt::to_json(e.noise);
    row["beams"] = {e.beam_i, e.beam_j};
    row["bias"] = e.bias;
    row["total_error"] = e.total;
    row["crossover_magnitude"] = std::isnan(e.crossover_magnitude) ? nlohmann::json(nullptr) : nlohmann::json(e.crossover_magnitude);
    rows.push_back(row);
  }
  nlohmann::json j{{"detector", detector.to_json()},
                   {"frames", detector.frames_per_observation()},
                   {"channels_um", detector.channel_wavelengths_um()},
                   {"baselines", rows}};
  if (!baselines.empty())
    j["worst"] = {{"beams", {baselines[worst].beam_i, baselines[worst].beam_j}}, {"total_error", baselines[worst].total}};
  return j;
}

std::string LayoutError::brief_report() const {
  std::ostringstream s;
  char line[200];
  const auto& z = band_zero_point(detector.band);
  std::snprintf(line, sizeof line,
                "detector: %s = %g, R = %g, throughput %g, read noise %g e-, %g ms frames, %ld frames (%g s), D = %g m\n",
                z.name, detector.magnitude, detector.resolution, detector.throughput, detector.read_noise_e,
                detector.frame_time_ms, detector.frames_per_observation(), detector.observation_time_s,
                detector.telescope_diameter_m);
  s << line;
  s << "  beams  freq    photons/beam/frame  pixels  bias        sigma(V2)   total       crossover mag\n";
  for (const auto& e : baselines) {
    std::snprintf(line, sizeof line, "  %d-%d  %6.2f  %-18.4g  %-6d  %+.3e  %.3e   %.3e   %s\n", e.beam_i, e.beam_j,
                  e.noise.spatial_frequency, e.noise.photons_per_beam, e.noise.pixels, e.bias, e.noise.sigma_v2, e.total,
                  std::isnan(e.crossover_magnitude) ? "none" : std::to_string(e.crossover_magnitude).substr(0, 5).c_str());
    s << line;
  }
  return s.str();
}

}  // namespace pupilxt
