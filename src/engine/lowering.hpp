#pragma once
// The one lowering from the physics (Condition) and the sampling (Sampling) to an engine
// configuration for beams at given pupil positions. Every geometry rule is stated here once: the
// image grid, the frequencies the MTF is kept to (the reach), the propagation grid, the pinhole's
// pixel radius, the removed Zernike modes, the two-beam separation of `simulate` and its bounds,
// the stop's support.
#include <vector>

#include "engine/engine.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/fields.hpp"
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

// The two-beam separations `simulate` accepts, beam diameters: wide enough that the beams (and,
// with a stop, the stops) do not overlap, at most 50; 0 = two_beam_separation's default.
Range two_beam_separation_range(const Condition& condition);

// simulate's two beams: the separation given (0 = the default), the one used (beam diameters),
// beam 2's offset in pupil px, and the range accepted. InputError where the beams would overlap
// (or beyond 50 d).
struct TwoBeamSeparation {
  double given = 0, used = 0;   // beam diameters
  int px = 0;                   // round(used * pupil_px)
  Range accepted;
};
TwoBeamSeparation two_beam_separation(const Condition& condition, const Sampling& sampling, double requested);

// Lags (px, from 0) within the stop's autocorrelation support: with a stop, every MTF term lies
// inside it.
int stop_support_lags(const Condition& condition, int pupil_px);

// The no-wrap bound of the periodic propagation grid for these beams, px (DESIGN.md): with a stop
// pi delta d^2 / 8 + (beta + 1) d / 2 for the most propagated beam; without one, what the largest
// relative propagation between two beams needs over the output lags.
long propagation_grid_bound(const EngineConfig& config);
// 16x the bound (the cost does not depend on G), at least 8192, rounded up to a fast length.
long automatic_propagation_grid(const EngineConfig& config);

struct LoweringRequest {
  int frequencies = 0;             // lags 0 .. frequencies - 1; 0 = N/2 or what the layout's reach needs
  std::vector<int> term_lags;      // lags at which the MTF terms are resolved (see Combiner)
};

// InputError where the sampling cannot hold this condition (a forced propagation grid smaller than
// the stop). positions_px: beam offsets along the baseline axis, ascending, px. The result holds
// every derived quantity of the run with the given value beside the used one (EngineConfig).
EngineConfig engine_config(const std::vector<int>& positions_px, const Condition& condition, const Sampling& sampling,
                           const LoweringRequest& request = {});

}  // namespace pupilxt::engine
