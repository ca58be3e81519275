#pragma once
// A run's bins of summed realisations and the statistics over them: the mean and standard error of
// per-bin estimates (the bins are independent), and the V^2 estimator's per-bin norm.
#include <cstddef>
#include <functional>
#include <vector>

namespace pupilxt::engine {

struct BinSums {
  long realisations = 0;
  std::vector<double> sums;  // width values
  bool done = false;
  bool resumed = false;      // read back from the checkpoint
};

// Mean and standard error of the mean over bins of per-bin estimates est[bin].
struct MeanError {
  double mean = 0;
  double standard_error = 0;
};
MeanError mean_and_error(const std::vector<double>& per_bin);
// The mean and standard error over bins of estimate(bin).
MeanError over_bins(const std::vector<BinSums>& bins, const std::function<double(const BinSums&)>& estimate);
// The estimator's factor n^2 / <F>^2 / R for one bin, <F> = sums[flux_index] / R: times a sum of
// |X|^2 over the bin it gives V^2.
double bin_norm(const BinSums& bin, std::size_t flux_index, int beams);

}  // namespace pupilxt::engine
