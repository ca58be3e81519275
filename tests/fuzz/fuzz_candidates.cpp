// Surface 5: a rank --candidates document (candidates_from_json: layout objects, {"layout": ...}
// items, comma lists and catalogue keys as strings, or {"layouts": [...]}), then the checks
// rank_layouts makes on entry (RankOptions::validate).
#include "fuzz_common.hpp"
#include "pupilxt/rank.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fuzz::use_checkout_catalogue();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json doc;
  if (!fuzz::parse_json(data, size, doc)) return 0;
  // A string that is not a comma list may name a file: the fuzzer reads no files.
  bool only_lists = true;
  const nlohmann::json& list = doc.is_object() && doc.contains("layouts") ? doc["layouts"] : doc;
  if (list.is_array())
    for (const auto& item : list)
      if (item.is_string() && item.get<std::string>().find('/') != std::string::npos) only_lists = false;
  if (!only_lists) return 0;
  fuzz::expect_input_errors_only([&] {
    RankOptions options;
    options.cache_directory.clear();
    candidates_from_json(doc, "candidates", options);
    for (const Layout& layout : options.candidates) fuzz::exercise_layout(layout);
    options.validate();
  });
  return 0;
}
