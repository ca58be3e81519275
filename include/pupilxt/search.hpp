#pragma once
// Layout search: every optimal (shortest) or near-optimal non-redundant beam layout under
// spacing, baseline and MTF-gap constraints, i.e. constrained Golomb rulers, found by an exact
// search over the whole space (no heuristics), in parallel, with output independent of threads.
#include <cstdint>
#include <functional>
#include <optional>
#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pupilxt/cluster.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/layout.hpp"

namespace pupilxt {

// What the progress callback sees, every `progress_interval_seconds` or so.
struct SearchProgress {
  int beams = 0;                           // beams of the search now running (smaller ones first:
                                           // their optimal lengths bound the full search)
  std::int64_t length_bound_in_steps = 0;  // the shortest length not yet ruled out: the window of
                                           // lengths searched now starts there
  std::uint64_t nodes = 0;                 // marks placed so far
  double seconds = 0;
};

struct SearchOptions {
  int beams = 5;
  Rational grid_step{1, 1};                // beam diameters per grid step
  std::optional<Rational> min_spacing;     // adjacent beams, beam diameters; unset = one grid step
  std::optional<Rational> min_baseline;    // shortest baseline, beam diameters; unset = one step
  std::optional<Rational> gap;             // between MTF terms incl. DC, beam diameters; unset = one step
  std::optional<Rational> max_length;      // list every layout up to this length (beam diameters)
  std::optional<Rational> slack;           // or: every layout up to optimal + slack (beam diameters)
  std::optional<std::int64_t> limit;       // at most this many layouts (shortest first)
  int threads = 0;                         // 0 = all available cores
  // The listing's memory, as Sampling::memory_limit_gib (0 = 90 % of what is available): a
  // listing that would hold more layouts than fit is refused (ResourceError) as soon as it does.
  double memory_limit_gib = 0;
  std::function<void(const SearchProgress&)> progress;  // null = silent
  double progress_interval_seconds = 3.0;
  // When it becomes true the search stops after the subtrees in flight and throws Interrupted
  // (pupilxt/io.hpp); nothing is returned.
  const std::atomic<bool>* cancel = nullptr;
  // The processes sharing the search (mpirun): the subtrees of each large window are handed out to
  // them as they ask; the result is the same for any count. Null: this process alone.
  const cluster::Communicator* communicator = nullptr;

  // Throws InputError(key, problem, accepted range) for anything the search cannot run, including
  // a search that would obviously take hours (it then asks for max_length).
  void validate() const;
  // Every parameter once (key, member, range, help): validate's range checks, the search flags'
  // help, the docs' table (`pupilxt schema --table search`).
  static Table<SearchOptions> field_table();
  // The query echoed in the JSON document, in beam diameters: beams, grid, min_spacing,
  // min_baseline, gap (unset limits as the one grid step they mean), max_length, slack, limit
  // (null when unset). InputError when a limit is off the grid (as validate()).
  nlohmann::json to_json() const;
};

// Largest number of beams accepted; lengths are also capped at 511 grid steps.
inline constexpr int kMaxSearchBeams = 24;
// From this many beams on, an unbounded (no --max-length) search is refused as too long.
inline constexpr int kUnboundedSearchBeamLimit = 16;

struct SearchResult {
  nlohmann::json query;                      // SearchOptions::to_json() of the search that ran
  int beams = 0;
  Rational grid_step{1, 1};
  std::int64_t optimal_length_in_steps = 0;  // shortest layout under the constraints
  bool proven = false;                       // every shorter length was searched exhaustively
  std::vector<Layout> layouts;               // canonical (one per mirror pair), by length then marks
  bool truncated_by_limit = false;           // --limit cut the list (more layouts may exist)
  std::uint64_t nodes = 0;                   // marks placed, all threads, bounds included
  double seconds = 0;
  double serial_seconds = 0;                 // of which on one thread: small windows, stub generation
  int threads = 1;                           // per process
  int processes = 1;                         // MPI processes that shared the search

  double optimal_length_in_beam_diameters() const;
  // The table of layouts (positions, length, shortest baseline, smallest gap), then a few lines:
  // optimal length, proof, count, nodes, time, threads. What `pupilxt search` prints.
  std::string brief_report() const;
  // document_head("search", query) with optimal_length, proven, truncated_by_limit, layouts
  // (to_json(Layout) each) and stats {nodes, seconds, threads}; lengths in beam diameters.
  nlohmann::json to_json() const;
};

// Runs the search. Validates first; throws InputError when --max-length is shorter than any layout.
SearchResult search_layouts(const SearchOptions& options);

// The verb's front door: search_layouts with the run's Control (cancel, processes; progress as
// ("searching N beams, lengths from L steps", nodes placed, 0) every progress_interval_seconds).
SearchResult run(const SearchOptions& options, const Control& control = {});

// The layout limits as the exact decimal text a front end was given (flags, keywords), each
// unset one std::nullopt: read once here for search, rank and check. InputError names the key
// (grid, min_spacing, min_baseline, gap, max_length, slack); text given but empty is malformed.
struct SearchLimitText {
  std::string grid = "1";
  std::optional<std::string> min_spacing, min_baseline, gap, max_length, slack;

  Rational grid_step() const;                  // InputError(grid) unless a decimal > 0
  void apply_to(SearchOptions& options) const;  // grid and every given limit; the others stay unset
  LayoutLimits limits_in_steps() const;         // check's: spacing, baseline, gap (unset: one step)
};

// Order-of-magnitude wall time (seconds, two cores) of the unbounded optimal search for these
// beams and constraints; `check` can skip the optimal-length comparison when it is large.
double estimated_search_seconds(const SearchOptions& options);
// The same from limits already in grid steps (as `check` holds them).
double estimated_search_seconds(int beams, const LayoutLimits& limits_in_steps);

// The optimal length (grid steps) for options.beams beams under options' constraints; the listing
// options (max_length, slack, limit) are ignored. Used by `pupilxt check`.
std::int64_t optimal_length_in_steps(const SearchOptions& options);
// The same from limits already in grid steps (as `check` holds them); threads 0 = all cores; the
// search runs under `control` (run(SearchOptions, Control): Ctrl-C, processes, progress).
std::int64_t optimal_length_in_steps(int beams, const LayoutLimits& limits_in_steps, int threads = 0,
                                     const Control& control = {});

}  // namespace pupilxt
