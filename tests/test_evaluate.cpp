// The n-beam evaluation: the terms add up to the MTF exactly, the ideal V^2 is 1 at every peak,
// classical terms of well-spaced beams do not overlap, pinhole leaks, the paper's section-4
// neighbour leaks, determinism, envelopes, Gaussian beams, images, bad input. Small pupils.
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <vector>

#include <doctest/doctest.h>

#include "cli_runner.hpp"
#include "evaluate_fixtures.hpp"
#include "images/fits.hpp"
#include "propagation/fresnel.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"
#include "engine/engine.hpp"
#include "engine/lowering.hpp"
#include "pupilxt/fields.hpp"

using namespace pupilxt;
using namespace pupilxt::testing;

namespace {

const BaselineCrosstalk& baseline_at(const LayoutEvaluation& e, double f) {
  for (const auto& b : e.baselines)
    if (std::abs(b.spatial_frequency - f) < 1e-9) return b;
  throw std::runtime_error("no baseline at that frequency");
}

// |sum of the terms|^2 against the combiner's own |MTF|^2 at every resolved lag.
double worst_term_sum_error(bool pinhole, bool stop) {
  Condition condition;  // alpha 4, three propagations, no tip/tilt removal
  condition.alpha = 4;
  condition.tiptilt = 0;
  condition.beta = stop ? 2 : kInfinity;
  condition.deltas = {0.4, 0.2, 0.3};
  condition.pinhole = pinhole;
  Sampling sampling;
  sampling.pupil_px = 16;
  sampling.image_grid = 5080;
  engine::LoweringRequest request;
  request.frequencies = 400;
  for (int k = 0; k < 400; k += 3) request.term_lags.push_back(k);
  const engine::EngineConfig c = engine::engine_config({0, 32, 80}, condition, sampling, request);
  const engine::Engine engine(c);
  auto ws = engine.make_workspace();
  std::vector<double> mtf2(400);
  std::vector<std::complex<double>> terms(9 * c.term_lags.size());
  double worst = 0;
  for (long r = 0; r < 3; ++r) {
    engine.realise(7, r, *ws, {mtf2.data(), terms.data()});
    for (std::size_t q = 0; q < c.term_lags.size(); ++q) {
      std::complex<double> sum(0, 0);
      for (int t = 0; t < 9; ++t) sum += terms[t * c.term_lags.size() + q];
      const double want = mtf2[c.term_lags[q]];
      worst = std::max(worst, std::abs(std::norm(sum) - want) / std::max(want, 1e-3 * mtf2[0]));
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("the MTF terms add up to the MTF at every lag (float accuracy): stop or none, pinhole or none") {
  CHECK(worst_term_sum_error(false, true) < 1e-4);
  CHECK(worst_term_sum_error(false, false) < 1e-4);
  CHECK(worst_term_sum_error(true, true) < 1e-4);
  CHECK(worst_term_sum_error(true, false) < 1e-4);
}

TEST_CASE("classical beams: V^2 = 1 at every peak, V^2(0) = n^2, no leak between terms 1 apart or more") {
  const auto e = evaluate_layout(layout_of("0,2,6"), {classical(false)}, small_options());
  REQUIRE(e.baselines.size() == 3);
  for (const auto& b : e.baselines) {
    CHECK(b.v2_own == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(b.v2_measured == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(std::abs(b.delta_v2) < 1e-12);
  }
  CHECK(e.per_condition[0].curve.v2[0] == doctest::Approx(9.0).epsilon(1e-6));
  CHECK(e.per_condition[0].realisations == 1);
}

TEST_CASE("a pinhole makes classical terms leak; the leaks are the whole delta V^2") {
  const auto e = evaluate_layout(layout_of("0,2,6"), {classical(true)}, small_options());
  for (const auto& b : e.baselines) {
    CHECK(b.delta_v2 > 1e-9);
    double sum = b.dc;
    for (const auto& t : b.baselines) sum += t.delta_v2;
    for (const auto& t : b.mirrored) sum += t.delta_v2;
    CHECK(sum == doctest::Approx(b.delta_v2).epsilon(1e-9));
  }
  // The central baseline (4) has neighbours on both sides: more leak than the outer ones.
  CHECK(baseline_at(e, 4).delta_v2 - baseline_at(e, 4).dc > baseline_at(e, 6).delta_v2 - baseline_at(e, 6).dc);
}

TEST_CASE("paper section 4: 0,3,9,11,16 in the MROI worst case leaks ~9e-4 per neighbour one unit away") {
  Sampling o = small_options(400, 60);
  const auto e = evaluate_layout(layout_of("0,3,9,11,16"), {Condition::mroi_worst_case()}, o);
  // One neighbour 1 unit away: 2 (3), 3 (2), 5 (6), 9 (8); both sides: 6, 7, 8. Far baselines: none.
  // The paper quotes one significant figure; 25 % covers that and the 60-px pupil.
  for (double f : {2.0, 3.0, 5.0}) CHECK(baseline_at(e, f).delta_v2 == doctest::Approx(9e-4).epsilon(0.25));
  for (double f : {6.0, 8.0}) CHECK(baseline_at(e, f).delta_v2 == doctest::Approx(1.8e-3).epsilon(0.25));
  for (double f : {11.0, 13.0, 16.0}) CHECK(baseline_at(e, f).delta_v2 == 0.0);
  for (const auto& b : e.baselines) CHECK(b.dc == 0.0);  // no pinhole: the DC term ends at beta = 2
}

TEST_CASE("evaluation results do not depend on the thread count") {
  Condition c = Condition::mroi_worst_case();
  c.pinhole = true;
  Sampling one = small_options(40, 16);
  one.image_grid = 1024;
  Sampling two = one;
  one.threads = 1;
  const auto a = evaluate_layout(layout_of("0,2,6"), {c}, one);
  const auto b = evaluate_layout(layout_of("0,2,6"), {c}, two);
  for (std::size_t i = 0; i < a.baselines.size(); ++i) {
    CHECK(a.baselines[i].delta_v2 == b.baselines[i].delta_v2);
    CHECK(a.baselines[i].v2_measured_direct == b.baselines[i].v2_measured_direct);
  }
  CHECK(a.per_condition[0].curve.v2 == b.per_condition[0].curve.v2);
}

TEST_CASE("an envelope reports, per baseline, the condition that gave the worst leak") {
  Condition mild = Condition::mroi_worst_case(), strong = mild;
  mild.delta = 0.1;
  mild.name = "mild";
  strong.name = "strong";
  const auto e = evaluate_layout(layout_of("0,3,9,11,16"), {mild, strong}, small_options(80, 24));
  CHECK(e.worst.condition == 1);
  CHECK(e.to_json()["worst"]["condition_name"] == "strong");
  for (std::size_t b = 0; b < e.baselines.size(); ++b)
    CHECK(e.baselines[b].delta_v2 == std::max(e.per_condition[0].baselines[b].delta_v2, e.per_condition[1].baselines[b].delta_v2));
}

TEST_CASE("Gaussian fibre beams: V^2 = 1 at the peak; smooth beams diffract into the stop less than top-hats") {
  Condition g;
  g.mode = BeamModel::gaussian;
  g.gaussian_diameter = 0.6;
  g.delta = 0.4;
  g.gamma = 1;
  Condition top_hat = g;  // alpha 0: no screens, the same propagation and stop
  top_hat.mode = BeamModel::atmosphere;
  top_hat.alpha = 0;
  const Sampling o = small_options(4, 32);
  const auto gauss = evaluate_layout(layout_of("0,2,5"), {g}, o);
  const auto flat = evaluate_layout(layout_of("0,2,5"), {top_hat}, o);
  for (const auto& b : gauss.baselines) CHECK(b.v2_own == doctest::Approx(1.0).epsilon(1e-5));
  // Terms 2 and 3 are one unit apart: both leak, the Gaussian (less edge diffraction) less.
  CHECK(flat.worst.delta_v2 > 1e-5);
  CHECK(gauss.worst.delta_v2 > 0);
  CHECK(gauss.worst.delta_v2 < 0.7 * flat.worst.delta_v2);
  // Without propagation the Gaussian, cut at the lens aperture d, has no leak between terms >= 1 apart.
  g.delta = 0;
  CHECK(std::abs(evaluate_layout(layout_of("0,2,5"), {g}, o).worst.delta_v2) < 1e-12);
}

TEST_CASE("evaluate and rank: bad input is one line naming the problem, exit 2, no JSON left") {
  const auto dir = std::filesystem::temp_directory_path() / "pupilxt-test-evaluate";
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "out.json").string();
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = (dir / name).string();
    write_text_atomically(p, text);
    return p;
  };
  const std::string empty = write("empty.json", "[]"), broken = write("broken.json", "{\"alpha\": ");
  const std::string unknown = write("unknown.json", "[{\"alpha\": 3, \"colour\": 1}]");
  struct Case {
    std::string args, names;
  };
  const std::vector<Case> cases = {
      {"evaluate --layout 0,1,6,8,10", "repeat"},
      {"evaluate --layout 0,1,4", "closer than the stop"},
      {"evaluate --layout 0,2,6 --deltas 0.4,0.3", "deltas"},
      {"evaluate --layout 0,2,6 --conditions " + empty, "non-empty"},
      {"evaluate --layout 0,2,6 --conditions " + broken, "broken.json"},
      {"evaluate --layout 0,2,6 --conditions " + unknown, "colour"},
      {"evaluate --layout 0,2,6 --alpha 30", "alpha"},
      {"evaluate --layout 0,2,6 --realisations 10 --bins 3", "bins"},
      {"rank --beams 4 --min-spacing 1", "stop diameter"},
      {"rank --candidates " + empty, "non-empty"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    const auto r = run_pupilxt(c.args + " --pupil-px 16 --json " + out);
    CHECK(r.status == 2);
    CHECK(count_lines(r.output) == 1);
    CHECK(r.output.find(c.names) != std::string::npos);
    CHECK(!std::filesystem::exists(out));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("evaluate a catalogue layout by name and write the documented JSON fields") {
  const auto path = (std::filesystem::temp_directory_path() / "pupilxt-evaluate-fourier.json").string();
  const auto r = run_pupilxt("evaluate --layout mroi-fourier --pupil-px 16 --realisations 8 --bins 4 --quiet --json " + path);
  REQUIRE(r.status == 0);
  const auto j = read_json_file(path);
  CHECK(j["schema_version"] == 2);
  CHECK(j["command"] == "evaluate");
  CHECK(j["query"]["sampling"]["pupil_px"] == 16);
  CHECK(j["layout"]["name"] == "mroi-fourier");
  CHECK(j["layout"]["positions"].size() == 3);
  for (const char* key : {"beams", "spatial_frequency", "v2_own", "v2_measured", "delta_v2", "delta_v2_stderr",
                          "relative_delta_v2", "leak"})
    CHECK(j["baselines"][0].contains(key));
  for (const char* key : {"dc", "baselines", "mirrored"}) CHECK(j["baselines"][0]["leak"].contains(key));
  for (const char* key : {"delta_v2", "beams", "condition"}) CHECK(j["worst"].contains(key));
  std::filesystem::remove(path);
}

TEST_CASE("evaluate --save-images writes the FITS pictures with the layout and the pinhole in the headers") {
  const auto dir = std::filesystem::temp_directory_path() / "pupilxt-test-images";
  std::filesystem::remove_all(dir);
  const auto r = run_pupilxt("evaluate --layout 0,2,6 --pinhole --pupil-px 16 --realisations 8 --bins 4 --image-grid 1024 "
                             "--quiet --save-images " + dir.string());
  REQUIRE(r.status == 0);
  for (const char* f : {"pupil_intensity.fits", "pupil_phase.fits", "psf.fits", "pinhole_mask.fits", "v2.fits", "mtf.fits"})
    CHECK(std::filesystem::exists(dir / f));
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate --save-images: the pictures read back with the run's parameters and pixel scale") {
  const auto dir = std::filesystem::temp_directory_path() / "pupilxt-test-simulate-images";
  std::filesystem::remove_all(dir);
  const auto r = run_pupilxt("simulate --alpha 2.5 --pupil-px 16 --realisations 8 --bins 4 --quiet --save-images " + dir.string());
  REQUIRE(r.status == 0);
  const auto pupil = images::read_fits_image((dir / "pupil_intensity.fits").string());
  CHECK(pupil.number("ALPHA") == doctest::Approx(2.5));
  CHECK(pupil.number("CDELT1") == doctest::Approx(1.0 / 16));
  CHECK(pupil.width > pupil.height);  // two beams side by side along x
  const auto v2 = images::read_fits_image((dir / "v2.fits").string());
  CHECK(v2.data[0] == doctest::Approx(4.0).epsilon(1e-3));  // V^2(0) = n^2 for two beams
  std::filesystem::remove_all(dir);
}
