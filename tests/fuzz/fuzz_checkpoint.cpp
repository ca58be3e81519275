// Surface 6: a --checkpoint file as run_realisations reads it back (engine::bins_from_checkpoint)
// for a run of 4 bins of 10 realisations, 3 sums each, with a fixed fingerprint. The checksum
// over the bins would stop the fuzzer at the door: when the first byte is odd the harness writes
// the correct checksum into the document first (a forged checkpoint), so the bins are reached.
#include "engine/runner.hpp"
#include "fuzz_common.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  bool forge = false;
  nlohmann::json doc;
  if (!fuzz::parse_flagged_json(data, size, forge, doc)) return 0;
  if (forge && doc.is_object() && doc.contains("bins")) doc["checksum"] = engine::checkpoint_checksum(doc["bins"]);
  engine::RunControl control;
  control.checkpoint_format = "pupilxt-fuzz-checkpoint";
  control.fingerprint = {{"alpha", 3.14}, {"beams", 2}};
  fuzz::expect_input_errors_only([&] {
    std::vector<engine::BinSums> bins(4);
    engine::bins_from_checkpoint(doc, control, 3, 10, bins);
    if (bins.size() != 4) throw std::logic_error("checkpoint changed the bin count");
    for (const auto& b : bins)
      if (b.done && (b.sums.size() != 3 || b.realisations != 10)) throw std::logic_error("a bin of the wrong shape read");
  });
  return 0;
}
