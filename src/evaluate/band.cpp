// The band: each spectral channel simulated with its own physics and scored with its own noise.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "evaluate/control.hpp"
#include "pupilxt/evaluate.hpp"

namespace pupilxt {

Detector channel_detector(const Detector& detector, double wavelength_um, double shortest_um) {
  Detector d = detector;
  d.pixels_per_fringe = detector.pixels_per_fringe * wavelength_um / shortest_um;
  d.window_lambda_over_d = detector.window_lambda_over_d * shortest_um / wavelength_um;
  return d;
}

BandError band_error(const EvaluateOptions& options, const PhysicalConditions& physical, const Detector& detector,
                     const Control& control) {
  detector.validate();
  const std::vector<double> wavelengths = detector.channel_wavelengths_um();
  BandError band;
  for (std::size_t k = 0; k < wavelengths.size(); ++k) {
    ChannelError channel;
    channel.wavelength_um = wavelengths[k];
    for (const Condition& reference : options.envelope)
      channel.conditions.push_back(channel_conditions(physical, reference, {wavelengths[k]}).front());
    EvaluateControl c{control};
    c.curves = false;
    c.object_terms = options.object_terms;
    c.checkpoint_path.clear();
    if (control.progress) {
      const std::string stage = "channel " + std::to_string(k + 1) + "/" + std::to_string(wavelengths.size());
      c.progress = [&control, stage](const std::string& what, long done, long total) { control.progress(stage + " " + what, done, total); };
    }
    const Detector seen = channel_detector(detector, wavelengths[k], wavelengths.front());
    if (options.pixel_detector) {  // each channel its own pixels' geometry and its own noise draws
      c.pixel_detector = channel_detector(*options.pixel_detector, wavelengths[k], wavelengths.front());
      c.pixel_channel = static_cast<int>(k);
    }
    channel.evaluation = evaluate_layout(options.layout, channel.conditions, options.sampling, c);
    channel.error = layout_error(channel.evaluation, seen);
    band.channels.push_back(std::move(channel));
  }
  const std::size_t baselines = band.channels.front().error.baselines.size();
  double worst = -1;
  for (std::size_t b = 0; b < baselines; ++b) {
    int best = 0;
    for (std::size_t k = 1; k < band.channels.size(); ++k)
      if (band.channels[k].error.baselines[b].total > band.channels[best].error.baselines[b].total) best = static_cast<int>(k);
    band.worst_channel.push_back(best);
    if (band.channels[best].error.baselines[b].total > worst) {
      worst = band.channels[best].error.baselines[b].total;
      band.worst_baseline = static_cast<int>(b);
    }
  }
  return band;
}

BandError run(const BandOptions& options, const Control& control) {
  if (options.evaluation.pixel_detector) options.evaluation.pixel_detector->validate("pixel_detector.");
  return band_error(options.evaluation, options.physical, options.detector, control);
}

nlohmann::json BandError::to_json() const {
  nlohmann::json channels_json = nlohmann::json::array();
  for (const ChannelError& c : channels) {
    nlohmann::json conditions = nlohmann::json::array();
    for (const Condition& condition : c.conditions) conditions.push_back(condition.to_json(c.evaluation.layout.beam_count()));
    nlohmann::json e = c.error.to_json();
    e.erase("channels_um");
    e["wavelength_um"] = c.wavelength_um;
    e["conditions"] = conditions;
    channels_json.push_back(e);
  }
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t b = 0; b < worst_channel.size(); ++b) {
    const ChannelError& c = channels[worst_channel[b]];
    const BaselineError& e = c.error.baselines[b];
    worst.push_back({{"beams", {e.beam_i, e.beam_j}}, {"wavelength_um", c.wavelength_um}, {"bias", e.bias},
                     {"sigma_v2", e.noise.sigma_v2}, {"total_error", e.total}});
  }
  nlohmann::json j{{"channels", channels_json}, {"worst_over_band", worst}};
  if (!worst_channel.empty()) j["worst"] = worst[worst_baseline];
  return j;
}

std::string BandError::brief_report() const {
  std::ostringstream s;
  char line[200];
  s << "band: " << channels.size() << " channels, each with its own physics; per baseline the worst channel\n";
  s << "  beams  lambda_um  bias        sigma(V2)   total\n";
  for (std::size_t b = 0; b < worst_channel.size(); ++b) {
    const ChannelError& c = channels[worst_channel[b]];
    const BaselineError& e = c.error.baselines[b];
    std::snprintf(line, sizeof line, "  %d-%d  %9.4f  %+.3e  %.3e   %.3e\n", e.beam_i, e.beam_j, c.wavelength_um, e.bias,
                  e.noise.sigma_v2, e.total);
    s << line;
  }
  return s.str();
}

}  // namespace pupilxt
