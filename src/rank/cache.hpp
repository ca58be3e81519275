#pragma once
// File names in the screening cache: a prefix and the FNV-1a hash of a JSON key's canonical text
// (the key itself is stored in, or checked against, the file).
#include <string>

#include <nlohmann/json.hpp>

namespace pupilxt::rank {

std::string cache_file_name(const std::string& directory, const std::string& prefix, const nlohmann::json& key);

}  // namespace pupilxt::rank
