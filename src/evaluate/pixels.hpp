#pragma once
// The pixel detector of the n-beam simulation (docs/detector.md, "The pixel detector"): each
// realisation's image, its complex MTF slice binned onto the read window's pixels, is one frame;
// photon and read noise are drawn per pixel from the realisation's own detector stream, and per
// baseline the bias-free power spectrum's moments are summed like every other figure.
#include <complex>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/runner.hpp"
#include "pupilxt/detector.hpp"
#include "pupilxt/evaluate.hpp"

namespace pupilxt::evaluate {

// The detector's random streams: RandomStream(seed, realisation, 2 (kDetectorStream + channel) + 0/1),
// far from the atmosphere's streams (one per pair of beams, from 0), so switching the detector on
// changes no screen.
inline constexpr std::uint64_t kDetectorStream = std::uint64_t{1} << 40;

// What a realisation adds: [F, F^2, F_0] (the noisy frame's counts, squared, the noiseless frame's),
// then per baseline kPixelSumsPerBaseline values: Q, Q^2, Q F, |m|^2, (Q - |m|^2)^2, Var(Q | image)
// (the closed form), |X|^2 (raw); then per triangle kPixelSumsPerTriangle: Re T, Im T, (Re T)^2,
// (Im T)^2, Re T Im T, Re T_0, Im T_0, |T - T_0|^2, Var(T | image) (the closed form).
inline constexpr std::size_t kPixelGlobalSums = 3, kPixelSumsPerBaseline = 7, kPixelSumsPerTriangle = 9;

// A triangle of beams i < j < k and its baselines' indices (evaluation order): f_ij, f_jk, f_ik.
struct PixelTriangleSpec {
  int i = 0, j = 0, k = 0;
  std::size_t ij = 0, jk = 0, ik = 0;
};

class PixelStage {
 public:
  // `baselines_d`: each baseline's length in beam diameters (evaluation order); `longest_d` the
  // layout's; `pupil_px` and `lags` the engine's (its slice's length).
  PixelStage(const Detector& detector, int beams, const std::vector<double>& baselines_d, double longest_d, int pupil_px,
             int lags, int channel, std::vector<PixelTriangleSpec> triangles);
  std::size_t sum_count() const {
    return kPixelGlobalSums + kPixelSumsPerBaseline * weights_.size() + kPixelSumsPerTriangle * triangles_.size();
  }
  // Realisation r's slice (lags values) into the sums; `mean` and `counts` are the caller's scratch.
  void accumulate(const std::complex<double>* slice, std::uint64_t seed, long r, std::vector<double>& mean,
                  std::vector<double>& counts, double* sums) const;
  // The figures per baseline from the bins' sums from `first`; `direct_index(b)` and `flux_index`:
  // where the slice's direct |X|^2 of baseline b and its flux sit in the same sums (the transfer).
  std::vector<PixelNoise> figures(const std::vector<engine::BinSums>& bins, std::size_t first,
                                  const std::vector<std::size_t>& direct_index, std::size_t flux_index) const;
  std::vector<PixelTriangle> triangle_figures(const std::vector<engine::BinSums>& bins, std::size_t first) const;
  const Detector& detector() const { return detector_; }

 private:
  Detector detector_;
  int beams_;
  double photons_per_beam_;
  std::uint64_t stream_;
  PixelBinning binning_;
  std::vector<std::vector<std::complex<double>>> weights_;  // per baseline: the DFT at its fringe frequency
  std::vector<PixelTriangleSpec> triangles_;
  std::size_t triangle_base() const { return kPixelGlobalSums + kPixelSumsPerBaseline * weights_.size(); }
};

}  // namespace pupilxt::evaluate
