// Tests of the layout search: known optimal Golomb rulers (OEIS A003022 lengths, A036501 counts),
// a brute-force cross-check on random constraint sets, and the rules (mirror, DC gap, grid,
// threads, limit, bad input). Cases named "[long]" are opt-in (see CMakeLists.txt).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include <doctest/doctest.h>

#include "pupilxt/io.hpp"
#include "pupilxt/search.hpp"
#include "search/ruler_engine.hpp"

using pupilxt::Rational;
using pupilxt::SearchOptions;
using Marks = std::vector<std::int64_t>;

namespace {

// A003022 (optimal lengths) and A036501 (optimal rulers up to mirror) for n = 2..14.
constexpr std::int64_t kOptimalLength[] = {1, 3, 6, 11, 17, 25, 34, 44, 55, 72, 85, 106, 127};
constexpr std::size_t kOptimalCount[] = {1, 1, 1, 2, 4, 5, 1, 1, 1, 2, 1, 1, 1};

Rational decimal(const char* text) { return Rational::parse(text, "test"); }

SearchOptions plain(int beams, int threads = 2) {
  SearchOptions options;
  options.beams = beams;
  options.threads = threads;
  return options;
}

void check_known_optimum(int beams) {
  CAPTURE(beams);
  const auto summary = pupilxt::search_layouts(plain(beams));
  CHECK(summary.optimal_length_in_steps == kOptimalLength[beams - 2]);
  CHECK(summary.proven);
  CHECK(summary.layouts.size() == kOptimalCount[beams - 2]);
  for (const auto& layout : summary.layouts) {
    CHECK(layout.is_non_redundant());
    CHECK(layout.beam_count() == beams);
  }
}

// ---- The brute-force reference: every subset of grid points, checked by the definition. ----

struct StepConstraints {
  std::int64_t spacing = 1, baseline = 1, gap = 1;  // grid steps
};

bool satisfies(const Marks& marks, const StepConstraints& c) {
  std::vector<std::int64_t> terms{0};  // the MTF terms: the DC term and every baseline
  for (std::size_t i = 0; i < marks.size(); ++i)
    for (std::size_t j = i + 1; j < marks.size(); ++j) terms.push_back(marks[j] - marks[i]);
  for (std::size_t i = 1; i < marks.size(); ++i)
    if (marks[i] - marks[i - 1] < c.spacing) return false;
  for (std::size_t t = 1; t < terms.size(); ++t)
    if (terms[t] < c.baseline) return false;
  std::sort(terms.begin(), terms.end());
  for (std::size_t t = 1; t < terms.size(); ++t)
    if (terms[t] - terms[t - 1] < c.gap) return false;
  return true;
}

Marks mirror_of(const Marks& marks) {
  Marks mirrored;
  for (auto it = marks.rbegin(); it != marks.rend(); ++it) mirrored.push_back(marks.back() - *it);
  return mirrored;
}

// Every interior choice for rulers of exactly `length` steps; keeps the smaller of each mirror pair.
void brute_force_length(int beams, std::int64_t length, const StepConstraints& c, std::set<Marks>& found) {
  Marks marks{0};
  auto extend = [&](auto& self, std::int64_t from) -> void {
    if (static_cast<int>(marks.size()) == beams - 1) {
      marks.push_back(length);
      if (satisfies(marks, c)) found.insert(std::min(marks, mirror_of(marks)));
      marks.pop_back();
      return;
    }
    for (std::int64_t p = from; p < length; ++p) {
      marks.push_back(p);
      self(self, p + 1);
      marks.pop_back();
    }
  };
  extend(extend, 1);
}

// All rulers from the optimum to optimum + slack steps, shortest first (lexicographic within).
std::vector<Marks> brute_force(int beams, const StepConstraints& c, std::int64_t slack) {
  std::vector<Marks> all;
  std::int64_t optimum = -1;
  for (std::int64_t length = 1; optimum < 0 || length <= optimum + slack; ++length) {
    std::set<Marks> found;
    brute_force_length(beams, length, c, found);
    if (!found.empty() && optimum < 0) optimum = length;
    all.insert(all.end(), found.begin(), found.end());
  }
  return all;
}

std::vector<Marks> marks_of(const pupilxt::SearchResult& summary) {
  std::vector<Marks> all;
  for (const auto& layout : summary.layouts) all.push_back(layout.marks_in_steps());
  return all;
}

Rational times(std::int64_t steps, const Rational& grid) { return {steps * grid.numerator, grid.denominator}; }

}  // namespace

TEST_CASE("search: optimal Golomb rulers for 2..12 beams, lengths and counts up to mirror") {
  for (int beams = 2; beams <= 12; ++beams) check_known_optimum(beams);
}

TEST_CASE("search: optimal Golomb ruler for 13 beams [long]") { check_known_optimum(13); }

TEST_CASE("search: optimal Golomb ruler for 14 beams [long]") { check_known_optimum(14); }

TEST_CASE("search: agrees with brute force on random constraint sets") {
  std::mt19937 random(20261214);  // fixed: the same cases every run
  int compared = 0, six_beams_with_gap = 0, half_grid = 0, with_baseline = 0;
  while (compared < 300) {
    const Rational grid = random() % 2 ? Rational{1, 1} : Rational{1, 2};
    const std::int64_t per_unit = grid.denominator;  // steps per beam diameter
    const int beams = 2 + static_cast<int>(random() % 5);
    // Constraints of 1..3 beam diameters (or grid steps), expressed in steps.
    auto pick = [&]() -> std::int64_t {
      return random() % 2 ? 1 + static_cast<std::int64_t>(random() % 3)
                          : per_unit * (1 + static_cast<std::int64_t>(random() % 3));
    };
    StepConstraints c{pick(), random() % 3 ? 1 : pick(), pick()};
    const std::int64_t slack = random() % 4;
    // Keep the brute force fast: its work grows like length^(beams - 2).
    const double scale = static_cast<double>(std::max({c.spacing, c.baseline, c.gap}));
    if (std::pow(scale * (beams * beams) / 2.0, beams - 2) > 8e6) continue;
    const auto expected = brute_force(beams, c, slack);

    SearchOptions options = plain(beams, 1 + compared % 2);
    options.grid_step = grid;
    options.min_spacing = times(c.spacing, grid);
    options.min_baseline = times(c.baseline, grid);
    options.gap = times(c.gap, grid);
    const bool by_max_length = random() % 2;
    if (by_max_length)
      options.max_length = times(expected.back().back(), grid);
    else
      options.slack = times(slack, grid);
    CAPTURE(beams);
    CAPTURE(grid.to_string());
    CAPTURE(c.spacing);
    CAPTURE(c.baseline);
    CAPTURE(c.gap);
    CAPTURE(slack);
    CAPTURE(by_max_length);
    const auto summary = pupilxt::search_layouts(options);
    CHECK(summary.optimal_length_in_steps == expected.front().back());
    CHECK(marks_of(summary) == expected);
    ++compared;
    six_beams_with_gap += beams == 6 && c.gap > 1;
    half_grid += grid.denominator == 2;
    with_baseline += c.baseline > c.spacing && c.baseline > c.gap;
  }
  // The random draw must really reach the interesting corners.
  CHECK(six_beams_with_gap >= 10);
  CHECK(half_grid >= 100);
  CHECK(with_baseline >= 15);
}

TEST_CASE("search: one layout per mirror pair, in canonical form") {
  SearchOptions options = plain(7);
  options.slack = decimal("3");
  const auto summary = pupilxt::search_layouts(options);
  REQUIRE(summary.layouts.size() > 10);
  std::set<Marks> seen;
  for (const auto& layout : summary.layouts) {
    CHECK(layout == layout.canonical());
    CHECK(seen.insert(layout.marks_in_steps()).second);
  }
  for (const auto& layout : summary.layouts)  // a mirror listed too would be a duplicate design
    CHECK(seen.count(layout.mirrored().marks_in_steps()) == (layout.mirrored() == layout ? 1U : 0U));
  // 0,1,4,10,18,23,25 and its mirror 0,2,7,15,21,24,25 are one optimal 7-beam design.
  const Marks canonical{0, 1, 4, 10, 18, 23, 25};
  CHECK(seen.count(canonical) == 1);
  CHECK(seen.count(mirror_of(canonical)) == 0);
}

TEST_CASE("search: the engine itself visits each mirror pair about once (the midpoint rule)") {
  // Without the rule every asymmetric ruler would come twice; only middle-at-L/2 ties may repeat.
  pupilxt::search_detail::SearchCounters counters;
  for (int beams = 5; beams <= 9; ++beams) {
    pupilxt::search_detail::RulerProblem problem{beams, 1, 1};
    pupilxt::search_detail::SpanBounds bounds(beams, 0);  // weak but valid bounds
    const auto raw = pupilxt::search_detail::enumerate_lengths(problem, kOptimalLength[beams - 2], 1, bounds, 1,
                                                               counters, {}, pupilxt::cluster::Communicator::single_process());
    CAPTURE(beams);
    CHECK(raw.rulers.size() == kOptimalCount[beams - 2]);
  }
}

TEST_CASE("search: the gap counts the DC term, so every baseline is at least one gap long") {
  // Two beams with gap 3: the single baseline must clear the DC term at 0 by 3.
  SearchOptions two = plain(2);
  two.gap = decimal("3");
  CHECK(pupilxt::search_layouts(two).optimal_length_in_steps == 3);
  // Three beams with gap 2: terms {0, a, b, a+b} pairwise >= 2 apart, so {2, 4, 6}: 0,2,6 only.
  SearchOptions three = plain(3);
  three.gap = decimal("2");
  const auto summary = pupilxt::search_layouts(three);
  REQUIRE(summary.layouts.size() == 1);
  CHECK(summary.layouts[0].marks_in_steps() == Marks{0, 2, 6});
  // 0,1,3,... style layouts whose shortest baseline is 1 < gap never appear.
  three.slack = decimal("4");
  for (const auto& layout : pupilxt::search_layouts(three).layouts) CHECK(layout.min_gap_in_steps() >= 2);
}

TEST_CASE("search: exact grid arithmetic (0.5 and 0.1 steps)") {
  // Half-diameter grid with all limits one step: the plain rulers at half scale, 5.5 for 5 beams.
  SearchOptions half = plain(5);
  half.grid_step = decimal("0.5");
  const auto fine = pupilxt::search_layouts(half);
  CHECK(fine.optimal_length_in_steps == 11);
  CHECK(fine.optimal_length_in_beam_diameters() == doctest::Approx(5.5));
  // 0.1 * 3 is not 0.3 in floating point; the search must still see exactly 3 steps.
  SearchOptions tenth = plain(5);
  tenth.grid_step = decimal("0.1");
  tenth.min_spacing = decimal("0.3");
  SearchOptions unit = plain(5);
  unit.min_spacing = decimal("3");
  CHECK(marks_of(pupilxt::search_layouts(tenth)) == marks_of(pupilxt::search_layouts(unit)));
  // Spacing 1 and gap 1 on a 0.5 grid are two steps each; 1.5 would be three.
  SearchOptions two_steps = plain(6);
  two_steps.grid_step = decimal("0.5");
  two_steps.min_spacing = decimal("1.5");
  two_steps.gap = decimal("1");
  const auto summary = pupilxt::search_layouts(two_steps);
  CHECK(marks_of(summary) == brute_force(6, {3, 1, 2}, 0));
  CHECK_THROWS_AS(([&] {
                    SearchOptions off_grid = plain(4);
                    off_grid.grid_step = decimal("0.5");
                    off_grid.gap = decimal("0.75");
                    off_grid.validate();
                  }()),
                  pupilxt::InputError);
}

TEST_CASE("search: the same layouts and node count for 1 and 2 threads") {
  // Big enough (> 200k nodes per length) that the parallel subtree split really runs.
  for (const char* gap : {"1", "2"}) {
    SearchOptions options = plain(gap[0] == '1' ? 11 : 10, 1);
    options.gap = decimal(gap);
    options.slack = decimal("1");
    const auto one = pupilxt::search_layouts(options);
    options.threads = 2;
    const auto two = pupilxt::search_layouts(options);
    CAPTURE(gap);
    CHECK(marks_of(one) == marks_of(two));
    CHECK(one.nodes == two.nodes);
    CHECK(one.threads == 1);
    CHECK(two.threads == 2);
  }
}

TEST_CASE("search: --limit keeps the shortest layouts and says it cut the list") {
  SearchOptions options = plain(6);
  options.slack = decimal("2");
  const auto all = pupilxt::search_layouts(options);
  REQUIRE(all.layouts.size() > 5);
  CHECK_FALSE(all.truncated_by_limit);
  options.limit = 5;
  const auto some = pupilxt::search_layouts(options);
  CHECK(some.truncated_by_limit);
  auto first_five = marks_of(all);
  first_five.resize(5);
  CHECK(marks_of(some) == first_five);
  // A limit the full list fits in cuts nothing.
  options.limit = static_cast<std::int64_t>(all.layouts.size());
  CHECK_FALSE(pupilxt::search_layouts(options).truncated_by_limit);
}

TEST_CASE("search: --max-length lists every length up to it, and a too short one is an input error") {
  SearchOptions options = plain(5);
  options.max_length = decimal("12");
  const auto summary = pupilxt::search_layouts(options);
  CHECK(summary.optimal_length_in_steps == 11);
  CHECK(marks_of(summary) == brute_force(5, {}, 1));
  options.max_length = decimal("10");  // passes the cheap bound (10), fails the search
  CHECK_THROWS_AS(pupilxt::search_layouts(options), pupilxt::InputError);
  options.max_length = decimal("9");  // below the counting bound: rejected before searching
  CHECK_THROWS_AS(options.validate(), pupilxt::InputError);
}

TEST_CASE("search: a listing beyond the memory limit is refused at once, naming max_length (issue #21)") {
  // 4 beams up to 300 steps: about a million layouts, GBs of JSON. A 20 MiB limit holds ~2,300.
  SearchOptions options = plain(4);
  options.max_length = decimal("300");
  options.memory_limit_gib = 20.0 / 1024;
  const auto t0 = std::chrono::steady_clock::now();
  std::string message;
  try {
    (void)pupilxt::search_layouts(options);
  } catch (const pupilxt::ResourceError& e) {
    message = e.what();
  }
  CHECK(message.starts_with("max_length: lists more than "));  // the key: each front end spells it
  CHECK(message.find("--memory-limit") != std::string::npos);
  CHECK(message.find('\n') == std::string::npos);
  // Refused from the first windows, not after listing everything (which takes minutes).
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 20);
  for (const int threads : {1, 2}) {  // the refusal does not depend on the thread count
    options.threads = threads;
    CHECK_THROWS_AS(pupilxt::search_layouts(options), pupilxt::ResourceError);
  }
  // A listing that fits is untouched by the limit; --slack names itself.
  options.max_length = decimal("20");
  CHECK(marks_of(pupilxt::search_layouts(options)) == brute_force(4, {}, 14));  // the optimum 6 + 14
  options.max_length.reset();
  options.slack = decimal("300");
  CHECK_THROWS_WITH_AS(pupilxt::search_layouts(options), doctest::Contains("slack: lists more than"),
                       pupilxt::ResourceError);
  options.memory_limit_gib = -1;
  CHECK_THROWS_AS(options.validate(), pupilxt::InputError);
}

TEST_CASE("search: bad options name the option") {
  auto field_of = [](const SearchOptions& options) {
    try {
      options.validate();
    } catch (const pupilxt::InputError& error) {
      return error.field();
    }
    return std::string("(accepted)");
  };
  SearchOptions options = plain(1);
  CHECK(field_of(options) == "beams");
  options = plain(pupilxt::kMaxSearchBeams + 1);
  CHECK(field_of(options) == "beams");
  options = plain(5);
  options.grid_step = Rational{0, 1};
  CHECK(field_of(options) == "grid");
  options = plain(5);
  options.min_spacing = decimal("1.5");
  CHECK(field_of(options) == "min_spacing");
  options = plain(5);
  options.max_length = decimal("20");
  options.slack = decimal("1");
  CHECK(field_of(options) == "slack");
  options = plain(5);
  options.limit = 0;
  CHECK(field_of(options) == "limit");
  // An unbounded search that would run for hours is refused; --max-length lifts the refusal.
  options = plain(16);
  CHECK(field_of(options) == "beams");
  options.max_length = decimal("200");
  CHECK(field_of(options) == "(accepted)");
  options = plain(14);
  options.gap = decimal("8");
  CHECK(field_of(options) == "beams");
  CHECK(field_of(plain(14)) == "(accepted)");
}

TEST_CASE("search: the optimal length for check, and progress reports") {
  CHECK(pupilxt::optimal_length_in_steps(plain(6)) == 17);
  CHECK(pupilxt::optimal_length_in_steps(4, pupilxt::LayoutLimits{1, 1, 2}) == 12);
  CHECK(pupilxt::optimal_length_in_steps(4, pupilxt::LayoutLimits{3, 1, 1}) == 12);  // 0,3,7,12
  CHECK(pupilxt::optimal_length_in_steps(4, pupilxt::LayoutLimits{3, 3, 3}) == 18);  // 3x OGR-4 (MATISSE)
  SearchOptions options = plain(10);
  options.progress_interval_seconds = 0;
  int reports = 0;
  std::int64_t last_bound = 0;
  options.progress = [&](const pupilxt::SearchProgress& progress) {
    ++reports;
    last_bound = progress.length_bound_in_steps;
  };
  pupilxt::search_layouts(options);
  CHECK(reports > 0);
  // The last report names the start of the window of lengths that holds the optimum 55.
  CHECK(last_bound <= 55);
  CHECK(last_bound > 55 - 64);
}

TEST_CASE("search: the start bound R(n-1) + spacing + gap holds, and is tight for 3 beams") {
  // Against the brute force: never above the true optimum (a wrong bound would skip it), and equal
  // to it for 3 beams (so a bound one step stronger would fail here).
  using pupilxt::search_detail::length_bound_from_smaller;
  using pupilxt::search_detail::RulerProblem;
  int tight = 0;
  for (std::int64_t gap = 1; gap <= 3; ++gap)
    for (std::int64_t spacing = gap; spacing <= gap + 2; ++spacing) {
      const StepConstraints c{spacing, 1, gap};
      std::int64_t smaller = brute_force(2, c, 0).front().back();
      for (int beams = 3; beams <= 5; ++beams) {
        const std::int64_t optimum = brute_force(beams, c, 0).front().back();
        RulerProblem problem;
        problem.marks = beams;
        problem.min_spacing = spacing;
        problem.gap = gap;
        CAPTURE(gap);
        CAPTURE(spacing);
        CAPTURE(beams);
        const std::int64_t bound = length_bound_from_smaller(problem, smaller);
        CHECK(bound <= optimum);
        if (beams == 3) CHECK(bound == optimum);
        tight += bound == optimum;
        smaller = optimum;
      }
    }
  CHECK(tight >= 9);
}

TEST_CASE("search: wide gaps (a gap neighbourhood wider than one word) agree with brute force") {
  for (const std::int64_t gap : {std::int64_t{20}, std::int64_t{33}}) {
    const StepConstraints c{gap, 1, gap};
    const auto expected = brute_force(4, c, 2);
    SearchOptions options = plain(4, 1);
    options.gap = Rational{gap, 1};
    options.slack = Rational{2, 1};
    CAPTURE(gap);
    const auto summary = pupilxt::search_layouts(options);
    CHECK(summary.optimal_length_in_steps == expected.front().back());
    CHECK(marks_of(summary) == expected);
  }
}

TEST_CASE("search: one tree for a window of lengths finds exactly each length's rulers (brute force)") {
  // Windows whose lengths cross the 64-bit words of the bitmaps (64, 128, up to the 511 limit),
  // full 64-length masks, gaps of one and more steps, spacing above the gap; 1 and 2 threads.
  struct Window {
    int marks;
    std::int64_t spacing, gap, first;
    int count;
  };
  const Window windows[] = {{4, 25, 25, 120, 64}, {5, 12, 12, 126, 8}, {5, 5, 2, 40, 30},
                            {6, 1, 1, 14, 9},     {3, 80, 80, 448, 64}, {4, 1, 1, 1, 64}};
  for (const auto& w : windows) {
    CAPTURE(w.marks);
    CAPTURE(w.gap);
    CAPTURE(w.first);
    std::set<Marks> expected;
    for (std::int64_t length = w.first; length < w.first + w.count; ++length)
      brute_force_length(w.marks, length, {w.spacing, 1, w.gap}, expected);
    const pupilxt::search_detail::RulerProblem problem{w.marks, w.spacing, w.gap};
    const pupilxt::search_detail::SpanBounds weak(w.marks, 0);  // valid for any problem
    for (const int threads : {1, 2}) {
      pupilxt::search_detail::SearchCounters counters;
      const auto found = pupilxt::search_detail::enumerate_lengths(problem, w.first, w.count, weak, threads,
                                                                   counters, {}, pupilxt::cluster::Communicator::single_process());
      std::set<Marks> canonical;
      for (const auto& ruler : found.rulers) canonical.insert(std::min(ruler, mirror_of(ruler)));
      CHECK(canonical == expected);
      CHECK(found.nodes == counters.nodes.load());
    }
  }
}

TEST_CASE("a search stops on its cancel flag with Interrupted, from the first window or mid-way") {
  std::atomic<bool> cancel{true};
  pupilxt::SearchOptions options;
  options.beams = 10;
  options.cancel = &cancel;
  CHECK_THROWS_AS(pupilxt::search_layouts(options), pupilxt::Interrupted);
  // Raised while the threads work through a window: the search still ends with Interrupted.
  cancel = false;
  options.beams = 14;  // about 6 s on two cores uncancelled
  options.threads = 2;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    cancel = true;
  });
  CHECK_THROWS_AS(pupilxt::search_layouts(options), pupilxt::Interrupted);
  stopper.join();
}
