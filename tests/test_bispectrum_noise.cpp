// The triple product's variance in closed form (src/detector/moments.cpp, the cumulant expansion):
// exact on one pixel (Poisson factorial moments), the same algebra reproduces the power spectrum's
// closed form, and the simulated detector's sample variances agree within 3 standard errors.
#include <cmath>
#include <complex>
#include <vector>

#include <doctest/doctest.h>

#include "pupilxt/detector.hpp"

using namespace pupilxt;
using cdouble = std::complex<double>;

TEST_CASE("one pixel, no read noise: T = D(D-1)(D-2) and Q = D(D-1), the Poisson factorial moments") {
  const std::vector<cdouble> one{1.0};
  for (double mu : {0.5, 3.0, 40.0}) {
    CAPTURE(mu);
    const BispectrumNoise t = bispectrum_noise({mu}, 0, one, one, one);
    // E[(D)_3^2] = mu^6 + 9 mu^5 + 18 mu^4 + 6 mu^3 (products of falling factorials).
    CHECK(t.value.real() == doctest::Approx(mu * mu * mu).epsilon(1e-12));
    CHECK(std::abs(t.mean_residual) < 1e-9 * mu * mu * mu);
    CHECK(t.variance == doctest::Approx(9 * std::pow(mu, 5) + 18 * std::pow(mu, 4) + 6 * std::pow(mu, 3)).epsilon(1e-12));
    CHECK(std::fabs(t.variance_imag) < 1e-9 * t.variance);
    const PowerSpectrumCheck q = power_spectrum_by_partitions({mu}, 0, one);
    CHECK(q.variance == doctest::Approx(4 * mu * mu * mu + 2 * mu * mu).epsilon(1e-12));
  }
}

namespace {

// Three beams at 0, 1, 3 (f = 1, 2, 3: a closing triangle) on 24 pixels, |V| = 0.7, fixed phases.
struct Pattern {
  std::vector<double> mu;
  std::vector<cdouble> w1, w2, w3;
};

Pattern pattern(double photons_per_beam) {
  Detector d;
  const std::vector<double> positions{0, 1, 3};
  const std::vector<cdouble> vis{std::polar(0.7, 0.3), std::polar(0.7, 1.1), std::polar(0.7, 0.8)};
  Pattern p;
  const int pixels = d.pixels(3);
  p.mu = fringe_pattern(d, positions, vis, photons_per_beam, pixels);
  p.w1 = dft_weights(pixels, d.cycles_per_pixel(1, 3));
  p.w2 = dft_weights(pixels, d.cycles_per_pixel(2, 3));
  p.w3 = dft_weights(pixels, d.cycles_per_pixel(3, 3));
  return p;
}

}  // namespace

TEST_CASE("the cumulant expansion reproduces the power spectrum's closed form") {
  for (double photons : {2.0, 50.0})
    for (double read : {0.0, 1.5}) {
      CAPTURE(photons);
      CAPTURE(read);
      const Pattern p = pattern(photons);
      for (const auto* w : {&p.w1, &p.w3}) {
        const PowerSpectrumNoise closed = power_spectrum_noise(p.mu, read, *w);
        const PowerSpectrumCheck check = power_spectrum_by_partitions(p.mu, read, *w);
        CHECK(check.variance == doctest::Approx(closed.variance).epsilon(1e-10));
        CHECK(std::fabs(check.mean_residual) < 1e-9 * (1 + closed.power));
      }
    }
}

TEST_CASE("the triple product's closed-form variance against the simulated detector, within 3 SE") {
  for (double photons : {3.0, 30.0})
    for (double read : {0.0, 2.0}) {
      CAPTURE(photons);
      CAPTURE(read);
      const Pattern p = pattern(photons);
      const BispectrumNoise closed = bispectrum_noise(p.mu, read, p.w1, p.w2, p.w3);
      CHECK(std::abs(closed.mean_residual) < 1e-9 * (1 + closed.variance));
      CHECK(closed.variance == doctest::Approx(closed.variance_real + closed.variance_imag).epsilon(1e-12));
      const BispectrumSample s = sample_bispectrum(p.mu, read, p.w1, p.w2, p.w3, 20000, 31, static_cast<std::uint64_t>(photons + 10 * read));
      CHECK(std::fabs(s.variance_real - closed.variance_real) < 3 * s.variance_real_se);
      CHECK(std::fabs(s.variance_imag - closed.variance_imag) < 3 * s.variance_imag_se);
    }
}
