#pragma once
// Ranking many candidate layouts by their worst crosstalk. Screening: each pair's MTF term and
// the DC term are simulated once per condition (beams stacked at one position, every term
// resolved at every lag) and cached on disk; a candidate's leak on a baseline is then the power
// sum of the other terms' curves at their separations. The best candidates are verified by the
// full n-beam evaluation. Units: beam diameters.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/assign.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/layout.hpp"
#include "pupilxt/search.hpp"

namespace pupilxt {

// The term curves of one condition for n beams (beam j has the condition's delta for beam j), in
// the n-beam estimator's units n^2 <|X_t(lag)|^2> / <F>^2, lag in pupil pixels.
struct ScreeningCurves {
  Condition condition;
  int beams = 0;
  int pupil_px = 0;
  int image_grid = 0;                     // N px: with a pinhole the terms are N-periodic in lag
  bool periodic = false;                  // pinhole: fold lags modulo N
  std::vector<std::vector<double>> pair_v2, pair_v2_stderr;  // [pair][lag], symmetric in lag
  std::vector<double> dc_v2, dc_v2_stderr;                   // [lag]
  long realisations = 0;
  double seconds = 0;                     // simulation time (0 when read from the cache)
  bool from_cache = false;
  std::string cache_file;                 // "" when not cached

  int lags() const { return static_cast<int>(dc_v2.size()); }
  // The term's value at `offset_px` from its centre (folded for the pinhole; 0 beyond the curve).
  double pair_at(int pair, long offset_px) const;
  double pair_stderr_at(int pair, long offset_px) const;
  double dc_at(long offset_px) const;
  double dc_stderr_at(long offset_px) const;
};

struct ScreeningRequest {
  int beams = 5;
  long max_offset_px = 0;      // the largest lag any candidate needs (twice its length)
  std::string cache_directory; // "" = no cache
};

// The curves for one condition: read from the cache when an entry with the same key (condition,
// beams, size, seed, grids, program version) exists, else simulated and stored. Their image grid
// is the one the verification uses: the sampling's, or the lowering's 5000 + L d for the longest
// candidate (L d = max_offset_px / 2).
ScreeningCurves screening_curves(const Condition& condition, const Sampling& sampling,
                                 const ScreeningRequest& request, const Control& control = {});

// The screened evaluation of one layout (method "screened"); `detail` false skips the per-term
// lists (the worst and the per-baseline totals are still filled). `closure`: the triangles too, by
// the screening model of the closure phase (docs/evaluate.md, "Ranking by closure phase"): per
// closing pair of leaks sqrt(leak_1 leak_2 / (own_1 own_2)) from the curves (the size of its share
// of the closure phase, radians, were it in quadrature with the own triple), summed per triangle
// into closure_phase_bias_deg; the phases and amplitudes are not screened (NaN).
LayoutEvaluation screen_layout(const Layout& layout, const std::vector<ScreeningCurves>& curves,
                               const Sampling& sampling, bool detail = true, bool closure = false);

// Where the screening cache lives: $PUPILXT_CACHE, else $XDG_CACHE_HOME/pupilxt, else
// ~/.cache/pupilxt.
std::string default_cache_directory();
// The cache folder a front end asks for (--no-cache / --cache DIR, cache=False / cache=DIR): none
// ("") when `use` is false, else `folder`, or default_cache_directory() when it is "".
std::string cache_directory_of(bool use, const std::string& folder);

// What rank orders the candidates by: the worst delta V^2; the worst |closure-phase bias| over
// triangles and conditions (then the worst delta V^2); or both: the Pareto layers of the two
// (then the worst delta V^2). Screened for every candidate, verified for the best.
enum class RankMetric { delta_v2, closure_phase, both };
const char* to_string(RankMetric metric);
// "delta_v2", "closure_phase", "both" (dashes for underscores accepted); InputError names `field`.
RankMetric rank_metric_of(const std::string& text, const std::string& field);

struct RankOptions {
  SearchOptions search;                   // beams and constraints of the candidates
  std::vector<Layout> candidates;         // given instead of a search (then `search` is unused)
  std::vector<std::string> candidate_names;
  std::vector<Condition> envelope{Condition::mroi_worst_case()};
  Sampling sampling;                      // of the screening curves and of the verification
  int top = 20;                           // layouts listed in full
  int verify = 3;                         // best screened layouts verified by the full simulation
  std::string cache_directory = default_cache_directory();
  // With an observation (array, telescopes, target; docs/assign.md): every candidate is scored by
  // its best telescope-to-position assignment (options.metric, smaller is better) instead of its
  // point-source worst delta V^2; screened from the term curves, verified for the best.
  std::optional<AssignOptions> assignment;
  // With a detector (docs/detector.md; rank --magnitude, --magnitudes): every candidate's worst total
  // error sqrt(bias^2 + sigma^2) over its baselines, at the detector's magnitude and at each of
  // `magnitudes`. `rank_by_total_error`: ranked by it at the detector's magnitude instead of by the
  // worst delta V^2. The winner at each of `magnitudes` (smallest worst total error) is verified.
  std::optional<Detector> detector;
  bool rank_by_total_error = false;
  std::vector<double> magnitudes;
  RankMetric metric = RankMetric::delta_v2;  // a point-source ranking's criterion (not with `assignment`)

  // The front ends' --metric / metric= word: with an assignment the assignment's (absolute,
  // relative, bias, closure-phase; "" = absolute), else the ranking's (delta-v2, closure-phase,
  // both; "" = unchanged); an assignment's word without an assignment is refused as such.
  // InputError names metric.
  void set_metric(const std::string& text);
  // InputError naming the key: the fields, the conditions, the sampling, the search (or the
  // candidates), the assignment for the candidates' beams (and its target observable), the detector.
  void validate() const;
  static Table<RankOptions> field_table();  // its own fields once: pupilxt/fields.hpp
};

// A --candidates document: a JSON list of layouts (objects with "positions", comma lists or
// catalogue names as strings), or the output of search/rank ({"layouts": [...]} or a list of
// {"layout": ...}). Appends every layout and its name ("" when it has none) to
// options.candidates and options.candidate_names; InputError names `field` or `field`[i].
void candidates_from_json(const nlohmann::json& document, const std::string& field, RankOptions& options);

struct RankedLayout {
  LayoutEvaluation evaluation;            // verified, or screened
  double screened_worst_delta_v2 = 0;
  double screened_worst_closure_phase_bias_deg = 0;  // with RankOptions::metric closure_phase or both
  int rank = 0;
  bool verified = false;
  std::optional<AssignResult> assignment;   // with RankOptions::assignment
  std::optional<LayoutError> error;         // with RankOptions::detector: per baseline, at its magnitude
};

// A candidate's noise at one magnitude (RankOptions::detector): the worst total error over its
// baselines and the largest sigma(V^2).
struct CandidateNoise {
  double magnitude = 0;
  double worst_total_error = 0;
  double worst_sigma_v2 = 0;
  int worst_beam_i = 0, worst_beam_j = 0;   // the baseline of the worst total
};

struct CandidateSummary {
  Layout layout{{0, 1}, Rational{1, 1}};
  double worst_delta_v2 = 0;              // verified when verified, else screened
  double assignment_score = 0;            // the best assignment's score, with RankOptions::assignment
  // With RankOptions::metric closure_phase or both: the worst |closure-phase bias| (verified, else
  // the screening model's) and its triangle; with both, the Pareto layer of (delta V^2, it), 1 first.
  double worst_closure_phase_bias_deg = 0;
  std::array<int, 3> worst_triangle{0, 0, 0};
  int pareto_layer = 0;
  int worst_beam_i = 0, worst_beam_j = 0;
  int rank = 0;
  bool verified = false;
  // With RankOptions::detector: at its magnitude first, then at each of RankOptions::magnitudes.
  std::vector<CandidateNoise> noise;
  double next_worst_delta_v2 = 0;         // the tie-break: the second-largest baseline delta V^2 (-inf: one baseline)
};

struct RankResult {
  RankOptions options;
  nlohmann::json query;                   // what was asked, in beam diameters
  std::int64_t min_length_in_steps = 0, max_length_in_steps = 0;
  std::vector<ScreeningCurves> curves;    // per condition
  std::vector<RankedLayout> ranking;      // the best `top`, best first
  std::vector<CandidateSummary> all;      // every candidate, by rank
  std::vector<int> pareto;                // indices into `all`, by length
  // With a detector: the candidates no other beats in all of length, worst delta V^2 and worst
  // sigma(V^2) at the detector's magnitude (indices into `all`, by length); and the winner (index
  // into `all`) at each of RankOptions::magnitudes.
  std::vector<int> pareto_noise;
  std::vector<int> winners;
  double screening_seconds = 0, verification_seconds = 0, search_seconds = 0;

  std::string brief_report() const;
  // docs/evaluate.md: the envelope (query: the candidates asked for, conditions, sampling) and the
  // ranking, Pareto front and every candidate.
  nlohmann::json to_json() const;
};

RankResult rank_layouts(const RankOptions& options, const Control& control = {});
// The verb's front door: rank_layouts with the search's threads and the assignment's seed and
// threads those of the sampling (results do not depend on the threads).
RankResult run(const RankOptions& options, const Control& control = {});
// The cache folder, created if need be (on the root; the front ends call it before checking their
// outputs, which may lie in it): InputError(cache_directory) when it names a file, OutputError when
// it cannot be created. "" = no cache: nothing.
void open_cache_directory(const std::string& folder, const cluster::Communicator& processes);

}  // namespace pupilxt
