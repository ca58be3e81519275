// `pupilxt check` end to end: exit statuses 0 / 1 / 2, one-line errors, JSON written atomically.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"

TEST_CASE("check: FOURIER passes, a redundant layout fails naming the baseline, malformed input exits 2") {
  const auto fourier = run_pupilxt("check --layout 0,2,6");
  CHECK(fourier.status == 0);
  CHECK(fourier.output.find("optimal length under these limits 3") != std::string::npos);

  const auto redundant = run_pupilxt("check --layout 0,1,6,8,10");
  CHECK(redundant.status == 1);
  CHECK(redundant.output.find("baseline 2 is repeated: beams 2-3 and beams 3-4") != std::string::npos);

  const auto spacing = run_pupilxt("check --layout mroi-fourier --min-spacing 3");
  CHECK(spacing.status == 1);
  CHECK(spacing.output.find("smallest spacing 2 is below the minimum spacing 3") != std::string::npos);

  const auto malformed = run_pupilxt("check --layout 0,x,3");
  CHECK(malformed.status == 2);
  CHECK(malformed.output.find("--layout") != std::string::npos);
  CHECK(count_lines(malformed.output) == 1);

  const auto off_grid = run_pupilxt("check --layout 0,2,6 --grid 0.5 --gap 0.75");
  CHECK(off_grid.status == 2);
  CHECK(off_grid.output.find("--gap") != std::string::npos);
}

TEST_CASE("check --json writes the verdict for a catalogue file") {
  const auto path = std::filesystem::temp_directory_path() / "pupilxt_check_test.json";
  std::filesystem::remove(path);
  const auto result =
      run_pupilxt("check --layout " + std::string(PUPILXT_SOURCE_DIR) + "/layouts/paper-5-beam.json --json " +
                  path.string());
  CHECK(result.status == 0);
  std::ifstream in(path);
  const auto document = nlohmann::json::parse(in);
  CHECK(document["schema_version"] == 2);
  CHECK(document["command"] == "check");
  CHECK(document["satisfied"] == true);
  CHECK(document["layout"]["positions"] == nlohmann::json({0.0, 3.0, 9.0, 11.0, 16.0}));
  CHECK(document["optimal_length"] == 11.0);
  std::filesystem::remove(path);
}
