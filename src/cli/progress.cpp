#include "cli/progress.hpp"

#include <cstdio>
#include <iostream>

#include <unistd.h>

#include "cli/commands.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::cli {

namespace {
std::atomic<bool> g_interrupted{false};

extern "C" void on_interrupt(int signal) {
  g_interrupted.store(true);
  std::signal(signal, SIG_DFL);
}
}  // namespace

Progress::Progress(bool enabled) : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}

void Progress::update(const std::string& stage, long done, long total, const char* unit) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (stage != stage_) {
    if (shown_) std::cerr << "\n";
    stage_ = stage;
    start_ = now;
    first_done_ = -1;
  } else if ((total <= 0 || done < total) && now - last_ < std::chrono::milliseconds(200)) {
    return;
  }
  last_ = now;
  if (first_done_ < 0) first_done_ = done;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? (done - first_done_) / elapsed : 0;
  const int width = 30;
  const int filled = total > 0 ? static_cast<int>(width * static_cast<double>(done) / total) : width;
  std::string bar(filled, '=');
  bar.resize(width, ' ');
  const std::string label = stage.empty() ? "" : stage + " ";
  char line[256];
  if (total <= 0)
    std::snprintf(line, sizeof line, "\r%s%s%.3g %s, %.3g %s/s, %.0f s   ", stage.c_str(), stage.empty() ? "" : ": ",
                  static_cast<double>(done), unit,
                  rate, unit, elapsed);
  else if (rate > 0 && done < total)
    std::snprintf(line, sizeof line, "\r[%s] %s%ld/%ld %s  %.0f/s  %.0f s left ", bar.c_str(), label.c_str(), done,
                  total, unit, rate, (total - done) / rate);
  else
    std::snprintf(line, sizeof line, "\r[%s] %s%ld/%ld %s              ", bar.c_str(), label.c_str(), done, total, unit);
  std::cerr << line << std::flush;
  shown_ = true;
}

void Progress::finish() {
  if (shown_) std::cerr << "\n";
  shown_ = false;
}

InterruptGuard::InterruptGuard() {
  g_interrupted = false;
  previous_ = std::signal(SIGINT, on_interrupt);
  previous_term_ = std::signal(SIGTERM, on_interrupt);
}

InterruptGuard::~InterruptGuard() {
  std::signal(SIGINT, previous_);
  std::signal(SIGTERM, previous_term_);
}

const std::atomic<bool>* InterruptGuard::flag() const { return &g_interrupted; }

namespace {

// `work` with Ctrl-C as its cancel flag and `progress` finished afterwards; false (after printing
// "pupilxt: interrupted; <what_survives>" when `announce`) when it was interrupted.
bool run_interruptible(Progress& progress, const std::function<void(const std::atomic<bool>*)>& work,
                       const std::string& what_survives, bool announce) {
  const InterruptGuard interrupt;
  try {
    work(interrupt.flag());
  } catch (const Interrupted&) {
    progress.finish();
    if (announce) std::cerr << "pupilxt: interrupted; " << what_survives << "\n";
    return false;
  } catch (...) {
    progress.finish();
    throw;
  }
  progress.finish();
  return true;
}

}  // namespace

int run_verb(const VerbTail& tail, const std::function<void(const Control& control)>& work,
             const std::function<std::string(OutputBatch& outputs)>& finish) {
  const bool root = tail.processes.is_root();
  Progress progress(root && !tail.quiet && isatty(STDERR_FILENO));
  const auto run = [&](const std::atomic<bool>* cancel) {
    Control control;
    control.progress = [&progress, &tail](const std::string& stage, long done, long total) {
      progress.update(stage, done, total, tail.progress_unit);
    };
    control.cancel = cancel;
    control.communicator = &tail.processes;
    control.checkpoint_path = tail.checkpoint_path;
    work(control);
  };
  const std::string survives = !tail.what_survives.empty() ? tail.what_survives
                               : tail.checkpoint_path.empty()
                                   ? "nothing written"
                                   : "finished bins are in " + tail.checkpoint_path + tail.checkpoint_files;
  if (!run_interruptible(progress, run, survives, root)) return kInterrupted;
  if (!root) return 0;   // the root alone writes
  OutputBatch outputs;   // all or none
  const std::string report = finish(outputs);
  outputs.commit();
  if (!tail.quiet || tail.report_when_quiet) std::cout << report;
  return 0;
}

}  // namespace pupilxt::cli
