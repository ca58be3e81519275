// Surface 9: an --array file (arrays/*.json, or a user's) as Array::from_json reads it, then
// everything assign does with an array: station lookup, the default telescopes, projected
// baselines and elevations, the geocentric frame of OIFITS.
#include "fuzz_common.hpp"
#include "pupilxt/sky.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json doc;
  if (!fuzz::parse_json(data, size, doc)) return 0;
  fuzz::expect_input_errors_only([&] {
    const Array array = Array::from_json(doc, "array");
    const std::vector<int> telescopes = array.telescopes({}, "telescopes");
    (void)array.to_json();
    (void)geocentric_position(array);
    for (int a : telescopes) {
      (void)geocentric_offset(array, array.stations[a]);
      for (int z : telescopes) (void)project(array, array.stations[a], array.stations[z], 1.5, -20);
    }
    (void)elevation_deg(array, 0, 10);
    if (!array.stations.empty()) (void)array.station_index(array.stations.back().name, "telescopes");
  });
  return 0;
}
