#pragma once
// The layout model: n beams side by side on a line, at positions that are exact integer
// multiples of a grid step (in beam diameters). Everything downstream (search, simulation,
// ranking) speaks in terms of a Layout: its baselines, length, spacings and MTF-term gaps.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pupilxt {

// An exact positive rational number of beam diameters, e.g. a grid step of 0.5 = 1/2.
// Parsed from decimal text ("0.5", "1.25", "2") so that no floating-point comparison is needed.
struct Rational {
  std::int64_t numerator = 0;
  std::int64_t denominator = 1;  // > 0, fraction in lowest terms

  static Rational parse(const std::string& text, const std::string& field);  // throws InputError
  static Rational from_double(double value, const std::string& field);     // via shortest decimal
  double to_double() const { return static_cast<double>(numerator) / static_cast<double>(denominator); }
  std::string to_string() const;  // shortest decimal when it terminates, else "p/q"
  bool operator==(const Rational&) const = default;
};

// The largest |position|, limit or grid step accepted, in beam diameters (a real combiner spans
// tens to hundreds): within it every mark, difference and pixel position fits its integer type.
inline constexpr std::int64_t kMaxBeamDiameters = 1'000'000;
// The most beams a layout may have. Real image-plane combiners have 2 to ~10 beams and the search
// stops at 24; 256 beams (32,640 baselines) still checks in well under a second, while the
// pairwise checks grow as n^2 (5000 beams: 12.5 million baselines, minutes and gigabytes).
inline constexpr int kMaxLayoutBeams = 256;

// How many whole grid steps `value` is; throws InputError(field) when it is not a multiple, or
// when the value (or InputError("grid") when the step) is beyond kMaxBeamDiameters.
std::int64_t steps_of(const Rational& value, const Rational& grid_step, const std::string& field);
// A grid step typed by the user ("1", "0.5"): InputError(field) unless an exact decimal > 0.
Rational parse_grid_step(const std::string& text, const std::string& field);
// A limit typed by the user (spacing, baseline, gap) in whole grid steps; "" is one step.
// InputError(field) when it is off the grid or below one step.
std::int64_t limit_in_steps(const std::string& text, const Rational& grid_step, const std::string& field);
// `steps` grid steps in beam diameters as exact decimal text, e.g. 3 steps of 0.5 -> "1.5".
std::string steps_text(std::int64_t steps, const Rational& grid_step);

// One baseline: the pair of beams (i < j, 0-based, in position order) and its separation.
struct Baseline {
  int beam_i = 0;
  int beam_j = 0;
  std::int64_t separation_in_steps = 0;
};

// A repeated separation: two beam pairs whose baselines land on the same MTF term.
struct Redundancy {
  Baseline first;
  Baseline second;
};

class Layout {
 public:
  // Marks in grid steps, sorted, strictly increasing, first mark 0 (validated; InputError "layout").
  Layout(std::vector<std::int64_t> marks_in_steps, Rational grid_step_in_beam_diameters);

  // Positions in beam diameters as decimal text, e.g. "0,3,9,11,16" or "0,1.5,4"; the layout is
  // shifted so that the first beam sits at 0. Throws InputError(field).
  static Layout parse(const std::string& comma_list, const Rational& grid_step, const std::string& field);

  int beam_count() const { return static_cast<int>(marks_.size()); }
  const std::vector<std::int64_t>& marks_in_steps() const { return marks_; }
  const Rational& grid_step() const { return grid_step_; }
  std::vector<double> positions_in_beam_diameters() const;

  std::int64_t length_in_steps() const { return marks_.back(); }
  double length_in_beam_diameters() const { return to_beam_diameters(length_in_steps()); }
  double to_beam_diameters(std::int64_t steps) const;

  // All n(n-1)/2 baselines, sorted by separation (ties by beam pair).
  std::vector<Baseline> baselines() const;
  std::int64_t min_spacing_in_steps() const;   // smallest adjacent-beam spacing
  std::int64_t min_baseline_in_steps() const;  // shortest baseline (equals min spacing)
  // Smallest distance between any two MTF terms, the DC term at 0 included (0 when redundant).
  std::int64_t min_gap_in_steps() const;
  std::optional<Redundancy> first_redundancy() const;
  bool is_non_redundant() const { return !first_redundancy().has_value(); }

  // The mirror image (x -> L - x); a layout and its mirror give the same MTF.
  Layout mirrored() const;
  // Canonical representative of {layout, mirror}: the lexicographically smaller marks.
  Layout canonical() const;

  bool operator==(const Layout& other) const = default;

 private:
  std::vector<std::int64_t> marks_;
  Rational grid_step_;
};

// Minimum distances a layout must respect, in grid steps (see `pupilxt check`).
struct LayoutLimits {
  std::int64_t min_spacing_in_steps = 1;   // adjacent beams (>= stop diameter beta)
  std::int64_t min_baseline_in_steps = 1;  // shortest baseline (clears the DC term)
  std::int64_t gap_in_steps = 1;           // between any two MTF terms, DC at 0 included
};

// The limits in beam diameters, as every JSON query echoes them: {"grid", "min_spacing",
// "min_baseline", "gap"}.
nlohmann::json to_json(const LayoutLimits& limits_in_steps, const Rational& grid_step);

// One readable sentence per violated limit (empty when the layout satisfies them all);
// a repeated baseline names both beam pairs.
std::vector<std::string> limit_violations(const Layout& layout, const LayoutLimits& limits);
std::string describe(const Redundancy& redundancy, const Layout& layout);

// JSON: {"positions": [...beam diameters], "grid": 1, "length": L, "baselines": [{"beams":[i,j],
// "separation": s}, ...], "min_spacing": s, "min_gap": g, "non_redundant": true}
nlohmann::json to_json(const Layout& layout);
// Accepts {"positions": [...], optional "grid"/"units"} (a catalogue file or a layout object).
Layout layout_from_json(const nlohmann::json& document, const Rational& default_grid_step, const std::string& field);

}  // namespace pupilxt
