#include "pupilxt/resources.hpp"

#include <cstdlib>
#include <system_error>
#include <vector>

#include "pupilxt/io.hpp"

namespace pupilxt::resources {

namespace {

std::filesystem::path executable_directory() {
  std::error_code error;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) throw InputError("/proc/self/exe", "cannot be read: " + error.message(), "a Linux /proc file system");
  return exe.parent_path();
}

// The first of <exe_dir>/share/pupilxt and <exe_dir>/../share/pupilxt that holds `subfolder`.
std::filesystem::path find(const std::string& subfolder, const std::string& field, const std::string& accepted) {
  const auto exe_dir = executable_directory();
  const std::vector<std::filesystem::path> candidates{exe_dir / "share" / "pupilxt",
                                                      (exe_dir / ".." / "share" / "pupilxt").lexically_normal()};
  std::string looked;
  for (const auto& candidate : candidates) {
    if (std::filesystem::is_directory(candidate / subfolder)) return candidate;
    looked += (looked.empty() ? "" : " nor ") + (candidate / subfolder).lexically_normal().string();
  }
  throw InputError(field, "pupilxt's data not found: neither " + looked + " is a folder", accepted);
}

constexpr const char* kLayout = "a build tree or an install prefix with bin/ and share/pupilxt/";

}  // namespace

std::filesystem::path data_directory(const std::string& subfolder) { return find(subfolder, "share/pupilxt", kLayout); }

std::filesystem::path directory(const std::string& name, const char* override_variable) {
  if (const char* value = std::getenv(override_variable); value && *value) return value;
  return find(name, override_variable, std::string(kLayout) + ", or " + override_variable + " set to the " + name + "/ folder") /
         name;
}

}  // namespace pupilxt::resources
