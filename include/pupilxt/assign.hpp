#pragma once
// From point-source crosstalk to the error in calibrated data on a resolved target, and the choice
// of which telescope feeds which pupil position. Each baseline's measured V^2 is its own term times
// the object's |V|^2 plus every leaking term times the |V|^2 of the pair that term belongs to (plus
// the DC leak); a point-source (or known) calibrator seen through the same leaks divides it out.
// Units: V^2 dimensionless, diameters in mas, baselines in metres, hour angles in hours.
#include <atomic>
#include <complex>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/evaluate.hpp"
#include "pupilxt/oifits.hpp"
#include "pupilxt/sky.hpp"

namespace pupilxt {

// One condition's breakdown in matrix form, for a layout of n beams with P = n(n-1)/2 baselines
// indexed as in ConditionEvaluation::baselines (by spatial frequency). Measured V^2 of baseline b
// for an object with |V_p|^2 on pair p: sum_p weight[b][p] |V_p|^2 + dc[b], where weight[b][b] holds
// the own term plus the own pair's mirror and weight[b][p] the baseline and mirrored terms of pair p.
// This is the evaluator's estimator (random pistons: distinct terms add in power), so it is exact
// for the expectation and assumes nothing beyond it.
struct LeakMatrix {
  int beams = 0, pairs = 0;
  std::vector<int> position_i, position_j;   // [p] the pair's pupil positions (beam indices)
  std::vector<double> spatial_frequency;     // [p] beam diameters
  std::vector<double> own, own_stderr;       // [b] the own term alone
  std::vector<double> dc, dc_stderr;         // [b]
  // [b][p] the terms of pair p on baseline b (own excluded), and their variances; each entry
  // also keeps the two terms apart for the "which leak dominates" answer.
  std::vector<std::vector<double>> baseline_term, mirrored_term, term_variance_baseline, term_variance_mirrored;

  // Per triangle of positions i < j < k (ConditionEvaluation::triangles' order; empty when the
  // evaluation had no EvaluateOptions::object_terms): the measured triple product's coefficients of
  // triple_product_weights' groups, so that T3 measured = sum_g terms[g] * weights[g].
  struct TriangleTerms {
    int position_i = 0, position_j = 0, position_k = 0;
    std::vector<std::complex<double>> terms;
    std::vector<std::vector<std::complex<double>>> bins;   // [bin][group]: the same per bin (standard errors)
  };
  std::vector<TriangleTerms> triangles;

  static LeakMatrix from(const ConditionEvaluation& evaluation);
  // weight[b][p] as described above.
  double weight(int b, int p) const { return (b == p ? own[b] : baseline_term[b][p]) + mirrored_term[b][p]; }
};

// m_b for every baseline of `leaks` (its order): the object's measured V^2 when the pair of pupil
// positions (i, j) sees |V|^2 = pair_v2(i, j). What the full simulation of the object gives on
// average (tools/validate_object, tests/test_object_weighting.cpp check it).
std::vector<double> object_measured_v2(const LeakMatrix& leaks, const std::function<double(int, int)>& pair_v2);

// One leak's part in a baseline's calibrated error (the parts add up to the error exactly).
struct ErrorContribution {
  std::string term;            // "dc", "baseline", "mirrored", "own mirror" or "transfer" (own term, target vs calibrator condition)
  int position_i = -1, position_j = -1;   // the leaking pair (-1 for dc and transfer)
  double error = 0;
};

struct CalibratedBaseline {
  int position_i = 0, position_j = 0;     // pupil positions (beam indices, i < j)
  int telescope_i = 0, telescope_j = 0;   // station indices into the array
  double spatial_frequency = 0;           // MTF peak, beam diameters
  double u_m = 0, v_m = 0, sky_baseline_m = 0;   // from telescope_i to telescope_j
  double v2_true = 0;                     // the object's |V|^2
  double v2_measured = 0, v2_measured_stderr = 0;   // the target through every leak
  double v2_calibrator = 0;               // the calibrator through its condition's leaks
  double v2_calibrator_true = 1;          // the calibrator's model |V|^2 (1: point source)
  double v2_calibrated = 0, v2_calibrated_stderr = 0;
  double error = 0, relative_error = 0;   // calibrated - true; / true (0 when true = 0)
  ErrorContribution dominant;             // the largest |part| of the error ("none" when the error is 0)
  std::vector<ErrorContribution> contributions;   // every part, largest |error| first (details only)
};

// Least-squares uniform-disk diameter fitted to calibrated V^2 (unweighted, the same baselines).
struct DiameterFit {
  bool fitted = false;                    // false when the target is not a uniform disk
  double diameter_mas = 0, bias_mas = 0, bias_percent = 0;
  double rms_residual = 0;
};

// One triangle's calibrated closure phase: the object's triple product through every leak that
// survives the piston average (LeakMatrix::triangles), divided by the calibrator's through its
// condition's, times the calibrator's model triple product. Baselines as OIFITS OI_T3: 1 from
// telescope_i to telescope_j, 2 from telescope_j to telescope_k; T3 = V_ij V_jk conj(V_ik).
struct CalibratedTriangle {
  int position_i = 0, position_j = 0, position_k = 0;   // pupil positions, i < j < k
  int telescope_i = 0, telescope_j = 0, telescope_k = 0;
  double u1_m = 0, v1_m = 0, u2_m = 0, v2_m = 0;
  double longest_baseline_m = 0;                        // of the triangle's three sky baselines
  double t3_amplitude_true = 0, closure_phase_true_deg = 0;    // the object's
  double t3_amplitude_measured = 0, closure_phase_measured_deg = 0;   // the target through the leaks
  double closure_phase_calibrator_deg = 0;              // the calibrator through its leaks
  double t3_amplitude_calibrated = 0, closure_phase_calibrated_deg = 0;
  // Linearised over the bins (target and calibrator bins paired when they share the condition).
  double t3_amplitude_calibrated_stderr = 0, closure_phase_calibrated_stderr_deg = 0;
  double closure_phase_error_deg = 0;                   // calibrated - true, in (-180, 180]
  double t3_amplitude_relative_error = 0;               // calibrated / true - 1 (0 when true = 0)
};

struct Snapshot {
  double hour_angle_h = 0, wavelength_um = 0, elevation_deg = 0;
  int condition = 0;                      // index into the envelope
  std::vector<CalibratedBaseline> baselines;   // by spatial frequency
  DiameterFit fit;                        // the exact least-squares fit to this snapshot's baselines
  double linearised_bias_mas = 0;         // its first-order value, sum J e / sum J^2 (what the search ranks by)
  double worst_error = 0;                 // largest |error|
  int worst_baseline = 0;
  std::vector<CalibratedTriangle> triangles;   // every i < j < k (when the breakdown has them)
  double worst_closure_phase_error_deg = 0;    // largest |closure_phase_error_deg|
  int worst_triangle = -1;                     // -1: no triangles
};

// One assignment: telescope_of_position[k] is the station index feeding pupil position k.
struct Assignment {
  std::vector<int> telescope_of_position;
  double score = 0;                       // the ranking metric (smaller is better)
  double worst_error = 0;                 // largest |calibrated error| over conditions, snapshots, baselines
  double worst_relative_error = 0;
  double worst_bias_mas = 0;              // largest |linearised diameter bias| over snapshots (uniform disk)
  // Largest |calibrated closure-phase error| over conditions, snapshots and triangles, degrees;
  // in a ranking only when the metric is closure_phase (its cost), always in a detail.
  double worst_closure_phase_error_deg = 0;
};

struct AssignmentDetail {
  Assignment assignment;
  std::vector<Snapshot> snapshots;        // every condition x hour angle x wavelength
  DiameterFit night_fit;                  // one fit over every snapshot of the worst condition

  nlohmann::json to_json(const Array& array) const;   // docs/assign.md ("best", "worst")
  std::string brief_report(const Array& array) const;  // the worst snapshot's per-baseline table
};

enum class AssignMetric { absolute_error, relative_error, diameter_bias, closure_phase };

constexpr double kDefaultSpectralResolution = 50;
// OIFITS VIS2ERR is never below this (V^2): a row whose Monte-Carlo standard error is 0 (every
// leak cancelled by the calibrator) would otherwise get an infinite weight in a fit.
constexpr double kVis2ErrFloor = 1e-5;
// OIFITS T3PHIERR is never below this (degrees), nor T3AMPERR below kVis2ErrFloor, for the same
// reason (a triangle no leak reaches has a standard error of 0).
constexpr double kT3PhiErrFloor = 1e-3;
const char* to_string(AssignMetric metric);
// A metric from its short word (absolute, relative, bias, closure-phase: the flag's and keyword's) or its JSON
// name (to_string's); InputError(field) for any other text.
AssignMetric assign_metric_from_text(const std::string& text, const std::string& field = "metric");

// Per-telescope propagation (docs/assign.md "Per-telescope propagation"): each beam's delta is its
// telescope's, from its internal path at each snapshot: common_path_m + the station's fixed path
// (delay_line_fixed_offset_m + PoP) + the delay-line throw for the pointing (DelaySolution), at
// the array's light_path_beam_diameter_m, plus the combiner's compressed leg; delta = 4 lambda z /
// (pi d^2) per leg (propagation_delta) at the snapshot's wavelength. The condition's deltas and
// gamma are then unused; its alpha, beta, T, modes, pinhole and L0 stay.
struct TelescopePathOptions {
  // "auto": per telescope when the array gives light paths (light_path_beam_diameter_m and every
  // used station's delay_line_fixed_offset_m), else per position; "per_telescope"; "per_position".
  std::string delta_model = "auto";
  // The path every telescope shares at the light-path diameter (the reference station's light
  // pipe with PoP and delay line at 0, and the lab's path to the beam reducer). No public
  // configuration gives it: 250 m is an estimate of CHARA's (S1 lies 171 m from the stations'
  // centroid, the central lab; MROI's paper figure is 260.3 m). It shifts every delta alike.
  double common_path_m = 250;
  // The combiner's compressed leg: by default the paper's MROI worst case (13 mm over 14.19 m).
  double compressed_beam_diameter_m = PhysicalConditions::mroi_worst_case().legs.back().beam_diameter_m;
  double compressed_path_m = PhysicalConditions::mroi_worst_case().legs.back().length_per_beam_m.front();
  // The cheaper computation (docs/assign.md, "Interpolated deltas"): 0 simulates the telescopes'
  // curves at every hour angle (the full computation); K >= 2 simulates them at K hour angles
  // spread evenly over the observable ones (both ends included) and interpolates every curve
  // linearly in hour angle between them. The deltas change smoothly over the night; the error
  // this makes is measured by bench_telescope_delta, not bounded.
  int delta_snapshots = 0;

  // Whether `array` with `telescopes` gets per-telescope deltas; InputError(delta_model) when
  // per_telescope is asked of an array without light paths.
  bool per_telescope(const Array& array, const std::vector<int>& telescopes) const;
  void validate(const std::string& prefix = "") const;
  // The options from an object of the table's keys (the defaults for those left out; the JSON
  // query's `telescope_paths`, Python's `paths`), validated; InputError(prefix + key) otherwise.
  static TelescopePathOptions from_json(const nlohmann::json& document, const std::string& prefix);
  static Table<TelescopePathOptions> field_table();  // every field once: pupilxt/fields.hpp
};

// One snapshot's delay lines and deltas, per telescope in AssignOptions::telescopes order.
struct TelescopePathSnapshot {
  double hour_angle_h = 0, wavelength_um = 0;
  DelaySolution delays;
  std::vector<double> path_m;             // common + fixed + throw, at the light-path diameter
  std::vector<double> delta;              // the beam's delta (every leg)
  bool simulated = true;                  // false: its curves interpolated (delta_snapshots)
};

// The term curves of the telescopes stacked at one position with their deltas at one snapshot:
// a pair's term depends on its two telescopes only, so any assignment's breakdown is read off them.
struct TelescopeTermCurves {
  std::vector<std::vector<double>> pair_v2, pair_v2_stderr;   // [telescope pair][lag px]
  std::vector<double> dc_v2, dc_v2_stderr;                    // [lag px]
  bool periodic = false;                  // pinhole: lags fold modulo image_grid
  int image_grid = 0;
  long realisations = 0;
};

// Everything per-telescope propagation needs, once per observation: usable for any layout whose
// offsets are within max_offset_px (rank computes it once for all its candidates).
struct TelescopeDeltas {
  bool enabled = false;                   // false: the fixed per-position deltas (nothing else is set)
  TelescopePathOptions options;
  std::vector<TelescopePathSnapshot> snapshots;   // hour angles outer, wavelengths inner (as the search's)
  std::vector<std::vector<TelescopeTermCurves>> target, calibrator;   // [condition][snapshot]; calibrator empty: the target's
  long max_offset_px = 0;
  int pupil_px = 0;
  long engine_runs = 0;                   // stacked simulations run
  double seconds = 0;
  int out_of_range() const;               // snapshots with a throw outside its delay line's range
};

struct AssignOptions {
  Array array;
  std::vector<int> telescopes;            // station indices, one per beam (empty: array.default_telescopes)
  Target target;
  Target calibrator = point_calibrator(); // its declination and hour angles are the target's
  AssignMetric metric = AssignMetric::absolute_error;
  int top = 10;                           // assignments listed
  int exhaustive_beams = 9;               // n! exhaustive up to this many beams, else local search
  int restarts = 200;                     // local search: random starts, each descended by swaps
  std::uint64_t seed = 1;                 // of the local search's starts
  int threads = 0;                        // 0: all cores (results do not depend on it)
  // lambda / delta-lambda of each channel: only the OIFITS EFF_BAND (the simulation is
  // monochromatic per channel). 50: MIRC-X's and MYSTIC's lowest prism mode.
  double spectral_resolution = kDefaultSpectralResolution;
  TelescopePathOptions paths;             // per-telescope propagation

  static Target point_calibrator();
  // One table; InputError naming the field. `beams`: the layout's.
  void validate(int beams) const;
  static Table<AssignOptions> field_table();  // every field once: pupilxt/fields.hpp
};

// The calibrator seen through the target's envelope with alpha x `alpha_factor` (as typed, so the
// condition's name says it: "calibrator alpha x 1.2"); InputError naming calibrator_alpha_factor
// outside [0.1, 10].
std::vector<Condition> calibrator_conditions(const std::vector<Condition>& envelope, const std::string& alpha_factor);

struct AssignResult {
  AssignOptions options;
  Layout layout{{0, 1}, Rational{1, 1}};
  std::string layout_name;
  std::vector<std::string> condition_labels;
  bool calibrator_conditions_differ = false;
  std::vector<double> hour_angles_h;      // observable, sampled
  std::string method;                     // "exhaustive" or "local search"
  long long permutations = 0;             // n!
  long long scored = 0;                   // assignments scored
  std::vector<Assignment> ranking;        // best first, `top` of them
  AssignmentDetail best, worst;           // worst: the worst scored
  // How the best (and the worst) was told from its runner-up: ranking by the metric, then the
  // worst relative error, the worst bias and the worst absolute error (those not the metric, in
  // that order), then the permutation number.
  struct Tie {
    long long tied = 0;                   // assignments with its metric score (exhaustive search; -1: not counted)
    std::string decided_by;               // "metric", "relative_error", "bias", "absolute_error", "permutation", "none"
  };
  Tie best_tie, worst_tie;
  // Per-telescope propagation's delay lines and deltas (snapshots empty: per-position deltas).
  bool per_telescope_delta = false;
  std::vector<TelescopePathSnapshot> telescope_paths;
  std::vector<Condition> envelope, calibrator_envelope;   // as asked (per-telescope runs evaluate nothing)
  Sampling sampling;
  long delta_engine_runs = 0;
  double delta_seconds = 0;
  // The point-source breakdowns it was derived from (assign_telescopes; empty from search_assignments).
  std::vector<LayoutEvaluation> evaluations;   // [0] the target's conditions, [1] the calibrator's if they differ
  double search_seconds = 0, evaluation_seconds = 0;

  std::string brief_report() const;
  nlohmann::json to_json() const;         // docs/assign.md
};

// What `pupilxt assign` and pupilxt.assign() ask for: the layout, the target's envelope and the
// calibrator's, the sampling and the observation with its search (AssignOptions).
struct AssignTelescopesOptions {
  Layout layout{{0, 1}, Rational{1, 1}};
  std::string name;                        // its catalogue key (catalogue_key), "" if none
  std::vector<Condition> envelope{Condition::mroi_worst_case()};
  // The calibrator's conditions, one per target condition; or (exclusive) the target's seen with
  // alpha x calibrator_alpha_factor (decimal text, as typed: the conditions' names say it, [0.1, 10]);
  // neither: the target's own.
  std::vector<Condition> calibrator_envelope;
  std::string calibrator_alpha_factor;
  Sampling sampling;                       // its seed also seeds the local search, its threads are the search's
  AssignOptions assignment;

  // The calibrator's envelope as run (empty: the target's). InputError naming
  // calibrator_alpha_factor (both given, out of range) or calibrator_conditions (another count).
  std::vector<Condition> calibrator() const;
  // The assignment as run (the sampling's seed and threads), checked for the layout's beams.
  AssignOptions observation() const;
};

// The calibrated figures of one assignment from the breakdowns (one per condition; calibrator:
// the same conditions, or its own breakdowns, same size). Cheap: no simulation.
AssignmentDetail calibrate_assignment(const std::vector<LeakMatrix>& target_leaks,
                                      const std::vector<LeakMatrix>& calibrator_leaks, const AssignOptions& options,
                                      const std::vector<int>& telescope_of_position, const std::vector<double>& hour_angles_h);

// Every assignment of options.telescopes over the positions (or the local search beyond
// options.exhaustive_beams), ranked by the metric, from the breakdowns. Deterministic for any thread count.
AssignResult search_assignments(const Layout& layout, const std::vector<LeakMatrix>& target_leaks,
                                const std::vector<LeakMatrix>& calibrator_leaks, const AssignOptions& options,
                                const std::atomic<bool>* cancel = nullptr);

// The per-telescope deltas of an observation (snapshots: observable_hour_angles x wavelengths)
// and, when enabled, the stacked term curves of every condition at every snapshot, for offsets up
// to max_offset_px (twice the longest layout, px of sampling.pupil_px). One simulation per
// condition and simulated snapshot (every one, or paths.delta_snapshots of the hour angles with
// the others interpolated); the telescopes stacked in station order, so a telescope's screens do
// not depend on the order options.telescopes lists them in. enabled false (per-position deltas)
// runs nothing.
TelescopeDeltas telescope_deltas(const AssignOptions& options, const std::vector<Condition>& envelope,
                                 const std::vector<Condition>& calibrator_envelope, const Sampling& sampling,
                                 long max_offset_px, int image_grid, const Control& control = {});

// search_assignments with per-telescope deltas: each assignment's V^2 breakdown at each snapshot
// read off `deltas`' curves (pupil px of deltas.pupil_px). The stacked curves carry no triangle
// terms: the calibrated closure phases (and the closure_phase metric) come from the per-position
// breakdowns closure_target (one per condition) and closure_calibrator (empty: the target's); none
// given, none are reported and the closure_phase metric is refused (InputError naming metric).
AssignResult search_assignments(const Layout& layout, const TelescopeDeltas& deltas, const AssignOptions& options,
                                const std::atomic<bool>* cancel = nullptr,
                                const std::vector<LeakMatrix>& closure_target = {},
                                const std::vector<LeakMatrix>& closure_calibrator = {});

// evaluate_layout over `envelope` (and over `calibrator_envelope` when it is not empty: the
// calibrator observed in other conditions, e.g. seeing alpha x 1.2), then search_assignments;
// with per-telescope propagation (options.paths) telescope_deltas instead of the evaluation.
AssignResult assign_telescopes(const Layout& layout, const std::vector<Condition>& envelope,
                               const std::vector<Condition>& calibrator_envelope, const Sampling& sampling,
                               const AssignOptions& options, const Control& control = {},
                               const std::string& layout_name = "");

// `evaluate --array/--target`'s calibrated section (docs/assign.md, docs/evaluate.md): the
// assignment as given (telescope k on pupil position k) calibrated from a layout's evaluation,
// under assign's delta rule (options.paths). Per telescope, each snapshot's V^2 breakdown comes
// from the telescopes' stacked curves at that snapshot's deltas (telescope_deltas over the
// evaluation's conditions and sampling: one simulation per condition and simulated snapshot),
// the numbers `assign` scores the same assignment by; the closure phases stay the evaluation's
// (per position), as in assign. Per position, the evaluation's own breakdown (no simulation).
struct EvaluationCalibration {
  AssignOptions options;                  // telescopes filled in
  AssignmentDetail detail;
  bool per_telescope_delta = false;
  std::vector<TelescopePathSnapshot> telescope_paths;
  long delta_engine_runs = 0;
  double delta_seconds = 0;

  // The "calibrated" object: the detail's figures, `array`, `target` and `telescope_paths` (null per position).
  nlohmann::json to_json() const;
  std::string brief_report() const;       // the delay-line table (per telescope) and the worst snapshot's baselines
};
EvaluationCalibration calibrate_evaluation(const LayoutEvaluation& evaluation, const AssignOptions& options,
                                           const Control& control = {});

// The band on a resolved object (evaluate --magnitude M --channels --array A --target T;
// docs/detector.md, "The band on a resolved object"): in every channel of a BandError, the object's
// |V(B/lambda_k)|^2 on each pair's projected baseline (telescope k on pupil position k) at each
// observable hour angle, taken through that channel's point-source breakdown (object_measured_v2,
// per condition) to its measured V^2; the bias is measured - own x |V|^2 (the point source's
// delta_v2 when |V| = 1), the noise the channel's detector's at the measured V^2. Per baseline and
// channel the (condition, hour angle) of the largest total error is kept. The channels' deltas are
// the band's physical ones (delta ∝ lambda), not assign's per-telescope paths.
struct ObjectBaselineError {
  int beam_i = 0, beam_j = 0;             // pupil positions
  std::string telescope_i, telescope_j;   // the stations feeding them
  int condition = 0;                      // index into the channel's conditions
  double hour_angle_h = 0;
  double baseline_m = 0;                  // projected length
  double v2_object = 0;                   // |V(B/lambda)|^2, the truth
  double v2_measured = 0;                 // through the channel's breakdown
  double bias = 0;                        // v2_measured - own x v2_object
  BaselineNoise noise;                    // at v2_measured
  double total = 0;                       // sqrt(bias^2 + sigma^2)
  double crossover_magnitude = 0;         // NaN: none in [-5, 25]
};
struct ObjectChannelError {
  double wavelength_um = 0;
  std::vector<ObjectBaselineError> baselines;  // the band's baseline order
};
struct ObjectBandError {
  std::string target;                     // its name
  std::vector<double> hour_angles_h;      // observable, sampled
  std::vector<ObjectChannelError> channels;  // the band's, shortest wavelength first
  std::vector<int> worst_channel;         // per baseline: the channel of the largest total
  int worst_baseline = 0;                 // the baseline with the largest total over the band
  nlohmann::json to_json() const;         // evaluate's "detector"."band"."object"
  std::string brief_report() const;
};
// InputError naming the observation's field (telescopes, target) as AssignOptions::validate does.
ObjectBandError object_band_error(const BandError& band, const AssignOptions& observation);

// The verb's front door: assign_telescopes of the options under the run's Control (checkpoint per
// condition path + ".c<i>", the calibrator's path + ".calibrator.c<i>").
AssignResult run(const AssignTelescopesOptions& options, const Control& control = {});

// The unweighted least-squares uniform-disk diameter through points (B_m, lambda_um, V^2), searched
// around the true diameter (within a factor of 1.5).
DiameterFit fit_uniform_disk(const std::vector<double>& baseline_m, const std::vector<double>& wavelength_um,
                             const std::vector<double>& v2, double true_diameter_mas);

// One assignment's calibrated V^2 as OIFITS 2 (docs/assign.md): the snapshots of its worst
// condition, one OI_VIS2 row per baseline and hour angle with the wavelengths as channels;
// INSNAME "PUPILXT" holds the calibrated V^2 with crosstalk and its standard error, "PUPILXT_TRUE"
// the object's true V^2. Times: the hour angles on `date_obs` (YYYY-MM-DD) at the target's RA.
// OIFITS times are continuous over the track (a track across 0 h UT runs into the next date);
// DATE-OBS is the UTC date of the first row; TIME is 0 (OIFITS 2); VIS2ERR is floored at
// kVis2ErrFloor; EFF_BAND is lambda / options.spectral_resolution. With closure phases (the
// snapshots' triangles), OI_T3 beside each OI_VIS2: one row per triangle and hour angle, T3PHI the
// calibrated (PUPILXT) or true (PUPILXT_TRUE) closure phase, T3AMPERR and T3PHIERR the calibrated
// standard errors floored at kVis2ErrFloor and kT3PhiErrFloor (the true table: the floors).
OifitsFile oifits_of(const AssignmentDetail& detail, const AssignOptions& options, const std::string& date_obs);

// The Modified Julian Date of 0 h UTC on a calendar date YYYY-MM-DD (1900 to 2200, the day within
// its month); InputError(field) otherwise.
double mjd_at_midnight(const std::string& date, const std::string& field);

}  // namespace pupilxt
