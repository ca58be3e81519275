// validate_section4: the paper's section-4 figures from the full n-beam simulation at the paper's
// size. FOURIER 0,2,6 and the 5-beam 0,3,9,11,16 in the MROI worst case (alpha 3.14, beta 2,
// delta 0.446, gamma 1.29, T 1), without and with the pinhole. Per baseline: the full evaluation
// (its DC part, which the paper leaves out, and its baseline-to-baseline part, which the paper
// quotes), the single-image estimator, and the screening model from independent realisations,
// with the agreement criterion of issue 4 (15 % or 3 combined standard errors).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/sampling.hpp"

using namespace pupilxt;

namespace {

struct Case {
  std::string name;
  std::string positions;
  bool pinhole;
  // The paper's baseline-to-baseline leak per spatial frequency (0: the paper gives none there).
  std::vector<std::pair<double, double>> paper;
};

std::vector<Case> cases() {
  return {{"FOURIER 0,2,6, no pinhole", "0,2,6", false, {{2, 0.0}, {4, 0.0}, {6, 0.0}}},
          {"FOURIER 0,2,6, pinhole", "0,2,6", true, {{2, 9.8e-5}, {4, 2.0e-4}, {6, 9.8e-5}}},
          {"5-beam 0,3,9,11,16, no pinhole", "0,3,9,11,16", false,
           {{2, 9e-4}, {3, 9e-4}, {5, 9e-4}, {9, 9e-4}, {6, 1.8e-3}, {7, 1.8e-3}, {8, 1.8e-3}}},
          {"5-beam 0,3,9,11,16, pinhole", "0,3,9,11,16", true,
           {{2, 3.3e-3}, {3, 3.3e-3}, {5, 3.3e-3}, {9, 3.3e-3}, {6, 6.6e-3}, {7, 6.6e-3}, {8, 6.6e-3}}}};
}

double paper_value(const Case& c, double f, bool* given) {
  for (const auto& [freq, v] : c.paper)
    if (std::abs(freq - f) < 1e-9) {
      *given = true;
      return v;
    }
  *given = false;
  return 0;
}

double sum_of(const std::vector<TermLeak>& leaks) {
  double s = 0;
  for (const auto& t : leaks) s += t.delta_v2;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"validate_section4: the paper's section-4 crosstalk figures from the full n-beam simulation"};
  Sampling o;  // the paper's size: 120-px pupil, 10,000 realisations in 20 bins
  std::string json_path, only;
  app.add_option("--realisations", o.realisations, "realisations")->capture_default_str();
  app.add_option("--bins", o.bins, "bins")->capture_default_str();
  app.add_option("--pupil-px", o.pupil_px, "pupil px")->capture_default_str();
  app.add_option("--threads", o.threads, "threads (0 = all)");
  app.add_option("--only", only, "run the cases whose name contains this text");
  app.add_option("--json", json_path, "write every figure as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    nlohmann::json out = nlohmann::json::array();
    int failures = 0;
    for (const Case& c : cases()) {
      if (!only.empty() && c.name.find(only) == std::string::npos) continue;
      Condition condition = Condition::mroi_worst_case();
      condition.pinhole = c.pinhole;
      const Layout layout = Layout::parse(c.positions, Rational{1, 1}, "layout");
      Sampling full_options = o;
      full_options.seed = 2;  // independent of the screening curves (seed 1)
      const LayoutEvaluation full = evaluate_layout(layout, {condition}, full_options);
      Sampling screen_options = o;
      screen_options.image_grid = full.per_condition[0].image_grid;
      const ScreeningCurves curves = screening_curves(
          condition, screen_options, {layout.beam_count(), 2L * full.positions_px.back(), ""});
      const LayoutEvaluation screened = screen_layout(layout, {curves}, screen_options);
      std::printf("\n%s: %ld realisations, pupil %d px, image grid %d px (full %.0f s, curves %.0f s)\n", c.name.c_str(),
                  full.per_condition[0].realisations, o.pupil_px, full.per_condition[0].image_grid, full.seconds,
                  curves.seconds);
      std::printf("  f     v2_own    dV2_full   +-se      dc_part    b2b_part   paper_b2b  dV2_direct +-se      "
                  "screened   +-se      agree\n");
      for (std::size_t b = 0; b < full.baselines.size(); ++b) {
        const auto& x = full.baselines[b];
        const auto& s = screened.baselines[b];
        const double b2b = sum_of(x.baselines) + sum_of(x.mirrored);
        bool given = false;
        const double paper = paper_value(c, x.spatial_frequency, &given);
        const double se = std::hypot(x.delta_v2_stderr, s.delta_v2_stderr);
        const bool agree = std::abs(s.delta_v2 - x.delta_v2) <= std::max(0.15 * std::abs(x.delta_v2), 3 * se);
        failures += agree ? 0 : 1;
        char paper_text[32];
        std::snprintf(paper_text, sizeof paper_text, given ? "%.2e" : "   -    ", paper);
        std::printf("  %-4g  %.3e  %.3e  %.1e  %.3e  %.3e  %s   %+.3e %.1e  %.3e  %.1e  %s\n", x.spatial_frequency,
                    x.v2_own, x.delta_v2, x.delta_v2_stderr, x.dc, b2b, paper_text, x.delta_v2_direct,
                    x.delta_v2_direct_stderr, s.delta_v2, s.delta_v2_stderr, agree ? "PASS" : "FAIL");
        out.push_back({{"case", c.name}, {"spatial_frequency", x.spatial_frequency}, {"v2_own", x.v2_own},
                       {"delta_v2", x.delta_v2}, {"delta_v2_stderr", x.delta_v2_stderr}, {"dc", x.dc},
                       {"baseline_to_baseline", b2b}, {"paper_baseline_to_baseline", given ? nlohmann::json(paper) : nlohmann::json(nullptr)},
                       {"delta_v2_direct", x.delta_v2_direct}, {"delta_v2_direct_stderr", x.delta_v2_direct_stderr},
                       {"interference", x.interference}, {"interference_stderr", x.interference_stderr},
                       {"screened", s.delta_v2}, {"screened_stderr", s.delta_v2_stderr}, {"agree", agree}});
      }
    }
    if (!json_path.empty()) write_json_atomically(json_path, out);
    std::printf("\nscreening vs full: %d disagreement(s)\n", failures);
    return failures == 0 ? 0 : 1;
  } catch (const InputError& e) {
    std::cerr << "validate_section4: error: " << e.what() << "\n";
    return 2;
  }
}
