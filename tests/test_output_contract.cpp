// The one output contract (issue 10) for search and check: every JSON document starts with the
// envelope (schema_version 2, program, command, query), the library's to_json() is what the CLI
// writes, and an output that cannot be written is an OutputError: exit status 4, one line naming
// the path, no temporary file left behind.
#include <filesystem>
#include <fstream>
#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/check.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/search.hpp"
#include "pupilxt/version.hpp"

namespace fs = std::filesystem;

namespace {

int entries_in(const fs::path& folder) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(folder)) count += entry.exists();
  return count;
}

void check_envelope(const nlohmann::json& document, const std::string& command) {
  CHECK(document["schema_version"] == pupilxt::kSchemaVersion);
  CHECK(document["schema_version"] == 2);
  CHECK(document["program"] == nlohmann::json({{"name", "pupilxt"}, {"version", pupilxt::kVersion}}));
  CHECK(document["command"] == command);
  CHECK(document["query"].is_object());
}

}  // namespace

TEST_CASE("write_text_atomically: an unwritable target is an OutputError naming the path, nothing left") {
  const fs::path folder = fresh_temp_folder("contract_io");
  std::ofstream(folder / "plain") << "x";
  const fs::path under_a_file = folder / "plain" / "out.json";
  CHECK_THROWS_AS(pupilxt::write_text_atomically(under_a_file, "{}"), pupilxt::OutputError);
  try {
    pupilxt::write_json_atomically(folder / "missing" / "out.json", nlohmann::json::object());
    FAIL("no OutputError");
  } catch (const pupilxt::OutputError& error) {
    CHECK(error.path() == (folder / "missing" / "out.json").string());
    CHECK(std::string(error.what()).find("cannot be written") != std::string::npos);
  }
  // The rename fails: the name is taken by a non-empty folder. The temporary file goes again.
  fs::create_directories(folder / "taken" / "inside");
  CHECK_THROWS_AS(pupilxt::write_text_atomically(folder / "taken", "x"), pupilxt::OutputError);
  CHECK(entries_in(folder) == 2);  // plain, taken
  // A full disk (where /dev/full exists and its folder is writable: root on Linux) is covered by
  // the same check after close(); not exercised here.
  fs::remove_all(folder);
}

TEST_CASE("search and check --json to an unwritable path: exit 4, one line naming the path") {
  const fs::path folder = fresh_temp_folder("contract_cli");
  std::ofstream(folder / "plain") << "x";
  const std::string target = (folder / "plain" / "out.json").string();
  for (const std::string command : {"search --beams 4 --quiet", "check --layout 0,2,6", "check --layout 0,1,6,8,10"}) {
    CAPTURE(command);
    const auto result = run_pupilxt(command + " --json " + target);
    CHECK(result.status == 4);
    // The report went to stdout before the write; the error is the last line, and only one.
    const auto error = result.output.find("pupilxt: error: " + target + ": cannot be written");
    REQUIRE(error != std::string::npos);
    CHECK(count_lines(result.output.substr(error)) == 1);
  }
  CHECK(entries_in(folder) == 1);
  fs::remove_all(folder);
}

TEST_CASE("search JSON: the envelope, and SearchResult::to_json() is what the CLI writes") {
  const fs::path folder = fresh_temp_folder("contract_search");
  const fs::path path = folder / "search.json";
  const auto cli = run_pupilxt("search --beams 5 --grid 0.5 --gap 1 --slack 1 --limit 3 --threads 2 --json " +
                               path.string());
  REQUIRE(cli.status == 0);
  nlohmann::json written = pupilxt::read_json_file(path);
  check_envelope(written, "search");
  CHECK(written["query"] == nlohmann::json({{"beams", 5}, {"grid", 0.5}, {"min_spacing", 0.5}, {"min_baseline", 0.5},
                                            {"gap", 1.0}, {"max_length", nullptr}, {"slack", 1.0}, {"limit", 3}}));

  pupilxt::SearchOptions options;
  options.beams = 5;
  options.grid_step = pupilxt::Rational{1, 2};
  options.gap = pupilxt::Rational{1, 1};
  options.slack = pupilxt::Rational{1, 1};
  options.limit = 3;
  options.threads = 2;
  const pupilxt::SearchResult result = pupilxt::search_layouts(options);
  nlohmann::json library = result.to_json();
  // Everything but the wall time is the same (node counts do not depend on timing or threads).
  for (const char* timing : {"seconds", "serial_seconds"}) {
    written["stats"].erase(timing);
    library["stats"].erase(timing);
  }
  CHECK(library == written);
  // The text the CLI prints is the library's report, but for the last line (the timing).
  auto without_timing = [](const std::string& text) { return text.substr(0, text.rfind('\n', text.size() - 2) + 1); };
  CHECK(without_timing(cli.output) == without_timing(result.brief_report()));
  CHECK(cli.output.find(" nodes in ") != std::string::npos);
  fs::remove_all(folder);
}

TEST_CASE("check JSON: the envelope, and check_layout().to_json() is what the CLI writes") {
  const fs::path folder = fresh_temp_folder("contract_check");
  const fs::path path = folder / "check.json";
  const auto cli = run_pupilxt("check --layout mroi-fourier --min-spacing 3 --json " + path.string());
  REQUIRE(cli.status == 1);
  const nlohmann::json written = pupilxt::read_json_file(path);
  check_envelope(written, "check");
  CHECK(written["query"] == nlohmann::json({{"positions", {0.0, 2.0, 6.0}}, {"grid", 1.0}, {"min_spacing", 3.0},
                                            {"min_baseline", 1.0}, {"gap", 1.0}, {"optimum", "auto"}}));
  CHECK(written["satisfied"] == false);

  pupilxt::CheckOptions options;
  options.limits.min_spacing_in_steps = 3;
  const auto layout = pupilxt::resolve_layout("mroi-fourier", options.grid_step, "--layout");
  const pupilxt::CheckResult result = pupilxt::check_layout(layout, options);
  CHECK_FALSE(result.satisfied());
  CHECK(result.to_json() == written);
  CHECK(cli.output == result.brief_report());
  fs::remove_all(folder);
}
