// Surface 1: layout text as typed on the command line. The input is up to three lines: a grid
// step ("0.5"; empty: 1), a comma list ("0,1.5,4") and a limit ("2"; empty: one grid step):
// parse_grid_step, Layout::parse, limit_in_steps, then resolve_layout_on_any_grid (the --layout
// rule of evaluate and rank: comma list on the coarsest grid that holds it, or a catalogue key).
#include "fuzz_common.hpp"
#include "pupilxt/catalogue.hpp"

using namespace pupilxt;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fuzz::use_checkout_catalogue();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = fuzz::text_of(data, size);
  std::string lines[3];
  std::size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t end = k == 2 ? std::string::npos : text.find('\n', start);
    lines[k] = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  fuzz::expect_input_errors_only([&] {
    const Rational grid = lines[0].empty() ? Rational{1, 1} : parse_grid_step(lines[0], "--grid");
    (void)grid.to_string();
    (void)limit_in_steps(lines[2], grid, "--gap");
    const Layout layout = Layout::parse(lines[1], grid, "--layout");
    fuzz::exercise_layout(layout);
    LayoutLimits limits;
    limits.gap_in_steps = limits.min_spacing_in_steps = limits.min_baseline_in_steps =
        limit_in_steps(lines[2], grid, "--gap");
    (void)limit_violations(layout, limits);
    (void)to_json(limits, grid);
  });
  // Only position lists: any other text is a file name, and the fuzzer must not read files.
  if (lines[1].find_first_not_of("0123456789.,+- \t") == std::string::npos)
    fuzz::expect_input_errors_only([&] {
      std::string key;
      fuzz::exercise_layout(resolve_layout_on_any_grid(lines[1], "--layout", &key));
    });
  return 0;
}
