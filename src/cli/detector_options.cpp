#include "cli/detector_options.hpp"

#include <cmath>

#include "pupilxt/io.hpp"

namespace pupilxt::cli {

void DetectorArguments::add_to(CLI::App& cmd) {
  plain.add_to(cmd, Detector::field_table(), Detector{});
  options = plain.options();  // --magnitude first: it switches the detector on
  options.push_back(cmd.add_option("--band", band, fields::help(*fields::find(Detector::field_table(), "band"), Detector{}) +
                                                       " (default H)"));
}

Detector DetectorArguments::resolve(const std::string& resolution, bool switched_on) const {
  Detector d;
  if (!given() && !switched_on) {
    for (const CLI::Option* option : options)
      if (option->count() > 0) throw InputError(option->get_name(), "needs --magnitude", "--magnitude M with the detector's flags");
    return d;
  }
  if (!config.is_null()) d = Detector::from_json(config, config_path + ".detector");
  plain.apply_to(d);
  if (!band.empty()) d.band = band_from_name(band, "--band");
  const Field<Detector>& r = *fields::find(Detector::field_table(), "resolution");
  if (!resolution.empty()) d.resolution = parse_real(resolution, "--resolution", r.range.text());
  fields::check_one(r, d, "--resolution");
  d.validate("");
  return d;
}

bool DetectorArguments::read_config_key(const std::string& key, const nlohmann::json& value, const std::string& path) {
  if (key != "detector") return false;
  config = value;
  config_path = path;
  return true;
}

namespace {

// FROM:TO:COUNT as COUNT equally spaced values, both ends included.
std::vector<double> spaced_values(const std::vector<std::string>& parts, const std::string& flag, const char* accepted) {
  if (parts.size() != 3) throw InputError(flag, "is not FROM:TO:COUNT", accepted);
  const double from = parse_real(parts[0], flag, accepted), to = parse_real(parts[1], flag, accepted);
  const double count = parse_real(parts[2], flag, accepted);
  if (!(count >= 1 && count <= 64 && count == std::floor(count)))
    throw InputError(flag, "COUNT " + parts[2] + " is not a whole number in [1, 64]", accepted);
  const int n = static_cast<int>(count);
  std::vector<double> values;
  for (int k = 0; k < n; ++k) values.push_back(n == 1 ? from : from + (to - from) * k / (n - 1));
  return values;
}

}  // namespace

std::vector<double> parse_magnitudes(const std::string& text, const std::string& flag) {
  const char* accepted = "FROM:TO:COUNT (e.g. 2:10:9) or a comma list of magnitudes";
  std::vector<std::string> parts;
  const char separator = text.find(':') != std::string::npos ? ':' : ',';
  for (std::size_t begin = 0;;) {
    const std::size_t end = text.find(separator, begin);
    parts.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  const Range& range = fields::find(Detector::field_table(), "magnitude")->range;
  std::vector<double> values;
  if (separator == ',') {
    for (const auto& part : parts) values.push_back(parse_real(part, flag, accepted));
  } else {
    values = spaced_values(parts, flag, accepted);
  }
  for (const double m : values) range.check(flag, m);
  return values;
}

}  // namespace pupilxt::cli
