#pragma once
// The simulation engine for one condition and one set of beam positions: shared by the full
// evaluation and by the screening curves, so both see exactly the same optics and grids.
#include <vector>

#include "pupilxt/evaluate.hpp"
#include "engine/engine.hpp"

namespace pupilxt::engine {

struct EngineRequest {
  std::vector<int> positions_px;  // beam offsets along the baseline axis
  int image_grid = 5000;          // N px
  int frequencies = 0;            // lags 0 .. frequencies - 1; 0 = N/2 or what the layout's reach needs
  std::vector<int> term_lags;
};

engine::EngineConfig engine_config(const Condition& condition, const EvaluateOptions& options,
                                       const EngineRequest& request);

// Whether a condition is simulated with random realisations (else one deterministic realisation
// with the terms added in power, as random beam pistons would).
bool is_random(const Condition& condition);

int thread_count(const EvaluateOptions& options);

}  // namespace pupilxt::engine
