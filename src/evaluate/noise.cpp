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
  for (std::size_t index = 0; index < evaluation.baselines.size(); ++index) {
    const BaselineCrosstalk& b = evaluation.baselines[index];
    BaselineError e;
    e.beam_i = b.beam_i;
    e.beam_j = b.beam_j;
    e.bias = b.delta_v2;
    e.noise = baseline_noise(detector, beams, b.spatial_frequency, longest, b.v2_measured);
    e.total = std::hypot(e.bias, e.noise.sigma_v2);
    e.crossover_magnitude = crossovers ? crossover_magnitude(detector, beams, b.spatial_frequency, longest, b.v2_measured, e.bias)
                                       : std::nan("");
    // The pixel detector's figures of the condition whose bias this is (summarise_worst's choice).
    if (index < evaluation.baseline_condition.size()) {
      const auto& pixels = evaluation.per_condition[static_cast<std::size_t>(evaluation.baseline_condition[index])].pixel_noise;
      if (index < pixels.size()) e.pixel = pixels[index];
    }
    if (e.total > (out.baselines.empty() ? -1 : out.baselines[out.worst].total))
      out.worst = static_cast<int>(out.baselines.size());
    out.baselines.push_back(e);
  }
  // The pixel detector's triangles, each from the condition of its largest closure-phase bias.
  for (std::size_t t = 0; t < evaluation.triangles.size() && t < evaluation.triangle_condition.size(); ++t) {
    const auto& pixels = evaluation.per_condition[static_cast<std::size_t>(evaluation.triangle_condition[t])].pixel_triangles;
    if (t < pixels.size()) out.triangles.push_back(pixels[t]);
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
    if (e.pixel) row["monte_carlo"] = e.pixel->to_json();
    rows.push_back(row);
  }
  nlohmann::json j{{"detector", detector.to_json()},
                   {"frames", detector.frames_per_observation()},
                   {"channels_um", detector.channel_wavelengths_um()},
                   {"baselines", rows}};
  if (!baselines.empty())
    j["worst"] = {{"beams", {baselines[worst].beam_i, baselines[worst].beam_j}}, {"total_error", baselines[worst].total}};
  if (!triangles.empty()) {
    nlohmann::json rows_t = nlohmann::json::array();
    for (const auto& t : triangles) rows_t.push_back(t.to_json());
    j["monte_carlo_triangles"] = rows_t;
  }
  // The baseline whose simulated sigma(V^2) is the largest, beside its closed form (a baseline whose
  // worst condition is deterministic has no Monte-Carlo figures).
  std::size_t w = baselines.size();
  for (std::size_t b = 0; b < baselines.size(); ++b)
    if (baselines[b].pixel && (w == baselines.size() || baselines[b].pixel->sigma_v2 > baselines[w].pixel->sigma_v2)) w = b;
  if (w < baselines.size()) {
    j["monte_carlo_worst"] = {{"beams", {baselines[w].beam_i, baselines[w].beam_j}},
                              {"sigma_v2", baselines[w].pixel->sigma_v2},
                              {"sigma_v2_closed_form", baselines[w].noise.sigma_v2}};
  }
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
  s << pixel_report();
  return s.str();
}

std::string LayoutError::pixel_report() const {
  std::ostringstream s;
  char line[240];
  const BaselineError* first = nullptr;
  for (const auto& e : baselines)
    if (e.pixel && !first) first = &e;
  if (!first) return "";
  std::snprintf(line, sizeof line, "pixel detector (Monte-Carlo, %ld frames of %d px, excess noise %g): sigma(V2) closed form "
                "vs simulated\n", first->pixel->frames, first->pixel->pixels, detector.excess_noise);
  s << line;
  s << "  beams  V2 noisy (+-SE)        residual bias (+-SE)    transfer  sigma/frame: detector  closed@image  "
       "sigma(V2): closed form  Monte-Carlo\n";
  for (const auto& e : baselines) {
    if (!e.pixel) continue;
    const PixelNoise& p = *e.pixel;
    std::snprintf(line, sizeof line, "  %d-%d  %.4e (%.1e)  %+.2e (%.1e)     %-8.4f  %.3e              %.3e     %.3e              %.3e\n",
                  e.beam_i, e.beam_j, p.v2, p.v2_stderr, p.residual_bias, p.residual_bias_stderr, p.transfer,
                  p.sigma_v2_frame_detector, p.sigma_v2_frame_closed, e.noise.sigma_v2, p.sigma_v2);
    s << line;
  }
  if (!triangles.empty())
    s << "  triangle  closure phase noisy / noiseless (deg)  residual (+-SE)      sigma per observation (deg)  "
         "T3 sigma/frame / |T0|: detector  closed@image\n";
  for (const auto& t : triangles) {
    std::snprintf(line, sizeof line, "  %d-%d-%d     %+9.4f / %+9.4f               %+.2e (%.1e)   %.3e                    "
                  "%.3e                 %.3e\n", t.beam_i, t.beam_j, t.beam_k, t.closure_phase_deg,
                  t.closure_phase_noiseless_deg, t.residual_deg, t.residual_stderr_deg, t.sigma_closure_phase_deg,
                  t.sigma_t3_frame_detector, t.sigma_t3_frame_closed);
    s << line;
  }
  return s.str();
}

nlohmann::json PixelTriangle::to_json() const {
  return {{"beams", {beam_i, beam_j, beam_k}}, {"closure_phase_deg", closure_phase_deg},
          {"closure_phase_noiseless_deg", closure_phase_noiseless_deg}, {"residual_deg", residual_deg},
          {"residual_stderr_deg", residual_stderr_deg}, {"sigma_closure_phase_deg", sigma_closure_phase_deg},
          {"sigma_t3_frame_detector", sigma_t3_frame_detector},
          {"sigma_t3_frame_closed_form_on_image", sigma_t3_frame_closed}};
}

nlohmann::json PixelNoise::to_json() const {
  return {{"pixels", pixels}, {"photons_per_beam_per_frame", photons_per_beam}, {"frames", frames},
          {"estimator_transfer", transfer}, {"v2", v2}, {"v2_stderr", v2_stderr}, {"v2_raw", v2_raw},
          {"v2_noiseless", v2_noiseless}, {"residual_bias", residual_bias}, {"residual_bias_stderr", residual_bias_stderr},
          {"sigma_v2_frame", sigma_v2_frame}, {"sigma_v2_frame_detector", sigma_v2_frame_detector},
          {"sigma_v2_frame_closed_form_on_image", sigma_v2_frame_closed}, {"sigma_v2", sigma_v2}};
}

}  // namespace pupilxt
