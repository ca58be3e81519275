#pragma once
// Progress on stderr (only on a terminal) and Ctrl-C as a cancel flag, for every long command.
#include <atomic>
#include <chrono>
#include <csignal>
#include <functional>
#include <string>

namespace pupilxt::cli {

class Progress {
 public:
  explicit Progress(bool enabled);
  // One line redrawn in place: "[====   ] stage done/total unit rate time-left".
  void update(const std::string& stage, long done, long total, const char* unit = "realisations");
  void finish();

 private:
  bool enabled_;
  bool shown_ = false;
  std::string stage_;
  long first_done_ = -1;
  std::chrono::steady_clock::time_point start_, last_{};
};

// While alive, the first Ctrl-C or SIGTERM (what mpirun, srun and scancel send) sets flag() (the
// run stops at its next chunk); a second one ends the process at once (outputs are written
// atomically, so nothing half-written is left).
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  const std::atomic<bool>* flag() const;

 private:
  void (*previous_)(int);
  void (*previous_term_)(int);
};

// Runs `work` with Ctrl-C as its cancel flag and `progress` finished afterwards. Returns false
// (after printing "pupilxt: interrupted; <what_survives>" when `announce`) when it was interrupted.
bool run_interruptible(Progress& progress, const std::function<void(const std::atomic<bool>* cancel)>& work,
                       const std::string& what_survives, bool announce = true);

}  // namespace pupilxt::cli
