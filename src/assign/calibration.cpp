// The calibrated V^2 of one assignment: the object's |V|^2 on every pair's sky baseline weighted
// by the point-source breakdown (LeakMatrix), divided by the calibrator's through its own
// condition's leaks, with each leak's share of the error, and the uniform-disk fit.
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "assign/internal.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

LeakMatrix LeakMatrix::from(const ConditionEvaluation& evaluation) {
  LeakMatrix m;
  m.pairs = static_cast<int>(evaluation.baselines.size());
  std::map<std::pair<int, int>, int> index;
  for (int b = 0; b < m.pairs; ++b) {
    const auto& x = evaluation.baselines[b];
    index[{x.beam_i, x.beam_j}] = b;
    m.position_i.push_back(x.beam_i);
    m.position_j.push_back(x.beam_j);
    m.spatial_frequency.push_back(x.spatial_frequency);
    m.beams = std::max(m.beams, x.beam_j + 1);
  }
  const std::size_t p = static_cast<std::size_t>(m.pairs);
  m.baseline_term.assign(p, std::vector<double>(p, 0.0));
  m.mirrored_term = m.term_variance_baseline = m.term_variance_mirrored = m.baseline_term;
  auto pair_of = [&](const TermLeak& t) {
    const auto found = index.find({t.beam_i, t.beam_j});
    if (found == index.end()) throw InputError("evaluation", "a leak names a pair that is not a baseline", "an evaluation of this layout");
    return found->second;
  };
  for (int b = 0; b < m.pairs; ++b) {
    const auto& x = evaluation.baselines[b];
    m.own.push_back(x.v2_own);
    m.own_stderr.push_back(x.v2_own_stderr);
    m.dc.push_back(x.dc);
    m.dc_stderr.push_back(x.dc_stderr);
    for (const auto& t : x.baselines) {
      m.baseline_term[b][pair_of(t)] = t.delta_v2;
      m.term_variance_baseline[b][pair_of(t)] = t.delta_v2_stderr * t.delta_v2_stderr;
    }
    for (const auto& t : x.mirrored) {
      m.mirrored_term[b][pair_of(t)] = t.delta_v2;
      m.term_variance_mirrored[b][pair_of(t)] = t.delta_v2_stderr * t.delta_v2_stderr;
    }
  }
  for (const auto& t : evaluation.triangles)
    if (!t.object_terms.empty()) m.triangles.push_back({t.beam_i, t.beam_j, t.beam_k, t.object_terms, t.object_terms_per_bin});
  return m;
}

namespace assign {

double through_leaks(const DenseLeaks& leaks, int b, const double* v2) {
  const int pairs = leaks.pairs;
  const double* row = leaks.weight.data() + static_cast<std::size_t>(b) * pairs;
  double sum = leaks.dc[b];
  for (int p = 0; p < pairs; ++p) sum += row[p] * v2[p];
  return sum;
}

DenseLeaks dense(const LeakMatrix& m) {
  DenseLeaks d;
  d.pairs = m.pairs;
  d.dc = m.dc;
  d.weight.resize(static_cast<std::size_t>(m.pairs) * m.pairs);
  for (int b = 0; b < m.pairs; ++b)
    for (int p = 0; p < m.pairs; ++p) d.weight[static_cast<std::size_t>(b) * m.pairs + p] = m.weight(b, p);
  return d;
}

std::vector<std::complex<double>> position_weights(const SkyTable& sky, int snapshot, const std::vector<int>& order,
                                                   bool calibrator) {
  const int n = static_cast<int>(order.size());
  std::vector<std::complex<double>> v;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      v.push_back(calibrator ? sky.calibrator_visibility(snapshot, order[i], order[j]) : sky.visibility(snapshot, order[i], order[j]));
  return triple_product_weights(n, v);
}

namespace {

std::complex<double> through_triangle(const LeakMatrix::TriangleTerms& t, const std::vector<std::complex<double>>& w) {
  std::complex<double> sum(0, 0);
  for (std::size_t g = 0; g < t.terms.size(); ++g) sum += t.terms[g] * w[g];
  return sum;
}

}  // namespace

TriangleCalibration calibrate_triangle(const LeakMatrix::TriangleTerms& target, const LeakMatrix::TriangleTerms& calibrator,
                                       std::size_t triangle, int pairs, const std::vector<std::complex<double>>& wt,
                                       const std::vector<std::complex<double>>& wc) {
  const std::size_t own = 1 + static_cast<std::size_t>(pairs) + 2 * triangle;   // T of the triangle itself
  TriangleCalibration c;
  c.truth = wt[own];
  c.calibrator_truth = wc[own];
  c.measured = through_triangle(target, wt);
  c.calibrator = through_triangle(calibrator, wc);
  c.calibrated = c.measured / c.calibrator * c.calibrator_truth;
  c.error_deg = std::remainder(std::arg(c.calibrated) - std::arg(c.truth), 2 * std::numbers::pi) * 180 / std::numbers::pi;
  return c;
}

}  // namespace assign

std::vector<double> object_measured_v2(const LeakMatrix& leaks, const std::function<double(int, int)>& pair_v2) {
  std::vector<double> v2;
  for (int p = 0; p < leaks.pairs; ++p) v2.push_back(pair_v2(leaks.position_i[p], leaks.position_j[p]));
  const assign::DenseLeaks d = assign::dense(leaks);
  std::vector<double> measured;
  for (int b = 0; b < leaks.pairs; ++b) measured.push_back(assign::through_leaks(d, b, v2.data()));
  return measured;
}

namespace {

using assign::SkyTable;

// Every part of baseline b's calibrated error (they add up to it): with m and c the target's and
// the calibrator's measured V^2 and Vc_b^2 the calibrator's model, error = (m Vc_b^2 - V_b^2 c) / c;
// each term t enters as (x_t V_t^2 Vc_b^2 - V_b^2 x'_t Vc_t^2) / c.
std::vector<ErrorContribution> contributions(const LeakMatrix& target, const LeakMatrix& calibrator, int b,
                                             const std::vector<double>& v2, const std::vector<double>& v2c, double c) {
  std::vector<ErrorContribution> parts;
  const double vb = v2[b], vcb = v2c[b];
  auto part = [&](const std::string& term, int p, double x, double x_cal, double vp, double vcp) {
    parts.push_back({term, p < 0 ? -1 : target.position_i[p], p < 0 ? -1 : target.position_j[p],
                     (x * vp * vcb - vb * x_cal * vcp) / c});
  };
  part("transfer", -1, target.own[b], calibrator.own[b], vb, vcb);
  part("dc", -1, target.dc[b], calibrator.dc[b], 1.0, 1.0);
  for (int p = 0; p < target.pairs; ++p) {
    if (p != b) part("baseline", p, target.baseline_term[b][p], calibrator.baseline_term[b][p], v2[p], v2c[p]);
    part(p == b ? "own mirror" : "mirrored", p, target.mirrored_term[b][p], calibrator.mirrored_term[b][p], v2[p], v2c[p]);
  }
  std::stable_sort(parts.begin(), parts.end(),
                   [](const ErrorContribution& a, const ErrorContribution& z) { return std::abs(a.error) > std::abs(z.error); });
  return parts;
}

// Standard errors by linear propagation of every term's standard error, the terms taken as
// independent; when target and calibrator share a condition their terms are the same numbers, so
// each term's two appearances are differentiated together.
void standard_errors(const LeakMatrix& target, const LeakMatrix& calibrator, bool shared, int b,
                     const std::vector<double>& v2, const std::vector<double>& v2c, double m, double c,
                     CalibratedBaseline& out) {
  const double vcb = v2c[b];
  double var_m = 0, var_cal = 0;
  auto add = [&](double variance, double variance_cal, double vp, double vcp) {
    var_m += vp * vp * variance;
    const double d_target = vcb * vp / c, d_cal = -m * vcb * vcp / (c * c);
    if (shared) {
      var_cal += (d_target + d_cal) * (d_target + d_cal) * variance;
    } else {
      var_cal += d_target * d_target * variance + d_cal * d_cal * variance_cal;
    }
  };
  auto sq = [](double s) { return s * s; };
  add(sq(target.own_stderr[b]), sq(calibrator.own_stderr[b]), v2[b], vcb);
  add(sq(target.dc_stderr[b]), sq(calibrator.dc_stderr[b]), 1.0, 1.0);
  for (int p = 0; p < target.pairs; ++p) {
    add(target.term_variance_baseline[b][p], calibrator.term_variance_baseline[b][p], v2[p], v2c[p]);
    add(target.term_variance_mirrored[b][p], calibrator.term_variance_mirrored[b][p], v2[p], v2c[p]);
  }
  out.v2_measured_stderr = std::sqrt(var_m);
  out.v2_calibrated_stderr = std::sqrt(var_cal);
}

}  // namespace

namespace assign {

namespace {

// The variance of the mean of per-bin deviations x (0 with fewer than two bins).
double variance_of_mean(const std::vector<double>& x) {
  const double n = static_cast<double>(x.size());
  if (x.size() < 2) return 0;
  double mean = 0, sum = 0;
  for (double v : x) mean += v / n;
  for (double v : x) sum += (v - mean) * (v - mean);
  return sum / (n - 1) / n;
}

// Standard errors of the calibrated T3 of one triangle, linearised about the bin means M and C:
// delta log T3 = delta m / M - delta c / C; its imaginary part is the phase's (radians), its real
// part the amplitude's relative error. Shared condition: the same bins, so paired; else independent.
void triangle_errors(const LeakMatrix::TriangleTerms& target, const LeakMatrix::TriangleTerms& calibrator, bool shared,
                     const std::vector<std::complex<double>>& wt, const std::vector<std::complex<double>>& wc,
                     const TriangleCalibration& c, CalibratedTriangle& x) {
  auto deviations = [](const LeakMatrix::TriangleTerms& t, const std::vector<std::complex<double>>& w, std::complex<double> mean) {
    std::vector<std::complex<double>> d;
    for (const auto& bin : t.bins) {
      std::complex<double> m(0, 0);
      for (std::size_t g = 0; g < bin.size(); ++g) m += bin[g] * w[g];
      d.push_back(m / mean - 1.0);
    }
    return d;
  };
  const auto dm = deviations(target, wt, c.measured), dc = deviations(calibrator, wc, c.calibrator);
  std::vector<double> phase_m, phase_c, amplitude_m, amplitude_c, phase, amplitude;
  for (const auto& z : dm) phase_m.push_back(z.imag()), amplitude_m.push_back(z.real());
  for (const auto& z : dc) phase_c.push_back(z.imag()), amplitude_c.push_back(z.real());
  double var_phase = 0, var_amplitude = 0;
  if (shared && dm.size() == dc.size()) {
    for (std::size_t b = 0; b < dm.size(); ++b) phase.push_back(phase_m[b] - phase_c[b]), amplitude.push_back(amplitude_m[b] - amplitude_c[b]);
    var_phase = variance_of_mean(phase), var_amplitude = variance_of_mean(amplitude);
  } else {
    var_phase = variance_of_mean(phase_m) + variance_of_mean(phase_c);
    var_amplitude = variance_of_mean(amplitude_m) + variance_of_mean(amplitude_c);
  }
  x.closure_phase_calibrated_stderr_deg = std::sqrt(var_phase) * 180 / std::numbers::pi;
  x.t3_amplitude_calibrated_stderr = x.t3_amplitude_calibrated * std::sqrt(var_amplitude);
}

// The snapshot's calibrated closure phases (CalibratedTriangle), its worst triangle.
void calibrate_triangles(const LeakMatrix& target, const LeakMatrix& calibrator, bool shared, const SkyTable& sky,
                         int snapshot, const std::vector<int>& order, const AssignOptions& options, Snapshot& s) {
  if (target.triangles.empty()) return;
  if (calibrator.triangles.size() != target.triangles.size())
    throw InputError("calibrator_conditions", "have no closure terms for the target's triangles", "evaluations with object_terms");
  const auto wt = position_weights(sky, snapshot, order, false), wc = position_weights(sky, snapshot, order, true);
  constexpr double kDegrees = 180 / std::numbers::pi;
  for (std::size_t t = 0; t < target.triangles.size(); ++t) {
    const auto& tri = target.triangles[t];
    const TriangleCalibration c = calibrate_triangle(tri, calibrator.triangles[t], t, target.pairs, wt, wc);
    CalibratedTriangle x;
    x.position_i = tri.position_i, x.position_j = tri.position_j, x.position_k = tri.position_k;
    const int a = order[x.position_i], b = order[x.position_j], z = order[x.position_k];
    x.telescope_i = options.telescopes[a], x.telescope_j = options.telescopes[b], x.telescope_k = options.telescopes[z];
    x.u1_m = sky.u_m(snapshot, a, b), x.v1_m = sky.v_m(snapshot, a, b);
    x.u2_m = sky.u_m(snapshot, b, z), x.v2_m = sky.v_m(snapshot, b, z);
    x.longest_baseline_m = std::max({std::hypot(x.u1_m, x.v1_m), std::hypot(x.u2_m, x.v2_m),
                                     std::hypot(sky.u_m(snapshot, a, z), sky.v_m(snapshot, a, z))});
    x.t3_amplitude_true = std::abs(c.truth), x.closure_phase_true_deg = std::arg(c.truth) * kDegrees;
    x.t3_amplitude_measured = std::abs(c.measured), x.closure_phase_measured_deg = std::arg(c.measured) * kDegrees;
    x.closure_phase_calibrator_deg = std::arg(c.calibrator) * kDegrees;
    x.t3_amplitude_calibrated = std::abs(c.calibrated), x.closure_phase_calibrated_deg = std::arg(c.calibrated) * kDegrees;
    x.closure_phase_error_deg = c.error_deg;
    x.t3_amplitude_relative_error = x.t3_amplitude_true != 0 ? x.t3_amplitude_calibrated / x.t3_amplitude_true - 1 : 0;
    triangle_errors(tri, calibrator.triangles[t], shared, wt, wc, c, x);
    if (std::abs(c.error_deg) > s.worst_closure_phase_error_deg || s.worst_triangle < 0) {
      s.worst_closure_phase_error_deg = std::abs(c.error_deg);
      s.worst_triangle = static_cast<int>(t);
    }
    s.triangles.push_back(x);
  }
}

}  // namespace

Snapshot calibrate_snapshot(const LeakMatrix& target, const LeakMatrix& calibrator, bool shared, const SkyTable& sky,
                            int snapshot, const std::vector<int>& order, const AssignOptions& options) {
  const int pairs = target.pairs;
  std::vector<double> v2(pairs), v2c(pairs);
  for (int p = 0; p < pairs; ++p) {
    const int a = order[target.position_i[p]], z = order[target.position_j[p]];
    v2[p] = sky.v2(snapshot, a, z);
    v2c[p] = sky.calibrator_v2(snapshot, a, z);
  }
  const DenseLeaks dt = dense(target), dcal = dense(calibrator);
  Snapshot s;
  s.hour_angle_h = sky.hour_angle_h[snapshot];
  s.wavelength_um = sky.wavelength_um[snapshot];
  s.elevation_deg = sky.elevation_deg[snapshot];
  std::vector<double> lengths, lambdas, calibrated;
  double jj = 0, je = 0;
  for (int b = 0; b < pairs; ++b) {
    CalibratedBaseline x;
    x.position_i = target.position_i[b];
    x.position_j = target.position_j[b];
    const int a = order[x.position_i], z = order[x.position_j];
    x.telescope_i = options.telescopes[a];
    x.telescope_j = options.telescopes[z];
    x.spatial_frequency = target.spatial_frequency[b];
    x.u_m = sky.u_m(snapshot, a, z);
    x.v_m = sky.v_m(snapshot, a, z);
    x.sky_baseline_m = std::hypot(x.u_m, x.v_m);
    x.v2_true = v2[b];
    x.v2_calibrator_true = v2c[b];
    x.v2_measured = through_leaks(dt, b, v2.data());
    x.v2_calibrator = through_leaks(dcal, b, v2c.data());
    x.v2_calibrated = x.v2_measured / x.v2_calibrator * v2c[b];
    x.error = x.v2_calibrated - x.v2_true;
    x.relative_error = x.v2_true != 0 ? x.error / x.v2_true : 0;
    x.contributions = contributions(target, calibrator, b, v2, v2c, x.v2_calibrator);
    // No part leaves an error (a point source, a peak no leak reaches): no leak dominates.
    x.dominant = x.contributions.front().error != 0 ? x.contributions.front() : ErrorContribution{"none", -1, -1, 0.0};
    standard_errors(target, calibrator, shared, b, v2, v2c, x.v2_measured, x.v2_calibrator, x);
    if (std::abs(x.error) > s.worst_error) {
      s.worst_error = std::abs(x.error);
      s.worst_baseline = b;
    }
    const double j = sky.jacobian(snapshot, a, z);
    jj += j * j, je += j * x.error;
    lengths.push_back(x.sky_baseline_m);
    lambdas.push_back(s.wavelength_um);
    calibrated.push_back(x.v2_calibrated);
    s.baselines.push_back(std::move(x));
  }
  if (options.target.model == TargetModel::uniform_disk) {
    s.fit = fit_uniform_disk(lengths, lambdas, calibrated, options.target.diameter_mas);
    s.linearised_bias_mas = jj > 0 ? je / jj : 0;
  }
  calibrate_triangles(target, calibrator, shared, sky, snapshot, order, options, s);
  return s;
}

}  // namespace assign

namespace {

double disk_v2(double diameter_mas, double baseline_m, double wavelength_um) {
  Target disk;
  disk.model = TargetModel::uniform_disk;
  disk.diameter_mas = diameter_mas;
  return std::norm(disk.visibility(baseline_m, 0.0, wavelength_um));
}

double sum_of_squares(double diameter, const std::vector<double>& b, const std::vector<double>& l, const std::vector<double>& y) {
  double s = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double r = disk_v2(diameter, b[k], l[k]) - y[k];
    s += r * r;
  }
  return s;
}

}  // namespace

// A scan of 400 diameters over [0.5, 1.5] x the true one finds the global minimum's basin (the
// sum of squares has others beyond the first null), then golden-section search refines it to
// 1e-12 relative.
DiameterFit fit_uniform_disk(const std::vector<double>& baseline_m, const std::vector<double>& wavelength_um,
                             const std::vector<double>& v2, double true_diameter_mas) {
  DiameterFit fit;
  if (v2.empty() || !(true_diameter_mas > 0)) return fit;
  const int steps = 400;
  const double lo = 0.5 * true_diameter_mas, step = true_diameter_mas / steps;
  int best = 0;
  double best_s = sum_of_squares(lo, baseline_m, wavelength_um, v2);
  for (int k = 1; k <= steps; ++k) {
    const double s = sum_of_squares(lo + k * step, baseline_m, wavelength_um, v2);
    if (s < best_s) best_s = s, best = k;
  }
  double a = lo + std::max(0, best - 1) * step, z = lo + std::min(steps, best + 1) * step;
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = z - g * (z - a), x2 = a + g * (z - a);
  double f1 = sum_of_squares(x1, baseline_m, wavelength_um, v2), f2 = sum_of_squares(x2, baseline_m, wavelength_um, v2);
  while (z - a > 1e-12 * true_diameter_mas) {
    if (f1 <= f2) {
      z = x2, x2 = x1, f2 = f1;
      x1 = z - g * (z - a);
      f1 = sum_of_squares(x1, baseline_m, wavelength_um, v2);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + g * (z - a);
      f2 = sum_of_squares(x2, baseline_m, wavelength_um, v2);
    }
  }
  fit.fitted = true;
  fit.diameter_mas = 0.5 * (a + z);
  fit.bias_mas = fit.diameter_mas - true_diameter_mas;
  fit.bias_percent = 100 * fit.bias_mas / true_diameter_mas;
  fit.rms_residual = std::sqrt(sum_of_squares(fit.diameter_mas, baseline_m, wavelength_um, v2) / static_cast<double>(v2.size()));
  return fit;
}

namespace assign {

AssignmentDetail calibrate_with(const LeaksAt& leaks, int conditions, bool shared, const AssignOptions& options,
                                const std::vector<int>& telescope_of_position, const std::vector<double>& hour_angles_h) {
  const SkyTable sky(options, hour_angles_h);
  const std::vector<int> order = sky.order_of(telescope_of_position);
  AssignmentDetail detail;
  detail.assignment.telescope_of_position = telescope_of_position;
  std::vector<double> lengths, lambdas, calibrated;
  double worst_condition_error = -1;
  for (int c = 0; c < conditions; ++c) {
    std::vector<double> cl, cw, cv;
    double condition_error = 0;
    for (int s = 0; s < sky.snapshots(); ++s) {
      const LeakMatrix target = leaks(c, s, false);
      const LeakMatrix cal = shared ? target : leaks(c, s, true);
      Snapshot snap = calibrate_snapshot(target, cal, shared, sky, s, order, options);
      snap.condition = c;
      for (const auto& x : snap.baselines) {
        cl.push_back(x.sky_baseline_m), cw.push_back(snap.wavelength_um), cv.push_back(x.v2_calibrated);
        detail.assignment.worst_relative_error = std::max(detail.assignment.worst_relative_error, std::abs(x.relative_error));
      }
      detail.assignment.worst_error = std::max(detail.assignment.worst_error, snap.worst_error);
      detail.assignment.worst_bias_mas = std::max(detail.assignment.worst_bias_mas, std::abs(snap.linearised_bias_mas));
      detail.assignment.worst_closure_phase_error_deg =
          std::max(detail.assignment.worst_closure_phase_error_deg, snap.worst_closure_phase_error_deg);
      condition_error = std::max(condition_error, snap.worst_error);
      detail.snapshots.push_back(std::move(snap));
    }
    if (condition_error > worst_condition_error) {
      worst_condition_error = condition_error;
      lengths = cl, lambdas = cw, calibrated = cv;
    }
  }
  if (options.target.model == TargetModel::uniform_disk)
    detail.night_fit = fit_uniform_disk(lengths, lambdas, calibrated, options.target.diameter_mas);
  detail.assignment.score = score_of(detail.assignment, options.metric);
  return detail;
}

}  // namespace assign

AssignmentDetail calibrate_assignment(const std::vector<LeakMatrix>& target_leaks,
                                      const std::vector<LeakMatrix>& calibrator_leaks, const AssignOptions& options,
                                      const std::vector<int>& telescope_of_position, const std::vector<double>& hour_angles_h) {
  const bool shared = calibrator_leaks.empty();
  auto leaks = [&](int c, int, bool calibrator) {
    return calibrator ? calibrator_leaks[static_cast<std::size_t>(c)] : target_leaks[static_cast<std::size_t>(c)];
  };
  return assign::calibrate_with(leaks, static_cast<int>(target_leaks.size()), shared, options, telescope_of_position,
                                hour_angles_h);
}

}  // namespace pupilxt
