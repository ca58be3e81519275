#pragma once
// Every beam of a condition stacked at one position, each pair's MTF term and the DC term
// resolved at every lag: a term depends only on its two beams' fields and moving a beam only
// shifts its terms, so these curves give any layout's (or assignment's) breakdown. Shared by
// rank's screening and assign's per-telescope propagation. Lags in pupil pixels.
#include <vector>

#include "engine/runner.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/sampling.hpp"

namespace pupilxt::engine {

// In the n-beam estimator's units n^2 <|X_t(lag)|^2> / <F>^2 (n: the stacked beams).
struct StackedCurves {
  std::vector<std::vector<double>> pair_v2, pair_v2_stderr;  // [pair (Combiner::pair_index)][lag], symmetric in lag
  std::vector<double> dc_v2, dc_v2_stderr;                   // [lag]
  long realisations = 0;
};

// The lags a curve needs to hold for offsets up to max_offset_px: all of them, capped by the
// stop's autocorrelation support, or half the image grid with a pinhole (terms N-periodic).
int stacked_lags(const Condition& condition, const Sampling& sampling, long max_offset_px, int image_grid);
// The stored lag of an offset: |offset|, folded into [0, N/2] when the terms are N-periodic.
long folded_lag(long offset_px, bool periodic, int image_grid);
// curve at offset_px (folded; 0 beyond the curve).
double curve_at(const std::vector<double>& curve, long offset_px, bool periodic, int image_grid);

// Simulates the curves of `beams` beams of `condition` (beam j with the condition's delta j).
StackedCurves stacked_term_curves(const Condition& condition, const Sampling& sampling, int beams, int image_grid,
                                  int lags, const RunControl& control);

}  // namespace pupilxt::engine
