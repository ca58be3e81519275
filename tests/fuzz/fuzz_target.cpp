// Surface 10: a --target (or --calibrator) file as Target::set_from_json reads it, or (first byte
// odd) the bytes as the short model text ("ud:2", "binary:5:30:0.5"); then the visibilities
// over a grid of baselines and the observable hour angles at CHARA-like coordinates.
#include <cmath>
#include <string>

#include "fuzz_common.hpp"
#include "pupilxt/sky.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Target target;
  const bool text = data[0] & 1;
  nlohmann::json doc;
  if (!text && !fuzz::parse_json(data + 1, size - 1, doc)) return 0;
  fuzz::expect_input_errors_only([&] {
    if (text) target.set_model_from_text(std::string(reinterpret_cast<const char*>(data + 1), size - 1), "--target");
    else target.set_from_json(doc, "target.");
    target.validate("target.");
    (void)target.to_json();
    for (double b : {0.0, 1.0, 33.0, 330.0, 1e4})
      for (double lambda : target.wavelengths_um) {
        const auto v = target.visibility(b, 0.5 * b, lambda);
        if (!(std::abs(v) <= 1 + 1e-9)) __builtin_trap();   // |V| <= 1 for every model
      }
    Array array;
    array.name = "fuzz";
    array.latitude_deg = 34.2;
    array.stations = {{"A", 0, 0, 0}};
    (void)observable_hour_angles(array, target);
  });
  return 0;
}
