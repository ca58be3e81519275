// The pixel detector of the n-beam simulation (docs/detector.md, "The pixel detector"): every
// realisation's image binned onto the pixels with photon and read noise drawn per pixel, the
// bias-free power spectrum per baseline. At small size: it changes no other figure, it is the
// same for any thread count, its bias removal leaves nothing, its noise is the closed form's on the
// same images (the power spectrum's and the triple product's) and scales as the closed forms say;
// the excess noise factor.
#include <cmath>
#include <complex>
#include <optional>
#include <utility>
#include <vector>

#include <doctest/doctest.h>

#include "evaluate/control.hpp"
#include "evaluate_fixtures.hpp"
#include "pupilxt/detector.hpp"
#include "pupilxt/evaluate.hpp"

using namespace pupilxt;
using pupilxt::testing::layout_of;
using pupilxt::testing::small_options;
using cdouble = std::complex<double>;

namespace {

// Weak seeing through a stop: random (an atmosphere), small, fast.
Condition weak_seeing() {
  Condition c;
  c.alpha = 1;
  c.delta = 0.1;
  return c;
}

Detector pixel_detector(double magnitude, double read_noise_e, double excess_noise = 1) {
  Detector d;
  d.magnitude = magnitude;
  d.read_noise_e = read_noise_e;
  d.excess_noise = excess_noise;
  d.simulate_pixels = true;
  return d;
}

LayoutEvaluation run(const std::string& layout, const std::optional<Detector>& detector, long realisations = 400,
                     int threads = 2) {
  Sampling s = small_options(realisations, 16);
  s.threads = threads;
  EvaluateControl control;
  control.curves = false;
  control.pixel_detector = detector;
  return evaluate_layout(layout_of(layout), {weak_seeing()}, s, control);
}

const PixelNoise& longest(const LayoutEvaluation& e) { return e.per_condition[0].pixel_noise.back(); }

}  // namespace

TEST_CASE("the pixel detector changes no other figure: its noise has streams of its own") {
  const Detector d = pixel_detector(5, 0.7);
  const LayoutEvaluation plain = run("0,2,5", std::nullopt, 200);
  const LayoutEvaluation with = run("0,2,5", d, 200);
  CHECK(plain.per_condition[0].pixel_noise.empty());
  REQUIRE(with.per_condition[0].pixel_noise.size() == 3);
  for (std::size_t b = 0; b < 3; ++b) {
    CAPTURE(b);
    const auto& x = plain.baselines[b];
    const auto& y = with.baselines[b];
    CHECK(x.v2_measured == y.v2_measured);  // bit for bit
    CHECK(x.delta_v2 == y.delta_v2);
    CHECK(x.v2_measured_direct == y.v2_measured_direct);
  }
  CHECK(plain.per_condition[0].triangles[0].closure_phase_deg == with.per_condition[0].triangles[0].closure_phase_deg);
  // The evaluation's document is the same, but for the time it took.
  nlohmann::json a = plain.to_json(), b = with.to_json();
  a["simulation"].erase("seconds");
  b["simulation"].erase("seconds");
  CHECK(a.dump() == b.dump());
}

TEST_CASE("the pixel detector's figures are the same for any thread count") {
  const Detector d = pixel_detector(7, 3);
  const PixelNoise one = longest(run("0,2,5", d, 200, 1));
  const PixelNoise two = longest(run("0,2,5", d, 200, 2));
  CHECK(one.v2 == two.v2);
  CHECK(one.sigma_v2 == two.sigma_v2);
  CHECK(one.residual_bias == two.residual_bias);
  const PixelTriangle t1 = run("0,2,5", d, 200, 1).per_condition[0].pixel_triangles[0];
  const PixelTriangle t2 = run("0,2,5", d, 200, 2).per_condition[0].pixel_triangles[0];
  CHECK(t1.sigma_closure_phase_deg == t2.sigma_closure_phase_deg);
  CHECK(t1.sigma_t3_frame_detector == t2.sigma_t3_frame_detector);
  CHECK(t1.sigma_t3_frame_closed == t2.sigma_t3_frame_closed);
}

TEST_CASE("the pixel detector removes the noise bias and its variance is the closed form's on the same images") {
  // Photons alone (a photon counter), and read noise with an e-APD's excess noise.
  for (const auto& noise : {std::pair{0.0, 1.0}, std::pair{3.0, 1.5}}) {
    {
      const double read = noise.first, excess = noise.second;  // no structured bindings: clang 14's CAPTURE
      CAPTURE(read);
      CAPTURE(excess);
      const Detector d = pixel_detector(8, read, excess);
      const LayoutEvaluation e = run("0,2,5", d, 2000);
      for (std::size_t b = 0; b < e.baselines.size(); ++b) {
        const PixelNoise& p = e.per_condition[0].pixel_noise[b];
        CHECK(std::fabs(p.residual_bias) < 3.5 * p.residual_bias_stderr);
        // The raw power spectrum is biased: that is what the removal takes away.
        CHECK(p.v2_raw > p.v2 + 3 * p.v2_stderr);
        CHECK(p.sigma_v2_frame_detector == doctest::Approx(p.sigma_v2_frame_closed).epsilon(0.1));
        // Calibrated by its transfer, the noiseless frames give the slice's direct V^2 (pooled, not per bin).
        CHECK(p.v2_noiseless == doctest::Approx(e.baselines[b].v2_measured_direct).epsilon(0.02));
      }
      // The triple product's bias removal: the noisy frames' closure phase is the noiseless frames'.
      REQUIRE(e.per_condition[0].pixel_triangles.size() == 1);
      const PixelTriangle& t = e.per_condition[0].pixel_triangles[0];
      CHECK(std::fabs(t.residual_deg) < 3.5 * t.residual_stderr_deg);
      CHECK(t.sigma_closure_phase_deg > 0);
      // Its detection-only frame scatter sqrt<|T - T_0|^2> is the closed form's (bispectrum_noise) on
      // the same images: 10 % (2,000 frames: about 3 standard errors of a second moment this skewed).
      CHECK(t.sigma_t3_frame_detector == doctest::Approx(t.sigma_t3_frame_closed).epsilon(0.1));
      CHECK(t.sigma_t3_frame_closed > 0);
      // The evaluate document's detector section carries both (layout_error from the evaluation).
      const nlohmann::json j = layout_error(e, d).to_json();
      CHECK(j["baselines"][0].contains("monte_carlo"));
      CHECK(j["monte_carlo_triangles"].size() == 1);
    }
  }
}

TEST_CASE("the pixel detector's sigma(V^2) falls as N^-1/2 photon-limited and N^-1 read-limited, as the closed form") {
  // Photon noise only: 100 times the photons (5 magnitudes), a tenth of the detection noise.
  const PixelNoise faint = longest(run("0,2,5", pixel_detector(6, 0), 1200));
  const PixelNoise bright = longest(run("0,2,5", pixel_detector(1, 0), 1200));
  const double photon_ratio = faint.sigma_v2_frame_detector / bright.sigma_v2_frame_detector;
  CHECK(photon_ratio == doctest::Approx(faint.sigma_v2_frame_closed / bright.sigma_v2_frame_closed).epsilon(0.1));
  CHECK(photon_ratio == doctest::Approx(10).epsilon(0.1));
  // Read noise above the photons (100 e- on each of 30 pixels) but below the fringe: 2.5 times the
  // photons (1 magnitude), the noise 2.5 times smaller (the photons' 3 to 7 % of the variance aside).
  const PixelNoise dim = longest(run("0,2,5", pixel_detector(2, 100), 1200));
  const PixelNoise lit = longest(run("0,2,5", pixel_detector(1, 100), 1200));
  const double read_ratio = dim.sigma_v2_frame_detector / lit.sigma_v2_frame_detector;
  CHECK(read_ratio == doctest::Approx(dim.sigma_v2_frame_closed / lit.sigma_v2_frame_closed).epsilon(0.1));
  CHECK(read_ratio == doctest::Approx(std::pow(10.0, 0.4)).epsilon(0.1));
}

TEST_CASE("with read noise a longer layout of the same beams has the larger simulated sigma(V^2)") {
  const Detector d = pixel_detector(7, 3);
  const LayoutEvaluation short_one = run("0,2,5", d, 400);
  const LayoutEvaluation long_one = run("0,3,10", d, 400);
  CHECK(longest(long_one).pixels > longest(short_one).pixels);
  // The same shortest spacing's baseline (2 against 3 beam diameters) and the longest both noisier.
  CHECK(long_one.per_condition[0].pixel_noise.front().sigma_v2 > short_one.per_condition[0].pixel_noise.front().sigma_v2);
  CHECK(longest(long_one).sigma_v2 > longest(short_one).sigma_v2);
}

TEST_CASE("the excess noise factor multiplies the photon noise's variance by F^2 in the closed forms") {
  const std::vector<double> mu{3, 7, 1, 12, 5, 9, 2, 4};
  const auto w = dft_weights(8, 0.25);
  const auto one = power_spectrum_noise(mu, 0, w);
  const auto f = power_spectrum_noise(mu, 0, w, 1.5);
  CHECK(f.photon_bias == doctest::Approx(2.25 * one.photon_bias));
  CHECK(f.flux_variance == doctest::Approx(2.25 * one.flux_variance));
  // The independent algebra (set partitions) gives the same variance with F as the closed form.
  const auto check = power_spectrum_by_partitions(mu, 2, w, 1.5);
  CHECK(check.variance == doctest::Approx(power_spectrum_noise(mu, 2, w, 1.5).variance).epsilon(1e-10));
  CHECK(std::fabs(check.mean_residual) < 1e-9);
  // And the triple product's bias removal is exact with F (E T - value = 0).
  const auto w2 = dft_weights(8, 0.125), w3 = dft_weights(8, 0.375);
  const auto t = bispectrum_noise(mu, 2, w, w2, w3, 1.5);
  CHECK(std::abs(t.mean_residual) < 1e-9 * std::abs(t.value));
  // F = 1 is the plain Poisson count, bit for bit.
  std::vector<double> a, b;
  detect_frame(mu, 1.0, 5, 3, 0, a);
  detect_frame(mu, 1.0, 5, 3, 0, b, 1.0);
  CHECK(a == b);
}

TEST_CASE("the simulated excess noise is the closed form's") {
  std::vector<double> mu(24);
  for (std::size_t p = 0; p < mu.size(); ++p) mu[p] = 20 * (1 + 0.6 * std::cos(0.9 * static_cast<double>(p)));
  const auto w = dft_weights(24, 0.15);
  const auto sample = sample_power_spectrum(mu, 1, {w}, 20000, 11, 0, 1.47);
  const auto closed = power_spectrum_noise(mu, 1, w, 1.47);
  CHECK(std::fabs(sample[0].mean - closed.power) < 3 * sample[0].mean_se);
  CHECK(std::fabs(sample[0].variance - closed.variance) < 3 * sample[0].variance_se);
}
