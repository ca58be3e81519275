// The band on a resolved object: each channel's point-source breakdown weighted by the object's
// |V|^2 at that channel's wavelength (B / lambda moves across the band), then scored with that
// channel's detector at the object's measured V^2.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "assign/internal.hpp"
#include "pupilxt/assign.hpp"

namespace pupilxt {

namespace {

// Baseline b of condition `leaks` at hour angle snapshot s, with `measured` that snapshot's
// object_measured_v2 through those leaks (the crossover is left to the baselines kept).
ObjectBaselineError object_baseline(const LeakMatrix& leaks, int b, const std::vector<double>& measured,
                                    const assign::SkyTable& sky, int s, const std::vector<int>& order,
                                    const Detector& detector, int beams, double longest_d) {
  ObjectBaselineError e;
  e.beam_i = leaks.position_i[b];
  e.beam_j = leaks.position_j[b];
  const int a = order[e.beam_i], z = order[e.beam_j];
  e.hour_angle_h = sky.hour_angle_h[s];
  e.baseline_m = std::hypot(sky.u_m(s, a, z), sky.v_m(s, a, z));
  e.v2_object = sky.v2(s, a, z);
  e.v2_measured = measured[b];
  e.bias = e.v2_measured - leaks.own[b] * e.v2_object;
  const double f = leaks.spatial_frequency[b];
  e.noise = baseline_noise(detector, beams, f, longest_d, e.v2_measured);
  e.total = std::hypot(e.bias, e.noise.sigma_v2);
  return e;
}

// Channel `k` of `channels`: per baseline (the band's order) the (condition, hour angle) of the
// largest total error.
ObjectChannelError object_channel(const ChannelError& channel, const assign::SkyTable& sky, int k, int channels,
                                  const AssignOptions& o) {
  ObjectChannelError out;
  out.wavelength_um = channel.wavelength_um;
  const LayoutEvaluation& evaluation = channel.evaluation;
  const int beams = evaluation.layout.beam_count();
  const double longest = evaluation.layout.length_in_beam_diameters();
  const std::vector<int> order = sky.order_of(o.telescopes);
  const int hour_angles = sky.snapshots() / channels;
  for (const BaselineError& point : channel.error.baselines) {
    ObjectBaselineError e;
    e.beam_i = point.beam_i, e.beam_j = point.beam_j, e.total = -1;
    out.baselines.push_back(e);
  }
  for (std::size_t c = 0; c < evaluation.per_condition.size(); ++c) {
    const LeakMatrix leaks = LeakMatrix::from(evaluation.per_condition[c]);
    for (int h = 0; h < hour_angles; ++h) {
      const int s = h * channels + k;
      const std::vector<double> measured =
          object_measured_v2(leaks, [&](int i, int j) { return sky.v2(s, order[i], order[j]); });
      for (int b = 0; b < leaks.pairs; ++b) {
        ObjectBaselineError e = object_baseline(leaks, b, measured, sky, s, order, channel.error.detector, beams, longest);
        e.condition = static_cast<int>(c);
        for (ObjectBaselineError& kept : out.baselines)
          if (kept.beam_i == e.beam_i && kept.beam_j == e.beam_j && e.total > kept.total) kept = e;
      }
    }
  }
  for (ObjectBaselineError& e : out.baselines) {  // the bisection only for the baselines kept
    e.crossover_magnitude = crossover_magnitude(channel.error.detector, beams, e.noise.spatial_frequency, longest,
                                                e.v2_measured, e.bias);
    e.telescope_i = o.array.stations[o.telescopes[e.beam_i]].name;
    e.telescope_j = o.array.stations[o.telescopes[e.beam_j]].name;
  }
  return out;
}

}  // namespace

ObjectBandError object_band_error(const BandError& band, const AssignOptions& observation) {
  AssignOptions o = observation;
  if (o.telescopes.empty()) o.telescopes = o.array.telescopes({}, "telescopes");
  const LayoutEvaluation& first = band.channels.front().evaluation;
  o.validate(first.layout.beam_count());
  o.target.wavelengths_um.clear();
  for (const ChannelError& c : band.channels) o.target.wavelengths_um.push_back(c.wavelength_um);
  ObjectBandError out;
  out.target = o.target.name;
  out.hour_angles_h = observable_hour_angles(o.array, o.target);
  const assign::SkyTable sky(o, out.hour_angles_h);  // hour angles outer, the channels inner
  const int channels = static_cast<int>(band.channels.size());
  for (int k = 0; k < channels; ++k) out.channels.push_back(object_channel(band.channels[k], sky, k, channels, o));
  double worst = -1;
  for (std::size_t b = 0; b < out.channels.front().baselines.size(); ++b) {
    int best = 0;
    for (int k = 1; k < channels; ++k)
      if (out.channels[k].baselines[b].total > out.channels[best].baselines[b].total) best = k;
    out.worst_channel.push_back(best);
    if (out.channels[best].baselines[b].total > worst) {
      worst = out.channels[best].baselines[b].total;
      out.worst_baseline = static_cast<int>(b);
    }
  }
  return out;
}

namespace {

nlohmann::json object_baseline_json(const ObjectBaselineError& e, double wavelength_um) {
  nlohmann::json row = to_json(e.noise);
  row["beams"] = {e.beam_i, e.beam_j};
  row["telescopes"] = {e.telescope_i, e.telescope_j};
  row["wavelength_um"] = wavelength_um;
  row["condition"] = e.condition;
  row["hour_angle_h"] = e.hour_angle_h;
  row["baseline_m"] = e.baseline_m;
  row["v2_object"] = e.v2_object;
  row["v2_measured"] = e.v2_measured;
  row["bias"] = e.bias;
  row["total_error"] = e.total;
  row["crossover_magnitude"] = std::isnan(e.crossover_magnitude) ? nlohmann::json(nullptr) : nlohmann::json(e.crossover_magnitude);
  return row;
}

}  // namespace

nlohmann::json ObjectBandError::to_json() const {
  nlohmann::json channels_json = nlohmann::json::array();
  for (const ObjectChannelError& c : channels) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& e : c.baselines) rows.push_back(object_baseline_json(e, c.wavelength_um));
    channels_json.push_back({{"wavelength_um", c.wavelength_um}, {"baselines", rows}});
  }
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t b = 0; b < worst_channel.size(); ++b)
    worst.push_back(object_baseline_json(channels[worst_channel[b]].baselines[b], channels[worst_channel[b]].wavelength_um));
  nlohmann::json j{{"target", target}, {"hour_angles_h", hour_angles_h}, {"channels", channels_json},
                   {"worst_over_band", worst}};
  if (!worst.empty()) j["worst"] = worst[worst_baseline];
  return j;
}

std::string ObjectBandError::brief_report() const {
  std::ostringstream s;
  char line[240];
  s << "band on " << target << ": per baseline the worst channel and hour angle\n";
  s << "  beams  telescopes  lambda_um  HA_h    V2_object  bias        sigma(V2)   total\n";
  for (std::size_t b = 0; b < worst_channel.size(); ++b) {
    const ObjectChannelError& c = channels[worst_channel[b]];
    const ObjectBaselineError& e = c.baselines[b];
    std::snprintf(line, sizeof line, "  %d-%d  %5s-%-5s  %9.4f  %+6.2f  %.3e  %+.3e  %.3e   %.3e\n", e.beam_i, e.beam_j,
                  e.telescope_i.c_str(), e.telescope_j.c_str(), c.wavelength_um, e.hour_angle_h, e.v2_object, e.bias,
                  e.noise.sigma_v2, e.total);
    s << line;
  }
  return s.str();
}

}  // namespace pupilxt
