// Surface 3: a simulate/evaluate/rank --config object, applied as src/cli/condition_options.cpp
// read_config does (every key through Condition::set_from_json, then Sampling::set_from_json;
// anything else unknown), then validated as the verbs do on entry and lowered to the engine's
// configuration for two beams (simulate's engine_config; the engine itself is not built).
#include "engine/lowering.hpp"
#include "fuzz_common.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json doc;
  if (!fuzz::parse_json(data, size, doc)) return 0;
  fuzz::expect_input_errors_only([&] {
    if (!doc.is_object()) throw InputError("config", "must be a JSON object");
    for (const Condition& preset : {Condition::mroi_worst_case(), Condition::paper_two_beam()}) {
      Condition condition = preset;
      Sampling sampling;
      for (const auto& [key, value] : doc.items()) {
        const std::string field = "config." + key;
        if (condition.set_from_json(key, value, field) || sampling.set_from_json(key, value, field)) continue;
        throw InputError(field, "unknown configuration key");
      }
      fuzz::exercise_condition(condition);
      sampling.validate();
      (void)sampling.to_json();
      (void)sampling.numbers_key();
      (void)sampling.thread_count();
      // As simulate: the condition validated for its two beams, then lowered (engine_config
      // assumes a validated condition with one delta per position).
      condition.validate(2, "");
      (void)engine::engine_config({0, 3 * sampling.pupil_px}, condition, sampling);
    }
  });
  return 0;
}
