// Benchmark of the assignment search (docs/assign.md): every permutation of 8 and 9 telescopes of
// MROI over a layout, scored from a breakdown with leaks between every pair of terms, and the
// local search's gap to the exhaustive optimum on the same problems.
//   bench_assign [--threads T] [--hour-angles N] [--restarts R]
// The breakdown is synthetic (random leaks of the size the MROI worst case gives, seeded): the
// search's cost depends only on the beam count, the snapshots and the threads, not on the values.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "pupilxt/assign.hpp"

using namespace pupilxt;

namespace {

LeakMatrix random_leaks(int beams, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> leak(0.0, 2e-3), own(0.3, 0.4);
  LeakMatrix m;
  m.beams = beams;
  for (int i = 0; i < beams; ++i)
    for (int j = i + 1; j < beams; ++j) {
      m.position_i.push_back(i), m.position_j.push_back(j);
      m.spatial_frequency.push_back(0);
    }
  m.pairs = static_cast<int>(m.position_i.size());
  const auto p = static_cast<std::size_t>(m.pairs);
  m.baseline_term.assign(p, std::vector<double>(p, 0.0));
  m.mirrored_term = m.term_variance_baseline = m.term_variance_mirrored = m.baseline_term;
  for (std::size_t b = 0; b < p; ++b) {
    m.own.push_back(own(random)), m.own_stderr.push_back(1e-4);
    m.dc.push_back(leak(random)), m.dc_stderr.push_back(1e-5);
    for (std::size_t q = 0; q < p; ++q) {
      if (q != b) m.baseline_term[b][q] = leak(random);
      m.mirrored_term[b][q] = 0.1 * leak(random);
    }
  }
  return m;
}

double seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 0, hour_angles = 7, restarts = 200;
  for (int k = 1; k + 1 < argc; k += 2) {
    if (!std::strcmp(argv[k], "--threads")) threads = std::atoi(argv[k + 1]);
    else if (!std::strcmp(argv[k], "--hour-angles")) hour_angles = std::atoi(argv[k + 1]);
    else if (!std::strcmp(argv[k], "--restarts")) restarts = std::atoi(argv[k + 1]);
    else {
      std::fprintf(stderr, "usage: bench_assign [--threads T] [--hour-angles N] [--restarts R]\n");
      return 2;
    }
  }
  try {
    const Array mroi = resolve_array("mroi", "array");
    std::printf("beams  permutations  snapshots  exhaustive_s  per_permutation_us  local_search_s  scored  gap_best  gap_worst\n");
    for (int beams : {8, 9}) {
      const std::vector<std::int64_t> positions_8{0, 1, 4, 9, 15, 22, 32, 34}, positions_9{0, 1, 5, 12, 25, 27, 35, 41, 44};
      const Layout layout(beams == 8 ? positions_8 : positions_9, Rational{1, 1});
      AssignOptions o;
      o.array = mroi;
      const char* names[] = {"W0", "W1", "W2", "N1", "N2", "N3", "S1", "S2", "S3"};
      for (int k = 0; k < beams; ++k) o.telescopes.push_back(mroi.station_index(names[k], "telescopes"));
      o.target.model = TargetModel::uniform_disk;
      o.target.diameter_mas = 3;
      o.target.declination_deg = 20;
      o.target.hour_angle_min_h = -3, o.target.hour_angle_max_h = 3, o.target.hour_angles = hour_angles;
      o.threads = threads;
      o.restarts = restarts;
      const std::vector<LeakMatrix> leaks{random_leaks(beams, 11)};
      auto t0 = std::chrono::steady_clock::now();
      const AssignResult full = search_assignments(layout, leaks, {}, o);
      const double exhaustive_s = seconds(t0);
      o.exhaustive_beams = beams - 1;
      t0 = std::chrono::steady_clock::now();
      const AssignResult local = search_assignments(layout, leaks, {}, o);
      const double local_s = seconds(t0);
      std::printf("%5d  %12lld  %9zu  %12.3f  %18.3f  %14.3f  %6lld  %8.2e  %9.2e\n", beams, full.permutations,
                  full.hour_angles_h.size() * o.target.wavelengths_um.size(), exhaustive_s,
                  1e6 * exhaustive_s / static_cast<double>(full.permutations), local_s, local.scored,
                  local.best.assignment.score - full.best.assignment.score,
                  full.worst.assignment.score - local.worst.assignment.score);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_assign: %s\n", e.what());
    return 1;
  }
  return 0;
}
