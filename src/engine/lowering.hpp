#pragma once
// The one lowering from the physics (Condition) and the sampling (Sampling) to an engine
// configuration for beams at given pupil positions. Every geometry rule is stated here once: the
// image grid, the frequencies the MTF is kept to (the reach), the propagation grid, the pinhole's
// pixel radius, the removed Zernike modes, the two-beam separation of `simulate`.
#include <vector>

#include "engine/engine.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/sampling.hpp"

namespace pupilxt::engine {

// Whether a condition is simulated with random realisations (else one deterministic realisation
// with the terms added in power, as random beam pistons would).
bool is_random(const Condition& condition);

// N px: the sampling's, or 5000 + the layout's span (so the classical terms of any layout are
// resolved at the same 1/N per pupil px as the paper's two-beam case).
int image_grid(const Sampling& sampling, int span_px);

// The two-beam separation, beam diameters: `requested` (> 0), else the paper's 4, or beta when
// the stop is wider than 4.
double two_beam_separation(const Condition& condition, double requested);

struct LoweringRequest {
  int frequencies = 0;             // lags 0 .. frequencies - 1; 0 = N/2 or what the layout's reach needs
  std::vector<int> term_lags;      // lags at which the MTF terms are resolved (see Combiner)
};

// InputError where the sampling cannot hold this condition (a forced propagation grid smaller than
// the stop). positions_px: beam offsets along the baseline axis, ascending, px.
EngineConfig engine_config(const std::vector<int>& positions_px, const Condition& condition, const Sampling& sampling,
                           const LoweringRequest& request = {});

}  // namespace pupilxt::engine
