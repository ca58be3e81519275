// Surface 4: a --conditions envelope (conditions_from_json: a list, one object or
// {"conditions": [...]}, entries with "physical" objects included), each condition validated as
// the verbs do; and the same document as `pupilxt conditions` physical units
// (physical_conditions_from_json, validate, to_dimensionless, the report).
#include "fuzz_common.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json doc;
  if (!fuzz::parse_json(data, size, doc)) return 0;
  fuzz::expect_input_errors_only([&] {
    for (const Condition& condition : conditions_from_json(doc, "conditions")) fuzz::exercise_condition(condition);
  });
  fuzz::expect_input_errors_only([&] {
    const PhysicalConditions physical = physical_conditions_from_json(doc, "physical");
    physical.validate();
    const DimensionlessConditions result = to_dimensionless(physical);
    (void)conditions_document(physical, result);
    (void)brief_report(physical, result);
  });
  return 0;
}
