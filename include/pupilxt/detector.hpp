#pragma once
// The detector of a dispersed image-plane combiner and its noise: photons per frame from a target's
// magnitude in a band, the fringe window on detector pixels, Poisson photon noise plus Gaussian read
// noise per pixel per frame (seeded streams, bit-identical for any thread count), and the power
// spectrum of a linear fringe estimator with its noise biases removed and its variance (Gordon &
// Buscher 2012, A&A 541, A46: the moment method for any linear estimator, Poisson + Gaussian noise).
#include <array>
#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/fields.hpp"

namespace pupilxt {

enum class Band { J, H, K };

// A photometric band: Cohen, Wheaton & Megeath 2003 (AJ 126, 1090), the 2MASS absolute calibration,
// their Table 2: isophotal wavelength, bandwidth and the zero-magnitude flux density F_nu (Jy).
// J 1.235 um, 0.162 um, 1594 Jy; H 1.662 um, 0.251 um, 1024 Jy; Ks 2.159 um, 0.262 um, 666.7 Jy.
struct BandZeroPoint {
  Band band;
  const char* name;
  double wavelength_um;   // isophotal
  double bandwidth_um;
  double zero_point_jy;   // F_nu of magnitude 0
};
const BandZeroPoint& band_zero_point(Band band);
// "J", "H", "K" (or "Ks"), any case; anything else is an InputError naming `field`.
Band band_from_name(const std::string& name, const std::string& field);

// One detector and observation. Defaults: MIRC-X-like (CHARA; Anugu et al. 2020, AJ 160, 158; the
// C-RED ONE e-APD camera, Lanthermann et al. 2019): H band, R = 50 (the prism), sub-electron read
// noise, frames of a few ms; see docs/detector.md for which value comes from where.
struct Detector {
  double magnitude = 5.0;              // target magnitude in the band, [-5, 25]
  Band band = Band::H;
  double resolution = 50.0;            // R = lambda / (channel bandwidth), [1, 100000]
  double throughput = 0.03;            // star to detected photo-electron, per telescope, (0, 1]
  double read_noise_e = 0.7;           // e- rms per pixel per frame, [0, 1000]
  double frame_time_ms = 2.5;          // one short exposure, [0.01, 100000] ms
  double observation_time_s = 300.0;   // frames averaged: floor(observation / frame), [frame, 1e6] s
  double telescope_diameter_m = 1.0;   // collecting diameter (CHARA: 1 m), [0.01, 100] m
  double pixels_per_fringe = 2.0;      // pixels per fringe period of the longest baseline, [2, 100] (2 = Nyquist)
  double window_lambda_over_d = 3.0;   // full width of the read window along the fringes, in lambda/d, [0.5, 100]
                                       // (3: the Airy core, 2.44, plus a margin)
  double excess_noise = 1.0;           // the camera's excess noise factor F (an avalanche gain's), [1, 10]:
                                       // the photon noise's variance times F^2 (1 = a photon counter)
  bool simulate_pixels = false;        // evaluate: each realisation's image binned onto the pixels, noise
                                       // drawn per pixel per frame (the Monte-Carlo V^2 beside the closed form)

  // InputError naming `prefix` + the key and the accepted range.
  void validate(const std::string& prefix = "detector.") const;
  static Table<Detector> field_table();  // every field once: pupilxt/fields.hpp
  // A JSON object of the table's keys (to_json's; any subset, the rest default) read and checked;
  // InputError naming `field`.key (the key alone for an empty `field`) for an unknown key, a wrong
  // type or a value out of range.
  static Detector from_json(const nlohmann::json& json, const std::string& field);
  // Photo-electrons per frame from one telescope in one channel of width lambda/R: F_nu 10^(-0.4 m)
  // / (h R) * area * throughput * frame time. F_nu is taken flat across the band, so every channel
  // gets the same count (a channel spans c/(lambda R) Hz of photons of energy h c / lambda).
  double photons_per_frame_per_telescope() const;
  long frames_per_observation() const;  // >= 1
  // Channel centres across the band: round(R * bandwidth / wavelength) channels (at least 1), equal widths.
  std::vector<double> channel_wavelengths_um() const;
  // Pixels read along the fringes for a layout whose longest baseline is `longest_baseline_d` beam
  // diameters: ceil(window * longest * pixels_per_fringe) (lambda/d holds `longest` fringe periods).
  int pixels(double longest_baseline_d) const;
  // Fringe frequency of a baseline `baseline_d` beam diameters long, cycles per pixel.
  double cycles_per_pixel(double baseline_d, double longest_baseline_d) const;
  nlohmann::json to_json() const;
};

// The mean photo-electrons per pixel of an n-beam fringe pattern, every beam `photons_per_beam`
// spread evenly over `pixels`: mu_p = photons_per_beam / P * [n + 2 sum_{i<j} Re(V_ij e^{2 pi i
// f_ij p})], f_ij = cycles_per_pixel(x_j - x_i); V in pair order (0,1), (0,2), ..., (n-2, n-1) (the
// coherent flux of each pair, its pistons included). InputError when a pixel's mean is negative
// (the V_ij are not a coherence matrix).
std::vector<double> fringe_pattern(const Detector& detector, const std::vector<double>& positions_d,
                                   const std::vector<std::complex<double>>& visibilities,
                                   double photons_per_beam, int pixels);

// The DFT weights of a linear fringe estimator at `cycles_per_pixel`: w_p = exp(-2 pi i f p).
std::vector<std::complex<double>> dft_weights(int pixels, double cycles_per_pixel);

// One frame on the detector: counts_p = F^2 Poisson(mean_p / F^2) + N(0, read_noise^2), drawn from
// the stream of (seed, frame, stream) alone, so a frame does not depend on which thread draws it.
// F = `excess_noise`: an avalanche gain's excess noise as an effective photon counter of mean/F^2
// events of F^2 electrons each (mean kept, variance F^2 mean, k-th cumulant F^(2k-2) mean); F = 1 is
// the plain Poisson count, bit for bit.
void detect_frame(const std::vector<double>& mean_counts, double read_noise_e, std::uint64_t seed,
                  std::uint64_t frame, std::uint64_t stream, std::vector<double>& counts, double excess_noise = 1);

// The power spectrum of one frame's linear estimate X = sum_p w_p D_p with the noise biases removed
// (Gordon & Buscher 2012): Q = |X|^2 - sum_p |w_p|^2 (F^2 D_p + sigma^2), unbiased for |E X|^2 (F the
// excess noise factor: the photon variance is F^2 mean).
double unbiased_power(const std::vector<double>& counts, double read_noise_e,
                      const std::vector<std::complex<double>>& weights, double excess_noise = 1);

// One frame's |X|^2 and the bias estimated from the same frame, sum_p |w_p|^2 (F^2 D_p + sigma^2):
// their difference is unbiased_power.
struct RawPower {
  double power = 0, bias = 0;
};
RawPower raw_power(const std::vector<double>& counts, double read_noise_e, const std::vector<std::complex<double>>& weights,
                   double excess_noise = 1);
// The frame's linear estimate X = sum_p w_p D_p (of a mean pattern: m). The overloads below that
// take it formed (an n-beam frame's baselines feed both the power spectrum and every triangle's
// bispectrum: each estimate formed once per frame) give the same bits as those that form it.
std::complex<double> linear_estimate(const std::vector<double>& counts, const std::vector<std::complex<double>>& weights);
RawPower raw_power(const std::vector<double>& counts, double read_noise_e, const std::vector<std::complex<double>>& weights,
                   double excess_noise, std::complex<double> estimate);

// The triple product of three linear estimates, X1 X2 conj(X3) (f3 = f1 + f2 for a closing triangle),
// with its noise biases removed by the same moment method: with u = (w1, w2, conj w3) and
// S_ab = sum_p u_a u_b (F^2 D_p + sigma^2) (F the excess noise factor),
//   T = X1 X2 conj(X3) - S_12 conj(X3) - S_13 X2 - S_23 X1 + sum_p u1 u2 u3 (2 F^4 D_p + 3 F^2 sigma^2),
// unbiased for m1 m2 conj(m3) (for the DFT without read noise: Wirnitzer 1985's
// X1 X2 X3* - |X1|^2 - |X2|^2 - |X3|^2 + 2N).
std::complex<double> unbiased_bispectrum(const std::vector<double>& counts, double read_noise_e,
                                         const std::vector<std::complex<double>>& w1,
                                         const std::vector<std::complex<double>>& w2,
                                         const std::vector<std::complex<double>>& w3, double excess_noise = 1);
// The same with the frame's estimates (linear_estimate by w1, w2, w3; not conjugated) formed.
std::complex<double> unbiased_bispectrum(const std::vector<double>& counts, double read_noise_e,
                                         const std::vector<std::complex<double>>& w1,
                                         const std::vector<std::complex<double>>& w2,
                                         const std::vector<std::complex<double>>& w3, double excess_noise,
                                         const std::array<std::complex<double>, 3>& estimates);
// The noiseless triple product m1 m2 conj(m3) of a mean pattern.
std::complex<double> noiseless_bispectrum(const std::vector<double>& mean_counts,
                                          const std::vector<std::complex<double>>& w1,
                                          const std::vector<std::complex<double>>& w2,
                                          const std::vector<std::complex<double>>& w3);

// The triple product's noise in closed form (src/detector/moments.cpp): T (unbiased_bispectrum) is a
// polynomial of degree 3 in the pixels' deviations; its moments follow from the joint cumulants of
// linear forms of independent pixels (Poisson: every cumulant mu_p, F^(2k-2) mu_p with an excess noise
// factor F; read noise adds sigma^2 to the second) summed over set partitions — the moment method of Gordon & Buscher 2012 to third order.
// One frame: E T = value (mean_residual = E T - value, zero by construction: a check), E|T - value|^2,
// and the variances of its real and imaginary parts.
struct BispectrumNoise {
  std::complex<double> value;          // m1 m2 conj(m3)
  std::complex<double> mean_residual;  // E T - value (0 up to rounding)
  double variance = 0, variance_real = 0, variance_imag = 0;
};
BispectrumNoise bispectrum_noise(const std::vector<double>& mean_counts, double read_noise_e,
                                 const std::vector<std::complex<double>>& w1, const std::vector<std::complex<double>>& w2,
                                 const std::vector<std::complex<double>>& w3, double excess_noise = 1);
// The power spectrum's Q by the same cumulant expansion: E Q - |m|^2 and Var Q, one frame (a check
// of power_spectrum_noise's closed form by independent algebra).
struct PowerSpectrumCheck {
  double mean_residual = 0, variance = 0;
};
PowerSpectrumCheck power_spectrum_by_partitions(const std::vector<double>& mean_counts, double read_noise_e,
                                                const std::vector<std::complex<double>>& weights, double excess_noise = 1);

// The closed forms for one linear estimator on independent pixels (mean mu_p, Poisson cumulants
// kappa_2..4 = mu_p, times F^2, F^4, F^6 with an excess noise factor F, plus Gaussian read noise
// sigma): the moment method of Gordon & Buscher 2012.
struct PowerSpectrumNoise {
  double power = 0;          // |m|^2, m = sum_p w_p mu_p (the noiseless estimate)
  double photon_bias = 0;    // E|X|^2 - |m|^2 from photons: F^2 sum_p |w_p|^2 mu_p
  double read_bias = 0;      // from read noise: sigma^2 sum_p |w_p|^2 (DFT: pixels * sigma^2)
  double variance = 0;       // Var(Q) of the unbiased estimator, one frame
  double covariance_flux = 0;  // Cov(Q, F), F = sum_p D_p (the flux that normalises V^2)
  double flux = 0;           // E F = sum_p mu_p
  double flux_variance = 0;  // Var F = sum_p (F^2 mu_p + sigma^2)
};
PowerSpectrumNoise power_spectrum_noise(const std::vector<double>& mean_counts, double read_noise_e,
                                        const std::vector<std::complex<double>>& weights, double excess_noise = 1);
// The same with m = linear_estimate(mean_counts, weights) formed.
PowerSpectrumNoise power_spectrum_noise(const std::vector<double>& mean_counts, double read_noise_e,
                                        const std::vector<std::complex<double>>& weights, double excess_noise,
                                        std::complex<double> m);

// V^2 of one baseline over an observation of `frames` frames, n beams: V^2 = n^2 <Q> / <F>^2 and its
// standard error by the delta method from the closed forms (Q's variance, F's, their covariance).
struct SquaredVisibilityNoise {
  double v2 = 0;            // n^2 |m|^2 / F^2 (noiseless)
  double sigma_frame = 0;   // one frame's sigma(V^2), flux known: n^2 sqrt(Var Q) / F^2
  double sigma = 0;         // the observation's sigma(V^2), flux measured on the same frames
  double bias_removed = 0;  // the bias the raw estimator would have had: n^2 (photon + read) / F^2
};
SquaredVisibilityNoise squared_visibility_noise(const PowerSpectrumNoise& noise, int beams, long frames);

// The simulated detector's moments: `frames` frames of `mean_counts` (frame f from the stream of
// (seed, f, stream)), each estimator's unbiased power Q and raw |X|^2 per frame. Sums in frame order:
// the same numbers for any caller's thread count.
struct PowerSpectrumSample {
  double mean = 0, mean_se = 0;          // <Q> and its standard error
  double variance = 0, variance_se = 0;  // the sample variance of Q, its standard error sqrt((m4 - s^4)/M)
  double raw_mean = 0, raw_se = 0;       // <|X|^2> and its standard error
};
// The simulated detector's triple product over `frames` frames (streams as sample_power_spectrum's):
// the mean of the unbiased T and of the raw X1 X2 conj(X3), with standard errors of each part.
struct BispectrumSample {
  std::complex<double> mean, raw_mean;
  double mean_se_real = 0, mean_se_imag = 0, raw_se_real = 0, raw_se_imag = 0;
  // The unbiased T's sample variances of the real and imaginary parts and their standard errors.
  double variance_real = 0, variance_real_se = 0, variance_imag = 0, variance_imag_se = 0;
};
BispectrumSample sample_bispectrum(const std::vector<double>& mean_counts, double read_noise_e,
                                   const std::vector<std::complex<double>>& w1,
                                   const std::vector<std::complex<double>>& w2,
                                   const std::vector<std::complex<double>>& w3, long frames, std::uint64_t seed,
                                   std::uint64_t stream, double excess_noise = 1);
std::vector<PowerSpectrumSample> sample_power_spectrum(const std::vector<double>& mean_counts, double read_noise_e,
                                                       const std::vector<std::vector<std::complex<double>>>& weights,
                                                       long frames, std::uint64_t seed, std::uint64_t stream,
                                                       double excess_noise = 1);

// The image of one realisation on the detector's read window (docs/detector.md, "The pixel
// detector"): the complex MTF slice X(k) of the image along the fringes (lag k pupil px, spatial
// frequency k/d cycles per lambda/d: the line-spread function's Fourier series) integrated over
// `pixels` pixels of `pitch` lambda/d centred on the image centre, scaled so that the whole image
// (X(0)) holds `photons`: mean_p = photons pitch/d sum_{|k|<K} X(k)/X(0) sinc(pi k pitch/d)
// exp(2 pi i k u_p/d), u_p the pixel's centre; a mean below zero (the slice's rounding) reads 0.
class PixelBinning {
 public:
  PixelBinning(int pixels, double pitch_lambda_over_d, int pupil_px, int lags);
  void bin(const std::complex<double>* slice, double photons, std::vector<double>& mean) const;
  int pixels() const { return pixels_; }

 private:
  int pixels_, lags_;
  double scale_;                  // pitch / d
  std::vector<double> cos_, sin_;  // [pixel][lag]: sinc(pi k pitch/d) cos/sin(2 pi k u_p/d)
};

// One baseline's noise in an observation of a layout: the fringe of that baseline alone on the
// piston-averaged background (the other fringes move with the atmosphere's pistons and average out
// of the moments to first order): mu_p = N / P [n + 2 V cos(2 pi f p + phi)], N photons per beam per
// frame, the moments averaged over the piston phi (its frame-to-frame spread of |m|^2 counted as
// variance), and V^2 calibrated by the estimator's transfer T (E|m|^2 = T N^2 V^2; 2 at Nyquist).
struct BaselineNoise {
  double spatial_frequency = 0;    // beam diameters
  double v2 = 0;                   // the V^2 the noise is computed for
  double photons_per_beam = 0;     // per frame, per channel
  int pixels = 0;
  double photon_bias = 0, read_bias = 0;  // removed, in V^2 units (n^2 bias / F^2)
  double sigma_v2 = 0;             // per observation (all frames), flux measured on the same frames
  double sigma_v2_frame = 0;       // one frame
  double transfer = 1;             // T of the pixelated estimator (1 away from Nyquist, 2 at it)
};
BaselineNoise baseline_noise(const Detector& detector, int beams, double baseline_d, double longest_baseline_d, double v2);
// The magnitude at which the observation's sigma(V^2) equals `bias` (bisection on [-5, 25]); NaN when
// sigma stays below it at 25 or exceeds it at -5 (no crossover in range).
double crossover_magnitude(Detector detector, int beams, double baseline_d, double longest_baseline_d, double v2,
                           double bias);
nlohmann::json to_json(const BaselineNoise& noise);

}  // namespace pupilxt
