// bench_simulate: realisations per second and peak memory of `pupilxt simulate` at the paper's size
// (120-px pupil, alpha 9, beta 2, delta 0.5, gamma 1), with and without pinhole, for 1 and 2
// threads, with the time split screens / propagation / combination+estimator. Each configuration
// runs in its own child process so that its peak resident memory (getrusage) is its own.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pupilxt/simulate.hpp"

namespace {
struct Measure {
  double wall, screens, propagation, combination, peak_mib;
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Benchmark of the crosstalk simulator at the paper's size"};
  long realisations = 2000;
  std::vector<int> threads{1, 2};
  int pupil = 120;
  app.add_option("--realisations", realisations, "realisations per configuration (timings scale to 10,000)");
  app.add_option("--threads", threads, "thread counts to run");
  app.add_option("--pupil-px", pupil, "pupil diameter, px");
  CLI11_PARSE(app, argc, argv);

  std::printf("%-8s %7s %12s %12s %14s %9s %9s %9s %10s\n", "pinhole", "threads", "realis./s", "10k run (s)",
              "ms/realis.", "screens", "propag.", "combin.", "peak MiB");
  for (bool pinhole : {false, true}) {
    double single = 0;
    for (int t : threads) {
      int fds[2];
      if (pipe(fds) != 0) return 1;
      const pid_t pid = fork();
      if (pid == 0) {
        close(fds[0]);
        pupilxt::Condition c = pupilxt::Condition::paper_two_beam();  // alpha 9, beta 2, delta 0.5, gamma 1, T 0
        c.pinhole = pinhole;
        pupilxt::Sampling s;
        s.pupil_px = pupil;
        s.realisations = realisations;
        s.bins = 20;
        while (s.realisations % s.bins) ++s.realisations;
        s.threads = t;
        const auto r = pupilxt::simulate(c, s);
        rusage usage{};
        getrusage(RUSAGE_SELF, &usage);
        Measure m{r.timing.total_wall, r.timing.screens, r.timing.propagation, r.timing.combination,
                  usage.ru_maxrss / 1024.0};
        if (write(fds[1], &m, sizeof m) != sizeof m) _exit(1);
        _exit(0);
      }
      close(fds[1]);
      Measure m{};
      const bool ok = read(fds[0], &m, sizeof m) == sizeof m;
      close(fds[0]);
      int status = 0;
      waitpid(pid, &status, 0);
      if (!ok) {
        std::fprintf(stderr, "bench_simulate: configuration failed\n");
        return 1;
      }
      const double rate = realisations / m.wall;
      if (t == 1) single = rate;
      const double busy = m.screens + m.propagation + m.combination;
      std::printf("%-8s %7d %12.1f %12.2f %14.3f %8.0f%% %8.0f%% %8.0f%% %10.1f", pinhole ? "yes" : "no", t, rate,
                  10000.0 / rate, 1000.0 * busy / realisations, 100 * m.screens / busy, 100 * m.propagation / busy,
                  100 * m.combination / busy, m.peak_mib);
      if (t != 1 && single > 0) std::printf("   speed-up %.2fx", rate / single);
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  std::printf("(ms/realis. = core time per realisation summed over threads)\n");
  return 0;
}
