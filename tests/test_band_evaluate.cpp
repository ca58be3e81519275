// The band in evaluate (docs/detector.md, evaluate --channels): each channel simulated with its own
// physics, on a fixed pixel grid; the detector's keys from a --config file.
#include <cmath>
#include <fstream>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "evaluate_fixtures.hpp"
#include "pupilxt/io.hpp"

using namespace pupilxt;
using namespace pupilxt::testing;

TEST_CASE("band_error: every channel's own pinhole, the same MTF peaks and pixels, the worst channel per baseline") {
  const Layout layout = layout_of("0,2,6");
  Detector d;
  d.read_noise_e = 1;
  const Condition reference = classical(true);
  const PhysicalConditions physical = PhysicalConditions::mroi_worst_case();
  EvaluateOptions options;
  options.layout = layout;
  options.envelope = {reference};
  options.sampling = small_options(8, 16);
  const BandError band = band_error(options, physical, d);
  const auto wavelengths = d.channel_wavelengths_um();
  REQUIRE(band.channels.size() == 8);  // H at R = 50
  const auto& first = band.channels.front();
  for (std::size_t k = 0; k < band.channels.size(); ++k) {
    const ChannelError& c = band.channels[k];
    CAPTURE(c.wavelength_um);
    CHECK(c.wavelength_um == wavelengths[k]);
    CHECK(c.conditions[0].pinhole_radius == doctest::Approx(reference.pinhole_radius * physical.wavelength_um / c.wavelength_um).epsilon(1e-12));
    for (std::size_t b = 0; b < c.error.baselines.size(); ++b) {
      // Without atmosphere the MTF peaks sit at the same beam diameters in every channel.
      CHECK(c.evaluation.baselines[b].spatial_frequency == first.evaluation.baselines[b].spatial_frequency);
      CHECK(c.error.baselines[b].noise.pixels == first.error.baselines[b].noise.pixels);  // one pixel grid
      CHECK(c.error.baselines[b].total <= band.channels[band.worst_channel[b]].error.baselines[b].total);
    }
  }
  // Nyquist at the shortest channel: the longer ones sample their fringes more finely.
  CHECK(first.error.baselines.back().noise.transfer == doctest::Approx(2).epsilon(1e-9));
  CHECK(band.channels.back().error.baselines.back().noise.transfer == doctest::Approx(1).epsilon(0.02));
  const nlohmann::json j = band.to_json();
  CHECK(j["channels"].size() == 8);
  CHECK(j["worst_over_band"].size() == 3);
}

TEST_CASE("evaluate --channels and a config's detector object") {
  const auto folder = fresh_temp_folder("band_evaluate");
  const std::string small = " --pupil-px 16 --realisations 8 --bins 2 --quiet --no-curves";
  const std::string out = (folder / "band.json").string(), flags = (folder / "flags.json").string(),
                    config = (folder / "config.json").string(), from_config = (folder / "from_config.json").string();
  REQUIRE(run_pupilxt("evaluate --layout 0,2,6 --classical --pinhole --magnitude 6 --channels --json " + out + small).status == 0);
  const auto j = read_json_file(out);
  REQUIRE(j["detector"]["band"]["channels"].size() == 8);
  CHECK(j["detector"]["band"]["channels"][0]["baselines"].size() == 3);
  auto r = run_pupilxt("evaluate --layout 0,2,6 --classical --channels" + small);
  CHECK(r.status == 2);
  CHECK(r.output.find("--channels") != std::string::npos);
  r = run_pupilxt("evaluate --layout 0,2,6 --classical --magnitude 6 --physical " + config + small);
  CHECK(r.status == 2);
  CHECK(r.output.find("--physical") != std::string::npos);
  // The detector's keys in --config are the flags'.
  write_text_atomically(config, R"({"detector": {"magnitude": 7, "read_noise_e": 1, "band": "J"}})");
  REQUIRE(run_pupilxt("evaluate --layout 0,2,6 --classical --config " + config + " --json " + from_config + small).status == 0);
  REQUIRE(run_pupilxt("evaluate --layout 0,2,6 --classical --magnitude 7 --read-noise 1 --band J --json " + flags + small).status == 0);
  CHECK(read_json_file(from_config)["detector"] == read_json_file(flags)["detector"]);
  write_text_atomically(config, R"({"detector": {"magnitude": 7, "read_noise": 1}})");
  r = run_pupilxt("evaluate --layout 0,2,6 --classical --config " + config + small);
  CHECK(r.status == 2);
  CHECK(r.output.find("detector.read_noise") != std::string::npos);
}
