// `pupilxt search` end to end: the table, the JSON fields users script against, one-line errors
// with exit status 2, and no progress noise when stderr is not a terminal.
#include <filesystem>
#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "pupilxt/io.hpp"

TEST_CASE("search command: table and JSON for the 5-beam optimum") {
  const auto path = std::filesystem::temp_directory_path() / "pupilxt_search_test.json";
  std::filesystem::remove(path);
  const auto result = run_pupilxt("search --beams 5 --threads 2 --json " + path.string());
  REQUIRE(result.status == 0);
  CHECK(result.output.find("0,1,4,9,11") != std::string::npos);
  CHECK(result.output.find("0,2,7,8,11") != std::string::npos);
  CHECK(result.output.find("proven optimal") != std::string::npos);
  CHECK(result.output.find("searching") == std::string::npos);  // stderr is a pipe here: no progress

  const nlohmann::json document = pupilxt::read_json_file(path);
  CHECK(document["schema_version"] == 2);
  CHECK(document["command"] == "search");
  CHECK(document["query"]["beams"] == 5);
  CHECK(document["optimal_length"] == 11);
  CHECK(document["proven"] == true);
  REQUIRE(document["layouts"].size() == 2);
  const auto& first = document["layouts"][0];
  CHECK(first["positions"] == nlohmann::json({0, 1, 4, 9, 11}));
  CHECK(first["length"] == 11);
  CHECK(first["min_spacing"] == 1);
  CHECK(first["min_gap"] == 1);
  REQUIRE(first["baselines"].size() == 10);
  CHECK(first["baselines"][0]["beams"] == nlohmann::json({0, 1}));
  CHECK(first["baselines"][0]["separation"] == 1);
  CHECK(document["stats"]["threads"] == 2);
  CHECK(document["stats"]["nodes"].get<long long>() > 0);
  CHECK(document["stats"].contains("seconds"));
  std::filesystem::remove(path);
}

TEST_CASE("search command: half-diameter grid, slack and limit") {
  const auto result = run_pupilxt("search --beams 4 --grid 0.5 --min-spacing 1.5 --gap 1 --slack 1 --limit 3");
  REQUIRE(result.status == 0);
  CHECK(result.output.find("0,1.5,5,7.5") != std::string::npos);
  CHECK(result.output.find("3 layouts") != std::string::npos);
  CHECK(result.output.find("cut by --limit") != std::string::npos);
}

TEST_CASE("search command: bad input is one line naming the option, exit 2") {
  struct Case {
    const char* arguments;
    const char* option;
  };
  for (const Case c : {Case{"search --beams 1", "--beams"}, Case{"search --beams 5 --grid 0", "--grid"},
                       Case{"search --beams 5 --grid 0.5 --gap 0.75", "--gap"},
                       Case{"search --beams 5 --min-spacing 1.5", "--min-spacing"},
                       Case{"search --beams 5 --max-length 9", "--max-length"},
                       Case{"search --beams 5 --max-length 10", "--max-length"},  // exhausted: none fits
                       Case{"search --beams 5 --limit 0", "--limit"},
                       Case{"search --beams 16", "bound it with max_length"},  // hours: asks for a bound (by its key)
                       Case{"search --beams 5 --slack 1 --max-length 12", "--slack"}}) {
    CAPTURE(c.arguments);
    const auto result = run_pupilxt(std::string(c.arguments) + " --quiet");
    CHECK(result.status == 2);
    CHECK(result.output.find(c.option) != std::string::npos);
    CHECK(count_lines(result.output) == 1);
  }
}
