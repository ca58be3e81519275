#pragma once
// The engine-level evaluation's control, internal to the verbs (rank, assign and the band build on
// it): the run's Control plus the evaluation's own switches. The public surface is Control and
// EvaluateOptions (pupilxt/evaluate.hpp); tests and tools that set a switch include this header.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "pupilxt/evaluate.hpp"

namespace pupilxt {

struct EvaluateControl : Control {
  EvaluateControl() = default;
  explicit EvaluateControl(const Control& control) : Control(control) {}
  bool curves = true;                        // also the measured V^2 over all spatial frequencies
  bool object_terms = false;                 // also TriangleClosure::object_terms (a point source only)
  // Per pair of pupil positions (Combiner::pair_index order: (0,1), (0,2), ..., (n-2,n-1)): the
  // object's complex visibility on the sky baseline feeding it; empty = a point source.
  std::vector<std::complex<double>> object_visibility;
  // The pixel detector (docs/detector.md): each random condition's realisations imaged onto this
  // detector's pixels with their noise (PixelNoise); none: the sums and every figure as without it.
  // The noise is drawn from streams of the realisation's seed apart from the atmosphere's, channel
  // `pixel_channel`'s own (a band's channels see independent noise).
  std::optional<Detector> pixel_detector;
  int pixel_channel = 0;
};

// evaluate_layout (pupilxt/evaluate.hpp) with the evaluation's switches.
LayoutEvaluation evaluate_layout(const Layout& layout, const std::vector<Condition>& envelope,
                                 const Sampling& sampling, const EvaluateControl& control, const std::string& name = "");

}  // namespace pupilxt
