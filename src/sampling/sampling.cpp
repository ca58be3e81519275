// Sampling: its field table, the thread count, JSON in and out (the keys are the field names).
#include "pupilxt/sampling.hpp"

#include <algorithm>
#include <fstream>

#include <unistd.h>

#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {

// Every field of a Sampling, once: the JSON keys are the member names.
constexpr Field<Sampling> kSamplingFields[] = {
    {"pupil_px", &Sampling::pupil_px, {.lo = 8, .hi = 1024, .unit = "px"}, "d, pixels across a beam"},
    {"propagation_grid", &Sampling::propagation_grid,
     {.lo = 16, .hi = 2e9, .unit = "px", .special = 0, .special_text = "automatic: 16x the no-wrap bound, >= 8192"},
     "G, the periodic grid of the propagation kernels"},
    {"image_grid", &Sampling::image_grid, {.lo = 64, .hi = 1e6, .unit = "px", .special = 0, .special_text = "5000 + L d"},
     "N, image sampling 1/N cycles per pupil px"},
    {"realisations", &Sampling::realisations, {.lo = 1, .hi = 1e9}, "atmospheric realisations per condition"},
    {"bins", &Sampling::bins, {.lo = 1, .hi = 100000}, "bins of realisations for the standard errors; divides realisations"},
    {"seed", {}, {}, "the random stream: realisation r of a seed is the same everywhere",
     R"({"type": "integer", "minimum": 0, "maximum": 18446744073709551615, "default": 1})"},
    {"threads", &Sampling::threads, kThreadsRange,
     "threads; never changes a result bit"},
    {"memory_limit_gib", &Sampling::memory_limit_gib, kMemoryLimitRange, "memory the run may use", "", false,
     "--memory-limit"},
    {"time_limit_hours", &Sampling::time_limit_hours,
     {.lo = 0, .hi = 1e6, .lo_open = true, .unit = "h", .special = 0, .special_text = "no limit"},
     "wall-clock hours a simulation run may take, estimated from a timed trial realisation", "", false, "--time-limit"},
    {"force", &Sampling::force, {}, "run even beyond the memory and time limits"},
};

}  // namespace

Table<Sampling> Sampling::field_table() { return kSamplingFields; }

void Sampling::validate(const std::string& prefix) const {
  fields::check(field_table(), *this, prefix);
  if (realisations % bins != 0)
    throw InputError(prefix + "bins", "does not divide realisations (" + std::to_string(realisations) + ")",
                     "a divisor of realisations");
}

int Sampling::thread_count() const { return threads_used(threads); }

nlohmann::json Sampling::to_json() const {
  nlohmann::json j = fields::write(field_table(), *this);
  j["seed"] = seed;
  return j;
}

nlohmann::json Sampling::numbers_key() const {
  nlohmann::json j = to_json();
  j.erase("threads");
  j.erase("memory_limit_gib");
  j.erase("time_limit_hours");
  j.erase("force");
  return j;
}

std::string Sampling::json_keys() { return fields::keys(field_table()); }

bool Sampling::set_from_json(const std::string& key, const nlohmann::json& v, const std::string& field) {
  const Field<Sampling>* f = fields::find(field_table(), key);
  if (!f) return false;
  if (fields::read(*f, *this, v, field)) return true;
  // "seed": any 64-bit unsigned integer.
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
    throw InputError(field, "must be a non-negative integer", "[0, 2^64)");
  seed = v.get<std::uint64_t>();
  return true;
}

double memory_limit_bytes(double memory_limit_gib) {
  if (memory_limit_gib > 0) return memory_limit_gib * 1073741824.0;
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  double kib;
  while (in >> key >> kib >> unit)
    if (key == "MemAvailable:") return 0.9 * kib * 1024.0;
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);  // no /proc: all of it
  return 0.9 * static_cast<double>(pages) * static_cast<double>(size);
}

}  // namespace pupilxt
