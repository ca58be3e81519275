// The outputs of one run are all or none, and never one of its inputs: an output naming an input
// (or another output) is refused before the run; one output that cannot be written leaves none of
// the others and no temporary file. A catalogue name stays inside the catalogue folder.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/stat.h>

#include <doctest/doctest.h>

#include "cli_runner.hpp"

namespace {

const std::string kSmall = " --pupil-px 16 --realisations 8 --bins 2 --quiet";

std::string text_of(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Only the files a test put there itself: no output, no temporary file.
int files_in(const std::filesystem::path& folder) {
  int count = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) count += entry.is_regular_file();
  return count;
}

void expect_error(const CliResult& r, int status, const std::string& says) {
  CAPTURE(r.output);
  CHECK(r.status == status);
  CHECK(count_lines(r.output) == 1);
  CHECK(r.output.find(says) != std::string::npos);
}

}  // namespace

TEST_CASE("an output that is an input or another output is refused, the input untouched") {
  const auto folder = fresh_temp_folder("outputs_clobber");
  const std::string f = (folder / "f.json").string();
  std::ofstream(f) << "{\"pupil_px\": 16, \"realisations\": 8, \"bins\": 2}";
  const std::string before = text_of(f);
  expect_error(run_pupilxt("simulate --config " + f + " --json " + f + kSmall), 2, "--json: is the same file as --config");
  expect_error(run_pupilxt("simulate --checkpoint " + f + " --json " + f + kSmall), 2, "--json: is the same file as --checkpoint");
  expect_error(run_pupilxt("simulate --json " + f + " --csv " + (folder / "." / "f.json").string() + kSmall), 2,
               "--csv: is the same file as --json");
  expect_error(run_pupilxt("evaluate --layout " + f + " --json " + f + kSmall), 2, "--json: is the same file as --layout");
  expect_error(run_pupilxt("rank --candidates " + f + " --json " + f + kSmall), 2, "--json: is the same file as --candidates");
  expect_error(run_pupilxt("conditions --config " + f + " --json " + f), 2, "--json: is the same file as --config");
  CHECK(text_of(f) == before);
  std::filesystem::remove_all(folder);
}

TEST_CASE("simulate's outputs are all or none") {
  const auto folder = fresh_temp_folder("outputs_all_or_none");
  const std::string json = (folder / "out.json").string(), csv = (folder / "out.csv").string();
  const std::string missing = (folder / "no" / "such" / "folder" / "x").string();
  std::ofstream(folder / "a-file") << "x";
  const std::string under_a_file = (folder / "a-file" / "images").string();
  for (const std::string& bad : {" --csv " + missing, " --paper-csv " + missing, " --save-images " + under_a_file}) {
    const CliResult r = run_pupilxt("simulate --json " + json + bad + kSmall);
    CAPTURE(bad);
    CAPTURE(r.output);
    CHECK(r.status == 4);
    CHECK(count_lines(r.output) == 1);
    CHECK(files_in(folder) == 1);  // a-file alone: no out.json, no temporary
  }
  const CliResult ok = run_pupilxt("simulate --json " + json + " --csv " + csv + " --save-images " +
                                   (folder / "images").string() + kSmall);
  REQUIRE(ok.status == 0);
  CHECK(std::filesystem::exists(json));
  CHECK(std::filesystem::exists(csv));
  CHECK(std::filesystem::exists(folder / "images" / "v2.fits"));
  CHECK(files_in(folder) == 1 + 2 + 5);  // a-file, the JSON and CSV, the five pictures
  std::filesystem::remove_all(folder);
}

TEST_CASE("rank checks its cache folder before any work") {
  const auto folder = fresh_temp_folder("outputs_rank_cache");
  std::ofstream(folder / "a-file") << "x";
  const std::string rank = "rank --beams 3 --max-length 8" + kSmall + " --cache ";
  expect_error(run_pupilxt(rank + (folder / "a-file").string()), 2, "is a file, not a folder");
  expect_error(run_pupilxt(rank + (folder / "a-file" / "cache").string()), 4, "cannot create the cache folder");
  std::filesystem::remove_all(folder);
}

TEST_CASE("a catalogue name cannot reach outside the catalogue folder") {
  const auto folder = fresh_temp_folder("catalogue_escape");
  std::filesystem::create_directories(folder / "catalogue");
  std::ofstream(folder / "catalogue" / "inside.json") << R"({"name": "inside", "positions": [0, 1, 3]})";
  std::ofstream(folder / "outside.json") << R"({"name": "outside", "positions": [0, 1, 3]})";
  const char* previous = std::getenv("PUPILXT_LAYOUTS");
  const std::string saved = previous ? previous : "";
  setenv("PUPILXT_LAYOUTS", (folder / "catalogue").c_str(), 1);
  CHECK(run_pupilxt("check --layout inside").status == 0);
  expect_error(run_pupilxt("check --layout ../outside"), 2, "neither a comma list, a JSON file nor a catalogue name");
  CHECK(run_pupilxt("check --layout " + (folder / "outside.json").string()).status == 0);  // a path the user named
  if (previous) setenv("PUPILXT_LAYOUTS", saved.c_str(), 1);
  else unsetenv("PUPILXT_LAYOUTS");
  std::filesystem::remove_all(folder);
}

TEST_CASE("outputs and cache entries follow the umask and are never world-writable") {
  const auto folder = fresh_temp_folder("outputs_umask");
  const mode_t previous = ::umask(0);  // the most permissive umask: 0666 would be world-writable
  const CliResult r = run_pupilxt("rank --beams 3 --max-length 8 --verify 1 --pupil-px 16 --realisations 8 --bins 2 --quiet --cache " +
                                  (folder / "cache").string() + " --json " + (folder / "rank.json").string());
  ::umask(previous);
  REQUIRE(r.status == 0);
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    CAPTURE(entry.path().string());
    CHECK((entry.status().permissions() & std::filesystem::perms::others_write) == std::filesystem::perms::none);
    CHECK((entry.status().permissions() & std::filesystem::perms::owner_write) != std::filesystem::perms::none);
  }
  CHECK(files >= 3);  // the JSON, a curves entry, a verification entry
  std::filesystem::remove_all(folder);
}
