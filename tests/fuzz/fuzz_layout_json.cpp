// Surface 2: a layout as JSON ({"positions": [...], "grid": ...}), read by layout_from_json for
// --layout files, catalogue entries and --candidates items.
#include "fuzz_common.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json doc;
  if (!fuzz::parse_json(data, size, doc)) return 0;
  for (const Rational grid : {Rational{1, 1}, Rational{1, 2}})
    fuzz::expect_input_errors_only([&] { fuzz::exercise_layout(layout_from_json(doc, grid, "layout")); });
  return 0;
}
