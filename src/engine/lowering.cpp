#include "engine/lowering.hpp"

#include <algorithm>
#include <cmath>

#include <omp.h>

#include "propagation/fresnel.hpp"

namespace pupilxt::engine {

bool is_random(const Condition& c) { return c.model == BeamModel::atmosphere && c.alpha > 0; }

int thread_count(const EvaluateOptions& o) { return o.threads > 0 ? o.threads : std::max(1, omp_get_num_procs()); }

engine::EngineConfig engine_config(const Condition& c, const EvaluateOptions& o, const EngineRequest& r) {
  engine::EngineConfig e;
  const int d = o.pupil_px;
  const int beams = static_cast<int>(r.positions_px.size());
  e.pupil_px = d;
  e.atmosphere = is_random(c);
  e.alpha = c.alpha;
  e.outer_scale_d = c.outer_scale;
  if (e.atmosphere && c.tiptilt > 0) e.modes = {{2, c.tiptilt}, {3, c.tiptilt}};
  e.stop = !(std::isinf(c.beta) && c.beta > 0);
  e.beta = e.stop ? c.beta : 0;
  const std::vector<double> deltas = c.beam_deltas(beams);
  for (int j = 0; j < beams; ++j) e.beams.push_back({r.positions_px[j], propagation::lambda_z_px2(deltas[j], d)});
  e.image_grid = r.image_grid;
  if (r.frequencies > 0) {
    e.frequencies = r.frequencies;
  } else {
    const int span = *std::max_element(r.positions_px.begin(), r.positions_px.end());
    const double reach = (e.stop ? c.beta : 6.0) + 4.0;
    e.frequencies = std::max(e.image_grid / 2, span + static_cast<int>(std::ceil(reach * d)) + 1);
  }
  e.term_lags = r.term_lags;
  e.pinhole = c.pinhole;
  e.pinhole_radius_px = c.pinhole_radius * e.image_grid / static_cast<double>(d);
  e.gaussian_diameter_px = c.model == BeamModel::gaussian ? c.gaussian_diameter * d : 0.0;
  e.grid = o.propagation_grid > 0 ? o.propagation_grid : engine::automatic_propagation_grid(e);
  return e;
}

}  // namespace pupilxt::engine
