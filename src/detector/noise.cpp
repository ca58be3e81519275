// Detection and the power spectrum's noise: one frame's Poisson + Gaussian counts, the bias-free
// power spectrum, and its closed-form moments (Gordon & Buscher 2012's moment method, written out
// for independent pixels; the derivation is in docs/detector.md).
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "detector/poisson.hpp"
#include "pupilxt/detector.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

using cdouble = std::complex<double>;

std::vector<double> fringe_pattern(const Detector& detector, const std::vector<double>& positions_d,
                                   const std::vector<cdouble>& visibilities, double photons_per_beam, int pixels) {
  const int n = static_cast<int>(positions_d.size());
  if (n < 2) throw InputError("positions", "has fewer than 2 beams", "at least 2 beam positions");
  if (static_cast<int>(visibilities.size()) != n * (n - 1) / 2)
    throw InputError("visibilities", "has " + std::to_string(visibilities.size()) + " entries",
                     std::to_string(n * (n - 1) / 2) + " (one per pair)");
  const double longest = positions_d.back() - positions_d.front();
  std::vector<double> mean(pixels, static_cast<double>(n));
  int pair = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j, ++pair) {
      const double f = detector.cycles_per_pixel(positions_d[j] - positions_d[i], longest);
      for (int p = 0; p < pixels; ++p)
        mean[p] += 2 * std::real(visibilities[pair] * std::polar(1.0, 2 * std::numbers::pi * f * p));
    }
  for (int p = 0; p < pixels; ++p) {
    if (mean[p] < -1e-12 * n)
      throw InputError("visibilities", "give a negative intensity at pixel " + std::to_string(p),
                       "the coherent fluxes of a physical fringe pattern (|V| <= 1, a coherence matrix)");
    mean[p] = std::max(0.0, mean[p]) * photons_per_beam / pixels;
  }
  return mean;
}

std::vector<cdouble> dft_weights(int pixels, double cycles_per_pixel) {
  std::vector<cdouble> w(pixels);
  for (int p = 0; p < pixels; ++p) w[p] = std::polar(1.0, -2 * std::numbers::pi * cycles_per_pixel * p);
  return w;
}

void detect_frame(const std::vector<double>& mean_counts, double read_noise_e, std::uint64_t seed,
                  std::uint64_t frame, std::uint64_t stream, std::vector<double>& counts, double excess_noise) {
  atmosphere::RandomStream photons(seed, frame, 2 * stream);
  atmosphere::RandomStream reads(seed, frame, 2 * stream + 1);  // its own stream: a fixed draw count
  const double f2 = excess_noise * excess_noise;  // 1 exactly for a photon counter: the same bits
  counts.resize(mean_counts.size());
  for (std::size_t p = 0; p < mean_counts.size(); ++p)
    counts[p] = f2 * static_cast<double>(detector::poisson(photons, mean_counts[p] / f2)) + read_noise_e * reads.normal();
}

cdouble linear_estimate(const std::vector<double>& counts, const std::vector<cdouble>& weights) {
  cdouble x = 0;
  for (std::size_t p = 0; p < counts.size(); ++p) x += weights[p] * counts[p];
  return x;
}

RawPower raw_power(const std::vector<double>& counts, double read_noise_e, const std::vector<cdouble>& weights,
                   double excess_noise) {
  return raw_power(counts, read_noise_e, weights, excess_noise, linear_estimate(counts, weights));
}

RawPower raw_power(const std::vector<double>& counts, double read_noise_e, const std::vector<cdouble>& weights,
                   double excess_noise, cdouble estimate) {
  const double f2 = excess_noise * excess_noise;
  RawPower out;
  for (std::size_t p = 0; p < counts.size(); ++p) out.bias += std::norm(weights[p]) * (f2 * counts[p] + read_noise_e * read_noise_e);
  out.power = std::norm(estimate);
  return out;
}

double unbiased_power(const std::vector<double>& counts, double read_noise_e, const std::vector<cdouble>& weights,
                      double excess_noise) {
  const RawPower raw = raw_power(counts, read_noise_e, weights, excess_noise);
  return raw.power - raw.bias;
}

namespace {

// Sums of powers of a sample's deviations from a shift near its mean (keeps the cancellation small):
// mean, its standard error, the sample variance and its standard error sqrt((m4 - s^4) / M).
struct ShiftedMoments {
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  void add(double d) {
    s1 += d;
    s2 += d * d;
    s3 += d * d * d;
    s4 += d * d * d * d;
  }
  double mean(long frames) const { return s1 / static_cast<double>(frames); }
  double variance(long frames) const {
    const double m = static_cast<double>(frames), e1 = s1 / m;
    return (s2 / m - e1 * e1) * m / (m - 1);
  }
  double mean_se(long frames) const { return std::sqrt(std::max(0.0, variance(frames)) / static_cast<double>(frames)); }
  double variance_se(long frames) const {
    const double m = static_cast<double>(frames), e1 = s1 / m, e2 = s2 / m, e3 = s3 / m, e4 = s4 / m;
    const double central4 = e4 - 4 * e3 * e1 + 6 * e2 * e1 * e1 - 3 * e1 * e1 * e1 * e1;
    const double var = variance(frames);
    return std::sqrt(std::max(0.0, central4 - var * var) / m);
  }
};

struct Triple {
  cdouble unbiased, raw;
};

// The frame's estimates x = (X1, X2, X3) given (linear_estimate of the frame by w1, w2, w3): the
// bias sums need the pixels again, the estimates not.
Triple triple_product(const std::vector<double>& d, double read_noise_e, const std::vector<cdouble>& w1,
                      const std::vector<cdouble>& w2, const std::vector<cdouble>& w3, double excess_noise,
                      const std::array<cdouble, 3>& x) {
  const double s2 = read_noise_e * read_noise_e, f2 = excess_noise * excess_noise;
  cdouble s12 = 0, s13 = 0, s23 = 0, s123 = 0;
  for (std::size_t p = 0; p < d.size(); ++p) {
    const cdouble u3 = std::conj(w3[p]);
    const double v = f2 * d[p] + s2;
    s12 += w1[p] * w2[p] * v;
    s13 += w1[p] * u3 * v;
    s23 += w2[p] * u3 * v;
    s123 += w1[p] * w2[p] * u3 * (2 * f2 * f2 * d[p] + 3 * f2 * s2);
  }
  // conj(X3) is the sum of conj(w3) D to the bit (negation is exact).
  const cdouble x1 = x[0], x2 = x[1], x3 = std::conj(x[2]);
  const cdouble raw = x1 * x2 * x3;
  return {raw - s12 * x3 - s13 * x2 - s23 * x1 + s123, raw};
}

Triple triple_product(const std::vector<double>& d, double read_noise_e, const std::vector<cdouble>& w1,
                      const std::vector<cdouble>& w2, const std::vector<cdouble>& w3, double excess_noise) {
  return triple_product(d, read_noise_e, w1, w2, w3, excess_noise,
                        {linear_estimate(d, w1), linear_estimate(d, w2), linear_estimate(d, w3)});
}

}  // namespace

cdouble unbiased_bispectrum(const std::vector<double>& counts, double read_noise_e, const std::vector<cdouble>& w1,
                            const std::vector<cdouble>& w2, const std::vector<cdouble>& w3, double excess_noise) {
  return triple_product(counts, read_noise_e, w1, w2, w3, excess_noise).unbiased;
}

cdouble unbiased_bispectrum(const std::vector<double>& counts, double read_noise_e, const std::vector<cdouble>& w1,
                            const std::vector<cdouble>& w2, const std::vector<cdouble>& w3, double excess_noise,
                            const std::array<cdouble, 3>& estimates) {
  return triple_product(counts, read_noise_e, w1, w2, w3, excess_noise, estimates).unbiased;
}

cdouble noiseless_bispectrum(const std::vector<double>& mu, const std::vector<cdouble>& w1,
                             const std::vector<cdouble>& w2, const std::vector<cdouble>& w3) {
  return linear_estimate(mu, w1) * linear_estimate(mu, w2) * std::conj(linear_estimate(mu, w3));
}

BispectrumSample sample_bispectrum(const std::vector<double>& mean_counts, double read_noise_e,
                                   const std::vector<cdouble>& w1, const std::vector<cdouble>& w2,
                                   const std::vector<cdouble>& w3, long frames, std::uint64_t seed,
                                   std::uint64_t stream, double excess_noise) {
  // Sums about the noiseless value keep the cancellation small; parts summed separately.
  const cdouble shift = noiseless_bispectrum(mean_counts, w1, w2, w3);
  ShiftedMoments re, im, raw_re, raw_im;
  std::vector<double> counts;
  for (long f = 0; f < frames; ++f) {
    detect_frame(mean_counts, read_noise_e, seed, static_cast<std::uint64_t>(f), stream, counts, excess_noise);
    const Triple t = triple_product(counts, read_noise_e, w1, w2, w3, excess_noise);
    const cdouble a = t.unbiased - shift, b = t.raw - shift;
    re.add(a.real());
    im.add(a.imag());
    raw_re.add(b.real());
    raw_im.add(b.imag());
  }
  BispectrumSample out;
  out.mean = shift + cdouble(re.mean(frames), im.mean(frames));
  out.raw_mean = shift + cdouble(raw_re.mean(frames), raw_im.mean(frames));
  out.mean_se_real = re.mean_se(frames);
  out.mean_se_imag = im.mean_se(frames);
  out.raw_se_real = raw_re.mean_se(frames);
  out.raw_se_imag = raw_im.mean_se(frames);
  out.variance_real = re.variance(frames);
  out.variance_real_se = re.variance_se(frames);
  out.variance_imag = im.variance(frames);
  out.variance_imag_se = im.variance_se(frames);
  return out;
}

PowerSpectrumNoise power_spectrum_noise(const std::vector<double>& mu, double read_noise_e,
                                        const std::vector<cdouble>& w, double excess_noise) {
  return power_spectrum_noise(mu, read_noise_e, w, excess_noise, linear_estimate(mu, w));
}

PowerSpectrumNoise power_spectrum_noise(const std::vector<double>& mu, double read_noise_e,
                                        const std::vector<cdouble>& w, double excess_noise, cdouble m) {
  // D_p = mu_p + e_p, e_p with variance v_p = F^2 mu_p + s^2 and third and fourth cumulants
  // k3 = F^4 mu_p, k4 = F^6 mu_p (Poisson, F = 1; the Gaussian read noise adds to the variance
  // only). With m = sum w_p mu_p, a_p = 2 Re(conj(m) w_p) and c_p = |w_p|^2, the bias estimate
  // sum c (F^2 D + s^2) = E|Z|^2 + F^2 sum c e, so Q - |m|^2 = sum g_p e_p + [|Z|^2 - E|Z|^2],
  // g = a - F^2 c, Z = sum w_p e_p, and
  //   Var Q = sum g^2 v + 2 sum g c k3 + sum c^2 k4 + (sum c v)^2 + |sum w^2 v|^2,
  //   Cov(Q, F) = sum g v + sum c k3.
  const double s2 = read_noise_e * read_noise_e, f2 = excess_noise * excess_noise;
  PowerSpectrumNoise out;
  out.power = std::norm(m);
  double linear = 0, skew = 0, kurt = 0, cv = 0, cov = 0;
  cdouble w2v = 0;
  for (std::size_t p = 0; p < mu.size(); ++p) {
    const double v = f2 * mu[p] + s2, k3 = f2 * f2 * mu[p];
    const double c = std::norm(w[p]);
    const double g = 2 * std::real(std::conj(m) * w[p]) - f2 * c;
    linear += g * g * v;
    skew += g * c * k3;
    kurt += c * c * f2 * k3;
    cv += c * v;
    w2v += w[p] * w[p] * v;
    cov += g * v + c * k3;
    out.photon_bias += c * f2 * mu[p];
    out.read_bias += c * s2;
    out.flux += mu[p];
    out.flux_variance += v;
  }
  out.variance = linear + 2 * skew + kurt + cv * cv + std::norm(w2v);
  out.covariance_flux = cov;
  return out;
}

SquaredVisibilityNoise squared_visibility_noise(const PowerSpectrumNoise& noise, int beams, long frames) {
  SquaredVisibilityNoise out;
  const double n2 = static_cast<double>(beams) * beams;
  const double f = noise.flux;
  const double ratio = noise.power / f;
  out.v2 = n2 * noise.power / (f * f);
  out.sigma_frame = n2 * std::sqrt(noise.variance) / (f * f);
  // Delta method for n^2 <Q>/<F>^2: d/dQ = 1/F^2, d/dF = -2Q/F^3.
  const double var = noise.variance - 4 * ratio * noise.covariance_flux + 4 * ratio * ratio * noise.flux_variance;
  out.sigma = n2 * std::sqrt(std::max(0.0, var) / static_cast<double>(frames)) / (f * f);
  out.bias_removed = n2 * (noise.photon_bias + noise.read_bias) / (f * f);
  return out;
}

std::vector<PowerSpectrumSample> sample_power_spectrum(const std::vector<double>& mean_counts, double read_noise_e,
                                                       const std::vector<std::vector<cdouble>>& weights, long frames,
                                                       std::uint64_t seed, std::uint64_t stream, double excess_noise) {
  // Shifted sums (about the closed-form |m|^2 of each estimator) keep the variance's cancellation small.
  const std::size_t k = weights.size();
  std::vector<double> shift(k);
  std::vector<ShiftedMoments> q(k), raw(k);
  for (std::size_t b = 0; b < k; ++b) shift[b] = power_spectrum_noise(mean_counts, read_noise_e, weights[b], excess_noise).power;
  std::vector<double> counts;
  for (long f = 0; f < frames; ++f) {
    detect_frame(mean_counts, read_noise_e, seed, static_cast<std::uint64_t>(f), stream, counts, excess_noise);
    for (std::size_t b = 0; b < k; ++b) {
      const RawPower frame = raw_power(counts, read_noise_e, weights[b], excess_noise);
      q[b].add(frame.power - frame.bias - shift[b]);
      raw[b].add(frame.power - shift[b]);
    }
  }
  std::vector<PowerSpectrumSample> out(k);
  for (std::size_t b = 0; b < k; ++b) {
    out[b].mean = shift[b] + q[b].mean(frames);
    out[b].mean_se = q[b].mean_se(frames);
    out[b].variance = q[b].variance(frames);
    out[b].variance_se = q[b].variance_se(frames);
    out[b].raw_mean = shift[b] + raw[b].mean(frames);
    out[b].raw_se = raw[b].mean_se(frames);
  }
  return out;
}

namespace {

// The closed-form moments of one baseline's estimator averaged over the fringe's phase (the
// atmosphere's piston): 16 equally spaced phases average the moments (trigonometric polynomials of
// degree <= 4 in the phase) exactly. The frame-to-frame spread of |m|^2 with the phase (large at
// Nyquist, where the estimator is real) adds to Q's variance; `unit_power` is E|m|^2 at V = 1.
PowerSpectrumNoise phase_averaged_moments(int beams, double photons, int pixels, double f, double v, double read,
                                          double excess_noise, double& unit_power) {
  constexpr int kPhases = 16;
  const auto w = dft_weights(pixels, f);
  PowerSpectrumNoise mean;
  double power2 = 0;
  unit_power = 0;
  std::vector<double> mu(pixels), unit(pixels);
  for (int k = 0; k < kPhases; ++k) {
    const double phase = 2 * std::numbers::pi * k / kPhases;
    for (int p = 0; p < pixels; ++p) {
      const double fringe = 2 * std::cos(2 * std::numbers::pi * f * p + phase);
      mu[p] = photons / pixels * (beams + v * fringe);
      unit[p] = photons / pixels * fringe;
    }
    const PowerSpectrumNoise m = power_spectrum_noise(mu, read, w, excess_noise);
    mean.power += m.power / kPhases;
    power2 += m.power * m.power / kPhases;
    mean.photon_bias += m.photon_bias / kPhases;
    mean.read_bias += m.read_bias / kPhases;
    mean.variance += m.variance / kPhases;
    mean.covariance_flux += m.covariance_flux / kPhases;
    mean.flux += m.flux / kPhases;
    mean.flux_variance += m.flux_variance / kPhases;
    unit_power += power_spectrum_noise(unit, 0, w).power / kPhases;
  }
  mean.variance += std::max(0.0, power2 - mean.power * mean.power);
  return mean;
}

}  // namespace

BaselineNoise baseline_noise(const Detector& detector, int beams, double baseline_d, double longest_baseline_d,
                             double v2) {
  BaselineNoise out;
  out.spatial_frequency = baseline_d;
  out.v2 = v2;
  out.photons_per_beam = detector.photons_per_frame_per_telescope();
  out.pixels = detector.pixels(longest_baseline_d);
  const double f = detector.cycles_per_pixel(baseline_d, longest_baseline_d);
  const double v = std::sqrt(std::clamp(v2, 0.0, 1.0));
  double unit_power = 0;
  const PowerSpectrumNoise moments =
      phase_averaged_moments(beams, out.photons_per_beam, out.pixels, f, v, detector.read_noise_e, detector.excess_noise,
                             unit_power);
  // The pixelated estimator's transfer: E|m|^2 = T N^2 V^2 (T = 1 away from Nyquist, 2 at it); a
  // calibrator sees the same T, so the calibrated sigma is the raw one over T.
  out.transfer = unit_power / (out.photons_per_beam * out.photons_per_beam);
  const SquaredVisibilityNoise noise = squared_visibility_noise(moments, beams, detector.frames_per_observation());
  const double scale = static_cast<double>(beams) * beams / (moments.flux * moments.flux) / out.transfer;
  out.photon_bias = scale * moments.photon_bias;
  out.read_bias = scale * moments.read_bias;
  out.sigma_v2 = noise.sigma / out.transfer;
  out.sigma_v2_frame = noise.sigma_frame / out.transfer;
  return out;
}

double crossover_magnitude(Detector detector, int beams, double baseline_d, double longest_baseline_d, double v2,
                           double bias) {
  auto excess = [&](double magnitude) {
    detector.magnitude = magnitude;
    return baseline_noise(detector, beams, baseline_d, longest_baseline_d, v2).sigma_v2 - std::fabs(bias);
  };
  double bright = -5, faint = 25;
  if (!(excess(bright) < 0 && excess(faint) > 0)) return std::nan("");
  for (int k = 0; k < 60; ++k) {  // sigma grows with the magnitude: 30 / 2^60 in magnitude
    const double mid = 0.5 * (bright + faint);
    (excess(mid) < 0 ? bright : faint) = mid;
  }
  return 0.5 * (bright + faint);
}

nlohmann::json to_json(const BaselineNoise& n) {
  return {{"spatial_frequency", n.spatial_frequency}, {"v2", n.v2},
          {"photons_per_beam_per_frame", n.photons_per_beam}, {"pixels", n.pixels},
          {"photon_bias_removed", n.photon_bias}, {"read_bias_removed", n.read_bias},
          {"sigma_v2", n.sigma_v2}, {"sigma_v2_frame", n.sigma_v2_frame}, {"estimator_transfer", n.transfer}};
}

}  // namespace pupilxt
