#pragma once
// One realisation of the pipeline, for any number of beams: screens -> Zernike filter -> pupil
// fields -> propagation + stop -> combination -> |MTF(k)|^2. Read-only after construction, so one
// Engine serves every thread; each thread owns a Workspace.
#include <complex>
#include <memory>
#include <optional>
#include <vector>

#include "atmosphere/phase_screen.hpp"
#include "atmosphere/zernike.hpp"
#include "combination/combiner.hpp"
#include "propagation/fresnel.hpp"

namespace pupilxt::engine {

struct BeamSpec {
  int position_px{};   // offset along the baseline axis, px
  double lambda_z{};   // propagation, px^2 (pi delta_j d^2 / 4)
};

// The lowered plan of one run, made only by engine_config (engine/lowering.hpp): every member is
// derived there from the Condition and the Sampling, so it has no defaults of its own (zero here).
struct EngineConfig {
  int pupil_px{};                   // d, px
  bool atmosphere{};                // random phase screens
  double alpha{};                   // D / r0
  double outer_scale_d{};           // L0 / D
  std::vector<atmosphere::ZernikeFilter::Mode> modes;   // removed per beam
  bool stop{};
  double beta{};                    // stop diameter / d (0 without stop)
  std::vector<BeamSpec> beams;
  long grid{};                      // propagation grid G, px
  bool pinhole{};
  double pinhole_radius_px{};       // image pixels
  int image_grid{};                 // N: image sampling 1/N cycles per pupil px
  int frequencies{};                // lags 0 .. frequencies - 1
  std::vector<int> term_lags;       // lags at which the MTF terms are resolved (see Combiner)
  // A resolved object: per pair (Combiner::pair_index order) the object's complex visibility that
  // weights the pair's interference in the slice (see CombinerConfig); empty = a point source.
  std::vector<std::complex<double>> pair_weights;
  // The beam's pupil as sampled, the same for every beam: its pixels (offsets from the centre, px;
  // x outer, y inner) and the beam's amplitude on each (1 for a top-hat beam, the fibre's Gaussian
  // profile for a fibre-fed one). The lowering's pupil_samples is the one place it is drawn.
  struct Pupil {
    int half = 0;                   // the pupil window's half width, px: the window is (2 half + 1)^2
    std::vector<int> x_px, y_px;
    std::vector<float> amplitude;
  } pupil;

  // What was given beside what is used (Ceres' num_threads_given / num_threads_used): each value as
  // the Sampling, the Condition or the caller's request stated it (0 = automatic), next to the one
  // the lowering derived above. The writers (JSON, FITS cards, reports) read both from here.
  int image_grid_given{};           // Sampling::image_grid (0 = 5000 + L d); used: image_grid
  long grid_given{};                // Sampling::propagation_grid (0 = automatic); used: grid
  long grid_bound{};                // the no-wrap bound of the propagation grid, px (propagation_grid_bound)
  int frequencies_given{};          // LoweringRequest::frequencies (0 = N/2 or the reach); used: frequencies
  double pinhole_radius_given{};    // lambda/d (Condition::pinhole_radius; 0 without a pinhole); used: pinhole_radius_px
  int pinhole_half_px{};            // the pinhole disc's half width, image px (0 without a pinhole)
  int field_half{};                 // each beam's field is (2 field_half + 1)^2 px: the stop's disc, else the pupil's
  int stop_support_lags{};          // lags inside the stop's autocorrelation support (0 without a stop)
  int threads_given{};              // Sampling::threads (0 = all cores)
  int threads_used{};               // threads_used(threads_given): the OpenMP threads of each process
};

struct StageTimes {
  double screens = 0, propagation = 0, combination = 0;
};

// Disc of radius r (px) centred on a pixel: largest |x| in row y with x^2 + y^2 < r^2 (-1: none).
int disc_row_half(double radius, int y);
// Largest integer offset strictly inside radius r: ceil(r) - 1.
int disc_half(double radius);

class Engine {
 public:
  explicit Engine(const EngineConfig& config);
  ~Engine();

  struct Workspace;
  struct WorkspaceDeleter {
    void operator()(Workspace* w) const;
  };
  using WorkspacePtr = std::unique_ptr<Workspace, WorkspaceDeleter>;
  WorkspacePtr make_workspace() const;
  static std::size_t workspace_bytes(const EngineConfig& config);
  static std::size_t shared_bytes(const EngineConfig& config);

  // Realisation r of the stream `seed`: writes |MTF(k)|^2 (config.frequencies values); returns F.
  double realise(std::uint64_t seed, long r, Workspace& work, double* mtf2, StageTimes* times = nullptr) const;
  // The same with any of the combiner's outputs (the slice and/or the terms at config.term_lags).
  double realise(std::uint64_t seed, long r, Workspace& work, const combination::CombinerOutput& out,
                 StageTimes* times = nullptr) const;

  // Pieces, exposed for the physics tests.
  void pupil_fields(std::uint64_t seed, long r, Workspace& work) const;   // -> the pupil fields
  void propagate(Workspace& work) const;                                  // -> field(work, j)
  const fft::cfloat* field(const Workspace& work, int beam) const;        // [y][x], field_side^2

  int field_half() const { return field_half_; }
  int screen_px() const { return screens_ ? screens_->fft_size() : 0; }
  const EngineConfig& config() const { return config_; }
  const combination::Combiner& combiner() const { return *combiner_; }

 private:
  EngineConfig config_;
  int pupil_half_, pupil_side_, field_half_, field_side_;
  std::vector<int> pixel_index_;    // pupil pixels: index into the [x][y] pupil window
  std::vector<double> px_, py_;     // their offsets from the centre, px
  std::vector<float> amplitude_;    // beam amplitude per pupil pixel (1, or the Gaussian profile)
  std::vector<int> stop_rows_;      // per field row: largest |x| inside the stop
  std::unique_ptr<atmosphere::PhaseScreenGenerator> screens_;
  std::unique_ptr<atmosphere::ZernikeFilter> filter_;
  std::vector<std::unique_ptr<propagation::FresnelPropagator>> propagators_;
  std::vector<int> beam_propagator_;   // index into propagators_ per beam
  std::unique_ptr<combination::Combiner> combiner_;
};

}  // namespace pupilxt::engine
