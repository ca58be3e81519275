#include "rank/cache.hpp"

#include <filesystem>
#include <sstream>

#include "pupilxt/io.hpp"

namespace pupilxt::rank {

std::string cache_file_name(const std::string& directory, const std::string& prefix, const nlohmann::json& key) {
  std::ostringstream name;
  name << prefix << "-" << std::hex << fnv1a_64(key.dump()) << ".json";
  return (std::filesystem::path(directory) / name.str()).string();
}

}  // namespace pupilxt::rank
