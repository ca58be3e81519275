#pragma once
// The checkpoint format of a run: its finished bins as one JSON document (format, version, the
// parameters it must match, a checksum over the bins), written by the root after each bin and
// read back, checked, on resume; also how a checkpoint or cache entry is read on the root.
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/statistics.hpp"
#include "pupilxt/cluster.hpp"

namespace pupilxt::engine {

struct RunControl;

// A checkpoint's checksum: FNV-1a (64 bits, hex) of its bins' JSON text, so a changed digit, a
// truncated list or another run's bins pasted in no longer match the checksum written beside them.
std::string checkpoint_checksum(const nlohmann::json& bins);

// The bins of a checkpoint document for this run (c's format and fingerprint, `width` sums per
// realisation, `per_bin` realisations per bin), each checked, into `bins` (sized to the run's bin
// count); InputError("checkpoint") for anything that is not an intact checkpoint of exactly these
// parameters. The check run_realisations applies to a --checkpoint file (exposed for the fuzzer).
void bins_from_checkpoint(const nlohmann::json& doc, const RunControl& c, std::size_t width, long per_bin,
                          std::vector<BinSums>& bins);

// Whether no array or object in `doc` lies more than `levels` deep (checked without recursion).
// Checkpoints and cache entries are a few levels deep; dump() and comparisons recurse, so a file
// nested 200,000 deep would overflow the stack: such a file is damaged.
bool nested_within(const nlohmann::json& doc, int levels);
inline constexpr int kMaxCheckpointNesting = 64;

// The JSON text of a checkpoint or cache entry, read on the root and shared with every process so
// that all resume alike: "" when there is no such file. A damaged file (not JSON, or nested deeper
// than kMaxCheckpointNesting) is "" too when `damaged_is_absent` (an entry computed again);
// otherwise InputError(field, "PATH is damaged (why)").
std::string read_entry_on_root(const std::string& path, const cluster::Communicator& processes,
                               bool damaged_is_absent, const std::string& field);

// Every finished bin of `bins` to c.checkpoint_path, atomically.
void write_checkpoint(const RunControl& c, std::size_t width, const std::vector<BinSums>& bins);
// The bins of c.checkpoint_path (if any) into `bins`; a damaged one is an InputError, or forgotten
// (every bin computed again) when c.checkpoint_is_cache.
void read_checkpoint(const RunControl& c, const cluster::Communicator& processes, std::size_t width, long per_bin,
                     std::vector<BinSums>& bins);

}  // namespace pupilxt::engine
