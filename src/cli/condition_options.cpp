#include "cli/condition_options.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <sstream>
#include <tuple>
#include <type_traits>

#include "pupilxt/catalogue.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::cli {

namespace {


int parse_noll(const std::string& text, const std::string& field) {
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size())
    throw InputError(field, "'" + text + "' is not a range of Noll indices", "i..j, e.g. 3..15");
  return value;
}

std::pair<int, int> parse_modes(const std::string& text) {
  for (const std::string sep : {"..", "-", ":"}) {
    const auto at = text.find(sep);
    if (at != std::string::npos)
      return {parse_noll(text.substr(0, at), "--remove-modes"), parse_noll(text.substr(at + sep.size()), "--remove-modes")};
  }
  throw InputError("--remove-modes", "'" + text + "' is not a range of Noll indices", "i..j, e.g. 3..15");
}

}  // namespace

void ConditionArguments::add_to(CLI::App& cmd, const Condition& p, bool envelope_file) {
  preset = p;
  plain.add_to(cmd, Condition::field_table(), p);
  given = plain.options();
  const Field<Condition>* gaussian = fields::find(Condition::field_table(), "gaussian_diameter");
  given.push_back(cmd.add_option("--remove-modes", remove_modes, "also remove Noll modes i..j completely (e.g. 3..15)"));
  given.push_back(cmd.add_flag("--no-atmosphere", no_atmosphere, "no phase screens (alpha 0): one deterministic realisation"));
  given.push_back(cmd.add_flag("--classical", classical, "no atmosphere, no propagation: the textbook MTF"));
  given.push_back(cmd.add_option("--gaussian-beam", gaussian_beam,
                                 "fibre-fed Gaussian beams of this " + fields::help(*gaussian, Condition{}) + "; flat wavefront"));
  // --deltas gives every beam's delta: --delta and --gamma would be ignored while echoed (issue #21).
  cmd.get_option("--deltas")->excludes(cmd.get_option("--delta"))->excludes(cmd.get_option("--gamma"));
  if (envelope_file)
    cmd.add_option("--conditions", conditions_path, "JSON list of conditions (an envelope); results are the worst over it");
}

bool ConditionArguments::any_given() const {
  return std::any_of(given.begin(), given.end(), [](const CLI::Option* o) { return o->count() > 0; });
}

void ConditionArguments::apply_to(Condition& c) const {
  if (!any_given()) return;
  c.name.clear();  // a preset's name no longer describes it
  for (const CLI::Option* o : given)  // "--remove-modes ''" is a typo, not "leave the default"
    if (o->count() > 0 && o->get_expected_min() > 0 && o->as<std::string>().empty()) throw InputError(o->get_name(), "is empty", "a value");
  plain.apply_to(c);
  if (!remove_modes.empty()) std::tie(c.remove_modes_first, c.remove_modes_last) = parse_modes(remove_modes);
  if (no_atmosphere) c.alpha = 0;
  const bool gaussian = !gaussian_beam.empty();
  if (classical && gaussian) throw InputError("--classical", "cannot be combined with --gaussian-beam", "one beam model");
  if (classical) c.mode = BeamModel::classical;
  if (gaussian) {
    const Field<Condition>& diameter = *fields::find(Condition::field_table(), "gaussian_diameter");
    c.mode = BeamModel::gaussian;
    c.gaussian_diameter = parse_real(gaussian_beam, "--gaussian-beam", diameter.range.text());
    fields::check_one(diameter, c, "--gaussian-beam (gaussian_diameter)");
  }
  const auto radius = std::find_if(given.begin(), given.end(), [](const CLI::Option* o) { return o->get_name() == "--pinhole-radius"; });
  if ((*radius)->count() > 0 && !c.pinhole)  // it would be ignored (issue #21)
    throw InputError("--pinhole-radius", "is given without a pinhole", "with --pinhole (or \"pinhole\": true in --config)");
}

std::vector<Condition> ConditionArguments::envelope(const Condition& base) const {
  if (!conditions_path.empty()) {
    if (base.to_json(2) != preset.to_json(2))
      throw InputError("--config", "sets condition keys, which cannot be combined with --conditions",
                       "sampling keys only in --config, or the conditions in the --conditions file");
    for (const CLI::Option* o : given)
      if (o->count() > 0)
        throw InputError(o->get_name(), "cannot be combined with --conditions", "either condition flags or a file");
    return conditions_from_json(read_json_file(conditions_path), conditions_path);
  }
  Condition c = base;
  apply_to(c);
  return {c};
}

void SamplingArguments::add_to(CLI::App& cmd) {
  plain.add_to(cmd, Sampling::field_table(), Sampling{});
  seed_option = cmd.add_option("--seed", seed, fields::help(*fields::find(Sampling::field_table(), "seed"), Sampling{}) +
                                                   ", [0, 2^64) (default 1)");
}

void SamplingArguments::apply_to(Sampling& s) const {
  plain.apply_to(s);
  if (seed_option->count() == 0) return;
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(seed.data(), seed.data() + seed.size(), value);
  if (seed.empty() || error != std::errc() || end != seed.data() + seed.size())
    throw InputError("--seed", "'" + seed + "' is not a non-negative integer", "[0, 2^64)");
  s.seed = value;
}

void read_config(const std::string& path, Condition& condition, Sampling& sampling, const std::string& extra_keys,
                 const std::function<bool(const std::string&, const nlohmann::json&)>& extra) {
  std::error_code ignored;
  if (std::filesystem::is_directory(path, ignored))
    throw InputError("--config", path + " is a directory, not a file", "a JSON file with condition and sampling keys");
  const nlohmann::json doc = read_json_file(path);
  if (!doc.is_object()) throw InputError(path, "must be a JSON object", "{\"alpha\": 9, \"pupil_px\": 120, ...}");
  Condition::check_physical_alone(doc, path + ".");
  Condition read = condition;
  for (const auto& [key, value] : doc.items()) {
    const std::string field = path + "." + key;
    if (read.set_from_json(key, value, field) || sampling.set_from_json(key, value, field)) continue;
    if (extra && extra(key, value)) continue;
    throw InputError(field, "unknown configuration key",
                     std::string(Condition::json_keys()) + ", " + Sampling::json_keys() + (extra_keys.empty() ? "" : ", " + extra_keys));
  }
  // A preset's name no longer describes it once a physics key changed it.
  if (read.to_json(2) != condition.to_json(2) && !doc.contains("name")) read.name.clear();
  condition = read;
}

std::vector<Condition> configured_envelope(const ConditionArguments& conditions, const SamplingArguments& sampling_flags,
                                           const std::string& config_path, Sampling& sampling, const std::string& extra_keys,
                                           const std::function<bool(const std::string&, const nlohmann::json&)>& extra) {
  Condition base = conditions.preset;
  if (!config_path.empty()) read_config(config_path, base, sampling, extra_keys, extra);
  sampling_flags.apply_to(sampling);
  return conditions.envelope(base);
}

void add_envelope_flags(CLI::App& command, ConditionArguments& conditions, SamplingArguments& sampling,
                        std::string& config_path, const std::string& config_keys) {
  conditions.add_to(command, Condition::mroi_worst_case(), true);
  sampling.add_to(command);
  command.add_option("--config", config_path, "JSON object with condition and sampling keys" + config_keys + "; flags override it");
}

void add_layout_flag(CLI::App& command, std::string& layout, const std::string& example) {
  command.add_option("--layout", layout, "positions (" + example + "), a JSON file, or a catalogue name")->required();
}

void add_json_flag(CLI::App& command, std::string& path, const std::string& what, const std::string& doc) {
  command.add_option("--json", path, "write the " + what + " as JSON (docs/" + doc + ".md)");
}

void add_oifits_flags(CLI::App& command, std::string& path, std::string& date, const std::string& what,
                      const std::string& doc) {
  command.add_option("--oifits", path, what + " as OIFITS 2" + (doc.empty() ? "" : " (docs/" + doc + ".md)"));
  command.add_option("--date", date, "observing date of the OIFITS times, YYYY-MM-DD")->capture_default_str();
}

void add_quiet_flag(CLI::App& command, bool& quiet) { command.add_flag("--quiet", quiet, "no progress or report"); }

std::vector<OutputPath> checkpoint_outputs(const std::string& path, std::size_t conditions) {
  std::vector<OutputPath> outputs;
  if (path.empty()) return outputs;
  for (std::size_t c = 0; c < conditions; ++c) outputs.push_back({"--checkpoint", condition_checkpoint_path(path, c)});
  return outputs;
}

}  // namespace pupilxt::cli
