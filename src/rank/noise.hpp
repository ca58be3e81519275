#pragma once
// rank's detector side (docs/detector.md): each candidate's worst total error at the magnitudes
// asked for, the options' checks, and the Pareto front with the noise axis.
#include <array>
#include <string>
#include <vector>

#include "pupilxt/rank.hpp"

namespace pupilxt::rank {

// RankOptions::magnitudes holds at most this many (the screened figures travel between processes as
// fixed-size records: cluster::map_items).
inline constexpr std::size_t kMaxMagnitudes = 64;

// One candidate's noise as a fixed-size record (trivially copyable: cluster::map_items sends it
// between processes as bytes); the first `count` entries hold candidate_noise's.
struct NoiseRecord {
  std::array<CandidateNoise, kMaxMagnitudes + 1> noise;
  std::size_t count;
  std::vector<CandidateNoise> values() const {
    return {noise.begin(), noise.begin() + static_cast<std::ptrdiff_t>(count)};
  }
};

// The magnitudes scored: the detector's first, then each of options.magnitudes (empty without a detector).
std::vector<double> scored_magnitudes(const RankOptions& options);
// The candidate's noise at each scored magnitude (empty without a detector): no crossover bisection.
std::vector<CandidateNoise> candidate_noise(const LayoutEvaluation& evaluation, const RankOptions& options);
NoiseRecord noise_record(const LayoutEvaluation& evaluation, const RankOptions& options);
// InputError naming the field: a detector out of range, a magnitude out of the detector's range,
// magnitudes or a total-error ranking without a detector, a detector with an observation.
void validate_noise_options(const RankOptions& options);
// Indices into `all` (each with its noise) that no other candidate beats in length, worst delta V^2
// and worst sigma(V^2) at the detector's magnitude all at once (equal in all three: the first kept), by length.
std::vector<int> pareto_noise_front(const std::vector<CandidateSummary>& all);
// The detector's keys added to a rank document made without them (nothing without a detector):
// "detector" (the detector, frames, ranked_by, per magnitude the winner), noise figures in every
// candidate, Pareto and ranking entry, and "pareto_noise".
void add_noise_json(const RankResult& result, nlohmann::json& document);
// The winners' table after the rank report ("" without a detector).
std::string noise_report(const RankResult& result);

}  // namespace pupilxt::rank
