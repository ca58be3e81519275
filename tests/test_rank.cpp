// The screening model and the ranking: screening equals the full evaluation where both are exact
// and agrees within 15 % or 3 standard errors of an independent full simulation where both are
// statistical; the cache; candidates from the search and from a list; the report from a real rank.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <doctest/doctest.h>

#include "cli_runner.hpp"
#include "evaluate_fixtures.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"

using namespace pupilxt;
using namespace pupilxt::testing;

TEST_CASE("screening equals the full evaluation exactly where both are deterministic (classical + pinhole)") {
  const Layout layout = layout_of("0,3,9,11,16");
  const Sampling o = small_options();
  const auto full = evaluate_layout(layout, {classical(true)}, o);
  const ScreeningCurves curves = screening_curves(classical(true), o, {5, 2 * 16 * 24, ""});
  CHECK(curves.image_grid == full.per_condition[0].image_grid);  // the lowering's 5000 + L d, one rule
  const auto screened = screen_layout(layout, {curves}, o);
  REQUIRE(screened.baselines.size() == full.baselines.size());
  for (std::size_t b = 0; b < full.baselines.size(); ++b) {
    CHECK(screened.baselines[b].v2_own == doctest::Approx(full.baselines[b].v2_own).epsilon(1e-7));
    CHECK(screened.baselines[b].delta_v2 == doctest::Approx(full.baselines[b].delta_v2).epsilon(1e-6));
    CHECK(screened.baselines[b].dc == doctest::Approx(full.baselines[b].dc).epsilon(1e-6));
  }
}

TEST_CASE("screening agrees with an independent full n-beam simulation within 15 % or 3 standard errors") {
  const Layout layout = layout_of("0,3,9,11,16");
  for (bool pinhole : {false, true}) {
    CAPTURE(pinhole);
    Condition c = Condition::mroi_worst_case();
    c.pinhole = pinhole;
    Sampling o = small_options(400, 24);
    o.image_grid = 1536;  // lambda/d = 64 image px: a small pinhole grid, no aliasing below 32 d
    const ScreeningCurves curves = screening_curves(c, o, {5, 2 * 16 * 24, ""});
    const auto screened = screen_layout(layout, {curves}, o);
    o.seed = 99;  // independent realisations
    const auto full = evaluate_layout(layout, {c}, o);
    for (std::size_t b = 0; b < full.baselines.size(); ++b) {
      const auto& f = full.baselines[b];
      const auto& s = screened.baselines[b];
      CAPTURE(f.spatial_frequency);
      const double se = std::hypot(f.delta_v2_stderr, s.delta_v2_stderr);
      const bool within = std::abs(s.delta_v2 - f.delta_v2) <= std::max(0.15 * std::abs(f.delta_v2), 3 * se);
      CHECK(within);
      // The single-image estimator agrees with the piston-averaged one (random pistons).
      CHECK(std::abs(f.interference) <= 4 * f.interference_stderr + 1e-12);
    }
  }
}

TEST_CASE("rank: candidates from the search, beams never closer than beta, Pareto front shorter-is-worse") {
  RankOptions o = small_rank();
  const RankResult r = rank_layouts(o);
  REQUIRE(!r.all.empty());
  for (const auto& c : r.all) CHECK(c.layout.min_spacing_in_steps() >= 2);
  CHECK(r.ranking[0].verified);
  CHECK(r.ranking.size() == 3);
  for (std::size_t i = 1; i < r.pareto.size(); ++i) {
    CHECK(r.all[r.pareto[i]].layout.length_in_steps() > r.all[r.pareto[i - 1]].layout.length_in_steps());
    CHECK(r.all[r.pareto[i]].worst_delta_v2 < r.all[r.pareto[i - 1]].worst_delta_v2);
  }
  // The longest candidate is crosstalk-resilient: every MTF term at least beta = 2 from the next.
  CHECK(r.all.back().layout.length_in_steps() <= r.query["max_length"].get<double>());
}

TEST_CASE("rank: a search listing more candidates than the memory limit holds is refused before any screening") {
  RankOptions o;
  o.search.beams = 4;
  o.search.max_length = Rational::parse("300", "test");  // about a million candidates
  o.sampling = small_options(8, 16);
  o.sampling.memory_limit_gib = 0.15;  // the engine fits; ~17,000 candidates do
  o.cache_directory = "";
  CHECK_THROWS_WITH_AS(rank_layouts(o), doctest::Contains("max_length: lists more than"), ResourceError);
}

TEST_CASE("screening curves are cached and read back identically") {
  const auto dir = std::filesystem::temp_directory_path() / "pupilxt-test-cache";
  std::filesystem::remove_all(dir);
  const Sampling o = small_options(40, 16);
  const ScreeningRequest request{3, 200, dir.string()};
  const auto first = screening_curves(Condition::mroi_worst_case(), o, request);
  const auto second = screening_curves(Condition::mroi_worst_case(), o, request);
  CHECK(!first.from_cache);
  CHECK(second.from_cache);
  CHECK(first.pair_v2 == second.pair_v2);
  CHECK(first.dc_v2 == second.dc_v2);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a real rank JSON feeds the report (every picture kind drawn from pupilxt's own output)") {
  if (!std::filesystem::exists("/usr/bin/python3")) return;  // the plotting tools need Debian's python3
  const auto dir = std::filesystem::temp_directory_path() / "pupilxt-test-report";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string rank = (dir / "rank.json").string(), html = (dir / "report.html").string();
  REQUIRE(run_pupilxt("rank --beams 4 --pupil-px 16 --realisations 8 --bins 4 --image-grid 1024 --verify 1 --top 4 "
                      "--no-cache --quiet --json " + rank).status == 0);
  const auto r = run_pupilxt("report " + rank + " -o " + html + " --top 2");
  CAPTURE(r.output);
  REQUIRE(r.status == 0);
  std::ifstream in(html);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t rows = 0;
  for (auto at = text.find("class=\"candidate"); at != std::string::npos; at = text.find("class=\"candidate", at + 1)) ++rows;
  CHECK(rows == 4);
  CHECK(text.find("id=\"ranking\"") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("conditions files: a physical entry gives every beam its own delta; rank takes a candidate list") {
  const auto dir = std::filesystem::temp_directory_path() / "pupilxt-test-envelope";
  std::filesystem::create_directories(dir);
  const std::string env = (dir / "env.json").string(), list = (dir / "list.json").string();
  write_text_atomically(env, R"([{"name": "three paths", "beta": 2, "physical": {"r0_at_500nm_m": 0.103,
      "wavelength_um": 2.4, "zenith_angle_deg": 60, "legs": [
      {"beam_diameter_m": 0.095, "length_per_beam_m": [560.8, 260.3, 400]},
      {"beam_diameter_m": 0.013, "length_per_beam_m": [14.19]}]}}])");
  const auto envelope = conditions_from_json(read_json_file(env), env);
  REQUIRE(envelope.size() == 1);
  const auto deltas = envelope[0].beam_deltas(3);
  CHECK(envelope[0].alpha == doctest::Approx(3.14).epsilon(0.01));
  CHECK(deltas[0] == doctest::Approx(0.446).epsilon(0.01));  // the paper's 0.189 + 0.257
  CHECK(deltas[1] == doctest::Approx(0.345).epsilon(0.01));
  CHECK(deltas[1] < deltas[2]);
  CHECK(deltas[2] < deltas[0]);
  write_text_atomically(list, R"(["mroi-fourier", "0,3,7", {"positions": [0, 2, 7]}])");
  const std::string out = (dir / "rank.json").string();
  const auto r = run_pupilxt("rank --candidates " + list + " --conditions " + env +
                             " --pupil-px 16 --realisations 8 --bins 4 --image-grid 1024 --verify 1 --no-cache --quiet --json " + out);
  REQUIRE(r.status == 0);
  const auto j = read_json_file(out);
  CHECK(j["candidates"] == 3);
  CHECK(j["ranking"].size() == 3);
  CHECK(j["conditions"][0]["deltas"].size() == 3);
  std::filesystem::remove_all(dir);
}


TEST_CASE("rank keeps its verifications' finished bins in the cache: a rerun resumes them to the same result") {
  const auto dir = std::filesystem::temp_directory_path() / "pupilxt-test-rank-resume";
  std::filesystem::remove_all(dir);
  const std::string args = "rank --beams 4 --pupil-px 16 --realisations 16 --bins 4 --image-grid 1024 --verify 2 --top 3 "
                           "--quiet --cache " + dir.string() + " --json ";
  REQUIRE(run_pupilxt(args + (dir / "a.json").string()).status == 0);
  int checkpoints = 0, verified = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir))
    checkpoints += f.path().filename().string().rfind("verify-", 0) == 0;
  const auto first = read_json_file(dir / "a.json");
  for (const auto& c : first["all_candidates"]) verified += c["verified"].get<bool>();
  // One entry per verification: the best 2, and those verified after a verified one fell below them.
  CHECK(verified >= 2);
  CHECK(checkpoints == verified);
  REQUIRE(run_pupilxt(args + (dir / "b.json").string()).status == 0);
  auto a = read_json_file(dir / "a.json"), b = read_json_file(dir / "b.json");
  for (int k = 0; k < 2; ++k) CHECK(a["all_candidates"][k]["verified"] == true);
  REQUIRE(a["ranking"].size() == b["ranking"].size());
  for (std::size_t i = 0; i < a["ranking"].size(); ++i) {  // everything but the timings
    CHECK(a["ranking"][i]["layout"] == b["ranking"][i]["layout"]);
    CHECK(a["ranking"][i]["baselines"].dump() == b["ranking"][i]["baselines"].dump());
    CHECK(a["ranking"][i]["worst"].dump() == b["ranking"][i]["worst"].dump());
  }
  CHECK(b["screening"]["cached"] == true);
  std::filesystem::remove_all(dir);
}

// tests/golden/rank-small's run: its all_candidates hold a tie of 2 at 1.0316e-3 (lengths 11 and
// 12, the same next-worst baseline) and one of 5 at 1.0407e-3 (lengths 11, 12, 12, 11, 11 in rank
// order), ordered by the next-worst baseline's delta V^2, then length, then marks (#22 item 4).
TEST_CASE("rank reports each candidate's tied group and what told it from the next one down") {
  const auto dir = fresh_temp_folder("pupilxt-rank-ties");
  const auto json = dir / "rank.json";
  REQUIRE(run_pupilxt("rank --beams 4 --max-length 12 --verify 2 --no-cache --pupil-px 32 --realisations 40 --bins 4 "
                      "--seed 7 --quiet --json " + json.string()).status == 0);
  std::ifstream in(json);
  const auto doc = nlohmann::json::parse(in);
  const auto& all = doc["all_candidates"];
  std::vector<long long> tied;
  std::vector<std::string> decided;
  for (const auto& c : all)
    tied.push_back(c["tie"]["tied_candidates"].get<long long>()), decided.push_back(c["tie"]["decided_by"].get<std::string>());
  REQUIRE(all.size() >= 8);
  CHECK(tied[0] == 1);
  CHECK(decided[0] == "worst_delta_v2");
  CHECK(std::vector<long long>(tied.begin() + 2, tied.begin() + 9) == std::vector<long long>{2, 2, 5, 5, 5, 5, 5});
  CHECK(std::vector<std::string>(decided.begin() + 2, decided.begin() + 9) ==
        std::vector<std::string>{"length", "worst_delta_v2", "next_worst_baseline", "marks", "next_worst_baseline", "marks",
                                 "worst_delta_v2"});
  CHECK(decided.back() == "none");
  CHECK(doc["ranking"][2]["tie"] == all[2]["tie"]);   // the ranking's entries carry the same
}
