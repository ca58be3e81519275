#include "engine/runner.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include <unistd.h>

#include <omp.h>

#include "pupilxt/io.hpp"

namespace pupilxt::engine {

namespace {

void write_checkpoint(const RunControl& c, std::size_t width, const std::vector<BinSums>& bins) {
  nlohmann::json doc;
  doc["format"] = c.checkpoint_format;
  doc["version"] = 2;
  doc["parameters"] = c.fingerprint;
  doc["width"] = width;
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t b = 0; b < bins.size(); ++b)
    if (bins[b].done) list.push_back({{"index", b}, {"realisations", bins[b].realisations}, {"sums", bins[b].sums}});
  doc["bins"] = list;
  write_text_atomically(c.checkpoint_path, doc.dump() + "\n");
}

void read_checkpoint(const RunControl& c, std::size_t width, std::vector<BinSums>& bins) {
  std::error_code ec;
  if (!std::filesystem::exists(c.checkpoint_path, ec)) return;
  const nlohmann::json doc = read_json_file(c.checkpoint_path);
  if (!doc.is_object() || doc.value("format", "") != c.checkpoint_format || doc.value("version", 0) != 2)
    throw InputError("checkpoint", "is not a checkpoint of this command", "a file written by --checkpoint");
  if (doc.at("parameters") != c.fingerprint)
    throw InputError("checkpoint", "was written for different parameters",
                     "the parameters of the run that wrote it, or a new file");
  if (doc.at("width").get<std::size_t>() != width)
    throw InputError("checkpoint", "has a different layout of sums", "a checkpoint of this pupilxt version");
  for (const auto& entry : doc.at("bins")) {
    const std::size_t b = entry.at("index").get<std::size_t>();
    if (b >= bins.size()) throw InputError("checkpoint", "names a bin that does not exist", "bins of this run");
    bins[b].realisations = entry.at("realisations").get<long>();
    bins[b].sums = entry.at("sums").get<std::vector<double>>();
    if (bins[b].sums.size() != width) throw InputError("checkpoint", "is damaged (wrong length)", "an intact checkpoint");
    bins[b].done = bins[b].resumed = true;
  }
}

}  // namespace

RunPlan RunPlan::of(const Sampling& s, bool random, std::size_t width, double scratch_bytes_per_thread) {
  RunPlan plan;
  plan.realisations = random ? s.realisations : 1;
  plan.bins = random ? s.bins : 1;
  plan.threads = s.thread_count();
  plan.width = width;
  plan.scratch_bytes_per_thread = scratch_bytes_per_thread;
  plan.memory_limit_gib = s.memory_limit_gib;
  plan.memory_field = s.propagation_grid > 0 ? "propagation_grid" : "memory";
  return plan;
}

std::vector<BinSums> run_realisations(const Engine& engine, const RunPlan& plan,
                                      const std::function<Accumulate()>& make_worker, const RunControl& control) {
  const long per_bin = plan.realisations / plan.bins;
  const long chunk = std::max<long>(1, (per_bin + 24) / 25);
  const long chunks_per_bin = (per_bin + chunk - 1) / chunk;
  const std::size_t width = plan.width;
  std::vector<BinSums> bins(plan.bins);
  if (!control.checkpoint_path.empty()) read_checkpoint(control, width, bins);
  std::vector<long> work;  // global chunk ids (bin * chunks_per_bin + c) still to do
  for (int b = 0; b < plan.bins; ++b)
    if (!bins[b].done)
      for (long c = 0; c < chunks_per_bin; ++c) work.push_back(b * chunks_per_bin + c);
  struct Pending {
    std::vector<std::vector<double>> sums;  // per chunk
    long remaining = 0;
  };
  std::vector<Pending> pending(plan.bins);
  for (int b = 0; b < plan.bins; ++b)
    if (!bins[b].done) pending[b] = {std::vector<std::vector<double>>(chunks_per_bin), chunks_per_bin};
  long done = 0;
  for (const auto& b : bins)
    if (b.done) done += b.realisations;
  std::atomic<long> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex mutex;
  const int threads = static_cast<int>(std::min<long>(plan.threads, std::max<std::size_t>(1, work.size())));
  if (control.progress) control.progress(done, plan.realisations);

  auto fail = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    if (!error) error = std::current_exception();
    failed = true;
  };
  auto finish_chunk = [&](int b, long c, std::vector<double>&& sums, long count) {
    std::lock_guard<std::mutex> lock(mutex);
    pending[b].sums[c] = std::move(sums);
    done += count;
    if (--pending[b].remaining == 0) {
      BinSums& bin = bins[b];
      bin.sums.assign(width, 0.0);
      for (const auto& s : pending[b].sums)
        for (std::size_t i = 0; i < width; ++i) bin.sums[i] += s[i];
      bin.realisations = per_bin;
      bin.done = true;
      pending[b] = Pending{};
      if (!control.checkpoint_path.empty()) write_checkpoint(control, width, bins);
    }
    if (control.progress) control.progress(done, plan.realisations);
  };

#pragma omp parallel num_threads(threads)
  {
    Accumulate accumulate;
    Engine::WorkspacePtr workspace;
    try {
      workspace = engine.make_workspace();
      accumulate = make_worker();
    } catch (...) {
      fail();
    }
    while (!failed) {
      if (control.cancel && control.cancel->load()) break;
      const long w = next.fetch_add(1);
      if (w >= static_cast<long>(work.size())) break;
      const int b = static_cast<int>(work[w] / chunks_per_bin);
      const long c = work[w] % chunks_per_bin;
      const long first = b * per_bin + c * chunk;
      const long last = std::min(first + chunk, (b + 1) * per_bin);
      try {
        std::vector<double> sums(width, 0.0);
        for (long r = first; r < last; ++r) accumulate(r, *workspace, sums.data());
        finish_chunk(b, c, std::move(sums), last - first);
      } catch (...) {
        fail();
      }
    }
  }
  if (error) std::rethrow_exception(error);
  for (const auto& b : bins)
    if (!b.done) throw Interrupted("simulation interrupted; finished bins are in the checkpoint");
  return bins;
}

namespace {
double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  double value;
  while (in >> key >> value >> unit)
    if (key == "MemAvailable:") return value * 1024.0;
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return static_cast<double>(pages) * size;
}
}  // namespace

std::unique_ptr<Engine> make_engine(const EngineConfig& config, const RunPlan& plan) {
  // Per thread: a workspace, the caller's scratch and a chunk's sums in flight (two, counting the
  // one being moved into its bin); shared: the engine and every bin's sums.
  const double sums = 8.0 * static_cast<double>(plan.width);
  const double per_thread = static_cast<double>(Engine::workspace_bytes(config)) + plan.scratch_bytes_per_thread + 2 * sums;
  const double need = static_cast<double>(Engine::shared_bytes(config)) + sums * plan.bins + per_thread * plan.threads;
  const double limit = plan.memory_limit_gib > 0 ? plan.memory_limit_gib * 1073741824.0 : 0.9 * available_memory_bytes();
  if (need > limit) {
    std::ostringstream msg;
    msg << "needs about " << need / 1073741824.0 << " GiB (grid " << config.grid << " px, " << plan.threads
        << " threads), more than the " << limit / 1073741824.0 << " GiB available";
    throw ResourceError(plan.memory_field, msg.str(), "use a smaller grid or fewer threads, or raise memory_limit_gib");
  }
  return std::make_unique<Engine>(config);
}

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
