#pragma once
// The crosstalk simulator: the paper's two-beam pipeline (Von Karman screens -> Zernike filter ->
// Fresnel propagation -> cropping stop -> beam combination -> optional pinhole -> LSF -> MTF ->
// V^2 = n^2 <|X(f)|^2> / <F>^2 per bin of realisations). Units: beam diameters d for positions and
// spatial frequency, lambda/d for the pinhole radius, telescope diameters D for the outer scale.
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pupilxt {

struct SimulationOptions {
  double alpha = 9.0;             // D / r0, [0, 20]
  double beta = 2.0;              // stop diameter / d, [1, 10] or infinity (no stop)
  double delta = 0.5;             // 4 lambda z1 / (pi d^2), beam 1; [0, 1]
  double gamma = 1.0;             // z1 / z2: beam 2 propagates delta / gamma; [1, 3]
  double tiptilt = 0.0;           // T: fraction of the fitted tip/tilt amplitude removed, [0, 1]
  int remove_modes_first = 0;     // Noll modes first..last removed completely (0 = none)
  int remove_modes_last = 0;
  bool pinhole = false;           // pinhole in the image plane
  double pinhole_radius = 1.22;   // lambda/d (1.22 = first Airy null of one beam)
  double separation = 0.0;        // beam diameters; 0 = the paper's: 4, or beta when beta > 4
  bool atmosphere = true;         // false: one deterministic realisation, no screens
  double outer_scale = 58.0;      // L0 in telescope diameters D
  int pupil_px = 120;             // d, pixels across the pupil
  long propagation_grid = 0;      // G, px; 0 = chosen automatically for convergence
  long realisations = 10000;
  int bins = 20;
  std::uint64_t seed = 1;
  int threads = 0;                // 0 = all cores (does not change any result bit)
  double memory_limit_gib = 0.0;  // 0 = the memory available on this machine

  // Throws InputError naming the field and the accepted range.
  void validate() const;
  // The beam separation actually used, beam diameters.
  double effective_separation() const;
  // Keys are the JSON/config names (see docs/simulate.md); unknown keys are an InputError.
  nlohmann::json to_json() const;
  static SimulationOptions from_json(const nlohmann::json& document);
  // Keys in `document` override `defaults`.
  static SimulationOptions from_json(const nlohmann::json& document, SimulationOptions defaults);
};

// Time split: thread CPU seconds summed over threads per stage, and the run's wall time.
struct SimulationTiming {
  double screens = 0;       // phase screens + Zernike filter + pupil fields
  double propagation = 0;   // Fresnel propagation + stop
  double combination = 0;   // image / autocorrelation + MTF + estimator accumulation
  double total_wall = 0;
};

struct SimulationResult {
  SimulationOptions options;
  // Grids actually used.
  long propagation_grid = 0;      // G, px
  bool propagation_grid_forced = false;
  long propagation_grid_minimum = 0;  // the no-wrap bound pi delta d^2 / 8 + (beta + 1) d / 2
  int screen_px = 0;              // FFT phase-screen side, px
  int image_grid = 0;             // N = 5000 + separation_px: image sampling 1/N per pupil px
  int separation_px = 0;          // beam 2 offset, px (= peak index)
  int stop_px = 0;                // stop bounding box, px (0: no stop)
  int pinhole_px = 0;             // pinhole pixel radius bound (disc r < pinhole_radius_px)
  double pinhole_radius_px = 0;
  long realisations = 0;          // realisations actually used (1 without atmosphere)
  int bins = 0;
  int bins_resumed = 0;           // bins read back from the checkpoint
  std::vector<double> spatial_frequency;   // k / pupil_px, beam diameters
  std::vector<double> v2;                  // mean over bins
  std::vector<double> v2_stderr;           // standard error of the mean over bins (0 for one bin)
  std::vector<std::vector<double>> v2_bins;  // [bin][k]
  SimulationTiming timing;
};

// Progress and cancellation hooks for long runs.
struct SimulationControl {
  // Called (serially) as realisations finish: (done, total).
  std::function<void(long, long)> progress;
  // When it becomes true the run stops at the next chunk and throws SimulationInterrupted.
  const std::atomic<bool>* cancel = nullptr;
  // Finished bins are saved here as they complete; an existing file with the same parameters is resumed.
  std::string checkpoint_path;
};

class SimulationInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

SimulationResult simulate(const SimulationOptions& options, const SimulationControl& control = {});

// Outputs (documented in docs/simulate.md).
nlohmann::json result_to_json(const SimulationResult& result);
std::string result_to_csv(const SimulationResult& result);
// V (not V^2) per bin, in the layout of the paper's published curves.
std::string result_to_paper_csv(const SimulationResult& result);
// The first realisation's pupil plane, PSF (and pinhole), and the V^2 and MTF curves, as FITS in
// `directory` (docs/images.md).
void write_simulation_images(const SimulationResult& result, const std::string& directory);

// Offsets from the peak at which delta V^2 is reported, beam diameters.
inline const std::vector<double>& delta_v2_offsets() {
  static const std::vector<double> offsets{0.5, 1.0, 1.3, 1.5, 2.0, 3.0};
  return offsets;
}

}  // namespace pupilxt
