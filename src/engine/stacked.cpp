// The stacked-beam term curves (engine/stacked.hpp): one run of the engine with every beam at 0,
// each pair's term and its mirror averaged (the curve symmetric in lag), estimated per bin.
#include "engine/stacked.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>

#include "engine/lowering.hpp"

namespace pupilxt::engine {

int stacked_lags(const Condition& condition, const Sampling& o, long max_offset_px, int image_grid) {
  long lags = max_offset_px + 1;
  if (condition.pinhole) return static_cast<int>(std::min<long>(lags, image_grid / 2 + 1));
  // With a stop every term lies within the stop's autocorrelation support.
  if (condition.has_stop()) lags = std::min<long>(lags, stop_support_lags(condition, o.pupil_px));
  return static_cast<int>(lags);
}

long folded_lag(long offset, bool periodic, int image_grid) {
  long a = std::labs(offset);
  if (periodic) {
    a %= image_grid;
    if (a > image_grid / 2) a = image_grid - a;
  }
  return a;
}

double curve_at(const std::vector<double>& curve, long offset, bool periodic, int image_grid) {
  const long a = folded_lag(offset, periodic, image_grid);
  return a < static_cast<long>(curve.size()) ? curve[a] : 0.0;
}

StackedCurves stacked_term_curves(const Condition& condition, const Sampling& o, int beams, int image_grid, int lags,
                                  const RunControl& rc) {
  using cdouble = std::complex<double>;
  const int n = beams;
  const int pairs = n * (n - 1) / 2;
  LoweringRequest request{lags, {}};
  for (int k = 0; k < lags; ++k) request.term_lags.push_back(k);
  Sampling sampling = o;
  sampling.image_grid = image_grid;
  const EngineConfig config = engine_config(std::vector<int>(n, 0), condition, sampling, request);
  const std::size_t width = 1 + static_cast<std::size_t>(lags) * (1 + pairs);
  RunPlan plan = RunPlan::of(o, is_random(condition), width, 16.0 * n * n * lags);
  plan.memory_field = "memory";
  const std::unique_ptr<Engine> engine = make_engine(config, plan);
  auto make_worker = [&]() -> Accumulate {
    auto terms = std::make_shared<std::vector<cdouble>>(static_cast<std::size_t>(n) * n * lags);
    return [&, terms, n, pairs, lags](long realisation, Engine::Workspace& work, double* s) {
      engine->realise(o.seed, realisation, work, {nullptr, terms->data()});
      const cdouble* t = terms->data();
      auto term = [&](int index, int k) { return t[static_cast<std::size_t>(index) * lags + k]; };
      for (int k = 0; k < lags; ++k) {
        cdouble dc(0, 0);
        for (int b = 0; b < n; ++b) dc += term(b, k);
        if (k == 0) s[0] += dc.real();
        s[1 + k] += std::norm(dc);
        // The mirror at +lag is the baseline term at -lag: averaging both makes the curve symmetric.
        for (int p = 0; p < pairs; ++p)
          s[1 + static_cast<std::size_t>(1 + p) * lags + k] += 0.5 * (std::norm(term(n + 2 * p, k)) + std::norm(term(n + 2 * p + 1, k)));
      }
    };
  };
  const auto bins = run_realisations(*engine, plan, make_worker, rc);
  StackedCurves c;
  auto curve = [&](std::size_t offset, std::vector<double>& mean, std::vector<double>& error) {
    mean.assign(lags, 0.0);
    error.assign(lags, 0.0);
    for (int k = 0; k < lags; ++k) {
      const auto m = over_bins(bins, [&](const BinSums& b) { return b.sums[offset + k] * bin_norm(b, 0, n); });
      mean[k] = m.mean;
      error[k] = m.standard_error;
    }
  };
  curve(1, c.dc_v2, c.dc_v2_stderr);
  c.pair_v2.resize(pairs);
  c.pair_v2_stderr.resize(pairs);
  for (int p = 0; p < pairs; ++p) curve(1 + static_cast<std::size_t>(1 + p) * lags, c.pair_v2[p], c.pair_v2_stderr[p]);
  c.realisations = plan.realisations;
  return c;
}

}  // namespace pupilxt::engine
