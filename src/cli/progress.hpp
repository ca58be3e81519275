#pragma once
// Progress on stderr (only on a terminal) and Ctrl-C as a cancel flag, for every long command.
#include <atomic>
#include <chrono>
#include <csignal>
#include <functional>
#include <optional>
#include <string>

#include "pupilxt/cluster.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::cli {

class Progress {
 public:
  explicit Progress(bool enabled);
  // One line redrawn in place: "[====   ] stage done/total unit rate time-left", or without a
  // known total (total <= 0: the search's nodes) "stage: done unit, rate unit/s, time".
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

// The tail of every verb that computes (search, check, simulate, evaluate, rank, assign), said
// once: progress on stderr (a terminal, the root, no --quiet), `work` run with the verb's Control
// (that progress, Ctrl-C / SIGTERM as its cancel flag, the processes and the checkpoint), then on
// the root alone `finish` stages every output into one batch, committed all or none, and returns
// the brief report, printed unless quiet (or always, report_when_quiet: search's table). The exit
// status: 0, or kInterrupted (after "pupilxt: interrupted; <what_survives>" on the root) when the
// run was stopped.
struct VerbTail {
  const cluster::Communicator& processes;
  bool quiet = false;
  std::string checkpoint_path;   // "" = none
  std::string checkpoint_files;  // what the path is followed by in the files it names (".c*": one per condition)
  // "" = said from the checkpoint: "nothing written", or "finished bins are in <path><files>".
  std::string what_survives;
  const char* progress_unit = "realisations";
  bool report_when_quiet = false;   // --quiet silences the progress only
};
int run_verb(const VerbTail& tail, const std::function<void(const Control& control)>& work,
             const std::function<std::string(OutputBatch& outputs)>& finish);

// run_verb for a verb whose one output is its result's JSON (search, check, rank): `result` is
// run(options, control), its to_json() staged to json_path (when given), its brief report printed.
template <class Options, class Result>
int run_verb_to_json(const VerbTail& tail, const Options& options, const std::string& json_path,
                     std::optional<Result>& result) {
  return run_verb(tail, [&](const Control& control) { result.emplace(run(options, control)); },
                  [&](OutputBatch& outputs) {
                    if (!json_path.empty()) outputs.stage_json(json_path, result->to_json());
                    return result->brief_report();
                  });
}

}  // namespace pupilxt::cli
