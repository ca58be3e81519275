// rank with a detector (docs/detector.md): ranked by the worst total error at a magnitude, the
// winner at each of several magnitudes (verified, the smallest total), the Pareto front with the
// noise axis; the options' errors name their field or flag.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <doctest/doctest.h>

#include "cli_runner.hpp"
#include "evaluate_fixtures.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"

using namespace pupilxt;
using namespace pupilxt::testing;

namespace {

// a no worse than b in length, worst delta V^2 and worst sigma, and better in one.
bool dominates(const CandidateSummary& a, const CandidateSummary& b) {
  const double la = a.layout.length_in_beam_diameters(), lb = b.layout.length_in_beam_diameters();
  const double sa = a.noise[0].worst_sigma_v2, sb = b.noise[0].worst_sigma_v2;
  return la <= lb && a.worst_delta_v2 <= b.worst_delta_v2 && sa <= sb &&
         (la < lb || a.worst_delta_v2 < b.worst_delta_v2 || sa < sb);
}

}  // namespace

TEST_CASE("rank --magnitude: ranked by the worst total error; the winner at each magnitude; the noise front") {
  RankOptions o = small_rank();
  o.detector = Detector{};
  o.detector->magnitude = 8;
  o.detector->read_noise_e = 3;  // read noise makes pixels, so length, cost
  o.rank_by_total_error = true;
  o.magnitudes = {0, 6, 12};
  const RankResult r = rank_layouts(o);
  REQUIRE(r.all.size() > 3);
  REQUIRE(r.winners.size() == 3);
  for (std::size_t i = 0; i < r.all.size(); ++i) {
    const CandidateSummary& c = r.all[i];
    REQUIRE(c.noise.size() == 4);
    CHECK(c.noise[0].magnitude == 8);
    for (const auto& n : c.noise) {
      CHECK(n.worst_total_error >= n.worst_sigma_v2);
      CHECK(n.worst_total_error >= c.worst_delta_v2);
    }
    // Fainter: more noise.
    CHECK(c.noise[1].worst_sigma_v2 < c.noise[2].worst_sigma_v2);
    CHECK(c.noise[2].worst_sigma_v2 < c.noise[3].worst_sigma_v2);
    if (i > 0) CHECK(r.all[i - 1].noise[0].worst_total_error <= c.noise[0].worst_total_error);
  }
  for (std::size_t k = 0; k < r.winners.size(); ++k) {
    const CandidateSummary& w = r.all[r.winners[k]];
    CHECK(w.verified);
    for (const auto& c : r.all) CHECK(w.noise[k + 1].worst_total_error <= c.noise[k + 1].worst_total_error);
  }
  // Bright, the bias rules and a longer layout may win; faint, the pixels' read noise does.
  CHECK(r.all[r.winners[2]].layout.length_in_beam_diameters() <= r.all[r.winners[0]].layout.length_in_beam_diameters());
  CHECK(r.ranking[0].error.has_value());
  CHECK(r.ranking[0].error->worst_total() == doctest::Approx(r.all[0].noise[0].worst_total_error).epsilon(1e-12));
  // The front: none of it beaten by any candidate, every other candidate beaten by (or equal to) one of it.
  REQUIRE(!r.pareto_noise.empty());
  for (std::size_t i = 0; i < r.all.size(); ++i) {
    const bool on_front = std::find(r.pareto_noise.begin(), r.pareto_noise.end(), static_cast<int>(i)) != r.pareto_noise.end();
    bool beaten = false;
    for (const int f : r.pareto_noise) beaten = beaten || dominates(r.all[f], r.all[i]);
    if (on_front) {
      for (const auto& c : r.all) CHECK_FALSE(dominates(c, r.all[i]));
    } else {
      bool equal = false;
      for (const int f : r.pareto_noise)
        equal = equal || (r.all[f].layout.length_in_beam_diameters() == r.all[i].layout.length_in_beam_diameters() &&
                          r.all[f].worst_delta_v2 == r.all[i].worst_delta_v2 &&
                          r.all[f].noise[0].worst_sigma_v2 == r.all[i].noise[0].worst_sigma_v2);
      CHECK((beaten || equal));
    }
  }
  const nlohmann::json j = r.to_json();
  CHECK(j["detector"]["winners"].size() == 3);
  CHECK(j["detector"]["ranked_by"] == "worst_total_error");
  CHECK(j["all_candidates"][0].contains("total_error_at_magnitudes"));
  CHECK(j["ranking"][0]["detector"]["baselines"].size() == 6);
  CHECK(j["pareto_noise"].size() == r.pareto_noise.size());
}

TEST_CASE("rank: a detector that does not rank leaves the ranking as without one") {
  RankOptions o = small_rank();
  const RankResult plain = rank_layouts(o);
  o.detector = Detector{};  // no magnitudes: no winner to verify beyond the ranking's
  const RankResult with = rank_layouts(o);
  REQUIRE(plain.all.size() == with.all.size());
  for (std::size_t i = 0; i < plain.all.size(); ++i) {
    CHECK(plain.all[i].layout.positions_in_beam_diameters() == with.all[i].layout.positions_in_beam_diameters());
    CHECK(plain.all[i].worst_delta_v2 == with.all[i].worst_delta_v2);
    CHECK(plain.all[i].verified == with.all[i].verified);
  }
  CHECK(plain.pareto == with.pareto);
  CHECK(plain.pareto_noise.empty());
  CHECK_FALSE(with.pareto_noise.empty());
  CHECK_FALSE(plain.to_json().contains("detector"));
}

TEST_CASE("rank's detector options: errors name the field or the flag") {
  RankOptions o = small_rank();
  o.magnitudes = {5};
  CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("magnitudes"), InputError);
  o.detector = Detector{};
  o.magnitudes = {5, 40};
  CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("magnitudes[1]"), InputError);
  o.magnitudes = {};
  o.detector->throughput = 0;
  CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("detector.throughput"), InputError);
  const std::string small = " --beams 3 --pupil-px 16 --realisations 8 --bins 2 --verify 1 --no-cache --quiet";
  auto r = run_pupilxt("rank --magnitudes 2:10:x" + small);
  CHECK(r.status == 2);
  CHECK(r.output.find("--magnitudes") != std::string::npos);
  r = run_pupilxt("rank --magnitudes 2:40:3" + small);
  CHECK(r.status == 2);
  CHECK(r.output.find("--magnitudes") != std::string::npos);
  r = run_pupilxt("rank --read-noise 2" + small);
  CHECK(r.status == 2);
  CHECK(r.output.find("--read-noise") != std::string::npos);
}

TEST_CASE("rank --magnitudes from the command line: the winners' table in the JSON and the report") {
  const auto folder = fresh_temp_folder("rank_noise");
  const std::string out = (folder / "rank.json").string();
  const auto r = run_pupilxt("rank --beams 3 --pupil-px 16 --realisations 8 --bins 2 --verify 1 --no-cache "
                             "--magnitudes 2:10:3 --read-noise 2 --json " + out);
  REQUIRE(r.status == 0);
  CHECK(r.output.find("winner") != std::string::npos);
  const auto j = read_json_file(out);
  REQUIRE(j["detector"]["winners"].size() == 3);
  CHECK(j["detector"]["winners"][1]["magnitude"] == 6.0);
  CHECK(j["detector"]["ranked_by"] == "worst_delta_v2");
  CHECK(j["pareto"][0]["total_error_at_magnitudes"].size() == 3);
}
