#include "engine/engine.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace pupilxt::engine {

using fft::cfloat;

int disc_half(double radius) { return std::max(0, static_cast<int>(std::ceil(radius)) - 1); }

int disc_row_half(double radius, int y) {
  const double r2 = radius * radius;
  const double yy = static_cast<double>(y) * y;
  if (yy >= r2) return -1;
  int x = static_cast<int>(std::floor(std::sqrt(r2 - yy)));
  while (x >= 0 && static_cast<double>(x) * x + yy >= r2) --x;
  while (static_cast<double>(x + 1) * (x + 1) + yy < r2) ++x;
  return x;
}

struct Engine::Workspace {
  std::unique_ptr<atmosphere::PhaseScreenGenerator::Workspace> screen;
  std::vector<double> screen_a, screen_b;
  std::vector<std::vector<double>> phase;              // per beam, per pupil pixel
  Eigen::ArrayXf wrapped, sines, cosines;
  std::vector<fft::aligned_vector<cfloat>> pupil;      // per beam, [x][y]
  std::vector<fft::aligned_vector<cfloat>> field;      // per beam, [y][x]
  std::vector<const cfloat*> field_pointers;           // field[j].data(), what the combiner reads
  fft::aligned_vector<cfloat> prop_work;
  combination::Combiner::WorkspacePtr combine;
};

namespace {
combination::CombinerConfig combiner_config(const EngineConfig& c) {
  combination::CombinerConfig cc;
  cc.half = c.field_half;
  for (const auto& b : c.beams) {
    cc.positions_px.push_back(b.position_px);
    cc.lambda_z.push_back(b.lambda_z);
  }
  cc.no_stop = !c.stop;
  cc.grid = c.grid;
  cc.pinhole = c.pinhole;
  cc.pinhole_radius_px = c.pinhole_radius_px;
  cc.image_grid = c.image_grid;
  cc.frequencies = c.frequencies;
  cc.term_lags = c.term_lags;
  cc.pair_weights = c.pair_weights;
  return cc;
}
}  // namespace

Engine::Engine(const EngineConfig& config) : config_(config) {
  const int d = config_.pupil_px;
  pupil_half_ = config_.pupil.half;
  pupil_side_ = 2 * pupil_half_ + 1;
  field_half_ = config_.field_half;
  field_side_ = 2 * field_half_ + 1;
  const EngineConfig::Pupil& pupil = config_.pupil;
  for (std::size_t p = 0; p < pupil.x_px.size(); ++p) {
    pixel_index_.push_back((pupil.x_px[p] + pupil_half_) * pupil_side_ + (pupil.y_px[p] + pupil_half_));
    px_.push_back(pupil.x_px[p]);
    py_.push_back(pupil.y_px[p]);
  }
  amplitude_ = pupil.amplitude;
  if (config_.stop)
    for (int y = -field_half_; y <= field_half_; ++y) stop_rows_.push_back(disc_row_half(config_.beta * d / 2.0, y));
  if (config_.atmosphere) {
    atmosphere::ScreenOptions so;
    so.window_px = pupil_side_;
    so.r0_px = config_.alpha > 0 ? d / config_.alpha : 1e300;
    so.outer_scale_px = config_.outer_scale_d * d;
    if (config_.alpha > 0) screens_ = std::make_unique<atmosphere::PhaseScreenGenerator>(so);
    if (!config_.modes.empty())
      filter_ = std::make_unique<atmosphere::ZernikeFilter>(px_, py_, d / 2.0, config_.modes);
  }
  if (config_.stop) {
    for (const auto& b : config_.beams) {
      int found = -1;
      for (std::size_t p = 0; p < beam_propagator_.size(); ++p)
        if (config_.beams[p].lambda_z == b.lambda_z) found = beam_propagator_[p];
      if (found < 0) {
        propagators_.push_back(std::make_unique<propagation::FresnelPropagator>(
            pupil_half_, -field_half_, field_half_, -field_half_, field_half_, b.lambda_z, config_.grid));
        found = static_cast<int>(propagators_.size()) - 1;
      }
      beam_propagator_.push_back(found);
    }
  }
  combiner_ = std::make_unique<combination::Combiner>(combiner_config(config_));
}

Engine::~Engine() = default;

std::size_t Engine::shared_bytes(const EngineConfig& c) {
  // Kernel construction holds a G-point double transform; the combiner its tables; the process
  // itself (program, libraries, FFTW, OpenMP) 18 MB, measured: tools/bench_memory.py.
  return 32 * static_cast<std::size_t>(c.grid) + (20u << 20) +
         combination::Combiner::shared_bytes(combiner_config(c));
}

std::size_t Engine::workspace_bytes(const EngineConfig& c) {
  const std::size_t side = 2 * static_cast<std::size_t>(c.pupil.half) + 1;
  const std::size_t fside = 2 * static_cast<std::size_t>(c.field_half) + 1;
  const std::size_t beams = c.beams.size();
  const std::size_t screen = static_cast<std::size_t>(fft::fast_square_side(2L * static_cast<long>(side)));
  std::size_t bytes = 8 * screen * screen + 16 * side * side + beams * (8 * side * side + 8 * side * side);
  bytes += beams * 8 * fside * fside;
  const std::size_t l = fft::fast_length(static_cast<long>(side + fside));
  bytes += 8 * (std::max(side, fside) * l + fside * side + 64);
  return bytes + combination::Combiner::workspace_bytes(combiner_config(c));
}

void Engine::WorkspaceDeleter::operator()(Workspace* w) const { delete w; }

Engine::WorkspacePtr Engine::make_workspace() const {
  WorkspacePtr w(new Workspace());
  const std::size_t side2 = static_cast<std::size_t>(pupil_side_) * pupil_side_;
  const std::size_t beams = config_.beams.size();
  if (screens_) {
    w->screen = std::make_unique<atmosphere::PhaseScreenGenerator::Workspace>(screens_->make_workspace());
    w->screen_a.assign(side2, 0.0);
    w->screen_b.assign(side2, 0.0);
  }
  w->phase.assign(beams, std::vector<double>(px_.size(), 0.0));
  w->wrapped.resize(static_cast<Eigen::Index>(px_.size()));
  w->sines.resize(w->wrapped.size());
  w->cosines.resize(w->wrapped.size());
  w->pupil.assign(beams, fft::aligned_vector<cfloat>(side2, cfloat(0, 0)));
  w->field.assign(beams, fft::aligned_vector<cfloat>(static_cast<std::size_t>(field_side_) * field_side_));
  for (const auto& f : w->field) w->field_pointers.push_back(f.data());
  std::size_t work = 0;
  for (const auto& p : propagators_) work = std::max(work, p->workspace_size());
  w->prop_work.assign(work + 64, cfloat(0, 0));
  w->combine = combiner_->make_workspace();
  return w;
}

void Engine::pupil_fields(std::uint64_t seed, long r, Workspace& w) const {
  const std::size_t pixels = px_.size();
  const std::size_t beams = config_.beams.size();
  for (std::size_t b = 0; b < beams; ++b) {
    std::vector<double>& phase = w.phase[b];
    if (screens_) {
      if (b % 2 == 0) {
        atmosphere::RandomStream rng(seed, static_cast<std::uint64_t>(r), b / 2);
        screens_->generate_pair(rng, *w.screen, w.screen_a.data(), w.screen_b.data());
      }
      const std::vector<double>& screen = (b % 2 == 0) ? w.screen_a : w.screen_b;
      for (std::size_t p = 0; p < pixels; ++p) phase[p] = screen[pixel_index_[p]];
      if (filter_) filter_->apply(phase.data());
    } else {
      std::fill(phase.begin(), phase.end(), 0.0);
    }
    cfloat* pupil = w.pupil[b].data();
    if (!screens_) {
      for (std::size_t p = 0; p < pixels; ++p) pupil[pixel_index_[p]] = cfloat(amplitude_[p], 0);
      continue;
    }
    // Reduce to [-pi, pi) in double so float sin/cos stay accurate for large tip/tilt.
    constexpr double two_pi = 2 * std::numbers::pi;
    for (std::size_t p = 0; p < pixels; ++p)
      w.wrapped[static_cast<Eigen::Index>(p)] = static_cast<float>(phase[p] - two_pi * std::nearbyint(phase[p] / two_pi));
    w.sines = w.wrapped.sin();
    w.cosines = w.wrapped.cos();
    for (std::size_t p = 0; p < pixels; ++p)
      pupil[pixel_index_[p]] = amplitude_[p] * cfloat(w.cosines[static_cast<Eigen::Index>(p)], w.sines[static_cast<Eigen::Index>(p)]);
  }
}

void Engine::propagate(Workspace& w) const {
  const std::size_t beams = config_.beams.size();
  const int n = field_side_;
  for (std::size_t b = 0; b < beams; ++b) {
    cfloat* out = w.field[b].data();
    if (!config_.stop) {
      // No stop: the field handed to the combiner is the pupil itself, [y][x].
      const int s = pupil_side_;
      for (int y = 0; y < s; ++y)
        for (int x = 0; x < s; ++x) out[y * s + x] = w.pupil[b][static_cast<std::size_t>(x) * s + y];
      continue;
    }
    propagators_[beam_propagator_[b]]->apply(w.pupil[b].data(), out, w.prop_work.data());
    for (int iy = 0; iy < n; ++iy) {
      const int keep = stop_rows_[iy];
      cfloat* row = out + static_cast<std::size_t>(iy) * n;
      for (int ix = 0; ix < n; ++ix)
        if (std::abs(ix - field_half_) > keep) row[ix] = cfloat(0, 0);
    }
  }
}

const cfloat* Engine::field(const Workspace& w, int beam) const { return w.field[beam].data(); }

namespace {
// Thread CPU time, s: the stage split stays meaningful on a machine shared with other work.
double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
}  // namespace

double Engine::realise(std::uint64_t seed, long r, Workspace& w, double* mtf2, StageTimes* times) const {
  return realise(seed, r, w, combination::CombinerOutput{mtf2, nullptr}, times);
}

double Engine::realise(std::uint64_t seed, long r, Workspace& w, const combination::CombinerOutput& out,
                       StageTimes* times) const {
  const double t0 = times ? thread_seconds() : 0;
  pupil_fields(seed, r, w);
  const double t1 = times ? thread_seconds() : 0;
  propagate(w);
  const double t2 = times ? thread_seconds() : 0;
  const double flux = combiner_->combine(w.field_pointers, *w.combine, out);
  if (times) {
    const double t3 = thread_seconds();
    times->screens += t1 - t0;
    times->propagation += t2 - t1;
    times->combination += t3 - t2;
  }
  return flux;
}

}  // namespace pupilxt::engine
