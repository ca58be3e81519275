#include "pupilxt/io.hpp"

#include <atomic>
#include <fstream>
#include <sstream>
#include <system_error>

#include <unistd.h>

#include "pupilxt/version.hpp"

namespace pupilxt {

namespace {
std::string compose(const std::string& field, const std::string& problem, const std::string& accepted) {
  std::string message = field + ": " + problem;
  if (!accepted.empty()) message += " (accepted: " + accepted + ")";
  return message;
}
}  // namespace

InputError::InputError(const std::string& field, const std::string& problem, const std::string& accepted)
    : std::invalid_argument(compose(field, problem, accepted)), field_(field) {}

OutputError::OutputError(const std::string& path, const std::string& problem)
    : std::runtime_error(path + ": " + problem), path_(path) {}

ResourceError::ResourceError(const std::string& field, const std::string& problem, const std::string& remedy)
    : std::runtime_error(field + ": " + problem + (remedy.empty() ? "" : " (" + remedy + ")")) {}

nlohmann::json document_head(const std::string& command, const nlohmann::json& query) {
  return {{"schema_version", kSchemaVersion},
          {"program", {{"name", "pupilxt"}, {"version", kVersion}}},
          {"command", command},
          {"query", query}};
}

void write_text_atomically(const std::filesystem::path& path, const std::string& text) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path temporary = path;
  temporary += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string(), "cannot be written", "a path in a writable folder");
    out << text;
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw InputError(path.string(), "write failed", "a path on a disk with free space");
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw InputError(path.string(), "cannot be replaced", "a writable file path");
  }
}

void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& document) {
  write_text_atomically(path, document.dump(2) + "\n");
}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot be opened", "an existing readable JSON file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return nlohmann::json::parse(buffer.str());
  } catch (const nlohmann::json::parse_error& error) {
    std::string what = error.what();
    throw InputError(path.string(), "is not valid JSON: " + what.substr(what.find(':') + 1), "a JSON document");
  }
}

std::string range_text(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}

void check_range(const std::string& field, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) throw InputError(field, "out of range", range_text(lo, hi));
}

}  // namespace pupilxt
