#pragma once
// Crosstalk of a whole layout: the full n-beam simulation (every beam with its own screen, delta
// and stop, all beams in one image) with each baseline's measured V^2 split into its own fringe
// term and the leaks of every other MTF term, worst case over an envelope of conditions.
// Units: positions and spatial frequencies in beam diameters d; the pinhole radius in lambda/d.
#include <array>
#include <atomic>
#include <complex>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/cluster.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/detector.hpp"
#include "pupilxt/layout.hpp"
#include "pupilxt/sampling.hpp"

namespace pupilxt {

namespace engine {
struct EngineConfig;
}

// One MTF term's leak onto a baseline.
struct TermLeak {
  int beam_i = 0, beam_j = 0;       // the term's pair
  double centre = 0;                // the term's centre, beam diameters (negative: mirrored)
  double offset = 0;                // distance from the measured peak to that centre, beam diameters
  double delta_v2 = 0;
  double delta_v2_stderr = 0;
};

// Figures at one baseline's peak. "Measured" is the estimator with every beam present, averaged
// over uniformly random beam pistons (as every real instrument has): distinct MTF terms carry
// distinct piston combinations, so they add in power, which is exact for the expectation and
// removes the noise of the random cross terms. The single-image estimator (`_direct`) is kept as
// the check: `interference` = delta_v2_direct - delta_v2 must vanish within its standard error.
struct BaselineCrosstalk {
  int beam_i = 0, beam_j = 0;
  double spatial_frequency = 0;     // beam diameters
  double v2_own = 0, v2_own_stderr = 0;
  double v2_measured = 0, v2_measured_stderr = 0;
  double delta_v2 = 0, delta_v2_stderr = 0;  // measured - own, same realisations (= sum of the leaks)
  double relative_delta_v2 = 0;
  double dc = 0, dc_stderr = 0;     // the DC term's leak
  std::vector<TermLeak> baselines;  // the other pairs' baseline terms, largest first
  std::vector<TermLeak> mirrored;   // every pair's mirrored term, largest first
  double v2_measured_direct = 0, v2_measured_direct_stderr = 0;  // |sum of the terms|^2 per image
  double delta_v2_direct = 0, delta_v2_direct_stderr = 0;
  double interference = 0, interference_stderr = 0;

  nlohmann::json to_json() const;
};

// Closure figures of one triangle of beams i < j < k (docs/evaluate.md, "Closure phases"): the
// triple product B = X(f_ij) X(f_jk) conj(X(f_ik)) at the three baselines' peaks, normalised like
// V^2 (n^3 B / <F>^3: 1 for a perfect point source). "Measured" is piston-averaged (the sum over the
// term combinations whose pistons close); "own" is the crosstalk-free reference from the same
// realisations (each baseline's own term alone); "direct" the single image's, the check.
// Standard errors: over the bins, linearised about the bins' mean phasor.
// One closing pair of leaks of a triangle (docs/evaluate.md, "Breakdown by leak"): two of the
// triangle's three peaks hold a leaking term, the third its own term, and their pistons close, so
// their product survives the piston average. The term at each peak (f_ij, f_jk, f_ik): u = -1 the
// DC term, else the term carrying phi_v - phi_u: u < v pair (u, v)'s baseline term, u > v the
// mirror of pair (v, u). Contributions are normalised as T3 and measured against the mean own T3.
struct TriangleLeak {
  int own = 0;                                  // the peak keeping its own term: 0 f_ij, 1 f_jk, 2 f_ik
  std::array<int, 3> term_u{-1, -1, -1}, term_v{-1, -1, -1};
  double t3_real = 0, t3_imag = 0;              // its mean contribution C to T3
  double closure_phase_deg = 0, closure_phase_stderr_deg = 0;  // Im(C / T3_own): linearised
  double t3_amplitude = 0, t3_amplitude_stderr = 0;            // Re(C conj(T3_own)) / |T3_own|
};

// The closing pairs of leaks of triangle i < j < k of n beams in the breakdown's order (terms and
// own peak; contributions 0): what rank's screening model estimates from the term curves.
std::vector<TriangleLeak> closing_leak_pairs(int i, int j, int k, int beams);

struct TriangleClosure {
  int beam_i = 0, beam_j = 0, beam_k = 0;
  bool independent = false;          // contains beam 0: the (n-1)(n-2)/2 independent closure phases
  double closure_phase_deg = 0, closure_phase_stderr_deg = 0;
  double closure_phase_bias_deg = 0, closure_phase_bias_stderr_deg = 0;  // measured - own, same realisations
  double closure_phase_own_deg = 0, closure_phase_own_stderr_deg = 0;
  double t3_amplitude = 0, t3_amplitude_stderr = 0;
  double t3_amplitude_own = 0, t3_amplitude_own_stderr = 0;
  double t3_amplitude_bias = 0, t3_amplitude_bias_stderr = 0;            // measured - own
  double closure_phase_direct_deg = 0, closure_phase_direct_stderr_deg = 0;
  double t3_amplitude_direct = 0, t3_amplitude_direct_stderr = 0;
  // The measured (piston-averaged) triple product as a function of a resolved object, from a
  // point-source run (EvaluateOptions::object_terms; empty otherwise): its coefficient of each of
  // triple_product_weights' groups, normalised and averaged over the bins like the figures above.
  // Measured T3 of an object = sum_g object_terms[g] * triple_product_weights(...)[g].
  std::vector<std::complex<double>> object_terms;
  std::vector<std::vector<std::complex<double>>> object_terms_per_bin;   // [bin][group], the same per bin
  // The breakdown by leak: every closing pair of leaks (6n - 9 per triangle, a fixed order), the
  // bias they predict together (arg(own + the pairs) - arg(own); the rest of the measured bias is
  // the products of three leaks) and the single image's bias (direct - own), the full simulation's
  // check of the prediction. Screened (rank): closure_phase_bias_deg is the screening estimate.
  std::vector<TriangleLeak> leaks;
  double closure_phase_bias_pairs_deg = 0, closure_phase_bias_pairs_stderr_deg = 0;
  double t3_amplitude_bias_pairs = 0, t3_amplitude_bias_pairs_stderr = 0;
  double closure_phase_bias_direct_deg = 0, closure_phase_bias_direct_stderr_deg = 0;

  nlohmann::json to_json() const;
};

// The object's factors of the terms of a piston-averaged triple product, for n beams and the
// object's visibility per pair of pupil positions (Combiner::pair_index order): 1 (the DC term's
// products), then |V_p|^2 per pair p (a leak times its own conjugate), then per triangle u < v < w
// (lexicographic) its object triple product T = V_uv V_vw conj(V_uw) and conj(T) (three terms whose
// pistons close around another triangle). 1 + P + 2 n(n-1)(n-2)/6 groups.
std::vector<std::complex<double>> triple_product_weights(int beams, const std::vector<std::complex<double>>& pair_visibility);

struct Curve {
  std::vector<double> spatial_frequency;  // beam diameters
  std::vector<double> v2, v2_stderr;
};

// The pixel detector's Monte-Carlo figures of one baseline (EvaluateOptions::pixel_detector;
// docs/detector.md, "The pixel detector"): each realisation's image binned onto the read window's
// pixels is one frame, its photon (times the excess noise) and read noise drawn per pixel; the
// power spectrum at the baseline's fringe frequency has Gordon & Buscher 2012's Poisson + Gaussian
// bias removed. V^2 = n^2 <Q> / <F>^2 over the frames (F the frame's counts), calibrated like the
// closed form by the estimator's noiseless transfer T on the same images (the pixelated, windowed
// estimator's V^2 on the noiseless frames over the slice's direct V^2, pooled over realisations).
struct PixelNoise {
  int pixels = 0;
  double photons_per_beam = 0;          // per frame
  long frames = 0;                      // realisations simulated: one frame each
  double transfer = 0;                  // T
  double v2 = 0, v2_stderr = 0;         // the noisy frames' V^2 (bias removed, flux measured), over bins
  double v2_raw = 0;                    // the same without the bias removal
  double v2_noiseless = 0;              // the estimator on the noiseless frames (the slice's direct V^2 by T)
  // n^2 (<Q> - <|m|^2>) / <F_0>^2 / T (F_0 the noiseless counts): what the bias removal leaves, over
  // bins; zero within its standard error when the estimator is unbiased.
  double residual_bias = 0, residual_bias_stderr = 0;
  double sigma_v2_frame = 0;            // frame-to-frame scatter of n^2 Q / <F>^2 / T (the atmosphere's too)
  double sigma_v2_frame_detector = 0;   // the detection noise's part: n^2 sqrt<(Q - |m|^2)^2> / <F>^2 / T
  double sigma_v2_frame_closed = 0;     // the closed form on the same frames: n^2 sqrt<Var(Q | image)> / <F>^2 / T
  double sigma_v2 = 0;                  // per observation: the detector's frames averaged, flux measured on them
  nlohmann::json to_json() const;
};

// The pixel detector's triple product of one triangle (i < j < k): per frame T = the bias-free
// X(f_ij) X(f_jk) conj(X(f_ik)) of the noisy pixels (Gordon & Buscher's moment method, unbiased_bispectrum).
struct PixelTriangle {
  int beam_i = 0, beam_j = 0, beam_k = 0;
  double closure_phase_deg = 0;            // arg <T> over the noisy frames
  double closure_phase_noiseless_deg = 0;  // arg <T_0>, the noiseless frames'
  // arg(<T> conj <T_0>) per bin, mean and SE over bins: what the noise leaves (0 within its SE).
  double residual_deg = 0, residual_stderr_deg = 0;
  // Per observation (the detector's frames averaged): sqrt(Var_perp(T) / frames) / |<T>|, Var_perp
  // the frames' variance across <T>'s direction (the atmosphere's and the detection noise's).
  double sigma_closure_phase_deg = 0;
  // The detection noise's frame scatter of T, sqrt<|T - T_0|^2>, and the closed form on the same
  // noiseless frames, sqrt<Var(T | image)> (bispectrum_noise: Gordon & Buscher's moments, Poisson +
  // Gaussian read noise), both over |<T_0>|: the like-for-like check of the V^2 side's
  // sigma_v2_frame_detector and sigma_v2_frame_closed.
  double sigma_t3_frame_detector = 0, sigma_t3_frame_closed = 0;
  nlohmann::json to_json() const;
};

struct ConditionEvaluation {
  Condition condition;
  std::vector<BaselineCrosstalk> baselines;  // sorted by spatial frequency
  Curve curve;                               // empty unless curves were asked for
  std::vector<TriangleClosure> triangles;    // every i < j < k, lexicographic; empty when screened
  std::vector<PixelNoise> pixel_noise;       // per baseline with EvaluateOptions::pixel_detector, else empty
  std::vector<PixelTriangle> pixel_triangles;  // per triangle (as `triangles`), likewise
  long realisations = 0;                     // 1 for deterministic models
  int bins = 0;
  int image_grid = 0;
  long propagation_grid = 0;
  double seconds = 0;
  // The engine configuration simulated, for the image writers.
  std::shared_ptr<const engine::EngineConfig> engine;
};

struct LayoutEvaluation {
  std::string name;                          // catalogue name, "" if none
  Layout layout{{0, 1}, Rational{1, 1}};
  std::vector<int> positions_px;
  Sampling sampling;
  bool curves = true;
  std::vector<std::complex<double>> object_visibility;  // the object's visibility per pair; empty = a point source
  std::vector<ConditionEvaluation> per_condition;
  // Per baseline, the condition with the largest delta_v2 and its figures.
  std::vector<BaselineCrosstalk> baselines;
  std::vector<int> baseline_condition;
  // Per triangle, the condition with the largest |closure_phase_bias_deg| and its figures.
  std::vector<TriangleClosure> triangles;
  std::vector<int> triangle_condition;
  struct Worst {
    double delta_v2 = 0, delta_v2_stderr = 0;
    int beam_i = 0, beam_j = 0;
    double spatial_frequency = 0;
    int condition = 0;
    // The triangle with the largest |closure_phase_bias_deg| (index into triangles; -1: none).
    int triangle = -1;
  } worst;
  std::string method = "verified";           // "verified": full simulation; "screened": term curves
  double seconds = 0;

  std::string brief_report() const;          // a table of the baselines and the worst
  // docs/evaluate.md: the envelope (query: layout, conditions, sampling, curves) and the results.
  nlohmann::json to_json() const;
};

// Throws InputError for a layout the beams cannot take (spacing below a stop, redundant), deltas
// whose count does not match, or a sampling out of range.
// The engine-level call (rank, assign and the band build on it): the measured curves on, a point
// source, no pixel detector; the run steered by `control`. The verb's door is run(EvaluateOptions).
LayoutEvaluation evaluate_layout(const Layout& layout, const std::vector<Condition>& envelope,
                                 const Sampling& sampling, const Control& control = {},
                                 const std::string& name = "");

// What `pupilxt evaluate` and pupilxt.evaluate() ask for (the observation's calibrated section and
// the detector's are added by their own calls on the result).
struct EvaluateOptions {
  Layout layout{{0, 1}, Rational{1, 1}};
  std::string name;                          // its catalogue key (catalogue_key), "" if none
  std::vector<Condition> envelope{Condition::mroi_worst_case()};
  Sampling sampling;
  bool curves = true;                        // also the measured V^2 over all spatial frequencies
  bool object_terms = false;                 // also TriangleClosure::object_terms (calibrated closure phases)
  std::optional<Detector> pixel_detector;    // the pixel detector (docs/detector.md); none: off
};

// The verb's front door: evaluate_layout of the options under the run's Control (progress stage
// "condition i/n"; checkpoint per condition path + ".c<i>").
LayoutEvaluation run(const EvaluateOptions& options, const Control& control = {});

// The checkpoint of condition `c` of an evaluation checkpointed at `path`: path + ".c<c>".
std::string condition_checkpoint_path(const std::string& path, std::size_t c);

// An object's visibilities as JSON: [[re, im], ...].
nlohmann::json object_visibility_json(const std::vector<std::complex<double>>& visibility);

// Beam offsets in pupil pixels; InputError when a position is not a whole number of pixels.
std::vector<int> positions_in_pixels(const Layout& layout, int pupil_px);
// Layout checks shared with rank: non-redundant, every adjacent spacing >= each condition's stop.
void check_layout_for(const Layout& layout, const std::vector<Condition>& envelope, const std::string& field);
// The worst-over-conditions baselines and the overall worst, from per_condition.
void summarise_worst(LayoutEvaluation& evaluation);

// Per condition (a sub-folder condition-<i> when there are several): the first realisation's pupil
// plane, PSF (and pinhole), and the V^2 and MTF curves, as FITS (docs/images.md).
void write_evaluation_images(const LayoutEvaluation& evaluation, const std::string& directory);

// Bias and detection noise together (docs/detector.md): per baseline, the crosstalk bias (the worst
// condition's delta_v2), the detector's sigma(V^2) per observation at the baseline's measured V^2,
// the total sqrt(bias^2 + sigma^2), and the magnitude at which sigma equals |bias| (NaN: none in
// [-5, 25]). One channel of the band (a flat F_nu gives every channel the same photons).
struct BaselineError {
  int beam_i = 0, beam_j = 0;
  double bias = 0;
  BaselineNoise noise;
  double total = 0;
  double crossover_magnitude = 0;
  std::optional<PixelNoise> pixel;  // the pixel detector's Monte-Carlo figures (the bias's condition), if run
};
struct LayoutError {
  Detector detector;
  std::vector<BaselineError> baselines;
  std::vector<PixelTriangle> triangles;      // the pixel detector's, of each triangle's worst condition (if run)
  int worst = 0;                             // index of the largest total
  nlohmann::json to_json() const;            // the "detector" section of evaluate's JSON
  std::string brief_report() const;          // with the pixel detector's table when it ran
  std::string pixel_report() const;          // that table: the Monte-Carlo beside the closed form
  double worst_total() const { return baselines.empty() ? 0 : baselines[worst].total; }
  double largest_sigma() const;              // the largest sigma(V^2) over the baselines
};
// `crossovers` false leaves every crossover_magnitude NaN (a bisection per baseline: rank scores
// thousands of candidates by their totals alone).
LayoutError layout_error(const LayoutEvaluation& evaluation, const Detector& detector, bool crossovers = true);

// The band (docs/detector.md, evaluate --channels): every spectral channel of the detector's band
// with its own physics — channel_conditions from `physical` with each condition of the envelope as
// the reference (alpha from r0 ∝ lambda^(6/5), every delta ∝ lambda, the pinhole's fixed size, the
// fibres' Gaussian beams) — simulated in full (the same seed in every channel: one atmosphere seen
// at every wavelength), and its detector: a fixed pixel grid, Nyquist (pixels_per_fringe) at the
// shortest channel, so a longer wavelength's fringes are sampled more finely (channel_detector).
struct ChannelError {
  double wavelength_um = 0;
  std::vector<Condition> conditions;  // the channel's envelope
  LayoutEvaluation evaluation;        // its per-baseline crosstalk (no curves, no images)
  LayoutError error;                  // its bias, noise and total per baseline
};
struct BandError {
  std::vector<ChannelError> channels;  // shortest wavelength first
  std::vector<int> worst_channel;      // per baseline (evaluation order): the channel of the largest total
  int worst_baseline = 0;              // the baseline with the largest total over the band
  nlohmann::json to_json() const;      // evaluate's "detector"."band" (docs/detector.md)
  std::string brief_report() const;
};
// The detector as channel `wavelength_um` of a band whose shortest channel is `shortest_um` sees it:
// the same pixels (window and pitch fixed on the detector), pixels_per_fringe * lambda / shortest,
// window * shortest / lambda (in that channel's lambda/d).
Detector channel_detector(const Detector& detector, double wavelength_um, double shortest_um);
// The band of `options` (its layout, envelope, sampling, object_terms and pixel_detector; no curves).
BandError band_error(const EvaluateOptions& options, const PhysicalConditions& physical, const Detector& detector,
                     const Control& control = {});

// What `pupilxt evaluate --magnitude M --channels [--physical FILE] [--pixel-detector]` and
// pupilxt.band_error() ask for: band_error of the options under the run's Control; the
// evaluation's pixel_detector (none: off) is the one each channel sees through channel_detector.
struct BandOptions {
  EvaluateOptions evaluation;
  PhysicalConditions physical = PhysicalConditions::mroi_worst_case();
  Detector detector;
};
BandError run(const BandOptions& options, const Control& control = {});

}  // namespace pupilxt
