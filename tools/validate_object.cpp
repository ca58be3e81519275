// validate_object: the full n-beam simulation of a resolved object against the point-source
// breakdown. 5 beams 0,3,9,11,16 in the MROI worst case at the paper's size: a point-source
// evaluation gives per baseline v2_own, the DC leak and every other term's leak; for an object with
// visibility V_p on pair p the piston-averaged model is
//   model_b = v2_own_b |V_b|^2 + dc_b + sum over the other terms t of leak_t |V_pair(t)|^2,
// and the weighted simulation (same seed, same sampling; the combiner weights each pair's
// interference where it forms the image) must measure it with its single-image estimator:
// within 3 combined standard errors or 10 % (`paired` also gives the difference in units of its
// own per-bin spread, the sharper test). The object: a uniform disc off the axis,
// V = 2 J1(x)/x e^{i phi}, x = disk * s / 16, phi = phase * s for a pair s beam diameters apart.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "evaluate/control.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/sampling.hpp"

using namespace pupilxt;

namespace {

using cdouble = std::complex<double>;

// Pair p = (i < j) in the order (0,1), (0,2), ..., (n-2,n-1).
int pair_of(int i, int j, int n) { return i * (2 * n - i - 1) / 2 + (j - i - 1); }

std::vector<cdouble> disc_object(const Layout& layout, double disk, double phase) {
  const auto pos = layout.positions_in_beam_diameters();
  std::vector<cdouble> v;
  for (std::size_t i = 0; i < pos.size(); ++i)
    for (std::size_t j = i + 1; j < pos.size(); ++j) {
      const double s = pos[j] - pos[i];
      const double x = disk * s / 16;
      v.push_back(std::polar(x > 0 ? 2 * std::cyl_bessel_j(1.0, x) / x : 1.0, phase * s));
    }
  return v;
}


}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"validate_object: a resolved object's simulated V^2 against the point-source breakdown"};
  Sampling o;  // the paper's size: 120-px pupil
  o.realisations = 2000;
  o.bins = 20;
  bool pinhole = false;
  double disk = 3.0, phase = 0.4;
  std::string json_path;
  app.add_option("--realisations", o.realisations, "realisations")->capture_default_str();
  app.add_option("--bins", o.bins, "bins")->capture_default_str();
  app.add_option("--pupil-px", o.pupil_px, "pupil px")->capture_default_str();
  app.add_option("--seed", o.seed, "random stream")->capture_default_str();
  app.add_option("--threads", o.threads, "threads (0 = all)");
  app.add_flag("--pinhole", pinhole, "a pinhole in the image plane (1.22 lambda/d)");
  app.add_option("--disk", disk, "the disc's x = disk * separation / 16 (first null at x = 3.83)")->capture_default_str();
  app.add_option("--phase", phase, "the object's phase per beam diameter of separation, rad")->capture_default_str();
  app.add_option("--json", json_path, "write every figure as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    Condition condition = Condition::mroi_worst_case();
    condition.pinhole = pinhole;
    const Layout layout = Layout::parse("0,3,9,11,16", Rational{1, 1}, "layout");
    const int n = layout.beam_count();
    const std::vector<cdouble> v = disc_object(layout, disk, phase);
    EvaluateControl control;
    control.curves = false;
    const LayoutEvaluation point = evaluate_layout(layout, {condition}, o, control);
    control.object_visibility = v;
    const LayoutEvaluation object = evaluate_layout(layout, {condition}, o, control);
    std::printf("5-beam 0,3,9,11,16, MROI worst case, %s: %ld realisations in %d bins, pupil %d px, seed %llu\n",
                pinhole ? "pinhole" : "no pinhole", object.per_condition[0].realisations, object.per_condition[0].bins,
                o.pupil_px, static_cast<unsigned long long>(o.seed));
    std::printf("object: V = 2 J1(x)/x e^{i phi}, x = %g s / 16, phi = %g s (point source %.1f s, object %.1f s)\n", disk,
                phase, point.seconds, object.seconds);
    std::printf("  beams  f     |V|^2     model      direct     se_direct  (d-m)/se  paired  rel_diff  agree\n");
    nlohmann::json out = nlohmann::json::array();
    bool consistent = true;
    double algebra = 0;
    // The assign module's model from the point-source breakdown.
    const std::vector<double> models = object_measured_v2(
        LeakMatrix::from(point.per_condition[0]), [&](int i, int j) { return std::norm(v[pair_of(i, j, n)]); });
    for (std::size_t b = 0; b < object.baselines.size(); ++b) {
      const auto& x = object.baselines[b];
      const double model = models[b];
      const double v2 = std::norm(v[pair_of(x.beam_i, x.beam_j, n)]);
      // The model's own spread (the piston average on the same realisations) and the direct one's.
      const double se = std::hypot(x.v2_measured_direct_stderr, x.v2_measured_stderr);
      const double z = se > 0 ? (x.v2_measured_direct - model) / se : 0;
      // The same difference against the spread of its per-bin values (the realisations are shared,
      // so most of the two errors cancel): `interference`, direct - piston average, bin by bin.
      const double paired = x.interference_stderr > 0 ? (x.v2_measured_direct - model) / x.interference_stderr : 0;
      const double rel = model != 0 ? (x.v2_measured_direct - model) / model : 0;
      const bool agree = std::abs(x.v2_measured_direct - model) <= std::max(3 * se, 0.1 * std::abs(model));
      consistent = consistent && agree;
      algebra = std::max(algebra, std::abs(x.v2_measured - model) / std::max(std::abs(model), 1e-300));
      std::printf("  %d-%d   %-4g  %.3e  %.4e  %.4e  %.2e   %+6.2f   %+6.2f  %+.4f   %s\n", x.beam_i, x.beam_j,
                  x.spatial_frequency, v2, model, x.v2_measured_direct, x.v2_measured_direct_stderr, z, paired, rel,
                  agree ? "yes" : "NO");
      out.push_back({{"beams", {x.beam_i, x.beam_j}}, {"spatial_frequency", x.spatial_frequency}, {"v2_object", v2},
                     {"model", model}, {"direct", x.v2_measured_direct}, {"direct_stderr", x.v2_measured_direct_stderr},
                     {"model_stderr", x.v2_measured_stderr}, {"z", z}, {"z_paired", paired}, {"relative_difference", rel}, {"agree", agree}});
    }
    std::printf("piston average against the model: largest relative difference %.1e (must be rounding)\n", algebra);
    if (algebra > 1e-9) consistent = false;
    std::printf("consistent: %s (within 3 SE or 10 %%)\n", consistent ? "yes" : "no");
    if (!json_path.empty()) write_json_atomically(json_path, out);
    return consistent ? 0 : 1;
  } catch (const InputError& e) {
    std::cerr << "validate_object: error: " << e.what() << "\n";
    return 2;
  }
}
