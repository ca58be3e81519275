// search_layouts: turns beam-diameter options into an integer ruler problem, computes the span
// bounds recursively (the constrained optimum for every smaller beam count), then searches the
// lengths upward from a lower bound, a window of lengths per tree, so the shortest length with
// layouts is proven optimal.
#include "pupilxt/search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <set>
#include <sstream>

#include <omp.h>

#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/sampling.hpp"
#include "search/ruler_engine.hpp"

namespace pupilxt {

namespace {

using search_detail::kMaxLengthInSteps;
using search_detail::RulerProblem;
using search_detail::SpanBounds;

std::int64_t constraint_steps(const std::optional<Rational>& value, const Rational& grid,
                              const std::string& field) {
  if (!value) return 1;
  if (value->numerator <= 0) throw InputError(field, "must be positive", "a positive multiple of the grid step");
  return steps_of(*value, grid, field);
}

RulerProblem ruler_problem(const SearchOptions& options) {
  RulerProblem problem;
  problem.marks = options.beams;
  problem.gap = constraint_steps(options.gap, options.grid_step, "gap");
  // The shortest baseline is always an adjacent spacing, and the gap keeps every baseline >= gap
  // away from the DC term, so all three are one limit on the adjacent spacing.
  problem.min_spacing = std::max({constraint_steps(options.min_spacing, options.grid_step, "min_spacing"),
                                  constraint_steps(options.min_baseline, options.grid_step, "min_baseline"),
                                  problem.gap});
  return problem;
}

// Order-of-magnitude wall time on two 2020s cores, measured: the plain 14-beam search takes ~5 s
// and each beam multiplies it by ~10 (13: 0.6 s, 15: 115 s); a gap of G grid steps refines the
// lattice, measured ~G^(n/3.6) (12 beams: gap 2 costs 7x, gap 3 31x the plain search; 13 beams,
// gap 2: 15x).
double estimated_seconds(const RulerProblem& problem) {
  return 5.0 * std::pow(10.0, problem.marks - 14) * std::pow(static_cast<double>(problem.gap), problem.marks / 3.6);
}
constexpr double kRefusedSeconds = 3 * 3600.0;
constexpr double kExactBoundSeconds = 120.0;

// Below this many nodes (~10 ms) a window search is not worth a parallel region.
constexpr std::uint64_t kParallelNodes = 200000;

// Lengths searched in one tree. A window costs about as much as the tree of its longest length
// alone, so a wide one saves the trees of the lengths below it; but the lengths past the optimum
// are wasted, and each costs more than the one before (plain 12 beams: x1.3 per length). With a
// wider gap the lattice is finer and the trees grow more slowly per grid step, so the width grows
// with the gap. Total nodes with 3, 4, 5, 6 lengths per gap step, 1 thread, for 11..13 plain and
// 10..12 beams with gaps 2 and 3: 4 was best or within 10 % of it in 7 of the 9 (2.7x fewer nodes
// than one length at a time at 12 beams and gap 2, 4.4x at 12 and gap 3); which width wins varies
// with where the optimum falls in the window, and a width fitted to the measured growth of the
// trees did worse (1.9x more nodes than 4 at 12 beams and gap 2).
std::int64_t window_lengths(const RulerProblem& problem) {
  return std::min<std::int64_t>(search_detail::kMaxWindowLengths, 4 * problem.gap);
}

std::int64_t shortest_length(const std::vector<std::vector<std::int64_t>>& rulers) {
  std::int64_t shortest = kMaxLengthInSteps + 1;
  for (const auto& ruler : rulers) shortest = std::min(shortest, ruler.back());
  return shortest;
}

// Everything one search run shares: the problem, the thread count, counters and the reporter.
class SearchRun {
 public:
  SearchRun(const SearchOptions& options, int threads)
      : options_(options), problem_(ruler_problem(options)), threads_(threads),
        processes_(cluster::or_single(options.communicator)), start_(std::chrono::steady_clock::now()) {
    hook_.cancel = options.cancel;
    if (options.progress)
      hook_.report = [this](int marks, std::int64_t length, std::uint64_t nodes) {
        const double now = seconds();
        if (now - last_report_seconds_ < options_.progress_interval_seconds) return;
        last_report_seconds_ = now;
        options_.progress({marks, length, nodes, now});
      };
  }

  const RulerProblem& problem() const { return problem_; }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  std::uint64_t nodes() const { return counters_.nodes.load(); }
  double serial_seconds() const { return serial_seconds_; }

  // bounds[k] = least span of k marks, k = 0..marks-1: exact optima while they are affordable.
  SpanBounds span_bounds(int marks) {
    SpanBounds bounds(marks, 0);
    for (int k = 2; k < marks; ++k) {
      RulerProblem smaller = problem_;
      smaller.marks = k;
      const std::int64_t weak =
          std::max(search_detail::trivial_length_bound(smaller),
                   k > 2 ? search_detail::length_bound_from_smaller(smaller, bounds[k - 1]) : 0);
      // Exact optima where they take at most minutes; beyond, the weak bound keeps it exact but slow.
      bounds[k] = estimated_seconds(smaller) < kExactBoundSeconds ? first_length_with_rulers(smaller, bounds, weak) : weak;
    }
    return bounds;
  }

  // The shortest length >= from that has a ruler (bounds must cover problem.marks entries).
  std::int64_t first_length_with_rulers(const RulerProblem& problem, const SpanBounds& bounds,
                                        std::int64_t from) {
    SpanBounds own(bounds.begin(), bounds.begin() + problem.marks);
    for (std::int64_t length = from; length <= kMaxLengthInSteps;) {
      const std::int64_t count = window_lengths(problem);
      const auto found = lengths(problem, length, count, own).rulers;
      if (!found.empty()) return shortest_length(found);
      length += count;
    }
    throw InputError("--beams", "the layouts are longer than the search supports",
                     "layouts up to " + std::to_string(kMaxLengthInSteps) + " grid steps");
  }

  // Every ruler of length first .. first + count - 1 (clipped to the longest supported).
  // At most max_rulers of them (0: no bound): more and the result is over_budget.
  search_detail::WindowResult lengths(const RulerProblem& problem, std::int64_t first, std::int64_t count,
                                      const SpanBounds& bounds, std::uint64_t max_rulers = 0) {
    count = std::min(count, kMaxLengthInSteps - first + 1);
    counters_.max_rulers = max_rulers;
    // Small searches run on one thread: a parallel region costs more than they do, and much more
    // when another process holds a core; every MPI process runs them alike, without messages. The
    // search tree grows with the length, so the previous window's node count predicts this one.
    // Results do not depend on the thread or process count.
    std::uint64_t& previous = previous_nodes_[problem.marks];
    const bool small = previous < kParallelNodes;
    const double t0 = seconds();
    auto result = search_detail::enumerate_lengths(problem, first, static_cast<int>(count), bounds,
                                                   small ? 1 : threads_, counters_, hook_,
                                                   small ? cluster::Communicator::single_process() : processes_);
    previous = result.nodes;
    serial_seconds_ += small ? seconds() - t0 : result.serial_seconds;
    return result;
  }

 private:
  const SearchOptions& options_;
  RulerProblem problem_;
  int threads_;
  const cluster::Communicator& processes_;
  std::chrono::steady_clock::time_point start_;
  search_detail::SearchCounters counters_;
  search_detail::ProgressHook hook_;
  double last_report_seconds_ = 0;
  double serial_seconds_ = 0;  // small windows (one thread) and stub generation
  std::vector<std::uint64_t> previous_nodes_ = std::vector<std::uint64_t>(kMaxSearchBeams + 1, 0);
};

// Canonical (one per mirror pair), deduplicated, by length then marks.
std::vector<Layout> canonical_layouts(const std::vector<std::vector<std::int64_t>>& rulers,
                                      const Rational& grid) {
  std::set<std::vector<std::int64_t>> unique;
  for (const auto& ruler : rulers) unique.insert(Layout(ruler, grid).canonical().marks_in_steps());
  std::vector<Layout> layouts;
  for (const auto& marks : unique) layouts.emplace_back(marks, grid);
  return layouts;
}

}  // namespace

namespace {

// The search's parameters, once. The lengths and spacings are exact rationals (a value the grid
// holds), read by their front ends: their rows give the key, help and schema only.
constexpr Field<SearchOptions> kSearchFields[] = {
    {"beams", &SearchOptions::beams, {.lo = 2, .hi = kMaxSearchBeams}, "number of beams (marks of the ruler)"},
    {"grid", {}, {}, "grid step of the positions, beam diameters (e.g. 1 or 0.5)", R"({"type": "number", "exclusiveMinimum": 0})"},
    {"min_spacing", {}, {}, "smallest adjacent spacing, beam diameters (unset: one grid step)", R"({"type": "number", "exclusiveMinimum": 0})"},
    {"min_baseline", {}, {}, "shortest baseline, beam diameters (unset: one grid step)", R"({"type": "number", "exclusiveMinimum": 0})"},
    {"gap", {}, {}, "smallest distance between MTF terms, DC included, beam diameters (unset: one grid step)",
     R"({"type": "number", "exclusiveMinimum": 0})"},
    {"max_length", {}, {}, "list every layout up to this length, beam diameters", R"({"type": "number", "exclusiveMinimum": 0})"},
    {"slack", {}, {}, "or: every layout up to the optimal length + this, beam diameters", R"({"type": "number", "minimum": 0})"},
    {"limit", {}, {}, "at most this many layouts, shortest first", R"({"type": "integer", "minimum": 1})"},
    {"threads", &SearchOptions::threads, kThreadsRange, "threads of the search; never changes a result"},
    {"memory_limit_gib", &SearchOptions::memory_limit_gib, kMemoryLimitRange, "memory the listing may hold", "", false,
     "--memory-limit"},
};

}  // namespace

Table<SearchOptions> SearchOptions::field_table() { return kSearchFields; }

void SearchOptions::validate() const {
  fields::check(field_table(), *this, "");
  if (grid_step.numerator <= 0 || grid_step.denominator <= 0)
    throw InputError("grid", "must be positive", "a grid step > 0 beam diameters, e.g. 1 or 0.5");
  const RulerProblem problem = ruler_problem(*this);
  const std::int64_t shortest = search_detail::trivial_length_bound(problem);
  if (shortest > kMaxLengthInSteps)
    throw InputError("beams", std::to_string(beams) + " beams need more than " +
                                  std::to_string(kMaxLengthInSteps) + " grid steps",
                     "fewer beams, smaller constraints or a coarser grid");
  if (max_length && slack) throw InputError("slack", "cannot be combined with max_length", "one of them");
  if (max_length) {
    if (max_length->numerator <= 0) throw InputError("max_length", "must be positive", "a length > 0");
    const std::int64_t steps = steps_of(*max_length, grid_step, "max_length");
    if (steps < shortest)
      throw InputError("max_length", "shorter than any possible " + std::to_string(beams) + "-beam layout",
                       ">= " + steps_text(shortest, grid_step) + " beam diameters");
    if (steps > kMaxLengthInSteps)
      throw InputError("max_length", "longer than the search supports",
                       "<= " + steps_text(kMaxLengthInSteps, grid_step) + " beam diameters");
  }
  if (slack) {
    if (slack->numerator < 0) throw InputError("slack", "must not be negative", ">= 0");
    steps_of(*slack, grid_step, "slack");
  }
  if (limit && *limit < 1) throw InputError("limit", "must be at least 1", ">= 1");
  if (!max_length && (beams >= kUnboundedSearchBeamLimit || estimated_seconds(problem) > kRefusedSeconds))
    throw InputError("beams", "an exhaustive search for " + std::to_string(beams) +
                                  " beams under these constraints would run for hours; bound it with max_length",
                     "<= " + std::to_string(kUnboundedSearchBeamLimit - 1) +
                         " plain beams (fewer with wide gaps), or max_length L");
}

nlohmann::json SearchOptions::to_json() const {
  auto optional = [](const auto& value) { return value ? nlohmann::json(value->to_double()) : nlohmann::json(); };
  const LayoutLimits limits{constraint_steps(min_spacing, grid_step, "min_spacing"),
                            constraint_steps(min_baseline, grid_step, "min_baseline"),
                            constraint_steps(gap, grid_step, "gap")};
  nlohmann::json query = pupilxt::to_json(limits, grid_step);
  query["beams"] = beams;
  query["max_length"] = optional(max_length);
  query["slack"] = optional(slack);
  query["limit"] = limit ? nlohmann::json(*limit) : nlohmann::json();
  return query;
}

double SearchResult::optimal_length_in_beam_diameters() const {
  return static_cast<double>(optimal_length_in_steps) * grid_step.to_double();
}

namespace {
std::string position_list(const Layout& layout) {
  std::string text;
  for (const std::int64_t mark : layout.marks_in_steps()) {
    if (!text.empty()) text += ',';
    text += steps_text(mark, layout.grid_step());
  }
  return text;
}
}  // namespace

std::string SearchResult::brief_report() const {
  std::ostringstream out;
  std::size_t width = 9;
  for (const auto& layout : layouts) width = std::max(width, position_list(layout).size());
  out << std::left << std::setw(5) << "#" << std::setw(static_cast<int>(width) + 2) << "positions"
      << std::setw(8) << "length" << std::setw(18) << "shortest baseline" << "smallest gap\n";
  int row = 0;
  for (const auto& layout : layouts) {
    auto shown = [&](std::int64_t steps) { return steps_text(steps, layout.grid_step()); };
    out << std::setw(5) << ++row << std::setw(static_cast<int>(width) + 2) << position_list(layout)
        << std::setw(8) << shown(layout.length_in_steps()) << std::setw(18) << shown(layout.min_baseline_in_steps())
        << shown(layout.min_gap_in_steps()) << "\n";
  }
  out << "(positions, lengths and gaps in beam diameters; one layout per mirror pair)\n";
  out << beams << " beams, grid " << grid_step.to_string() << ": optimal length "
      << steps_text(optimal_length_in_steps, grid_step) << " beam diameters ("
      << optimal_length_in_steps << " steps)" << (proven ? ", proven optimal" : ", not proven") << "\n";
  out << layouts.size() << " layout" << (layouts.size() == 1 ? "" : "s") << " (one per mirror pair)"
      << (truncated_by_limit ? ", cut by --limit: more may exist" : "") << "\n";
  char timing[160];
  std::snprintf(timing, sizeof timing, "%llu nodes in %.3f s (%.3g nodes/s) on %d thread%s",
                static_cast<unsigned long long>(nodes), seconds,
                seconds > 0 ? static_cast<double>(nodes) / seconds : 0.0, threads, threads == 1 ? "" : "s");
  out << timing << (processes > 1 ? " x " + std::to_string(processes) + " processes" : "") << "\n";
  return out.str();
}

nlohmann::json SearchResult::to_json() const {
  nlohmann::json listed = nlohmann::json::array();
  for (const auto& layout : layouts) listed.push_back(pupilxt::to_json(layout));
  nlohmann::json document = document_head("search", query);
  document["optimal_length"] = optimal_length_in_beam_diameters();
  document["proven"] = proven;
  document["truncated_by_limit"] = truncated_by_limit;
  document["layouts"] = listed;
  document["stats"] = {{"nodes", nodes}, {"seconds", seconds}, {"serial_seconds", serial_seconds},
                       {"threads", threads}, {"processes", processes}};
  return document;
}

namespace {

// What the window-by-window listing found, before canonical sorting and the limit.
struct Listing {
  std::vector<std::vector<std::int64_t>> rulers;
  std::optional<std::int64_t> optimal_length;
  bool lengths_left_unsearched = false;  // the limit stopped it before the last length
};

// The layouts a listing may hold within the memory limit: each costs its ruler, its Layout, and
// in the JSON document (search's layouts, rank's all_candidates) an object per baseline. Measured
// peak RSS per listed layout of `search --json`: 7.1 KB at 4 beams, 14.2 KB at 6 (about 2.4 KB +
// 0.8 KB per baseline); rank holds 2.9 KB per candidate at 4 beams. Rounded up.
std::uint64_t layouts_within(double memory_limit_gib, int beams) {
  const double bytes_per_layout = 3000.0 + 1000.0 * beams * (beams - 1) / 2;
  return static_cast<std::uint64_t>(std::max(1.0, memory_limit_bytes(memory_limit_gib) / bytes_per_layout));
}

[[noreturn]] void refuse_listing(const SearchOptions& options, std::uint64_t most) {
  const std::string field = options.max_length ? "max_length" : options.slack ? "slack" : "beams";
  const long long mib = static_cast<long long>(memory_limit_bytes(options.memory_limit_gib) / 1048576.0);
  throw ResourceError(field, "lists more than " + std::to_string(most) + " layouts, more than fit in the memory limit (" +
                                 std::to_string(mib) + " MiB)",
                      "a shorter " + field + ", --limit N, or " + kRaiseMemoryLimit);
}

// Searches windows of lengths from `lower` up: the shortest length with rulers is the (proven)
// optimum; then on to the optimum + slack or to --max-length, stopping early once the limit is
// reached. Once the last length is known, one window takes every length up to it.
Listing list_by_length(SearchRun& run, const SearchOptions& options, const SpanBounds& bounds,
                       std::int64_t lower) {
  std::optional<std::int64_t> max_steps;
  if (options.max_length) max_steps = steps_of(*options.max_length, options.grid_step, "max_length");
  const std::int64_t slack_steps = options.slack ? steps_of(*options.slack, options.grid_step, "slack") : 0;
  Listing listing;
  // With --limit the listing stops there (with a window's rulers beyond it); without, within memory.
  const std::uint64_t most = layouts_within(options.memory_limit_gib, options.beams);
  auto last_length = [&]() -> std::optional<std::int64_t> {
    if (max_steps) return max_steps;
    if (listing.optimal_length) return *listing.optimal_length + slack_steps;
    return std::nullopt;
  };
  for (std::int64_t length = lower; length <= kMaxLengthInSteps;) {
    if (last_length() && length > *last_length()) break;
    const std::int64_t count = std::min<std::int64_t>(
        last_length() ? *last_length() - length + 1 : window_lengths(run.problem()), search_detail::kMaxWindowLengths);
    auto window = run.lengths(run.problem(), length, count, bounds, most - std::min<std::uint64_t>(most - 1, listing.rulers.size()));
    if (window.over_budget) refuse_listing(options, most);
    auto& found = window.rulers;
    length += count;
    if (!found.empty() && !listing.optimal_length) listing.optimal_length = shortest_length(found);
    for (auto& ruler : found)  // a window may reach past the optimum + slack
      if (ruler.back() <= *last_length()) listing.rulers.push_back(std::move(ruler));
    if (options.limit && static_cast<std::int64_t>(canonical_layouts(listing.rulers, options.grid_step).size()) >=
                             *options.limit) {
      listing.lengths_left_unsearched = length <= last_length().value_or(length - 1);
      break;
    }
  }
  if (!listing.optimal_length && max_steps)
    throw InputError("--max-length",
                     "no " + std::to_string(options.beams) + "-beam layout is that short (searched exhaustively)",
                     "> " + steps_text(*max_steps, options.grid_step) + " beam diameters");
  if (!listing.optimal_length)
    throw InputError("--beams", "no layout within the supported length", "fewer beams or smaller constraints");
  return listing;
}

}  // namespace

SearchResult search_layouts(const SearchOptions& options) {
  options.validate();
  const int threads = threads_used(options.threads);
  SearchRun run(options, threads);
  const RulerProblem& problem = run.problem();
  const SpanBounds bounds = run.span_bounds(problem.marks);
  const std::int64_t lower =
      std::max(search_detail::trivial_length_bound(problem),
               problem.marks > 2 ? search_detail::length_bound_from_smaller(problem, bounds[problem.marks - 1]) : 0);
  const Listing listing = list_by_length(run, options, bounds, lower);

  SearchResult result;
  result.query = options.to_json();
  result.beams = options.beams;
  result.grid_step = options.grid_step;
  result.threads = threads;
  result.processes = cluster::or_single(options.communicator).size();
  result.optimal_length_in_steps = *listing.optimal_length;
  result.proven = true;  // every length from a valid lower bound up to the optimum was exhausted
  result.layouts = canonical_layouts(listing.rulers, options.grid_step);
  std::stable_sort(result.layouts.begin(), result.layouts.end(), [](const Layout& a, const Layout& b) {
    return a.length_in_steps() < b.length_in_steps();
  });
  if (options.limit && static_cast<std::int64_t>(result.layouts.size()) >= *options.limit) {
    result.truncated_by_limit =
        static_cast<std::int64_t>(result.layouts.size()) > *options.limit || listing.lengths_left_unsearched;
    result.layouts.erase(result.layouts.begin() + *options.limit, result.layouts.end());
  }
  result.nodes = run.nodes();
  result.seconds = run.seconds();
  result.serial_seconds = run.serial_seconds();
  return result;
}

double estimated_search_seconds(const SearchOptions& options) {
  return estimated_seconds(ruler_problem(options));
}

std::int64_t optimal_length_in_steps(const SearchOptions& options) {
  SearchOptions plain = options;
  plain.max_length.reset();
  plain.slack.reset();
  plain.limit.reset();
  return search_layouts(plain).optimal_length_in_steps;
}

namespace {
// The same constraints on a grid of one step (what `check` holds).
SearchOptions options_in_steps(int beams, const LayoutLimits& limits_in_steps, int threads) {
  SearchOptions options;
  options.beams = beams;
  options.threads = threads;
  options.min_spacing = Rational{limits_in_steps.min_spacing_in_steps, 1};
  options.min_baseline = Rational{limits_in_steps.min_baseline_in_steps, 1};
  options.gap = Rational{limits_in_steps.gap_in_steps, 1};
  return options;
}
}  // namespace

double estimated_search_seconds(int beams, const LayoutLimits& limits_in_steps) {
  return estimated_search_seconds(options_in_steps(beams, limits_in_steps, 0));
}

std::int64_t optimal_length_in_steps(int beams, const LayoutLimits& limits_in_steps, int threads, const Control& control) {
  return run(options_in_steps(beams, limits_in_steps, threads), control).optimal_length_in_steps;
}

SearchResult run(const SearchOptions& options, const Control& control) {
  SearchOptions o = options;
  if (control.cancel) o.cancel = control.cancel;
  if (control.communicator) o.communicator = control.communicator;
  if (control.progress)
    o.progress = [&control](const SearchProgress& p) {
      control.progress("searching " + std::to_string(p.beams) + " beams, lengths from " +
                           std::to_string(p.length_bound_in_steps) + " steps",
                       static_cast<long>(p.nodes), 0);
    };
  return search_layouts(o);
}

namespace {

// An optional limit: unset, or the decimal text given (empty text is malformed: Rational::parse says so).
std::optional<Rational> optional_rational(const std::optional<std::string>& text, const std::string& key) {
  if (!text) return std::nullopt;
  return Rational::parse(*text, key);
}

std::int64_t steps_or_one(const std::optional<std::string>& text, const Rational& step, const std::string& key) {
  if (!text) return 1;
  if (text->empty()) (void)Rational::parse(*text, key);  // throws: "" is no limit
  return limit_in_steps(*text, step, key);
}

}  // namespace

Rational SearchLimitText::grid_step() const { return parse_grid_step(grid, "grid"); }

void SearchLimitText::apply_to(SearchOptions& options) const {
  options.grid_step = grid_step();
  options.min_spacing = optional_rational(min_spacing, "min_spacing");
  options.min_baseline = optional_rational(min_baseline, "min_baseline");
  options.gap = optional_rational(gap, "gap");
  options.max_length = optional_rational(max_length, "max_length");
  options.slack = optional_rational(slack, "slack");
}

LayoutLimits SearchLimitText::limits_in_steps() const {
  const Rational step = grid_step();
  return {steps_or_one(min_spacing, step, "min_spacing"), steps_or_one(min_baseline, step, "min_baseline"),
          steps_or_one(gap, step, "gap")};
}

}  // namespace pupilxt
