// Issue 21, the output and input layer on a shared machine: temporary files that a planted symlink
// cannot redirect, outputs that are regular files (or absent) and never an input, all-or-none over
// every output of a run, and one bounded, non-blocking, strict reader for every input file.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <doctest/doctest.h>

#include "cli_runner.hpp"
#include "engine/runner.hpp"
#include "pupilxt/io.hpp"
#include "rank/cache.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSmall = " --pupil-px 16 --realisations 8 --bins 2 --quiet";

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// Exit `status` with one line naming `field`.
void expect_refusal(const CliResult& r, int status, const std::string& field, const std::string& says = "") {
  CAPTURE(r.output);
  CHECK(r.status == status);
  CHECK(count_lines(r.output) == 1);
  CHECK(has(r.output, field));
  if (!says.empty()) CHECK(has(r.output, says));
}

// Files whose name says they are temporaries of ours.
int temporaries_in(const fs::path& folder) {
  int count = 0;
  for (const auto& entry : fs::recursive_directory_iterator(folder))
    count += has(entry.path().filename().string(), ".tmp.");
  return count;
}

// A FIFO nobody writes to; a reader that waited on it would hang. The guard opens it for writing
// after 5 s (which ends such a wait with an empty read), so a regression fails the test instead
// of hanging it.
class Fifo {
 public:
  explicit Fifo(const fs::path& path) : path_(path) {
    REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
    guard_ = std::thread([this] {
      for (int i = 0; i < 50 && !done_; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (done_) return;
      const int fd = ::open(path_.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd >= 0) ::close(fd);
    });
  }
  ~Fifo() {
    done_ = true;
    guard_.join();
  }
  Fifo(const Fifo&) = delete;
  Fifo& operator=(const Fifo&) = delete;

 private:
  fs::path path_;
  std::atomic<bool> done_{false};
  std::thread guard_;
};



}  // namespace

TEST_CASE("io: a symlink planted at the old predictable temporary names is never followed") {
  const fs::path folder = fresh_temp_folder("io_planted");
  put(folder / "victim", "precious");
  // The names the writer used before issue 21: NAME.tmp.<pid>.<counter>.
  for (int n = 0; n < 64; ++n)
    fs::create_symlink(folder / "victim", folder / ("out.json.tmp." + std::to_string(::getpid()) + "." + std::to_string(n)));
  for (int i = 0; i < 8; ++i) pupilxt::write_text_atomically(folder / "out.json", "{}\n");
  CHECK(read(folder / "victim") == "precious");
  CHECK(fs::symlink_status(folder / "out.json").type() == fs::file_type::regular);
  CHECK(read(folder / "out.json") == "{}\n");
  fs::remove_all(folder);
}

TEST_CASE("io: simulate --json with symlinks planted by the shell at the predictable names of its pid") {
  const fs::path folder = fresh_temp_folder("io_planted_cli");
  put(folder / "victim", "precious");
  // exec keeps the shell's pid: $$ is pupilxt's pid, as in the issue's repro.
  const CliResult r = run_shell("cd " + folder.string() + " && exec sh -c 'for n in 0 1 2 3; do ln -s victim o.json.tmp.$$.$n; done; exec " +
                                std::string(PUPILXT_BINARY) + " simulate" + kSmall + " --json o.json'");
  CAPTURE(r.output);
  CHECK(r.status == 0);
  CHECK(read(folder / "victim") == "precious");
  CHECK(fs::symlink_status(folder / "o.json").type() == fs::file_type::regular);
  fs::remove_all(folder);
}

TEST_CASE("io: temporary names are random and the file is never writable by others") {
  const fs::path folder = fresh_temp_folder("io_random");
  const mode_t previous = ::umask(0);
  pupilxt::OutputBatch batch;
  batch.stage(folder / "a.json", "1");
  batch.stage(folder / "a.json.second", "2");
  std::vector<fs::path> staged;
  for (const auto& entry : fs::directory_iterator(folder)) staged.push_back(entry.path());
  ::umask(previous);
  REQUIRE(staged.size() == 2);
  for (const auto& path : staged) {
    CAPTURE(path.string());
    const std::string name = path.filename().string();
    CHECK(has(name, ".tmp."));
    CHECK_FALSE(has(name, ".tmp." + std::to_string(::getpid())));  // not the pid
    CHECK(name.size() - name.find(".tmp.") - 5 == 12);                // 12 random characters
    CHECK((fs::status(path).permissions() & fs::perms::others_write) == fs::perms::none);
  }
  batch.commit();
  CHECK(read(folder / "a.json") == "1");
  CHECK(temporaries_in(folder) == 0);
  fs::remove_all(folder);
}

TEST_CASE("io: an output that is a device, FIFO, folder or link to a device is refused before any work (exit 2)") {
  const fs::path folder = fresh_temp_folder("io_devices");
  fs::create_symlink("/dev/null", folder / "to-null");
  fs::create_directories(folder / "dir");
  const Fifo fifo(folder / "fifo");
  const std::string checkpoint = (folder / "run.ckpt").string();
  struct Case {
    std::string flag, path;
  };
  for (const Case& c : {Case{"--json", (folder / "to-null").string()}, Case{"--json", (folder / "fifo").string()},
                        Case{"--csv", (folder / "dir").string()}, Case{"--paper-csv", (folder / "dir").string()},
                        Case{"--save-images", (folder / "fifo").string()}}) {
    CAPTURE(c.flag + " " + c.path);
    // The checkpoint would hold the first bin if any work were done.
    expect_refusal(run_pupilxt("simulate" + kSmall + " --checkpoint " + checkpoint + " " + c.flag + " " + c.path), 2,
                   c.flag, "accepted: a");
    CHECK_FALSE(fs::exists(checkpoint));
  }
  CHECK(fs::symlink_status(folder / "to-null").type() == fs::file_type::symlink);
  CHECK(fs::symlink_status(folder / "fifo").type() == fs::file_type::fifo);
  CHECK(fs::is_character_file("/dev/null"));
  fs::remove_all(folder);
}

TEST_CASE("io: an output that is an input, a catalogue key's file or a per-condition checkpoint is refused") {
  const fs::path folder = fresh_temp_folder("io_same_file");
  fs::create_directories(folder / "catalogue");
  fs::copy_file(fs::path(PUPILXT_SOURCE_DIR) / "layouts" / "mroi-fourier.json", folder / "catalogue" / "mroi-fourier.json");
  const std::string entry = read(folder / "catalogue" / "mroi-fourier.json");
  const std::string keyed = "PUPILXT_LAYOUTS=" + (folder / "catalogue").string() + " " + PUPILXT_BINARY;
  expect_refusal(run_shell(keyed + " check --layout mroi-fourier --json " + (folder / "catalogue" / "mroi-fourier.json").string()),
                 2, "--json", "same file as --layout");
  expect_refusal(run_shell(keyed + " evaluate --layout mroi-fourier" + kSmall + " --json " +
                           (folder / "catalogue" / "mroi-fourier.json").string()),
                 2, "--json", "same file as --layout");
  CHECK(read(folder / "catalogue" / "mroi-fourier.json") == entry);
  // plot and report: -o naming the input (the scripts' own check).
  put(folder / "l.svg", R"({"positions": [0, 2, 6]})");
  put(folder / "r.html", "{}");
  expect_refusal(run_pupilxt("plot layout " + (folder / "l.svg").string() + " -o " + (folder / "l.svg").string()), 2, "-o",
                 "same file as the input");
  expect_refusal(run_pupilxt("report " + (folder / "r.html").string() + " -o " + (folder / "r.html").string()), 2, "-o",
                 "same file as the input");
  CHECK(read(folder / "l.svg") == R"({"positions": [0, 2, 6]})");
  CHECK(read(folder / "r.html") == "{}");
  const std::string x = (folder / "X").string();
  expect_refusal(run_pupilxt("evaluate --layout 0,2,5" + kSmall + " --checkpoint " + x + " --json " + x + ".c0"), 2,
                 "--json", "same file as --checkpoint");
  CHECK_FALSE(fs::exists(x + ".c0"));
  fs::remove_all(folder);
}

TEST_CASE("io: all or none: a later output that cannot be written leaves no earlier one in place") {
  const fs::path folder = fresh_temp_folder("io_all_or_none");
  fs::create_directories(folder / "dir");
  put(folder / "file", "x");
  const std::string json = (folder / "s.json").string();
  expect_refusal(run_pupilxt("simulate" + kSmall + " --json " + json + " --csv " + (folder / "dir").string()), 2, "--csv");
  expect_refusal(run_pupilxt("simulate" + kSmall + " --json " + json + " --paper-csv " + (folder / "dir").string()), 2,
                 "--paper-csv");
  expect_refusal(run_pupilxt("simulate" + kSmall + " --json " + json + " --save-images " + (folder / "file").string()), 2,
                 "--save-images");
  CHECK_FALSE(fs::exists(json));
  // Found only when the pictures are staged: condition-1 is a file where a folder goes. Nothing
  // is renamed: no JSON, no condition-0.
  put(folder / "two.json", R"([{"name": "a", "alpha": 2}, {"name": "b", "alpha": 3}])");
  fs::create_directories(folder / "images");
  put(folder / "images" / "condition-1", "x");
  const CliResult r = run_pupilxt("evaluate --layout 0,2,5" + kSmall + " --conditions " + (folder / "two.json").string() +
                                  " --json " + json + " --save-images " + (folder / "images").string());
  expect_refusal(r, 4, "condition-1", "cannot be replaced");
  CHECK_FALSE(fs::exists(json));
  CHECK_FALSE(fs::exists(folder / "images" / "condition-0"));
  CHECK(temporaries_in(folder) == 0);
  fs::remove_all(folder);
}

TEST_CASE("io: the reader refuses /dev/zero, a FIFO, a folder and an oversized file, without waiting") {
  const fs::path folder = fresh_temp_folder("io_reader");
  const Fifo fifo(folder / "fifo");
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH_AS(pupilxt::read_json_file("/dev/zero"), doctest::Contains("not a regular file"), pupilxt::InputError);
  CHECK_THROWS_WITH_AS(pupilxt::read_json_file(folder / "fifo"), doctest::Contains("not a regular file"), pupilxt::InputError);
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3));  // the guard opens it after 5 s
  CHECK_THROWS_WITH_AS(pupilxt::read_json_file(folder), doctest::Contains("is a directory"), pupilxt::InputError);
  put(folder / "big.json", "");
  fs::resize_file(folder / "big.json", pupilxt::kDocumentLimit + 1);  // sparse: no disk used
  CHECK_THROWS_WITH_AS(pupilxt::read_json_file(folder / "big.json"), doctest::Contains("more than the limit of 67108864"),
                       pupilxt::InputError);
  put(folder / "ok.json", "{\"a\": 1}");
  CHECK(pupilxt::read_json_file(folder / "ok.json", 8) == nlohmann::json{{"a", 1}});
  CHECK_THROWS_WITH_AS(pupilxt::read_json_file(folder / "ok.json", 7), doctest::Contains("more than the limit of 7"),
                       pupilxt::InputError);
  fs::remove_all(folder);
}

TEST_CASE("io: strict JSON: a key twice in one object is an error, the same key in two objects is not") {
  auto parse = [](const std::string& text) { return pupilxt::parse_json_strictly(text, "f.json"); };
  CHECK_THROWS_WITH_AS(parse(R"({"alpha": 1, "alpha": 2})"), "f.json: has the key 'alpha' twice in one object (accepted: a JSON document, each key once)",
                       pupilxt::InputError);
  CHECK_THROWS_WITH_AS(parse(R"({"a": {"b": 1, "c": [1, {"d": 0, "d": 0}]}})"), doctest::Contains("'d' twice"),
                       pupilxt::InputError);
  CHECK(parse(R"({"x": {"a": 1}, "y": {"a": 2}, "a": [{"a": 3}, {"a": 4}]})")["y"]["a"] == 2);
  CHECK_THROWS_WITH_AS(parse("{\"a\": 1,}"), doctest::Contains("is not valid JSON"), pupilxt::InputError);
}

TEST_CASE("io: every JSON input on the command line goes through the reader") {
  const fs::path folder = fresh_temp_folder("io_inputs");
  const Fifo fifo(folder / "fifo");
  put(folder / "twice.json", R"({"pupil_px": 16, "pupil_px": 24})");
  const std::string f = (folder / "fifo").string(), twice = (folder / "twice.json").string();
  expect_refusal(run_pupilxt("simulate --config /dev/zero" + kSmall), 2, "/dev/zero", "not a regular file");
  expect_refusal(run_pupilxt("simulate --config " + f + kSmall), 2, f, "not a regular file");
  expect_refusal(run_pupilxt("simulate --config " + twice + kSmall), 2, twice, "'pupil_px' twice");
  expect_refusal(run_pupilxt("evaluate --layout 0,2,5 --conditions /dev/zero" + kSmall), 2, "/dev/zero");
  expect_refusal(run_pupilxt("rank --candidates " + f + kSmall), 2, f, "not a regular file");
  expect_refusal(run_pupilxt("assign --layout 0,2,5 --array mroi --target " + f + kSmall), 2, f);
  fs::remove_all(folder);
}

TEST_CASE("io: a checkpoint that is a FIFO is refused at once; a cache entry that is one is recomputed") {
  const fs::path folder = fresh_temp_folder("io_state_fifo");
  {
    const Fifo fifo(folder / "run.ckpt");
    expect_refusal(run_pupilxt("simulate" + kSmall + " --checkpoint " + (folder / "run.ckpt").string()), 2, "--checkpoint");
  }
  const std::string rank = "rank --beams 3 --max-length 6 --verify 1" + kSmall + " --cache " + (folder / "cache").string();
  REQUIRE(run_pupilxt(rank + " --json " + (folder / "a.json").string()).status == 0);
  std::vector<fs::path> entries;
  for (const auto& entry : fs::directory_iterator(folder / "cache")) entries.push_back(entry.path());
  REQUIRE_FALSE(entries.empty());
  std::vector<std::unique_ptr<Fifo>> fifos;
  for (const auto& entry : entries) {
    fs::remove(entry);
    fifos.push_back(std::make_unique<Fifo>(entry));
  }
  const auto t0 = std::chrono::steady_clock::now();
  const CliResult again = run_pupilxt(rank + " --json " + (folder / "b.json").string());
  CAPTURE(again.output);
  CHECK(again.status == 0);
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(4));
  for (const auto& entry : entries) CHECK(fs::is_regular_file(entry));  // recomputed and replaced
  auto ranked = [&](const char* name) {
    const nlohmann::json doc = pupilxt::read_json_file(folder / name);
    nlohmann::json worst = nlohmann::json::array();
    for (const auto& entry : doc["ranking"]) worst.push_back(entry["screened_worst_delta_v2"]);
    return worst;
  };
  CHECK(ranked("a.json").size() >= 1);
  CHECK(ranked("a.json") == ranked("b.json"));
  fifos.clear();
  fs::remove_all(folder);
}

TEST_CASE("io: a --cache path that is not UTF-8 does not fail the run after the work") {
  const fs::path folder = fresh_temp_folder("io_non_utf8");
  const std::string cache = (folder / "cache-\xff\xfe").string();
  const CliResult r = run_pupilxt("rank --beams 3 --max-length 6 --verify 1" + kSmall + " --cache '" + cache + "' --json " +
                                  (folder / "r.json").string());
  CAPTURE(r.output);
  CHECK(r.status == 0);
  REQUIRE(fs::exists(folder / "r.json"));
  CHECK(has(read(folder / "r.json"), "cache-\xef\xbf\xbd\xef\xbf\xbd"));  // each bad byte as U+FFFD
  fs::remove_all(folder);
}

TEST_CASE("state: a cache entry carries a checksum; an implausible one is recomputed even with its checksum mended") {
  const nlohmann::json key = {{"beams", 3}, {"lags", 2}, {"realisations", 100}, {"version", 1}};
  pupilxt::ScreeningCurves written;  // the default condition has an atmosphere: random
  written.realisations = 100;
  written.pair_v2 = {{1.0, 0.01}, {0.5, 0.02}, {0.25, 0.0}};
  written.pair_v2_stderr = {{0.1, 0.001}, {0.1, 0.001}, {0.1, 0.0}};
  written.dc_v2 = {9.0, 0.1};
  written.dc_v2_stderr = {0.1, 0.01};
  const nlohmann::json intact = pupilxt::rank::cache_document(key, written);
  auto reads = [&](const nlohmann::json& doc) {
    pupilxt::ScreeningCurves c;
    return pupilxt::rank::curves_from_cache_document(doc, key, c);
  };
  CHECK(reads(intact));
  // An edit without a new checksum.
  nlohmann::json edited = intact;
  edited["pair_v2"][0][0] = 1e300;
  CHECK_FALSE(reads(edited));
  // Edits whose checksum was recomputed (FNV-1a is no secret): still implausible.
  auto mended = [&](const std::function<void(pupilxt::ScreeningCurves&)>& edit) {
    pupilxt::ScreeningCurves c = written;
    edit(c);
    return pupilxt::rank::cache_document(key, c);
  };
  CHECK_FALSE(reads(mended([](auto& c) { c.pair_v2[0][0] = 1e300; })));   // beyond n^2 N
  CHECK_FALSE(reads(mended([](auto& c) { c.pair_v2[1][1] = -0.02; })));   // a negative V^2
  CHECK_FALSE(reads(mended([](auto& c) { c.dc_v2_stderr[0] = -1; })));    // a negative error
  CHECK_FALSE(reads(mended([](auto& c) { c.realisations = 1; })));        // not the key's 100
  CHECK(reads(mended([](auto& c) { c.pair_v2[2][1] = 900.0; })));          // large but possible
}

TEST_CASE("io: an output symlink is followed (the link stays, its target gets the file); another account's link in a sticky shared folder is refused before any work") {
  const fs::path folder = fresh_temp_folder("io_follow");
  fs::create_directories(folder / "results");
  put(folder / "results" / "latest.json", "old");
  fs::create_symlink("results/latest.json", folder / "out.json");
  const CliResult r = run_pupilxt("simulate" + kSmall + " --json " + (folder / "out.json").string());
  CAPTURE(r.output);
  CHECK(r.status == 0);
  CHECK(fs::symlink_status(folder / "out.json").type() == fs::file_type::symlink);
  CHECK(has(read(folder / "results" / "latest.json"), "\"command\": \"simulate\""));
  CHECK(temporaries_in(folder) == 0);
  if (::geteuid() == 0) {  // only root can make a link another account owns
    const fs::path shared = folder / "shared";
    fs::create_directories(shared);
    fs::permissions(shared, fs::perms::all | fs::perms::sticky_bit);
    put(folder / "victim", "precious");
    fs::create_symlink(folder / "victim", shared / "o.json");
    REQUIRE(::lchown((shared / "o.json").c_str(), 65534, 65534) == 0);
    const std::string checkpoint = (folder / "run.ckpt").string();
    expect_refusal(run_pupilxt("simulate" + kSmall + " --checkpoint " + checkpoint + " --json " + (shared / "o.json").string()), 4,
                   "o.json", "another account owns");
    CHECK(read(folder / "victim") == "precious");
    CHECK_FALSE(fs::exists(checkpoint));
  }
  fs::remove_all(folder);
}
