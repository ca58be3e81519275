// The simulator's outputs: JSON (documented in docs/simulate.md), a tidy CSV, V per bin in the
// layout of the paper's published curves, and the brief text report.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "pupilxt/io.hpp"
#include "pupilxt/simulate.hpp"

namespace pupilxt {

nlohmann::json SimulationResult::to_json() const {
  const SimulationResult& r = *this;
  nlohmann::json j = document_head(
      "simulate", {{"condition", condition.to_json(2)}, {"sampling", sampling.to_json()}, {"separation", separation}});
  j["grid"] = {{"propagation_grid", r.propagation_grid},
               {"propagation_grid_forced", r.propagation_grid_forced},
               {"propagation_grid_no_wrap_bound", r.propagation_grid_minimum},
               {"screen_px", r.screen_px},
               {"image_grid", r.image_grid},
               {"separation_px", r.separation_px},
               {"stop_px", r.stop_px},
               {"pinhole_radius_px", r.pinhole_radius_px}};
  j["seed"] = r.sampling.seed;
  j["realisations"] = r.realisations;
  j["bins"] = r.bins;
  j["bins_resumed"] = r.bins_resumed;
  j["peak_index"] = r.separation_px;
  j["peak_frequency"] = static_cast<double>(r.separation_px) / r.sampling.pupil_px;
  j["spatial_frequency"] = r.spatial_frequency;
  j["v2"] = r.v2;
  j["v2_stderr"] = r.v2_stderr;
  j["v2_bins"] = r.v2_bins;
  nlohmann::json delta = nlohmann::json::array();
  const int d = r.sampling.pupil_px;
  const long k_count = static_cast<long>(r.v2.size());
  for (double offset : delta_v2_offsets()) {
    const long step = std::lround(offset * d);
    nlohmann::json entry{{"offset", offset}};
    const long above = r.separation_px + step, below = r.separation_px - step;
    if (above < k_count) {
      entry["frequency_above"] = r.spatial_frequency[above];
      entry["v2_above"] = r.v2[above];
      entry["v2_above_stderr"] = r.v2_stderr[above];
    }
    if (below >= 0) {
      entry["frequency_below"] = r.spatial_frequency[below];
      entry["v2_below"] = r.v2[below];
      entry["v2_below_stderr"] = r.v2_stderr[below];
    }
    delta.push_back(entry);
  }
  j["delta_v2"] = delta;
  j["threads"] = r.sampling.thread_count();  // per process: the sampling's, "0 = all cores" resolved
  j["timing_s"] = {{"screens", r.timing.screens},
                   {"propagation", r.timing.propagation},
                   {"combination", r.timing.combination},
                   {"wall", finite(r.timing.total_wall)}};
  return j;
}

std::string SimulationResult::to_csv() const {
  const SimulationResult& r = *this;
  std::ostringstream out;
  out << "spatial_frequency,v2,v2_stderr\n";
  char line[128];
  for (std::size_t k = 0; k < r.v2.size(); ++k) {
    std::snprintf(line, sizeof line, "%.10g,%.9e,%.3e\n", r.spatial_frequency[k], r.v2[k], r.v2_stderr[k]);
    out << line;
  }
  return out.str();
}

std::string SimulationResult::to_paper_csv() const {
  const SimulationResult& r = *this;
  std::ostringstream out;
  const int columns = std::max(r.sampling.bins, static_cast<int>(r.v2_bins.size()));
  out << "Spatial_frequency";
  for (int c = 1; c <= columns; ++c) out << ",Run_" << c;
  out << "\n";
  char cell[32];
  for (std::size_t k = 0; k < r.v2.size(); ++k) {
    std::snprintf(cell, sizeof cell, "%.2E", r.spatial_frequency[k]);
    out << cell;
    for (int c = 0; c < columns; ++c) {
      out << ",";
      if (c < static_cast<int>(r.v2_bins.size())) {
        std::snprintf(cell, sizeof cell, "%.2E", std::sqrt(std::max(0.0, r.v2_bins[c][k])));
        out << cell;
      }
    }
    out << "\n";
  }
  return out.str();
}

std::string SimulationResult::brief_report() const {
  const int peak = separation_px;
  const int d = sampling.pupil_px;
  char line[256];
  std::string out;
  std::snprintf(line, sizeof line, "pupilxt simulate: %ld realisations in %d bins, pupil %d px, grid %ld px%s, image %d px (%.1f s)\n",
                realisations, bins, d, propagation_grid, propagation_grid_forced ? " (forced)" : " (automatic)", image_grid,
                timing.total_wall);
  out += line;
  std::snprintf(line, sizeof line, "  V2 at 0: %.6g   peak (f = %.3g): %.6g +- %.2g\n", v2[0], static_cast<double>(peak) / d,
                v2[peak], v2_stderr[peak]);
  out += line;
  for (double off : delta_v2_offsets()) {
    const long k = peak + std::lround(off * d);
    if (k >= static_cast<long>(v2.size())) continue;
    std::snprintf(line, sizeof line, "  delta V2 at peak + %.1f: %.4e +- %.1e\n", off, v2[k], v2_stderr[k]);
    out += line;
  }
  return out;
}

}  // namespace pupilxt
