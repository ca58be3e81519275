// validate_closure_breakdown: the closure phase's breakdown by leak (#23 item 2) against the full
// n-beam simulation. 5 beams 0,3,9,11,16 in the MROI worst case, with and without the pinhole: per
// triangle the bias the closing pairs of leaks predict together (arg(own + pairs) - arg(own), from
// the term-resolved products of each pair), against
//   - the measured bias (the piston average of the whole image: every closing combination, the
//     products of three leaks included): within 3 of its standard errors or 10 %;
//   - the single image's bias (direct - own: every cross term with the realisations' own pistons,
//     the full simulation as an instrument sees it): within 3 combined standard errors or 10 %.
// Prints the figures and the largest pair of each triangle; exit 1 when a triangle disagrees.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "evaluate/control.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/sampling.hpp"

using namespace pupilxt;

namespace {

std::string term_name(int u, int v) {
  if (u < 0) return "DC";
  return (u < v ? "" : "~") + std::to_string(std::min(u, v)) + "-" + std::to_string(std::max(u, v));
}

// "own@i-k: 0-2@f_ij + DC@f_jk" for the pair with the largest share of the closure phase.
std::string largest_pair(const TriangleClosure& t) {
  if (t.leaks.empty()) return "-";
  const auto l = *std::max_element(t.leaks.begin(), t.leaks.end(), [](const TriangleLeak& a, const TriangleLeak& b) {
    return std::abs(a.closure_phase_deg) < std::abs(b.closure_phase_deg);
  });
  const char* peak[3] = {"ij", "jk", "ik"};
  std::string out = "own@" + std::string(peak[l.own]) + ":";
  for (int p = 0; p < 3; ++p)
    if (p != l.own) out += " " + term_name(l.term_u[p], l.term_v[p]) + "@" + peak[p];
  char share[48];
  std::snprintf(share, sizeof share, " %+.2e", l.closure_phase_deg);
  return out + share;
}

bool within(double predicted, double full, double se) {
  return std::abs(predicted - full) <= std::max(3 * se, 0.1 * std::abs(full));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"validate_closure_breakdown: the closure phase's breakdown by leak against the full simulation"};
  Sampling o;  // the paper's size: 120-px pupil
  o.realisations = 2000;
  o.bins = 20;
  std::string json_path;
  app.add_option("--realisations", o.realisations, "realisations")->capture_default_str();
  app.add_option("--bins", o.bins, "bins")->capture_default_str();
  app.add_option("--pupil-px", o.pupil_px, "pupil px")->capture_default_str();
  app.add_option("--seed", o.seed, "random stream")->capture_default_str();
  app.add_option("--threads", o.threads, "threads (0 = all)");
  app.add_option("--json", json_path, "write every figure as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    const Layout layout = Layout::parse("0,3,9,11,16", Rational{1, 1}, "layout");
    EvaluateControl control;
    control.curves = false;
    nlohmann::json out = nlohmann::json::array();
    bool consistent = true;
    for (bool pinhole : {false, true}) {
      Condition condition = Condition::mroi_worst_case();
      condition.pinhole = pinhole;
      const LayoutEvaluation e = evaluate_layout(layout, {condition}, o, control);
      const ConditionEvaluation& c = e.per_condition[0];
      std::printf("0,3,9,11,16, MROI worst case, %s: %ld realisations in %d bins, pupil %d px, seed %llu (%.1f s)\n",
                  pinhole ? "pinhole" : "no pinhole", c.realisations, c.bins, o.pupil_px,
                  static_cast<unsigned long long>(o.seed), e.seconds);
      std::printf("  tri    measured (se)          pairs (se)             3-leak     direct (se)            "
                  "z_meas  z_dir  agree  largest pair (deg)\n");
      for (const auto& t : c.triangles) {
        const double se_direct = std::hypot(t.closure_phase_bias_pairs_stderr_deg, t.closure_phase_bias_direct_stderr_deg);
        const double p = t.closure_phase_bias_pairs_deg;
        const bool agree = within(p, t.closure_phase_bias_deg, t.closure_phase_bias_stderr_deg) &&
                           within(p, t.closure_phase_bias_direct_deg, se_direct);
        consistent = consistent && agree;
        const double z_measured = t.closure_phase_bias_stderr_deg > 0 ? (p - t.closure_phase_bias_deg) / t.closure_phase_bias_stderr_deg : 0;
        const double z_direct = se_direct > 0 ? (p - t.closure_phase_bias_direct_deg) / se_direct : 0;
        std::printf("  %d-%d-%d  %+.3e (%.1e)  %+.3e (%.1e)  %+.1e  %+.3e (%.1e)  %+5.2f  %+5.2f  %-5s  %s\n", t.beam_i,
                    t.beam_j, t.beam_k, t.closure_phase_bias_deg, t.closure_phase_bias_stderr_deg, p,
                    t.closure_phase_bias_pairs_stderr_deg, t.closure_phase_bias_deg - p, t.closure_phase_bias_direct_deg,
                    t.closure_phase_bias_direct_stderr_deg, z_measured, z_direct, agree ? "yes" : "NO",
                    largest_pair(t).c_str());
        out.push_back({{"pinhole", pinhole}, {"beams", {t.beam_i, t.beam_j, t.beam_k}},
                       {"measured_deg", t.closure_phase_bias_deg}, {"measured_stderr_deg", t.closure_phase_bias_stderr_deg},
                       {"pairs_deg", p}, {"pairs_stderr_deg", t.closure_phase_bias_pairs_stderr_deg},
                       {"direct_deg", t.closure_phase_bias_direct_deg},
                       {"direct_stderr_deg", t.closure_phase_bias_direct_stderr_deg}, {"z_measured", z_measured},
                       {"z_direct", z_direct}, {"largest_pair", largest_pair(t)}, {"agree", agree}});
      }
    }
    std::printf("consistent: %s (per triangle within 3 SE or 10 %% of the measured and of the direct bias)\n",
                consistent ? "yes" : "no");
    if (!json_path.empty()) write_json_atomically(json_path, out);
    return consistent ? 0 : 1;
  } catch (const InputError& e) {
    std::cerr << "validate_closure_breakdown: error: " << e.what() << "\n";
    return 2;
  }
}
