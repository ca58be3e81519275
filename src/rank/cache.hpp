#pragma once
// File names in the screening cache: a prefix and the FNV-1a hash of a JSON key's canonical text
// (the key itself is stored in, or checked against, the file).
#include <string>

#include <nlohmann/json.hpp>

#include "pupilxt/rank.hpp"

namespace pupilxt::rank {

std::string cache_file_name(const std::string& directory, const std::string& prefix, const nlohmann::json& key);

// The curves of a screening-cache document written for `key` (its beams, lags and realisations
// decide the shapes): true and `c`'s curves and realisations set when the entry is intact, false
// for a foreign, damaged or wrongly shaped one (then it is simulated again). Never throws for any
// `doc`; `key` is one the program built. The check read_cache applies (exposed for the fuzzer).
bool curves_from_cache_document(const nlohmann::json& doc, const nlohmann::json& key, ScreeningCurves& c);

}  // namespace pupilxt::rank
