// The pixel detector of the n-beam simulation: a realisation's frame, its per-baseline sums, and
// the Monte-Carlo V^2, its scatter and its noise per observation from the bins.
#include "evaluate/pixels.hpp"

#include <algorithm>
#include <cmath>

#include "engine/statistics.hpp"

namespace pupilxt::evaluate {

using cdouble = std::complex<double>;

PixelStage::PixelStage(const Detector& detector, int beams, const std::vector<double>& baselines_d, double longest_d,
                       int pupil_px, int lags, int channel, std::vector<PixelTriangleSpec> triangles)
    : detector_(detector), beams_(beams), photons_per_beam_(detector.photons_per_frame_per_telescope()),
      stream_(kDetectorStream + static_cast<std::uint64_t>(channel)),
      binning_(detector.pixels(longest_d), detector.cycles_per_pixel(1.0, longest_d), pupil_px, lags),
      triangles_(std::move(triangles)) {
  // The pitch in lambda/d is the cycles per pixel of a fringe of one cycle per lambda/d.
  for (double b : baselines_d) weights_.push_back(dft_weights(binning_.pixels(), detector.cycles_per_pixel(b, longest_d)));
}

void PixelStage::accumulate(const cdouble* slice, std::uint64_t seed, long r, std::vector<double>& mean,
                            std::vector<double>& counts, double* sums) const {
  const double read = detector_.read_noise_e, excess = detector_.excess_noise;
  binning_.bin(slice, beams_ * photons_per_beam_, mean);
  detect_frame(mean, read, seed, static_cast<std::uint64_t>(r), stream_, counts, excess);
  double flux = 0, flux0 = 0;
  for (std::size_t p = 0; p < counts.size(); ++p) {
    flux += counts[p];
    flux0 += mean[p];
  }
  sums[0] += flux;
  sums[1] += flux * flux;
  sums[2] += flux0;
  // Each baseline's estimate of the noisy frame (x) and of the noiseless one (m), formed once for
  // its power spectrum and every triangle's bispectrum.
  std::vector<cdouble> x(weights_.size()), m(weights_.size());
  for (std::size_t b = 0; b < weights_.size(); ++b) {
    x[b] = linear_estimate(counts, weights_[b]);
    m[b] = linear_estimate(mean, weights_[b]);
  }
  for (std::size_t b = 0; b < weights_.size(); ++b) {
    double* s = sums + kPixelGlobalSums + kPixelSumsPerBaseline * b;
    const RawPower raw = raw_power(counts, read, weights_[b], excess, x[b]);
    const PowerSpectrumNoise closed = power_spectrum_noise(mean, read, weights_[b], excess, m[b]);
    const double q = raw.power - raw.bias;
    s[0] += q;
    s[1] += q * q;
    s[2] += q * flux;
    s[3] += closed.power;
    s[4] += (q - closed.power) * (q - closed.power);
    s[5] += closed.variance;
    s[6] += raw.power;
  }
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const PixelTriangleSpec& c = triangles_[t];
    double* s = sums + triangle_base() + kPixelSumsPerTriangle * t;
    const cdouble y = unbiased_bispectrum(counts, read, weights_[c.ij], weights_[c.jk], weights_[c.ik], excess,
                                          {x[c.ij], x[c.jk], x[c.ik]});
    const cdouble y0 = m[c.ij] * m[c.jk] * std::conj(m[c.ik]);  // noiseless_bispectrum of the mean
    s[0] += y.real();
    s[1] += y.imag();
    s[2] += y.real() * y.real();
    s[3] += y.imag() * y.imag();
    s[4] += y.real() * y.imag();
    s[5] += y0.real();
    s[6] += y0.imag();
    s[7] += std::norm(y - y0);
    s[8] += bispectrum_noise(mean, read, weights_[c.ij], weights_[c.jk], weights_[c.ik], excess).variance;
  }
}

namespace {

// Sums pooled over every bin.
std::vector<double> pooled(const std::vector<engine::BinSums>& bins, long& realisations) {
  std::vector<double> total(bins.front().sums.size(), 0.0);
  realisations = 0;
  for (const auto& b : bins) {
    realisations += b.realisations;
    for (std::size_t i = 0; i < total.size(); ++i) total[i] += b.sums[i];
  }
  return total;
}

}  // namespace

std::vector<PixelNoise> PixelStage::figures(const std::vector<engine::BinSums>& bins, std::size_t first,
                                            const std::vector<std::size_t>& direct_index, std::size_t flux_index) const {
  long frames = 0;
  const std::vector<double> all = pooled(bins, frames);
  const double m = static_cast<double>(frames), n2 = static_cast<double>(beams_) * beams_;
  const double* g = all.data() + first;
  const double f_mean = g[0] / m, f0_mean = g[2] / m, f_var = g[1] / m - f_mean * f_mean;
  const long observation = detector_.frames_per_observation();
  std::vector<PixelNoise> out;
  for (std::size_t b = 0; b < weights_.size(); ++b) {
    const std::size_t at = first + kPixelGlobalSums + kPixelSumsPerBaseline * b;
    const double* s = all.data() + at;
    PixelNoise x;
    x.pixels = binning_.pixels();
    x.photons_per_beam = photons_per_beam_;
    x.frames = frames;
    // T: the noiseless frames' V^2 over the slice's direct V^2 (flux = the slice's MTF(0)).
    const double slice_v2 = n2 * all[direct_index[b]] * m / (all[flux_index] * all[flux_index]);
    const double noiseless_raw = n2 * s[3] / m / (f0_mean * f0_mean);
    x.transfer = noiseless_raw / slice_v2;
    const double norm = n2 / (f_mean * f_mean) / x.transfer, norm0 = n2 / (f0_mean * f0_mean) / x.transfer;
    x.v2_noiseless = norm0 * s[3] / m;
    x.v2_raw = norm * s[6] / m;
    const auto v2 = engine::over_bins(bins, [&](const engine::BinSums& bin) {
      const double r = static_cast<double>(bin.realisations), f = bin.sums[first] / r;
      return n2 * bin.sums[at] / r / (f * f) / x.transfer;
    });
    const auto residual = engine::over_bins(bins, [&](const engine::BinSums& bin) {
      const double r = static_cast<double>(bin.realisations), f0 = bin.sums[first + 2] / r;
      return n2 * (bin.sums[at] - bin.sums[at + 3]) / r / (f0 * f0) / x.transfer;
    });
    x.v2 = v2.mean, x.v2_stderr = v2.standard_error;
    x.residual_bias = residual.mean, x.residual_bias_stderr = residual.standard_error;
    const double q_mean = s[0] / m, q_var = std::max(0.0, s[1] / m - q_mean * q_mean);
    const double cov = s[2] / m - q_mean * f_mean;
    x.sigma_v2_frame = norm * std::sqrt(q_var);
    x.sigma_v2_frame_detector = norm * std::sqrt(s[4] / m);
    x.sigma_v2_frame_closed = norm * std::sqrt(s[5] / m);
    // n^2 <Q>/<F>^2 over `observation` frames, the delta method on the Monte-Carlo moments.
    const double ratio = q_mean / f_mean;
    const double var = q_var - 4 * ratio * cov + 4 * ratio * ratio * f_var;
    x.sigma_v2 = norm * std::sqrt(std::max(0.0, var) / static_cast<double>(observation));
    out.push_back(x);
  }
  return out;
}

std::vector<PixelTriangle> PixelStage::triangle_figures(const std::vector<engine::BinSums>& bins,
                                                        std::size_t first) const {
  constexpr double kDeg = 180 / 3.14159265358979323846;
  long frames = 0;
  const std::vector<double> all = pooled(bins, frames);
  const double m = static_cast<double>(frames);
  std::vector<PixelTriangle> out;
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const std::size_t at = first + triangle_base() + kPixelSumsPerTriangle * t;
    const double* s = all.data() + at;
    PixelTriangle x;
    x.beam_i = triangles_[t].i, x.beam_j = triangles_[t].j, x.beam_k = triangles_[t].k;
    const cdouble mean(s[0] / m, s[1] / m), mean0(s[5] / m, s[6] / m);
    x.closure_phase_deg = kDeg * std::arg(mean);
    x.closure_phase_noiseless_deg = kDeg * std::arg(mean0);
    const auto residual = engine::over_bins(bins, [&](const engine::BinSums& bin) {
      return kDeg * std::arg(cdouble(bin.sums[at], bin.sums[at + 1]) * std::conj(cdouble(bin.sums[at + 5], bin.sums[at + 6])));
    });
    x.residual_deg = residual.mean, x.residual_stderr_deg = residual.standard_error;
    // The frames' variance across <T>'s direction: rotate the second moments by arg <T>.
    const double c = std::cos(std::arg(mean)), sn = std::sin(std::arg(mean));
    const double var_re = s[2] / m - mean.real() * mean.real(), var_im = s[3] / m - mean.imag() * mean.imag();
    const double cov = s[4] / m - mean.real() * mean.imag();
    const double across = sn * sn * var_re + c * c * var_im - 2 * sn * c * cov;
    x.sigma_closure_phase_deg =
        kDeg * std::sqrt(std::max(0.0, across) / static_cast<double>(detector_.frames_per_observation())) / std::abs(mean);
    x.sigma_t3_frame_detector = std::sqrt(s[7] / m) / std::abs(mean0);
    x.sigma_t3_frame_closed = std::sqrt(s[8] / m) / std::abs(mean0);
    out.push_back(x);
  }
  return out;
}

}  // namespace pupilxt::evaluate
