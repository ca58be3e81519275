// `pupilxt simulate` end to end: outputs, config file, exit status 2 with one-line errors.
#include <filesystem>
#include <fstream>
#include <string>

#include <doctest/doctest.h>

#include "cli_runner.hpp"
#include "pupilxt/io.hpp"

namespace {
std::string temp(const std::string& name) { return (std::filesystem::temp_directory_path() / name).string(); }
}  // namespace

TEST_CASE("simulate writes JSON, CSV and the paper's layout") {
  const std::string json = temp("pupilxt_sim.json"), csv = temp("pupilxt_sim.csv"), paper = temp("pupilxt_sim_paper.csv");
  const auto r = run_pupilxt("simulate --alpha 3 --beta 2 --delta 0.5 --gamma 1 --tiptilt 1 --pupil-px 24 --realisations 20 "
                             "--bins 4 --seed 9 --quiet --json " + json + " --csv " + csv + " --paper-csv " + paper);
  REQUIRE(r.status == 0);
  const auto j = pupilxt::read_json_file(json);
  for (const char* key : {"query", "grid", "seed", "spatial_frequency", "v2", "v2_stderr", "v2_bins", "delta_v2"})
    CHECK(j.contains(key));
  CHECK(j["seed"] == 9);
  CHECK(j["v2_bins"].size() == 4);
  CHECK(j["grid"]["propagation_grid"].get<long>() > 0);
  CHECK(j["delta_v2"].size() == 6);
  CHECK(j["delta_v2"][1]["offset"] == 1.0);
  CHECK(j["query"]["condition"]["beta"] == 2.0);
  CHECK(j["command"] == "simulate");
  CHECK(j["query"]["sampling"]["seed"] == 9);
  std::ifstream p(paper);
  std::string header, first;
  std::getline(p, header);
  std::getline(p, first);
  CHECK(header == "Spatial_frequency,Run_1,Run_2,Run_3,Run_4");
  CHECK(first.rfind("0.00E+00,", 0) == 0);
  std::ifstream c(csv);
  std::getline(c, header);
  CHECK(header == "spatial_frequency,v2,v2_stderr");
  for (const auto& f : {json, csv, paper}) std::filesystem::remove(f);
}

TEST_CASE("simulate reads --config and command-line options override it") {
  const std::string config = temp("pupilxt_sim_config.json"), json = temp("pupilxt_sim_config_out.json");
  pupilxt::write_json_atomically(config, {{"alpha", 2.0}, {"beta", "inf"}, {"pupil_px", 24}, {"realisations", 8}, {"bins", 2}});
  auto r = run_pupilxt("simulate --config " + config + " --alpha 4 --quiet --json " + json);
  REQUIRE(r.status == 0);
  const auto j = pupilxt::read_json_file(json);
  CHECK(j["query"]["condition"]["alpha"] == 4.0);
  CHECK(j["query"]["condition"]["beta"] == "inf");
  CHECK(j["realisations"] == 8);
  pupilxt::write_json_atomically(config, {{"alpha", 2.0}, {"colour", "blue"}});
  r = run_pupilxt("simulate --config " + config);
  CHECK(r.status == 2);
  CHECK(r.output.find("colour") != std::string::npos);
  std::filesystem::remove(config);
  std::filesystem::remove(json);
}

TEST_CASE("simulate: bad input is a one-line error naming the parameter, exit 2") {
  struct Case {
    std::string args, field;
  };
  for (const Case& c : {Case{"--alpha 25", "alpha"}, Case{"--beta 0.5", "beta"}, Case{"--beta wide", "--beta"},
                        Case{"--delta 2", "delta"}, Case{"--gamma 5", "gamma"}, Case{"--tiptilt 2", "tiptilt"},
                        Case{"--realisations 10 --bins 3", "bins"},
                        Case{"--remove-modes 9..3", "--remove-modes"}}) {
    const bool counts = c.args.find("--bins") != std::string::npos;
    const auto r = run_pupilxt("simulate --pupil-px 24 " + std::string(counts ? "" : "--realisations 4 --bins 2 ") + c.args);
    INFO(c.args << " -> " << r.output);
    CHECK(r.status == 2);
    CHECK(count_lines(r.output) == 1);
    CHECK(r.output.find(c.field) != std::string::npos);
  }
}

TEST_CASE("simulate: a run that cannot fit in memory is exit 5, naming the grid") {
  const auto r = run_pupilxt("simulate --pupil-px 24 --realisations 4 --bins 2 --propagation-grid 1900000000");
  INFO(r.output);
  CHECK(r.status == 5);
  CHECK(count_lines(r.output) == 1);
  CHECK(r.output.find("--propagation-grid: needs about") != std::string::npos);  // the key said as the flag typed
}

TEST_CASE("simulate --no-atmosphere gives the deterministic curve and a summary") {
  const auto r = run_pupilxt("simulate --no-atmosphere --beta 2 --delta 0.5 --pupil-px 24");
  CHECK(r.status == 0);
  CHECK(r.output.find("peak") != std::string::npos);
}
