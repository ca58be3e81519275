// soak_evaluate (issue #13): many consecutive small evaluations in one process must not grow its
// memory. Runs --runs evaluations of the 3-beam layout 0,2,5 (pupil 16 px, 8 realisations, MROI worst
// case: engine, FFTW plans, workspaces, per-thread scratch built and torn down every time),
// prints the resident set (VmRSS of /proc/self/status) after the first --warmup runs and after
// the last, and exits 1 when it grew by more than --tolerance percent. Every run must give the
// same worst delta V^2 as the first (exit 1 otherwise). In a sanitizer tree (tools/sanitize.sh)
// LeakSanitizer checks the whole run on exit as well.
//
//   build/soak_evaluate                       # 500 runs, RSS after 50 and 500, fails above +5 %
//   build/soak_evaluate --runs 100 --warmup 10 --tolerance 10
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>

#include "evaluate/control.hpp"
#include "pupilxt/evaluate.hpp"

using namespace pupilxt;

namespace {

// Resident memory of this process in KiB (VmRSS), or -1 when /proc is not there.
long resident_kib() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      long kib = -1;
      in >> kib;
      return kib;
    }
    std::string rest;
    std::getline(in, rest);
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"soak_evaluate: consecutive small evaluations in one process; fails if the resident memory grows"};
  int runs = 500, warmup = 50;
  double tolerance = 5.0;
  Sampling sampling;
  sampling.pupil_px = 16;
  sampling.realisations = 8;
  sampling.bins = 4;
  sampling.seed = 11;
  sampling.threads = 2;
  app.add_option("--runs", runs, "evaluations in all")->capture_default_str()->check(CLI::Range(2, 1000000));
  app.add_option("--warmup", warmup, "evaluations before the first reading")->capture_default_str()->check(CLI::Range(1, 1000000));
  app.add_option("--tolerance", tolerance, "allowed growth of VmRSS from the first to the last reading, percent")
      ->capture_default_str();
  app.add_option("--threads", sampling.threads, "threads per evaluation (0 = all cores)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (warmup >= runs) {
    std::fprintf(stderr, "soak_evaluate: --warmup (%d) must be below --runs (%d)\n", warmup, runs);
    return 2;
  }

  const Layout layout = Layout::parse("0,2,5", Rational{1, 1}, "layout");
  const std::vector<Condition> envelope{Condition::mroi_worst_case()};
  EvaluateControl control;
  control.curves = true;

  const auto t0 = std::chrono::steady_clock::now();
  double first_worst = 0;
  long after_warmup = -1, after_all = -1;
  for (int run = 1; run <= runs; ++run) {
    const LayoutEvaluation e = evaluate_layout(layout, envelope, sampling, control);
    if (run == 1) {
      first_worst = e.worst.delta_v2;
    } else if (e.worst.delta_v2 != first_worst) {
      std::fprintf(stderr, "soak_evaluate: run %d gave worst delta V^2 %.17g, run 1 gave %.17g\n", run,
                   e.worst.delta_v2, first_worst);
      return 1;
    }
    if (run == warmup) after_warmup = resident_kib();
  }
  after_all = resident_kib();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (after_warmup <= 0 || after_all <= 0) {
    std::fprintf(stderr, "soak_evaluate: VmRSS not readable from /proc/self/status\n");
    return 2;
  }
  const double growth = 100.0 * (static_cast<double>(after_all) - after_warmup) / after_warmup;
  std::printf("soak_evaluate: %d evaluations in %.1f s; VmRSS %ld KiB after %d, %ld KiB after %d (%+.2f %%, limit +%.1f %%)\n",
              runs, seconds, after_warmup, warmup, after_all, runs, growth, tolerance);
  if (growth > tolerance) {
    std::printf("FAILED: the resident memory grew by more than %.1f %%\n", tolerance);
    return 1;
  }
  std::printf("ok\n");
  return 0;
}
