// The band on a resolved object (docs/detector.md, evaluate --channels with --array/--target): each
// channel's object visibility at B / lambda_k, through that channel's breakdown; a point source is
// the point-source band's figures.
#include <cmath>
#include <numbers>

#include <doctest/doctest.h>

#include "cli_runner.hpp"
#include "evaluate_fixtures.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/io.hpp"

using namespace pupilxt;
using namespace pupilxt::testing;

namespace {

// Three channels of H (R = 10), MROI's worst case at 2 d spacing: crosstalk in every channel.
BandError small_band() {
  EvaluateOptions options;
  options.layout = layout_of("0,2,5");
  options.sampling = small_options(8, 16);
  Detector detector;
  detector.resolution = 10;
  detector.read_noise_e = 1;
  return band_error(options, PhysicalConditions::mroi_worst_case(), detector);
}

AssignOptions chara(TargetModel model, double diameter_mas) {
  AssignOptions o;
  o.array = resolve_array("chara", "array");
  o.telescopes = o.array.telescopes({"S1", "E1", "W1"}, "telescopes");
  o.target.model = model;
  o.target.diameter_mas = diameter_mas;
  o.target.declination_deg = 30;
  return o;
}

}  // namespace

TEST_CASE("the band on a point source is the point-source band, on a disc each channel sees V(B / lambda)") {
  const BandError band = small_band();
  REQUIRE(band.channels.size() >= 2);
  const ObjectBandError point = object_band_error(band, chara(TargetModel::point, 0));
  REQUIRE(point.channels.size() == band.channels.size());
  for (std::size_t k = 0; k < band.channels.size(); ++k) {
    const auto& expected = band.channels[k].error.baselines;
    const auto& got = point.channels[k].baselines;
    REQUIRE(got.size() == expected.size());
    for (std::size_t b = 0; b < got.size(); ++b) {
      CAPTURE(k);
      CAPTURE(b);
      CHECK(got[b].beam_i == expected[b].beam_i);
      CHECK(got[b].beam_j == expected[b].beam_j);
      CHECK(got[b].v2_object == 1.0);
      // The leaks add up to the point source's delta_v2 (the engine's own sum, so to rounding).
      CHECK(got[b].bias == doctest::Approx(expected[b].bias).epsilon(1e-9).scale(1e-12));
      CHECK(got[b].noise.sigma_v2 == doctest::Approx(expected[b].noise.sigma_v2).epsilon(1e-9));
    }
  }
  bool some_crosstalk = false;
  for (const auto& c : band.channels)
    for (const auto& e : c.error.baselines) some_crosstalk = some_crosstalk || std::abs(e.bias) > 1e-6;
  CHECK(some_crosstalk);

  const double theta_mas = 0.6;  // CHARA's longest baseline (331 m) inside the first lobe in H
  const ObjectBandError disc = object_band_error(band, chara(TargetModel::uniform_disk, theta_mas));
  for (std::size_t k = 0; k < disc.channels.size(); ++k)
    for (const ObjectBaselineError& e : disc.channels[k].baselines) {
      const double x = std::numbers::pi * theta_mas * std::numbers::pi / (180.0 * 3600e3) * e.baseline_m /
                       (disc.channels[k].wavelength_um * 1e-6);
      const double v = 2 * std::cyl_bessel_j(1.0, x) / x;
      CAPTURE(k);
      CAPTURE(e.baseline_m);
      CHECK(e.v2_object == doctest::Approx(v * v).epsilon(1e-12));
      CHECK(e.v2_object < 1);
      // Its noise is the channel detector's at the object's measured V^2, the bias its own leaks'.
      CHECK(e.noise.v2 == e.v2_measured);
      CHECK(e.total == doctest::Approx(std::hypot(e.bias, e.noise.sigma_v2)).epsilon(1e-15));
    }
  // The same baseline at the same hour angle is less resolved at a longer wavelength (first lobe).
  const auto& short_channel = disc.channels.front().baselines.front();
  for (const ObjectBaselineError& e : disc.channels.back().baselines)
    if (e.beam_i == short_channel.beam_i && e.beam_j == short_channel.beam_j && e.hour_angle_h == short_channel.hour_angle_h)
      CHECK(e.v2_object > short_channel.v2_object);
  const nlohmann::json j = disc.to_json();
  CHECK(j["channels"].size() == disc.channels.size());
  CHECK(j["worst_over_band"].size() == 3);
  CHECK(j["worst"]["telescopes"].size() == 2);
}

TEST_CASE("evaluate --channels with --array and --target writes the band on the object") {
  const auto folder = fresh_temp_folder("band_object");
  const std::string out = (folder / "band.json").string();
  REQUIRE(run_pupilxt("evaluate --layout 0,2,5 --pupil-px 16 --realisations 8 --bins 2 --quiet --no-curves --magnitude 6"
                      " --resolution 10 --channels --array chara --telescopes S1,E1,W1 --target ud:1.5 --json " + out)
              .status == 0);
  const auto j = read_json_file(out);
  const auto& object = j["detector"]["band"]["object"];
  REQUIRE(object["channels"].size() == j["detector"]["band"]["channels"].size());
  CHECK(object["hour_angles_h"].size() == 5);
  for (const auto& row : object["worst_over_band"]) {
    CHECK(row["v2_object"].get<double>() < 1);
    CHECK(row["v2_measured"].get<double>() == row["v2"].get<double>());
  }
}
