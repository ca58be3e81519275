// Physical conditions -> dimensionless parameters, checked against the paper's MROI numbers.
#include <doctest/doctest.h>

#include "pupilxt/conditions.hpp"
#include "pupilxt/io.hpp"

using namespace pupilxt;

namespace {
// The paper's section 4.1 worst case: 347 m baseline, 30° above the horizon, 2.4 µm.
PhysicalConditions mroi_worst_case() {
  PhysicalConditions conditions;
  conditions.telescope_diameter_m = 1.4;
  conditions.r0_at_500nm_m = 0.103;  // "r0 of 10.3 cm (the equivalent of 1 arc-second of seeing)"
  conditions.wavelength_um = 2.4;
  conditions.zenith_angle_deg = 60;
  // 200.3 m to the array centre + 50 m to the delay lines + 10 m to the compressor, and the
  // 300.5 m delay on one beam; then 14.19 m at 13 mm to FOURIER.
  conditions.legs = {{0.095, {200.3 + 50 + 300.5 + 10, 200.3 + 50 + 10}}, {0.013, {14.19}}};
  return conditions;
}
}  // namespace

TEST_CASE("the paper's MROI worst case: alpha 3.14, delta 0.189 + 0.257 = 0.446, gamma 1.29") {
  const DimensionlessConditions result = to_dimensionless(mroi_worst_case());
  CHECK(result.alpha == doctest::Approx(3.14).epsilon(0.005));
  REQUIRE(result.deltas.size() == 2);
  CHECK(result.delta_per_leg[0][0] == doctest::Approx(0.189).epsilon(0.005));
  CHECK(result.delta_per_leg[1][0] == doctest::Approx(0.257).epsilon(0.005));
  CHECK(result.deltas[0] == doctest::Approx(0.446).epsilon(0.003));
  CHECK(result.gamma == doctest::Approx(1.29).epsilon(0.005));
  CHECK(result.largest_delta == result.deltas[0]);
}

TEST_CASE("seeing in arcsec: 1 arcsec is r0 = 10.3 cm with the paper's factor 1.0, 10.1 cm with 0.98") {
  PhysicalConditions conditions = mroi_worst_case();
  conditions.r0_at_500nm_m = 0;
  conditions.seeing_fwhm_arcsec = 1.0;
  conditions.seeing_factor = 1.0;
  CHECK(to_dimensionless(conditions).alpha == doctest::Approx(3.14).epsilon(0.005));
  conditions.seeing_factor = 0.98;
  conditions.wavelength_um = 0.5;
  conditions.zenith_angle_deg = 0;
  CHECK(fried_parameter_m(conditions) == doctest::Approx(0.1011).epsilon(0.002));
  // r0 ∝ λ^(6/5) and cos(θ)^(3/5): doubling λ multiplies r0 by 2^1.2; 60° by 0.5^0.6.
  const double r0 = fried_parameter_m(conditions);
  conditions.wavelength_um = 1.0;
  conditions.zenith_angle_deg = 60;
  CHECK(fried_parameter_m(conditions) == doctest::Approx(r0 * std::pow(2.0, 1.2) * std::pow(0.5, 0.6)));
}

TEST_CASE("the smallest MROI delta: 7.8 m baseline at 0.6 µm gives about 0.006 + 0.064 = 0.07") {
  PhysicalConditions conditions = mroi_worst_case();
  conditions.wavelength_um = 0.6;
  conditions.legs = {{0.095, {70.0}}, {0.013, {14.19}}};
  const DimensionlessConditions result = to_dimensionless(conditions);
  CHECK(result.delta_per_leg[1][0] == doctest::Approx(0.064).epsilon(0.01));
  CHECK(result.delta_per_leg[0][0] == doctest::Approx(0.006).epsilon(0.02));
  CHECK(result.deltas[0] == doctest::Approx(0.07).epsilon(0.02));
  CHECK(result.gamma == 1.0);
}

TEST_CASE("bad physical conditions name the field") {
  PhysicalConditions conditions = mroi_worst_case();
  conditions.wavelength_um = -1;
  CHECK_THROWS_WITH_AS(to_dimensionless(conditions), doctest::Contains("wavelength_um"), InputError);
  conditions = mroi_worst_case();
  conditions.legs[1].length_per_beam_m = {1, 2, 3};
  CHECK_THROWS_WITH_AS(to_dimensionless(conditions), doctest::Contains("length_per_beam_m"), InputError);
  CHECK_THROWS_WITH_AS(physical_conditions_from_json({{"wavelenght_um", 2.2}}, "conditions"),
                       doctest::Contains("conditions.wavelenght_um"), InputError);
}

TEST_CASE("a condition giving physical and alpha, delta, gamma or deltas is refused, naming the key (#21 item 9)") {
  const nlohmann::json physical = {{"telescope_diameter_m", 1.4},
                                   {"legs", {{{"beam_diameter_m", 0.095}, {"length_per_beam_m", {100, 50, 20}}}}}};
  for (const char* key : {"alpha", "delta", "gamma", "deltas"}) {
    nlohmann::json doc = {{"physical", physical}, {key, key == std::string("deltas") ? nlohmann::json{0.1, 0.2} : nlohmann::json(0.5)}};
    const std::string says = std::string("conditions[0].") + key + ": is given together with \"physical\"";
    CHECK_THROWS_WITH_AS(Condition::from_json(doc, "conditions[0]"), doctest::Contains(says.c_str()), InputError);
  }
  CHECK_NOTHROW(Condition::from_json({{"physical", physical}, {"beta", 3}}, "c"));
  CHECK_NOTHROW(Condition::from_json({{"alpha", 2}, {"delta", 0.3}}, "c"));
}

TEST_CASE("a preset's name labels the preset only: a changed member gives the parameters (#21 item 9)") {
  Condition c = Condition::mroi_worst_case();
  CHECK(c.label() == "MROI worst case");
  c.alpha = 5;
  CHECK(c.label().rfind("atmosphere alpha 5 beta 2", 0) == 0);
  CHECK(c.to_json(2)["name"] == c.label());
  c.alpha = Condition{}.alpha;
  CHECK(c.label() == "MROI worst case");
  c.pinhole = true;
  CHECK(c.label() != "MROI worst case");
  c.name = "my site";  // a user's own name stays whatever the physics
  CHECK(c.label() == "my site");
}
