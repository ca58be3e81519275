#pragma once
// The crosstalk simulator: the paper's two-beam pipeline (Von Karman screens -> Zernike filter ->
// Fresnel propagation -> cropping stop -> beam combination -> optional pinhole -> LSF -> MTF ->
// V^2 = n^2 <|X(f)|^2> / <F>^2 per bin of realisations), the two-beam case of the same engine and
// lowering as `evaluate`, with its own estimator over the whole MTF and the paper's CSV layout.
// Units: beam diameters d for positions and spatial frequency, lambda/d for the pinhole radius.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/cluster.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/sampling.hpp"

namespace pupilxt {

namespace engine {
struct EngineConfig;
}

// Time split: thread CPU seconds summed over threads per stage, and the run's wall time.
struct SimulationTiming {
  double screens = 0;       // phase screens + Zernike filter + pupil fields
  double propagation = 0;   // Fresnel propagation + stop
  double combination = 0;   // image / autocorrelation + MTF + estimator accumulation
  double total_wall = 0;
};

struct SimulationResult {
  Condition condition;
  Sampling sampling;
  double separation = 0;          // beam diameters, the one used (beam 1 at 0, beam 2 here)
  double separation_given = 0;    // beam diameters, as asked (0: the paper's default)
  double separation_min = 0, separation_max = 0;  // the separations accepted for this condition, d
  // The engine configuration simulated (the lowered plan: every grid given and used), for the
  // writers: the JSON's given values and the image writers read it.
  std::shared_ptr<const engine::EngineConfig> engine;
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

  // Documented in docs/simulate.md: the envelope (query: condition, sampling, separation), grids,
  // V^2 per bin and its mean, delta V^2 at the offsets below.
  nlohmann::json to_json() const;
  std::string to_csv() const;        // spatial_frequency,v2,v2_stderr
  std::string to_paper_csv() const;  // V (not V^2) per bin, in the layout of the paper's published curves
  std::string brief_report() const;  // run size, grids, V^2 at 0 and at the peak, delta V^2 at the offsets
};

// What `pupilxt simulate` and pupilxt.simulate() ask for: two beams, beam 1 at 0 and beam 2 at
// `separation` beam diameters (0: the paper's 4, or beta when beta > 4), beam 1 propagating delta
// and beam 2 delta / gamma (or the condition's two deltas).
struct SimulateOptions {
  Condition condition = Condition::paper_two_beam();
  Sampling sampling;
  double separation = 0;  // beam diameters; 0: the paper's default
};

// The verb's front door: every front end maps its flags or keywords onto SimulateOptions and calls
// this. InputError for a condition, sampling or separation out of range (a separation below the
// stop, where the beams would overlap). Progress: stage "", done and total realisations.
SimulationResult run(const SimulateOptions& options, const Control& control = {});
// The same as plain arguments (tools, tests).
SimulationResult simulate(const Condition& condition, const Sampling& sampling, double separation = 0,
                          const Control& control = {});
// The first realisation's pupil plane, PSF (and pinhole), and the V^2 and MTF curves, as FITS in
// `directory` (docs/images.md).
void write_simulation_images(const SimulationResult& result, const std::string& directory);

// Offsets from the peak at which delta V^2 is reported, beam diameters.
inline const std::vector<double>& delta_v2_offsets() {
  static const std::vector<double> offsets{0.5, 1.0, 1.3, 1.5, 2.0, 3.0};
  return offsets;
}

}  // namespace pupilxt
