// Run-time data found relative to the executable: the test binary lives in the build tree, whose
// share/pupilxt holds the staged copies of layouts/ and scripts/; PUPILXT_LAYOUTS overrides.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "pupilxt/catalogue.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/resources.hpp"

using namespace pupilxt;

namespace {

std::filesystem::path executable_directory() { return std::filesystem::read_symlink("/proc/self/exe").parent_path(); }

// Sets (or, with nullptr, unsets) an environment variable for one scope, restoring it after.
class ScopedEnvironment {
 public:
  ScopedEnvironment(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~ScopedEnvironment() { had_ ? setenv(name_, old_.c_str(), 1) : unsetenv(name_); }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

}  // namespace

TEST_CASE("the build tree's staged share/pupilxt is found next to the executable") {
  const ScopedEnvironment no_layouts("PUPILXT_LAYOUTS", nullptr), no_scripts("PUPILXT_SCRIPTS", nullptr);
  const auto share = executable_directory() / "share" / "pupilxt";
  CHECK(resources::data_directory() == share);
  CHECK(resources::directory("layouts", "PUPILXT_LAYOUTS") == share / "layouts");
  CHECK(catalogue_directory() == share / "layouts");
  CHECK(std::filesystem::is_regular_file(share / "layouts" / "mroi-fourier.json"));
  CHECK(std::filesystem::is_regular_file(resources::directory("scripts", "PUPILXT_SCRIPTS") / "pupilxt_plot.py"));
}

TEST_CASE("PUPILXT_LAYOUTS overrides the catalogue folder; a missing folder is one line naming where it looked") {
  {
    const ScopedEnvironment layouts("PUPILXT_LAYOUTS", "/nonexistent/layouts");
    CHECK(catalogue_directory() == std::filesystem::path("/nonexistent/layouts"));
    CHECK_THROWS_AS(read_catalogue(), InputError);
  }
  try {
    resources::directory("no-such-folder", "PUPILXT_NO_SUCH_FOLDER");
    FAIL("no error");
  } catch (const InputError& error) {
    const std::string message = error.what();
    CHECK(error.field() == "PUPILXT_NO_SUCH_FOLDER");
    CHECK(message.find((executable_directory() / "share" / "pupilxt" / "no-such-folder").string()) != std::string::npos);
    CHECK(message.find("share/pupilxt/no-such-folder") != std::string::npos);
    CHECK(message.find('\n') == std::string::npos);
  }
}
