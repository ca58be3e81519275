// The checkpoint format: finished bins as JSON with a checksum, written by the root and read back
// (checked against the run's format, version, parameters and physics) on resume.
#include "engine/checkpoint.hpp"

#include <cstdio>
#include <filesystem>

#include "engine/runner.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::engine {

namespace {

constexpr int kCheckpointVersion = 3;  // 3: a checksum over the bins

}  // namespace

bool nested_within(const nlohmann::json& doc, int levels) {
  std::vector<std::pair<const nlohmann::json*, int>> stack{{&doc, 0}};
  while (!stack.empty()) {
    const auto [value, depth] = stack.back();
    stack.pop_back();
    if (!value->is_structured()) continue;
    if (depth >= levels) return false;
    for (const auto& item : *value) stack.push_back({&item, depth + 1});
  }
  return true;
}

std::string checkpoint_checksum(const nlohmann::json& bins) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(fnv1a_64(bins.dump())));
  return text;
}

void write_checkpoint(const RunControl& c, std::size_t width, const std::vector<BinSums>& bins) {
  nlohmann::json doc;
  doc["format"] = c.checkpoint_format;
  doc["version"] = kCheckpointVersion;
  doc["parameters"] = c.fingerprint;
  doc["width"] = width;
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t b = 0; b < bins.size(); ++b)
    if (bins[b].done) list.push_back({{"index", b}, {"realisations", bins[b].realisations}, {"sums", bins[b].sums}});
  doc["checksum"] = checkpoint_checksum(list);
  doc["bins"] = list;
  write_text_atomically(c.checkpoint_path, json_text(doc) + "\n");
}

void bins_from_checkpoint(const nlohmann::json& doc, const RunControl& c, std::size_t width, long per_bin,
                          std::vector<BinSums>& bins) {
  auto damaged = [](const std::string& what) {
    return InputError("checkpoint", "is damaged (" + what + ")", "an intact checkpoint, or a new file");
  };
  if (!doc.is_object() || !doc.contains("format") || doc.at("format") != c.checkpoint_format)
    throw InputError("checkpoint", "is not a checkpoint of this command", "a file written by --checkpoint");
  if (!doc.contains("version") || doc.at("version") != kCheckpointVersion)
    throw InputError("checkpoint", "was written by another pupilxt version", "a checkpoint of this version, or a new file");
  if (!doc.contains("parameters") || doc.at("parameters") != c.fingerprint)
    throw InputError("checkpoint", "was written for different parameters",
                     "the parameters of the run that wrote it, or a new file");
  if (!doc.contains("width") || doc.at("width") != width) throw damaged("a different layout of sums");
  if (!doc.contains("bins") || !doc.at("bins").is_array() || !doc.contains("checksum") ||
      doc.at("checksum") != checkpoint_checksum(doc.at("bins")))
    throw damaged("its checksum does not match its bins");
  std::vector<BinSums> read(bins.size());
  try {
    for (const auto& entry : doc.at("bins")) {
      // Counts are JSON integers: a real such as 1e30 does not fit the integer it would be cast to.
      if (entry.at("index").is_number_float() || entry.at("realisations").is_number_float())
        throw damaged("a bin that is not {index, realisations, sums}");
      const std::size_t b = entry.at("index").get<std::size_t>();
      if (b >= read.size() || read[b].done) throw damaged("a bin that does not exist or appears twice");
      read[b].realisations = entry.at("realisations").get<long>();
      read[b].sums = entry.at("sums").get<std::vector<double>>();
      if (read[b].realisations != per_bin) throw damaged("a bin of the wrong size");
      if (read[b].sums.size() != width) throw damaged("a bin of the wrong length");
      if (c.implausible)
        if (const std::string why = c.implausible(read[b]); !why.empty()) throw damaged(why);
      read[b].done = read[b].resumed = true;
    }
  } catch (const nlohmann::json::exception&) {
    throw damaged("a bin that is not {index, realisations, sums}");
  }
  bins = std::move(read);
}

std::string read_entry_on_root(const std::string& path, const cluster::Communicator& processes,
                               bool damaged_is_absent, const std::string& field) {
  return cluster::read_on_root(processes, [&]() -> std::string {
    auto damaged = [&](const std::string& why) -> std::string {
      if (damaged_is_absent) return "";
      throw InputError(field, path + " is damaged (" + why + ")", "an intact " + field + ", or a new file");
    };
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return "";
    nlohmann::json doc;
    try {
      doc = read_json_file(path, kStateLimit);  // a regular file only: a planted FIFO or device is damage
    } catch (const InputError& error) {
      return damaged(error.problem());
    }
    // dump() recurses: a file nested far deeper than any checkpoint would overflow the stack.
    return nested_within(doc, kMaxCheckpointNesting) ? doc.dump() : damaged("nested too deeply");
  }, field);
}

void read_checkpoint(const RunControl& c, const cluster::Communicator& processes, std::size_t width, long per_bin,
                     std::vector<BinSums>& bins) {
  // Every process parses the root's text, so all resume the same bins (or all stop).
  const std::string text = read_entry_on_root(c.checkpoint_path, processes, c.checkpoint_is_cache, "checkpoint");
  if (text.empty()) return;
  try {
    bins_from_checkpoint(nlohmann::json::parse(text), c, width, per_bin, bins);
  } catch (const InputError&) {
    if (!c.checkpoint_is_cache) throw;
    bins.assign(bins.size(), BinSums{});  // a cache entry: computed again and overwritten
  }
}

}  // namespace pupilxt::engine
