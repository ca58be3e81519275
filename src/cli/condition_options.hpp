#pragma once
// The command-line flags of the physics (one Condition) and of the sampling (one Sampling), shared
// by simulate, evaluate and rank so that every option is spelled and read the same way; the
// envelope from --conditions FILE; --config FILE with the same keys; --layout on the grid it needs.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "pupilxt/conditions.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/layout.hpp"
#include "pupilxt/sampling.hpp"
#include "cli/field_flags.hpp"

namespace pupilxt::cli {

struct ConditionArguments {
  Condition preset;            // what the flags change (simulate: the paper's two-beam case; else MROI)
  FieldFlags<Condition> plain; // one flag per plain field of the table (--alpha, --beta, --pinhole, ...)
  // The flags that are not one field's value.
  std::string remove_modes, gaussian_beam;
  bool classical = false, no_atmosphere = false;
  std::string conditions_path; // evaluate and rank: an envelope file
  std::vector<CLI::Option*> given;

  void add_to(CLI::App& command, const Condition& preset, bool envelope_file);
  bool any_given() const;
  // The flags the user gave, onto `condition` (which already holds the preset and any config file).
  void apply_to(Condition& condition) const;
  // The envelope: the --conditions file's list, or `base` (the preset with any config file) with the
  // flags applied; InputError when both a file and flags are given.
  std::vector<Condition> envelope(const Condition& base) const;
};

struct SamplingArguments {
  FieldFlags<Sampling> plain;  // one flag per plain field of the table
  std::string seed;            // as typed: a non-negative integer below 2^64
  CLI::Option* seed_option = nullptr;

  void add_to(CLI::App& command);
  void apply_to(Sampling& sampling) const;  // the flags the user gave
};

// The flags every run over an envelope (evaluate, rank, assign) registers in this order, each
// spelled once: the condition flags on the MROI preset with --conditions FILE, the sampling flags,
// then --config FILE ("JSON object with condition and sampling keys" + `config_keys`).
void add_envelope_flags(CLI::App& command, ConditionArguments& conditions, SamplingArguments& sampling,
                        std::string& config_path, const std::string& config_keys);
// The run's own outputs and switches, the same words on every verb: --layout (required; `example`
// shows positions), --json (`what` as JSON, documented in docs/`doc`.md), --oifits (`what`: which
// V^2 it holds; `doc`: "" or the page that says more) with --date (the night of its times), --quiet.
void add_layout_flag(CLI::App& command, std::string& layout, const std::string& example);
void add_json_flag(CLI::App& command, std::string& path, const std::string& what, const std::string& doc);
void add_oifits_flags(CLI::App& command, std::string& path, std::string& date, const std::string& what,
                      const std::string& doc);
void add_quiet_flag(CLI::App& command, bool& quiet);

// --config FILE: one JSON object with condition keys, sampling keys and the command's own keys
// `extra_keys` (e.g. simulate's "separation"), which `extra` reads. Unknown keys are an InputError.

// The files an evaluation checkpointed at `path` (--checkpoint; "" = none) over `conditions`
// conditions writes, path.c0 ... (evaluate.hpp), as outputs for check_outputs.
std::vector<OutputPath> checkpoint_outputs(const std::string& path, std::size_t conditions);

void read_config(const std::string& path, Condition& condition, Sampling& sampling, const std::string& extra_keys = "",
                 const std::function<bool(const std::string&, const nlohmann::json&)>& extra = {});

// The envelope and sampling of evaluate, rank and assign: the preset, --config FILE (read_config,
// with the command's `extra_keys`), the sampling flags, then the envelope (the condition flags on
// the preset and config, or the --conditions file).
std::vector<Condition> configured_envelope(const ConditionArguments& conditions, const SamplingArguments& sampling_flags,
                                           const std::string& config_path, Sampling& sampling,
                                           const std::string& extra_keys = "",
                                           const std::function<bool(const std::string&, const nlohmann::json&)>& extra = {});

}  // namespace pupilxt::cli
