// The statistics over bins: means, standard errors and the V^2 estimator's per-bin norm.
#include "engine/statistics.hpp"

#include <cmath>

namespace pupilxt::engine {

MeanError mean_and_error(const std::vector<double>& v) {
  MeanError m;
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= static_cast<double>(v.size());
  if (v.size() < 2) return m;
  double var = 0;
  for (double x : v) var += (x - m.mean) * (x - m.mean);
  m.standard_error = std::sqrt(var / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
  return m;
}

MeanError over_bins(const std::vector<BinSums>& bins, const std::function<double(const BinSums&)>& estimate) {
  std::vector<double> v;
  v.reserve(bins.size());
  for (const auto& b : bins) v.push_back(estimate(b));
  return mean_and_error(v);
}

double bin_norm(const BinSums& b, std::size_t flux_index, int beams) {
  const double f = b.sums[flux_index] / b.realisations;
  return static_cast<double>(beams) * beams / (f * f) / b.realisations;
}

}  // namespace pupilxt::engine
