#pragma once
// The command-line flags of the detector (docs/detector.md): --magnitude switches it on; the others
// change its MIRC-X-like defaults. evaluate's --resolution (shared with the observation's OIFITS
// channels) also sets the detector's spectral resolution.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "pupilxt/detector.hpp"
#include "cli/field_flags.hpp"

namespace pupilxt::cli {

// What --config's help adds on the verbs that read a "detector" object from it (evaluate, rank).
inline constexpr const char* kDetectorConfigKeys = " (and a \"detector\" object)";

struct DetectorArguments {
  FieldFlags<Detector> plain;  // one flag per field of the table (--magnitude, --read-noise, ...)
  std::string band;
  std::vector<CLI::Option*> options;
  nlohmann::json config;       // --config's "detector" object (null: none); it switches the detector on
  std::string config_path;

  void add_to(CLI::App& command);
  bool given() const { return options.front()->count() > 0 || !config.is_null(); }  // --magnitude or the config's
  // read_config's extra key: "detector" (docs/detector.md) is kept for resolve(); false for any other.
  bool read_config_key(const std::string& key, const nlohmann::json& value, const std::string& path);
  // The detector from the defaults and the flags; `resolution` as typed ("" = the default).
  // InputError naming the flag; a detector flag without --magnitude (or `switched_on`: another
  // flag, rank's --magnitudes, that turns the detector on) is an InputError too.
  Detector resolve(const std::string& resolution, bool switched_on = false) const;
};

// rank's --magnitudes: FROM:TO:COUNT (COUNT equally spaced, both ends included) or a comma list;
// InputError naming `flag`. Each magnitude's range is the library's check.
std::vector<double> parse_magnitudes(const std::string& text, const std::string& flag);

}  // namespace pupilxt::cli
