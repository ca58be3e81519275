// FITS images: write/read round trip, the --save-images snapshot files (shape, header, physics of
// the pupil plane and the PSF), the MTF curve, and failure without leftovers. A 24-px pupil, two
// beams and no atmosphere keep it fast.
#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "cli_runner.hpp"
#include "images/fits.hpp"
#include "images/snapshot.hpp"
#include "pupilxt/io.hpp"
#include "engine/engine.hpp"
#include "engine/lowering.hpp"
#include "pupilxt/fields.hpp"

using namespace pupilxt;
using images::FitsCard;
using images::FitsImage;
namespace fs = std::filesystem;

namespace {

// A fresh, empty folder under the system temporary folder (cli_runner.hpp's rule).
fs::path fresh_dir(const std::string& name) { return fresh_temp_folder("images_" + name); }

// d = 24 px, beams at 0 and 48 px, no atmosphere, no propagation (lambda z = 0). N = 129 image
// pixels per period, so a 129-pixel PSF is one whole period of the discrete transform.
engine::EngineConfig small_config(bool stop, bool pinhole) {
  Condition condition;
  condition.mode = BeamModel::classical;
  condition.beta = stop ? 2 : kInfinity;
  condition.pinhole = pinhole;
  condition.pinhole_radius = 10.5 * 24 / 129.0;  // 10.5 image px
  Sampling sampling;
  sampling.pupil_px = 24;
  sampling.propagation_grid = 256;
  sampling.image_grid = 129;
  engine::LoweringRequest request;
  request.frequencies = 64;
  return engine::engine_config({0, 48}, condition, sampling, request);
}

bool inside_pupil(int x, int y, int d) { return static_cast<double>(x) * x + static_cast<double>(y) * y < d * d / 4.0; }

// Pupil pixels of a d-pixel beam (the engine's disc x^2 + y^2 < d^2 / 4 about a pixel).
long pupil_pixel_count(int d) {
  long count = 0;
  for (int x = -d; x <= d; ++x)
    for (int y = -d; y <= d; ++y) count += inside_pupil(x, y, d);
  return count;
}

}  // namespace

TEST_CASE("fits: round trip of shape, data and header cards") {
  const fs::path dir = fresh_dir("roundtrip");
  const std::string path = (dir / "a.fits").string();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> data = {0.0f, 1.5f, -2.0f, nan, 1e30f, 7.0f};   // 3 x 2, [y][x]
  const std::string long_text(100, 'x');
  const std::vector<FitsCard> cards = {
      {"DVAL", 1.0 / 24, "a double"},
      {"ival", -42LL, "lower case is upper-cased"},
      {"FLAGT", true, ""},
      {"FLAGF", false, ""},
      {"NAME", std::string("O'Brien"), "a quote inside"},
      {"LONGSTR", long_text, "CONTINUE convention"},
      {"BETA", std::numeric_limits<double>::infinity(), "no stop"},
  };
  images::write_fits_image(path, 3, 2, data, cards);
  images::write_fits_image(path, 3, 2, data, cards);   // replacing an existing file is fine
  const FitsImage im = images::read_fits_image(path);
  CHECK(im.naxis == 2);
  CHECK(im.width == 3);
  CHECK(im.height == 2);
  CHECK(im.number("NAXIS1") == 3);
  CHECK(im.number("NAXIS2") == 2);
  CHECK(im.text("BITPIX") == "-32");
  REQUIRE(im.data.size() == data.size());
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (std::isnan(data[i])) CHECK(std::isnan(im.data[i]));
    else CHECK(im.data[i] == data[i]);
  }
  CHECK(im.at(1, 0) == 1.5f);
  CHECK(im.at(2, 1) == 7.0f);
  CHECK(im.number("DVAL") == doctest::Approx(1.0 / 24).epsilon(1e-14));
  CHECK(im.number("IVAL") == -42);
  CHECK(im.flag("FLAGT"));
  CHECK_FALSE(im.flag("FLAGF"));
  CHECK(im.text("NAME") == "O'Brien");
  CHECK(im.text("LONGSTR") == long_text);
  CHECK(im.text("BETA") == "inf");
  CHECK_THROWS_AS(im.number("NAME"), std::invalid_argument);
  CHECK_THROWS_AS(im.text("ABSENT"), std::out_of_range);

  // height 1: a 1-D image.
  images::write_fits_image(path, 5, 1, {1, 2, 3, 4, 5}, {});
  const FitsImage line = images::read_fits_image(path);
  CHECK(line.naxis == 1);
  CHECK(line.number("NAXIS") == 1);
  CHECK(line.width == 5);
  CHECK(line.height == 1);
  CHECK_FALSE(line.has("NAXIS2"));
  CHECK(line.data[4] == 5.0f);

  // Bad input is refused before anything is written.
  CHECK_THROWS_AS(images::write_fits_image(path, 2, 2, {1, 2, 3}, {}), std::invalid_argument);
  CHECK_THROWS_AS(images::write_fits_image(path, 1, 1, {1}, {{"TOOLONGKEY", 1.0, ""}}), std::invalid_argument);
  CHECK_THROWS_AS(images::write_fits_image(path, 1, 1, {1}, {{"NAXIS1", 1LL, ""}}), std::invalid_argument);
  CHECK_THROWS_AS(images::write_fits_image(path, 1, 1, {1}, {{"A", 1.0, ""}, {"a", 2.0, ""}}), std::invalid_argument);
  CHECK(images::read_fits_image(path).width == 5);   // the earlier file is untouched
  fs::remove_all(dir);
}

TEST_CASE("fits: an unwritable target throws and leaves no temporary file") {
  const fs::path dir = fresh_dir("unwritable");
  // The target name is taken by a non-empty folder: the file is written, the rename fails.
  fs::create_directories(dir / "psf.fits");
  std::ofstream(dir / "psf.fits" / "keep") << "x";
  CHECK_THROWS_AS(images::write_fits_image((dir / "psf.fits").string(), 1, 1, {1}, {}), std::exception);
  long entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path().filename() != "psf.fits";
  CHECK(entries == 0);
  // A folder that does not exist: cfitsio cannot create the file.
  CHECK_THROWS_AS(images::write_fits_image((dir / "missing" / "a.fits").string(), 1, 1, {1}, {}), OutputError);
  // The snapshot folder cannot be created under a regular file.
  std::ofstream(dir / "plain") << "x";
  const engine::Engine engine(small_config(false, false));
  CHECK_THROWS_AS(images::write_realisation_images(engine, 1, 0, (dir / "plain" / "images").string(), {}), OutputError);
  fs::remove_all(dir);
}

TEST_CASE("image snapshot: files, shapes, header values and the unpropagated pupil") {
  const fs::path dir = fresh_dir("snapshot");
  const engine::EngineConfig c = small_config(true, true);
  const engine::Engine engine(c);
  const std::vector<FitsCard> parameters = {{"ALPHA", 0.0, "D / r0"}, {"LAYOUT", std::string("0 2"), "positions, d"}};
  images::write_realisation_images(engine, 7, 3, (dir / "new" / "images").string(), parameters);
  const fs::path out = dir / "new" / "images";
  for (const char* f : {"pupil_intensity.fits", "pupil_phase.fits", "psf.fits", "pinhole_mask.fits"})
    CHECK(fs::exists(out / f));

  // Pupil plane: side 2 * disc_half(beta d / 2) + 1 = 47, beams 48 px apart.
  const int h = engine.field_half();
  REQUIRE(h == 23);
  const FitsImage in = images::read_fits_image((out / "pupil_intensity.fits").string());
  const FitsImage ph = images::read_fits_image((out / "pupil_phase.fits").string());
  CHECK(in.width == 48 + 2 * h + 1);
  CHECK(in.height == 2 * h + 1);
  CHECK(in.number("NAXIS1") == in.width);
  CHECK(in.number("CDELT1") == doctest::Approx(1.0 / 24).epsilon(1e-14));
  CHECK(in.number("CDELT2") == doctest::Approx(1.0 / 24).epsilon(1e-14));
  CHECK(in.number("CRPIX1") == h + 1);
  CHECK(in.number("CRPIX2") == h + 1);
  CHECK(in.number("CRVAL1") == 0);
  CHECK(in.text("BUNIT").empty());
  CHECK(ph.text("BUNIT") == "rad");
  CHECK(in.number("PUPILPX") == 24);
  CHECK(in.number("NBEAMS") == 2);
  CHECK(in.number("POS1") == 48);
  CHECK(in.number("SEED") == 7);
  CHECK(in.number("REALISN") == 3);
  CHECK(in.flag("STOP"));
  CHECK(in.flag("PROPAGD"));
  CHECK(in.number("ALPHA") == 0);
  CHECK(in.text("LAYOUT") == "0 2");
  // No atmosphere, lambda z = 0: intensity 1 inside each disc, 0 outside; phase 0 inside, NaN outside.
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x) {
      const bool lit = inside_pupil(x - h, y - h, 24) || inside_pupil(x - h - 48, y - h, 24);
      CHECK(in.at(x, y) == doctest::Approx(lit ? 1.0 : 0.0).epsilon(1e-6));
      if (lit) CHECK(std::abs(ph.at(x, y)) < 1e-6);
      else CHECK(std::isnan(ph.at(x, y)));
    }

  // PSF: automatic half width 3 lambda/d = round(3 N / d) = 16 image pixels; pinhole recorded.
  const FitsImage psf = images::read_fits_image((out / "psf.fits").string());
  const FitsImage mask = images::read_fits_image((out / "pinhole_mask.fits").string());
  CHECK(psf.width == 33);
  CHECK(psf.height == 33);
  CHECK(psf.number("CDELT1") == doctest::Approx(24.0 / 129).epsilon(1e-14));
  CHECK(psf.number("CRPIX1") == 17);
  CHECK(psf.number("PSFSTEP") == 1);
  CHECK(psf.flag("PINHOLE"));
  CHECK(psf.number("PINRAD") == doctest::Approx(c.pinhole_radius_px).epsilon(1e-14));
  CHECK(psf.number("PINRADLD") == doctest::Approx(c.pinhole_radius_px * 24 / 129).epsilon(1e-14));
  CHECK(psf.number("IMGGRID") == 129);
  REQUIRE(mask.width == 33);
  for (int v = -16; v <= 16; ++v)
    for (int u = -16; u <= 16; ++u) CHECK(mask.at(u + 16, v + 16) == (u * u + v * v < 10.5 * 10.5 ? 1.0f : 0.0f));
  const double peak = std::pow(2.0 * static_cast<double>(pupil_pixel_count(24)), 2);
  CHECK(psf.at(16, 16) == doctest::Approx(peak).epsilon(1e-4));
  fs::remove_all(dir);
}

TEST_CASE("image snapshot: PSF peak, Parseval over one period, symmetry, coarse sampling") {
  const fs::path dir = fresh_dir("psf");
  const engine::EngineConfig c = small_config(false, false);
  const engine::Engine engine(c);
  // Half width 64 at N = 129: the PSF covers every image pixel of one period exactly once.
  images::write_realisation_images(engine, 1, 0, dir.string(), {}, 64);
  CHECK_FALSE(fs::exists(dir / "pinhole_mask.fits"));
  const FitsImage psf = images::read_fits_image((dir / "psf.fits").string());
  REQUIRE(psf.width == 129);
  REQUIRE(psf.height == 129);
  CHECK_FALSE(psf.flag("PINHOLE"));
  CHECK_FALSE(psf.has("PINRAD"));
  CHECK_FALSE(images::read_fits_image((dir / "pupil_intensity.fits").string()).flag("PROPAGD"));
  const double pixels = static_cast<double>(pupil_pixel_count(24));
  // n coherent unit beams: A(0, 0) = n P.
  const double peak = (2 * pixels) * (2 * pixels);
  CHECK(psf.at(64, 64) == doctest::Approx(peak).epsilon(1e-4));
  // Parseval for the length-N DFT: sum over one period of |A|^2 = N^2 sum |E|^2 = N^2 n P.
  double sum = 0;
  for (float v : psf.data) sum += v;
  CHECK(sum == doctest::Approx(129.0 * 129.0 * 2 * pixels).epsilon(1e-5));
  // Two identical beams: mirror symmetric in u and in v.
  double worst = 0;
  for (int v = 0; v < 129; ++v)
    for (int u = 0; u < 129; ++u)
      worst = std::max({worst, std::abs(double(psf.at(u, v)) - psf.at(128 - u, v)), std::abs(double(psf.at(u, v)) - psf.at(u, 128 - v))});
  CHECK(worst < 1e-5 * peak);

  // Beyond 511 pixels half width the sampling coarsens: 1200 -> every 3rd pixel, 801 x 801.
  images::write_realisation_images(engine, 1, 0, dir.string(), {}, 1200);
  const FitsImage coarse = images::read_fits_image((dir / "psf.fits").string());
  CHECK(coarse.width == 801);
  CHECK(coarse.number("PSFSTEP") == 3);
  CHECK(coarse.number("CDELT1") == doctest::Approx(3 * 24.0 / 129).epsilon(1e-14));
  CHECK(coarse.at(400, 400) == doctest::Approx(peak).epsilon(1e-4));
  CHECK(coarse.at(401, 400) == doctest::Approx(psf.at(67, 64)).epsilon(1e-4));
  fs::remove_all(dir);
}

// |sum_b A_b(u, v)|^2 by the plain double DFT of the engine's fields, for the picture test below.
double direct_psf(const engine::Engine& engine, const engine::Engine::Workspace& work, long u, long v) {
  constexpr double kPi = 3.141592653589793;
  const engine::EngineConfig& c = engine.config();
  const int h = engine.field_half(), n = 2 * h + 1;
  const double big_n = c.image_grid;
  std::complex<double> total(0, 0);
  for (std::size_t b = 0; b < c.beams.size(); ++b) {
    const fft::cfloat* f = engine.field(work, static_cast<int>(b));
    std::complex<double> a(0, 0);
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        a += std::complex<double>(f[static_cast<std::size_t>(y) * n + x]) *
             std::polar(1.0, -2 * kPi * static_cast<double>(u * (x - h) + v * (y - h)) / big_n);
    const double lz = c.stop ? 0.0 : c.beams[b].lambda_z;
    const double phase = -2 * kPi * static_cast<double>(u * c.beams[b].position_px) / big_n -
                         kPi * lz * (static_cast<double>(u * u + v * v) / (big_n * big_n));
    total += a * std::polar(1.0, phase);
  }
  return std::norm(total);
}

TEST_CASE("image snapshot: the PSF is the combiner's own image, the one its pinhole integrates") {
  // A propagated pair without a stop (the image-plane propagation phases apply) and a pinhole.
  Condition condition;
  condition.mode = BeamModel::classical;
  condition.beta = kInfinity;
  condition.delta = 0.5;
  condition.pinhole = true;
  condition.pinhole_radius = 10.5 * 24 / 129.0;
  Sampling sampling;
  sampling.pupil_px = 24;
  sampling.propagation_grid = 256;
  sampling.image_grid = 129;
  const engine::EngineConfig c = engine::engine_config({0, 48}, condition, sampling, {64, {}});
  const engine::Engine engine(c);
  auto work = engine.make_workspace();
  std::vector<double> mtf2(c.frequencies);
  const double flux = engine.realise(1, 0, *work, mtf2.data());   // F = the flux inside the pinhole
  std::vector<const fft::cfloat*> fields;
  for (int j = 0; j < 2; ++j) fields.push_back(engine.field(*work, j));
  const combination::Combiner& combiner = engine.combiner();
  // On the pinhole's own square the picture summed over the disc is the estimator's F.
  const int half = combiner.pinhole_half();
  const std::vector<float> square = combiner.picture(fields, half, 1);
  double inside = 0;
  for (int v = -half; v <= half; ++v)
    for (int u = -half; u <= half; ++u)
      if (combination::inside_pinhole(u, v, c.pinhole_radius_px))
        inside += square[static_cast<std::size_t>(v + half) * (2 * half + 1) + u + half];
  CHECK(inside == doctest::Approx(flux).epsilon(1e-6));
  // Any step: every sampled pixel is the plain double DFT's, to single-precision rounding.
  for (int step : {1, 2, 5}) {
    CAPTURE(step);
    const int h = 30, side = 2 * h + 1;
    const std::vector<float> p = combiner.picture(fields, h, step);
    double peak = 0, worst = 0;
    for (int j = 0; j < side; j += 3)
      for (int i = 0; i < side; i += 3) {
        const double direct = direct_psf(engine, *work, static_cast<long>(step) * (i - h), static_cast<long>(step) * (j - h));
        peak = std::max(peak, direct);
        worst = std::max(worst, std::abs(direct - p[static_cast<std::size_t>(j) * side + i]));
      }
    CHECK(peak > 0);
    CHECK(worst < 2e-6 * peak);
  }
}

TEST_CASE("fits: MTF curve as a 1-D image") {
  const fs::path dir = fresh_dir("mtf");
  const std::string path = (dir / "mtf.fits").string();
  images::write_mtf_image(path, {0, 0.25, 0.5, 0.75}, {1, 0.6, 0.3, 0.1}, {{"GAMMA", 1.0, ""}}, "");
  const FitsImage m = images::read_fits_image(path);
  CHECK(m.naxis == 1);
  CHECK(m.width == 4);
  CHECK(m.number("CDELT1") == doctest::Approx(0.25));
  CHECK(m.number("CRVAL1") == 0);
  CHECK(m.number("CRPIX1") == 1);
  CHECK(m.number("GAMMA") == 1);
  CHECK(m.data[1] == doctest::Approx(0.6));
  CHECK_THROWS_AS(images::write_mtf_image(path, {0, 0.25, 0.6}, {1, 2, 3}, {}, ""), std::invalid_argument);
  CHECK_THROWS_AS(images::write_mtf_image(path, {0, 0.25}, {1, 2, 3}, {}, ""), std::invalid_argument);
  fs::remove_all(dir);
}
