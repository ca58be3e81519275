#include "images/snapshot.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <complex>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "pupilxt/io.hpp"
#include "pupilxt/version.hpp"

namespace pupilxt::images {

namespace fs = std::filesystem;
using engine::Engine;
using engine::EngineConfig;

namespace {

constexpr int kMaxPsfHalf = 511;   // PSF side <= 1023 pixels

// ---- Pupil plane ----------------------------------------------------------------------------

// Every beam's field (after propagation and the stop) added at its offset along x on one canvas,
// as the combiner sees the pupil plane: overlapping wings interfere. [y][x].
struct Canvas {
  int width = 0, height = 0;
  int beam0_x = 0;                  // column of beam 0's centre
  std::vector<std::complex<float>> e;
};

Canvas combined_pupil(const Engine& engine, const Engine::Workspace& work) {
  const auto& beams = engine.config().beams;
  const int h = engine.field_half(), n = 2 * h + 1;
  int lo = beams[0].position_px, hi = lo;
  for (const auto& b : beams) lo = std::min(lo, b.position_px), hi = std::max(hi, b.position_px);
  Canvas c;
  c.width = hi - lo + n;
  c.height = n;
  c.beam0_x = beams[0].position_px - lo + h;
  c.e.assign(static_cast<std::size_t>(c.width) * n, {0, 0});
  for (std::size_t j = 0; j < beams.size(); ++j) {
    const fft::cfloat* f = engine.field(work, static_cast<int>(j));
    const int x0 = beams[j].position_px - lo;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) c.e[static_cast<std::size_t>(y) * c.width + x0 + x] += f[static_cast<std::size_t>(y) * n + x];
  }
  return c;
}

// ---- Image plane ----------------------------------------------------------------------------

// The PSF samples image pixels u = (k - half) * step, k = 0 .. 2 half, in the engine's image pixels.
struct PsfGrid {
  int half = 0;
  int step = 1;
  int side() const { return 2 * half + 1; }
  long offset(int k) const { return static_cast<long>(k - half) * step; }
};

PsfGrid psf_grid(const EngineConfig& c, int requested_half) {
  const int wanted = requested_half > 0
                         ? requested_half
                         : std::max(1, static_cast<int>(std::lround(3.0 * c.image_grid / c.pupil_px)));
  PsfGrid g;
  g.step = (wanted + kMaxPsfHalf - 1) / kMaxPsfHalf;
  g.half = wanted / g.step;
  return g;
}

// |sum_j A_j(u, v)|^2, [v][u]: the engine's own combiner forms the image (Combiner::picture: the
// chirp-z transform and the beam phases its pinhole image uses), on the PSF's grid.
std::vector<float> psf_image(const Engine& engine, const Engine::Workspace& work, const PsfGrid& g) {
  std::vector<const fft::cfloat*> fields;
  for (int j = 0; j < static_cast<int>(engine.config().beams.size()); ++j) fields.push_back(engine.field(work, j));
  return engine.combiner().picture(fields, g.half, g.step);
}

// The combiner's pixelated pinhole u^2 + v^2 < r^2 (engine image pixels) on the PSF grid: 1 / 0.
std::vector<float> pinhole_mask(const EngineConfig& c, const PsfGrid& g) {
  const int side = g.side();
  std::vector<float> mask(static_cast<std::size_t>(side) * side);
  for (int v = 0; v < side; ++v)
    for (int u = 0; u < side; ++u) {
      const double du = static_cast<double>(g.offset(u)), dv = static_cast<double>(g.offset(v));
      mask[static_cast<std::size_t>(v) * side + u] = combination::inside_pinhole(du, dv, c.pinhole_radius_px) ? 1.0f : 0.0f;
    }
  return mask;
}

// ---- Header cards -----------------------------------------------------------------------------

// Linear axis `axis` (1 = x, 2 = y): pixel crpix (1-based, FITS) has coordinate 0; cdelt per pixel.
void add_axis(std::vector<FitsCard>& cards, int axis, const std::string& ctype, double crpix, double cdelt,
              const std::string& unit) {
  const std::string a = std::to_string(axis);
  cards.push_back({"CTYPE" + a, ctype, "coordinate in " + unit});
  cards.push_back({"CRPIX" + a, crpix, "reference pixel (1-based): coordinate 0"});
  cards.push_back({"CRVAL" + a, 0.0, unit});
  cards.push_back({"CDELT" + a, cdelt, unit + " per pixel"});
}

FitsCard seed_card(std::uint64_t seed) {
  if (seed <= static_cast<std::uint64_t>(LLONG_MAX)) return {"SEED", static_cast<long long>(seed), "random stream"};
  return {"SEED", std::to_string(seed), "random stream (above 2^63: as text)"};
}

// What every snapshot file records about the engine and the realisation.
std::vector<FitsCard> geometry_cards(const EngineConfig& c, int field_half, std::uint64_t seed, long realisation) {
  std::vector<FitsCard> cards;
  cards.push_back({"CREATOR", std::string("pupilxt ") + kVersion, "program"});
  cards.push_back({"PUPILPX", static_cast<long long>(c.pupil_px), "pupil pixels per beam diameter d"});
  cards.push_back({"NBEAMS", static_cast<long long>(c.beams.size()), "beams"});
  for (std::size_t j = 0; j < c.beams.size(); ++j) {
    const std::string i = std::to_string(j);
    cards.push_back({"POS" + i, static_cast<long long>(c.beams[j].position_px), "beam " + i + " offset along x, pupil px"});
    cards.push_back({"LAMZ" + i, c.beams[j].lambda_z, "beam " + i + " propagation lambda z, pupil px^2"});
  }
  cards.push_back({"STOP", c.stop, "field stop at the combiner"});
  cards.push_back({"FIELDPX", static_cast<long long>(2 * field_half + 1), "side of each beam's field, pupil px"});
  cards.push_back({"IMGGRID", static_cast<long long>(c.image_grid), "N: image pixel = lambda / (N pupil px)"});
  cards.push_back({"IMGGIVEN", static_cast<long long>(c.image_grid_given), "N as given (0: 5000 + L d)"});
  cards.push_back({"PINHOLE", c.pinhole, "pinhole in the image plane"});
  if (c.pinhole) {
    cards.push_back({"PINRAD", c.pinhole_radius_px, "pinhole radius, image px (disc u^2+v^2 < r^2)"});
    cards.push_back({"PINRADLD", c.pinhole_radius_px * c.pupil_px / c.image_grid, "pinhole radius, lambda/d"});
    cards.push_back({"PINGIVEN", c.pinhole_radius_given, "pinhole radius as given, lambda/d"});
  }
  cards.push_back(seed_card(seed));
  cards.push_back({"REALISN", static_cast<long long>(realisation), "realisation index in the stream"});
  return cards;
}

std::vector<FitsCard> joined(std::vector<FitsCard> a, const std::vector<FitsCard>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

void write_pupil_images(const Engine& engine, const Engine::Workspace& work, const fs::path& dir,
                        const std::vector<FitsCard>& common) {
  const EngineConfig& c = engine.config();
  const Canvas canvas = combined_pupil(engine, work);
  std::vector<float> intensity(canvas.e.size()), phase(canvas.e.size());
  for (std::size_t i = 0; i < canvas.e.size(); ++i) {
    intensity[i] = std::norm(canvas.e[i]);
    // No light, no phase: NaN, which ds9 and astropy show as blank.
    phase[i] = intensity[i] > 0 ? std::arg(canvas.e[i]) : std::numeric_limits<float>::quiet_NaN();
  }
  std::vector<FitsCard> cards;
  const double scale = 1.0 / c.pupil_px;
  add_axis(cards, 1, "PUPIL-X", canvas.beam0_x + 1.0, scale, "beam diameters d (x = 0: beam 0 centre)");
  add_axis(cards, 2, "PUPIL-Y", engine.field_half() + 1.0, scale, "beam diameters d");
  cards.push_back({"PROPAGD", c.stop, c.stop ? "after propagation and the stop" : "no stop: unpropagated pupils"});
  cards = joined(std::move(cards), common);
  auto with = [&cards](const std::string& bunit, const std::string& what) {
    return joined({{"BUNIT", bunit, what}}, cards);
  };
  write_fits_image((dir / "pupil_intensity.fits").string(), canvas.width, canvas.height, intensity,
                   with("", "|E|^2, unit input amplitude"));
  write_fits_image((dir / "pupil_phase.fits").string(), canvas.width, canvas.height, phase,
                   with("rad", "arg E in (-pi, pi]; NaN where E = 0"));
}

void write_image_plane(const Engine& engine, const Engine::Workspace& work, const fs::path& dir,
                       const std::vector<FitsCard>& common, int psf_half_width_px) {
  const EngineConfig& c = engine.config();
  const PsfGrid g = psf_grid(c, psf_half_width_px);
  // One engine image pixel is d / N lambda/d (lambda / (N pupil px), d pupil px per diameter).
  const double scale = static_cast<double>(g.step) * c.pupil_px / c.image_grid;
  std::vector<FitsCard> cards;
  add_axis(cards, 1, "IMAGE-X", g.half + 1.0, scale, "lambda/d");
  add_axis(cards, 2, "IMAGE-Y", g.half + 1.0, scale, "lambda/d");
  cards.push_back({"PSFSTEP", static_cast<long long>(g.step), "engine image px per PSF pixel"});
  cards = joined(std::move(cards), common);
  write_fits_image((dir / "psf.fits").string(), g.side(), g.side(), psf_image(engine, work, g),
                   joined({{"BUNIT", std::string(), "|sum_j A_j|^2, unit pupil amplitude, unnormalised DFT"}}, cards));
  if (c.pinhole)
    write_fits_image((dir / "pinhole_mask.fits").string(), g.side(), g.side(), pinhole_mask(c, g),
                     joined({{"BUNIT", std::string(), "1 inside the pinhole, 0 outside"}}, cards));
}

}  // namespace

void write_realisation_images(const Engine& engine, std::uint64_t seed, long realisation, const std::string& directory,
                              const std::vector<FitsCard>& parameters, int psf_half_width_px) {
  if (psf_half_width_px < 0) throw InputError("psf_half_width", "negative", "0 (automatic) or a positive pixel count");
  const fs::path dir(directory);
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir))
    throw OutputError(directory, "cannot create the --save-images folder" + (error ? ": " + error.message() : ""));
  auto work = engine.make_workspace();
  engine.pupil_fields(seed, realisation, *work);
  engine.propagate(*work);
  const auto common = joined(geometry_cards(engine.config(), engine.field_half(), seed, realisation), parameters);
  write_pupil_images(engine, *work, dir, common);
  write_image_plane(engine, *work, dir, common, psf_half_width_px);
}

void write_mtf_image(const std::string& path, const std::vector<double>& spatial_frequency,
                     const std::vector<double>& values, const std::vector<FitsCard>& parameters, const std::string& bunit) {
  const std::size_t count = values.size();
  if (count == 0 || spatial_frequency.size() != count)
    throw std::invalid_argument(path + ": MTF image needs as many frequencies as values (and at least one)");
  const double step = count > 1 ? spatial_frequency[1] - spatial_frequency[0] : 1.0;
  for (std::size_t i = 1; i < count; ++i)
    if (std::abs(spatial_frequency[i] - spatial_frequency[0] - step * static_cast<double>(i)) > 1e-6 * std::abs(step))
      throw std::invalid_argument(path + ": MTF image needs uniformly spaced frequencies (a linear FITS axis)");
  std::vector<FitsCard> cards = {
      {"BUNIT", bunit, "values"},
      {"CTYPE1", std::string("SPATFREQ"), "spatial frequency: baseline / beam diameter d"},
      {"CRPIX1", 1.0, "reference pixel (1-based)"},
      {"CRVAL1", spatial_frequency[0], "frequency of the first pixel, beam diameters"},
      {"CDELT1", step, "frequency step, beam diameters per pixel"},
      {"CREATOR", std::string("pupilxt ") + kVersion, "program"},
  };
  const std::vector<float> data(values.begin(), values.end());
  write_fits_image(path, static_cast<int>(count), 1, data, joined(std::move(cards), parameters));
}

std::vector<FitsCard> condition_cards(const Condition& c, int beams) {
  std::vector<FitsCard> cards = {{"CONDITN", c.label(), "condition"},
                                 {"MODEL", std::string(beam_model_name(c.mode)), "beam model"},
                                 {"ALPHA", c.alpha, "D / r0"},
                                 {"BETA", c.beta, "stop diameter / d (inf: no stop)"},
                                 {"TIPTILT", c.tiptilt, "fraction of tip/tilt removed"},
                                 {"L0_D", c.outer_scale, "outer scale / D"}};
  const auto deltas = c.beam_deltas(beams);
  for (std::size_t j = 0; j < deltas.size() && j < 100; ++j)
    cards.push_back({"DELTA" + std::to_string(j), deltas[j], "4 lambda z / (pi d^2) of beam " + std::to_string(j)});
  return cards;
}

}  // namespace pupilxt::images
