#include "rank/cache.hpp"

#include <cstdint>
#include <filesystem>
#include <sstream>

namespace pupilxt::rank {

std::string cache_file_name(const std::string& directory, const std::string& prefix, const nlohmann::json& key) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : key.dump()) h = (h ^ ch) * 1099511628211ULL;
  std::ostringstream name;
  name << prefix << "-" << std::hex << h << ".json";
  return (std::filesystem::path(directory) / name.str()).string();
}

}  // namespace pupilxt::rank
