#include "engine/lowering.hpp"

#include <algorithm>
#include <cmath>

#include "fft/fft.hpp"
#include "propagation/fresnel.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::engine {

namespace {

// Zernike modes removed per beam: tip and tilt (Noll 2, 3) by the fraction T, then every mode of
// the removed range completely (a tip/tilt inside the range is removed once, completely).
std::vector<atmosphere::ZernikeFilter::Mode> removed_modes(const Condition& c) {
  std::vector<atmosphere::ZernikeFilter::Mode> modes;
  const bool range = c.remove_modes_first > 0;
  for (int j = 2; j <= 3; ++j)
    if (c.tiptilt > 0 && !(range && j >= c.remove_modes_first && j <= c.remove_modes_last)) modes.push_back({j, c.tiptilt});
  if (range)
    for (int j = c.remove_modes_first; j <= c.remove_modes_last; ++j) modes.push_back({j, 1.0});
  return modes;
}

// The pupil's pixels: r < d/2 about pixel (d/2, d/2) (integer division), i.e. symmetric offsets,
// x outer and y inner; the beam's amplitude on each: 1, or for a fibre-fed beam exp(-r^2 / w^2)
// with w the 1/e^2 intensity radius.
EngineConfig::Pupil pupil_samples(const Condition& c, int d) {
  EngineConfig::Pupil pupil;
  const int half = pupil.half = disc_half(d / 2.0);
  const double w = c.mode == BeamModel::gaussian ? c.gaussian_diameter * d / 2.0 : 0.0;
  for (int x = -half; x <= half; ++x)
    for (int y = -half; y <= half; ++y)
      if (static_cast<double>(x) * x + static_cast<double>(y) * y < d * d / 4.0) {
        pupil.x_px.push_back(x);
        pupil.y_px.push_back(y);
        pupil.amplitude.push_back(w > 0 ? static_cast<float>(std::exp(-(x * x + y * y) / (w * w))) : 1.0f);
      }
  return pupil;
}

// The MTF is kept out to the layout's span plus the reach of its terms beyond it: the stop's
// diameter (or 6 d without a stop, where the seeing halo ends), plus 4 d of the propagated wings.
int frequencies_for(const Condition& c, int span_px, int image_grid, int pupil_px) {
  const double reach = (c.has_stop() ? c.beta : 6.0) + 4.0;
  return std::max(image_grid / 2, span_px + static_cast<int>(std::ceil(reach * pupil_px)) + 1);
}

// The image grid N must hold what the layout needs: its terms are read at frequencies k/N, so the
// MTF out to its reach (`frequencies` px) fits one period only when N >= 2 * frequencies; a smaller
// --image-grid folds the far terms onto the near ones. The automatic grid 5000 + L d must stay
// within the image grid's range.
void check_image_grid(const Sampling& s, int grid, int frequencies, int span_px, int pupil_px) {
  constexpr long long kMaxImageGrid = 1'000'000;  // Sampling's range for image_grid
  if (s.image_grid > 0 && grid < 2LL * frequencies)
    throw InputError("image_grid", std::to_string(grid) + " px is smaller than this layout needs",
                     ">= " + std::to_string(2LL * frequencies) + " px (twice the MTF reach), or 0 (5000 + L d)");
  if (s.image_grid == 0 && grid > kMaxImageGrid)
    throw InputError("layout", "is " + std::to_string(span_px / pupil_px) + " beam diameters long: its image grid 5000 + L d = " +
                                     std::to_string(grid) + " px is above " + std::to_string(kMaxImageGrid),
                     "a length of at most " + std::to_string((kMaxImageGrid - 5000) / pupil_px) +
                         " beam diameters at pupil_px " + std::to_string(pupil_px));
}

}  // namespace

long propagation_grid_bound(const EngineConfig& c) {
  double lz_max = 0, lz_min = 0;
  for (std::size_t b = 0; b < c.beams.size(); ++b) {
    lz_max = b == 0 ? c.beams[b].lambda_z : std::max(lz_max, c.beams[b].lambda_z);
    lz_min = b == 0 ? c.beams[b].lambda_z : std::min(lz_min, c.beams[b].lambda_z);
  }
  double bound;
  if (c.stop) {
    bound = propagation::no_wrap_grid(lz_max, c.beta, c.pupil_px);
  } else {
    const int n = 2 * c.pupil.half + 1;
    bound = (lz_max - lz_min) / 2.0 + 2.0 * c.frequencies + 2.0 * n;
  }
  return static_cast<long>(std::ceil(bound));
}

long automatic_propagation_grid(const EngineConfig& c) {
  return fft::fast_length(std::max<long>(16L * propagation_grid_bound(c), 8192));
}

bool is_random(const Condition& c) { return c.mode == BeamModel::atmosphere && c.alpha > 0; }

int image_grid(const Sampling& s, int span_px) { return s.image_grid > 0 ? s.image_grid : 5000 + span_px; }

double two_beam_separation(const Condition& c, double requested) {
  if (requested > 0) return requested;
  return (c.has_stop() && c.beta > 4) ? c.beta : 4.0;
}

Range two_beam_separation_range(const Condition& c) {
  const double min_sep = c.has_stop() ? std::max(1.0, c.beta) : 1.0;
  return Range{.lo = min_sep, .hi = 50, .special = 0, .special_text = "the paper's default"};
}

int stop_support_lags(const Condition& c, int pupil_px) {
  return 2 * disc_half(c.beta * pupil_px / 2.0) + 1;
}

EngineConfig engine_config(const std::vector<int>& positions_px, const Condition& c, const Sampling& s,
                           const LoweringRequest& r) {
  EngineConfig e;
  const int d = s.pupil_px;
  const int beams = static_cast<int>(positions_px.size());
  const int span = *std::max_element(positions_px.begin(), positions_px.end());
  e.pupil_px = d;
  e.atmosphere = is_random(c);
  e.alpha = c.alpha;
  e.outer_scale_d = c.outer_scale;
  if (e.atmosphere) e.modes = removed_modes(c);
  e.stop = c.has_stop();
  e.beta = e.stop ? c.beta : 0;
  const std::vector<double> deltas = c.beam_deltas(beams);
  for (int j = 0; j < beams; ++j) e.beams.push_back({positions_px[j], propagation::lambda_z_px2(deltas[j], d)});
  e.image_grid = image_grid(s, span);
  e.frequencies = r.frequencies > 0 ? r.frequencies : frequencies_for(c, span, e.image_grid, d);
  if (r.frequencies == 0) check_image_grid(s, e.image_grid, e.frequencies, span, d);
  e.term_lags = r.term_lags;
  e.pinhole = c.pinhole;
  e.pinhole_radius_px = c.pinhole_radius * e.image_grid / static_cast<double>(d);
  e.pupil = pupil_samples(c, d);
  if (s.propagation_grid > 0 && e.stop && s.propagation_grid < c.beta * d)
    throw InputError("propagation_grid", "smaller than the stop", ">= beta * pupil_px");
  e.grid = s.propagation_grid > 0 ? s.propagation_grid : automatic_propagation_grid(e);
  e.image_grid_given = s.image_grid;
  e.grid_given = s.propagation_grid;
  e.grid_bound = propagation_grid_bound(e);
  e.frequencies_given = r.frequencies;
  e.pinhole_radius_given = c.pinhole ? c.pinhole_radius : 0;
  e.pinhole_half_px = c.pinhole ? combination::Combiner::pinhole_half_of(e.pinhole_radius_px) : 0;
  e.field_half = e.stop ? disc_half(c.beta * d / 2.0) : e.pupil.half;
  e.stop_support_lags = e.stop ? stop_support_lags(c, d) : 0;
  e.threads_given = s.threads;
  e.threads_used = s.thread_count();
  return e;
}

TwoBeamSeparation two_beam_separation(const Condition& c, const Sampling& s, double requested) {
  TwoBeamSeparation t;
  t.given = requested;
  t.accepted = two_beam_separation_range(c);
  if (!t.accepted.holds(requested)) throw InputError("separation", "out of range (beams may not overlap)", t.accepted.text());
  t.used = two_beam_separation(c, requested);
  t.px = static_cast<int>(std::lround(t.used * s.pupil_px));
  return t;
}

}  // namespace pupilxt::engine
