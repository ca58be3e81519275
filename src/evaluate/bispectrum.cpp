// The triple products of one realisation and the closure figures of the bins (docs/evaluate.md,
// "Closure phases").
#include "evaluate/bispectrum.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "combination/combiner.hpp"

namespace pupilxt::evaluate {

std::optional<PistonClass> closing_sum(PistonClass a, PistonClass b) {
  if (a.dc()) return b;
  if (b.dc()) return a;
  if (b.u == a.v && b.v == a.u) return PistonClass{};
  if (b.u == a.v) return PistonClass{a.u, b.v};
  if (b.v == a.u) return PistonClass{b.u, a.v};
  return std::nullopt;
}

std::vector<ClosingTerms> closing_combinations(int i, int j, int k, int n) {
  std::vector<PistonClass> classes{PistonClass{}};
  for (int u = 0; u < n; ++u)
    for (int v = 0; v < n; ++v)
      if (u != v) classes.push_back({u, v});
  const std::array<PistonClass, 3> own{PistonClass{i, j}, PistonClass{j, k}, PistonClass{i, k}};
  std::vector<ClosingTerms> out;
  for (const PistonClass& a : classes)
    for (const PistonClass& b : classes) {
      const std::optional<PistonClass> c = closing_sum(a, b);
      if (!c) continue;
      ClosingTerms t{{a, b, *c}, -1};
      int owns = 0;
      for (int p = 0; p < 3; ++p)
        if (t.at[p] == own[p]) ++owns, t.own = p;
      if (owns != 1) t.own = -1;
      out.push_back(t);
    }
  return out;
}

TriangleLeak leak_of(const ClosingTerms& c) {
  TriangleLeak leak;
  leak.own = c.own;
  for (int p = 0; p < 3; ++p) leak.term_u[p] = c.at[p].u, leak.term_v[p] = c.at[p].v;
  return leak;
}

std::vector<Triangle> triangles_of(int n, const std::vector<std::size_t>& probe_of_pair) {
  using combination::Combiner;
  std::vector<Triangle> out;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) {
        Triangle t{i, j, k, probe_of_pair[Combiner::pair_index(i, j, n)], probe_of_pair[Combiner::pair_index(j, k, n)],
                   probe_of_pair[Combiner::pair_index(i, k, n)], i == 0, {}};
        for (const ClosingTerms& c : closing_combinations(i, j, k, n))
          if (c.own >= 0) t.leak_pairs.push_back(c);
        out.push_back(std::move(t));
      }
  return out;
}

cdouble TermView::at(int t, std::size_t q) const {
  const cdouble x = terms[static_cast<std::size_t>(t) * q_count + q];
  if (object == nullptr || object->empty() || t < beams) return x;
  const cdouble w = (*object)[static_cast<std::size_t>(t - beams) / 2];
  return ((t - beams) % 2 ? std::conj(w) : w) * x;
}

namespace {

// The terms at one lag grouped by their piston combination: the DC term (the own terms, piston 0)
// and, per ordered pair u != v, the one term carrying phi_v - phi_u: pair (u < v)'s baseline term
// at m[u n + v], its mirror at m[v n + u]. (Which sign a baseline term carries is a convention; the
// closing rule below is the same under the swap of every pair.)
struct PistonClasses {
  cdouble dc{0, 0};
  std::vector<cdouble> m;
};

PistonClasses classes_at(const TermView& x, std::size_t q) {
  const int n = x.beams;
  PistonClasses c;
  c.m.assign(static_cast<std::size_t>(n) * n, cdouble(0, 0));
  for (int b = 0; b < n; ++b) c.dc += x.at(b, q);
  for (int u = 0; u < n; ++u)
    for (int v = u + 1; v < n; ++v) {
      const int t = n + 2 * combination::Combiner::pair_index(u, v, n);
      c.m[static_cast<std::size_t>(u) * n + v] = x.at(t, q);
      c.m[static_cast<std::size_t>(v) * n + u] = x.at(t + 1, q);
    }
  return c;
}

// Sum over classes c1 (at f_ij), c2 (at f_jk) and c3 = c1 + c2 (at f_ik) of Y1 Y2 conj(Y3): the
// expectation of the triple product over uniform pistons keeps exactly the products whose piston
// vectors e_v - e_u (or 0) add up. c1 + c2 is a class when both are 0, one is 0, or they chain:
// (u,v) + (v,w) = (u,w) and (u,v) + (x,u) = (x,v) (w, x distinct from u and v), or
// (u,v) + (v,u) = 0.
cdouble piston_average(const PistonClasses& a, const PistonClasses& b, const PistonClasses& c, int n) {
  cdouble s = a.dc * b.dc * std::conj(c.dc);
  auto at = [n](int u, int v) { return static_cast<std::size_t>(u) * n + v; };
  for (int u = 0; u < n; ++u)
    for (int v = 0; v < n; ++v) {
      if (u == v) continue;
      const std::size_t d = at(u, v);
      s += (a.dc * b.m[d] + a.m[d] * b.dc) * std::conj(c.m[d]);
      cdouble inner = b.m[at(v, u)] * std::conj(c.dc);
      for (int w = 0; w < n; ++w)
        if (w != u && w != v) inner += b.m[at(v, w)] * std::conj(c.m[at(u, w)]) + b.m[at(w, u)] * std::conj(c.m[at(w, v)]);
      s += a.m[d] * inner;
    }
  return s;
}

cdouble slice_value(const PistonClasses& c) {
  cdouble x = c.dc;
  for (const cdouble& t : c.m) x += t;
  return x;
}

cdouble value_of(const PistonClasses& c, PistonClass k, int n) {
  return k.dc() ? c.dc : c.m[static_cast<std::size_t>(k.u) * n + k.v];
}

using PeakClasses = std::array<PistonClasses, 3>;  // at f_ij, f_jk, f_ik

PeakClasses classes_of(const TermView& terms, const Triangle& t) {
  return {classes_at(terms, t.q_ij), classes_at(terms, t.q_jk), classes_at(terms, t.q_ik)};
}

TripleProducts products_of(const PeakClasses& c, const Triangle& t, int n) {
  TripleProducts p;
  p.averaged = piston_average(c[0], c[1], c[2], n);
  p.own = value_of(c[0], {t.i, t.j}, n) * value_of(c[1], {t.j, t.k}, n) * std::conj(value_of(c[2], {t.i, t.k}, n));
  p.direct = slice_value(c[0]) * slice_value(c[1]) * std::conj(slice_value(c[2]));
  return p;
}

cdouble product_of(const PeakClasses& c, const ClosingTerms& combination, int n) {
  return value_of(c[0], combination.at[0], n) * value_of(c[1], combination.at[1], n) *
         std::conj(value_of(c[2], combination.at[2], n));
}

}  // namespace

cdouble closing_product(const TermView& terms, const Triangle& t, const ClosingTerms& combination) {
  return product_of(classes_of(terms, t), combination, terms.beams);
}

TripleProducts triple_products(const TermView& terms, const Triangle& t) {
  return products_of(classes_of(terms, t), t, terms.beams);
}

std::size_t triangle_sum_count(const std::vector<Triangle>& triangles) {
  std::size_t count = 0;
  for (const Triangle& t : triangles) count += kTriangleSums + 2 * t.leak_pairs.size();
  return count;
}

void accumulate_triangles(const TermView& terms, const std::vector<Triangle>& triangles, double* sums) {
  const int n = terms.beams;
  double* pairs = sums + kTriangleSums * triangles.size();
  auto add = [](double*& to, const cdouble& z) {
    to[0] += z.real();
    to[1] += z.imag();
    to += 2;
  };
  for (const Triangle& t : triangles) {
    const PeakClasses c = classes_of(terms, t);
    const TripleProducts p = products_of(c, t, n);
    for (const cdouble& z : {p.averaged, p.own, p.direct}) add(sums, z);
    for (const ClosingTerms& l : t.leak_pairs)
      add(pairs, product_of(c, l, n));
  }
}

ObjectGroups::ObjectGroups(int n) : beams(n) {
  const int pairs = n * (n - 1) / 2;
  count = 1 + static_cast<std::size_t>(pairs);
  loop.assign(static_cast<std::size_t>(n) * n * n, -1);
  auto set = [&](int u, int v, int w, int group) { loop[(static_cast<std::size_t>(u) * n + v) * n + w] = group; };
  for (int u = 0; u < n; ++u)
    for (int v = u + 1; v < n; ++v)
      for (int w = v + 1; w < n; ++w) {
        const int t = static_cast<int>(count);   // T of u < v < w; its three rotations alike, the reversed loops conj(T)
        set(u, v, w, t), set(v, w, u, t), set(w, u, v, t);
        set(u, w, v, t + 1), set(w, v, u, t + 1), set(v, u, w, t + 1);
        count += 2;
      }
}

int ObjectGroups::pair(int u, int v) const {
  return 1 + combination::Combiner::pair_index(std::min(u, v), std::max(u, v), beams);
}

namespace {

// The closing combinations of piston_average, each added to its object group: a pair class d =
// (u, v) carries w(u -> v) (V_uv for u < v, conj(V_vu) otherwise), so (dc, d, d) and (d, dc, d)
// carry |V_uv|^2, (d, (v, u), dc) too, (d, (v, w), (u, w)) the loop u -> v -> w, (d, (x, u), (x, v))
// the loop x -> u -> v. Their sum at every V = 1 is piston_average (tests/test_closure.cpp).
void object_groups_of(const PistonClasses& a, const PistonClasses& b, const PistonClasses& c, const ObjectGroups& g,
                      cdouble* out) {
  const int n = g.beams;
  auto at = [n](int u, int v) { return static_cast<std::size_t>(u) * n + v; };
  auto loop = [&](int u, int v, int w) { return g.loop[(static_cast<std::size_t>(u) * n + v) * n + w]; };
  out[0] += a.dc * b.dc * std::conj(c.dc);
  for (int u = 0; u < n; ++u)
    for (int v = 0; v < n; ++v) {
      if (u == v) continue;
      const std::size_t d = at(u, v);
      out[g.pair(u, v)] += (a.dc * b.m[d] + a.m[d] * b.dc) * std::conj(c.m[d]) + a.m[d] * b.m[at(v, u)] * std::conj(c.dc);
      for (int w = 0; w < n; ++w)
        if (w != u && w != v) {
          out[loop(u, v, w)] += a.m[d] * b.m[at(v, w)] * std::conj(c.m[at(u, w)]);
          out[loop(w, u, v)] += a.m[d] * b.m[at(w, u)] * std::conj(c.m[at(w, v)]);
        }
    }
}

}  // namespace

void accumulate_object_terms(const TermView& terms, const std::vector<Triangle>& triangles, const ObjectGroups& groups,
                             double* sums) {
  std::vector<cdouble> out(groups.count);
  for (const Triangle& t : triangles) {
    std::fill(out.begin(), out.end(), cdouble(0, 0));
    object_groups_of(classes_at(terms, t.q_ij), classes_at(terms, t.q_jk), classes_at(terms, t.q_ik), groups, out.data());
    for (const cdouble& z : out) {
      sums[0] += z.real();
      sums[1] += z.imag();
      sums += 2;
    }
  }
}

std::string implausible_triangles(const engine::BinSums& b, std::size_t first, std::size_t values, int beams) {
  const double n3 = static_cast<double>(beams) * beams * beams, f = std::max(b.sums[0], b.sums[1]);
  const double most = n3 * n3 * f * f * f;
  for (std::size_t i = first; i < first + values; ++i)
    if (!(std::abs(b.sums[i]) <= most)) return "a bin whose triple product is not finite or beyond n^6 F^3";
  return "";
}

namespace {

// The mean of per-bin complex estimates and its linearised errors: each bin's value rotated onto
// the mean's phase; its real part is the amplitude's spread, its imaginary part over |mean| the
// phase's (radians). The standard errors are those of the means of these over the bins.
struct Phasor {
  double amplitude = 0, phase = 0;
  std::vector<double> along, across;  // per bin
};

Phasor phasor_of(const std::vector<cdouble>& per_bin) {
  cdouble mean(0, 0);
  for (const cdouble& z : per_bin) mean += z;
  mean /= static_cast<double>(per_bin.size());
  Phasor p;
  p.amplitude = std::abs(mean);
  p.phase = std::arg(mean);
  const cdouble rotate = std::polar(1.0, -p.phase);
  for (const cdouble& z : per_bin) {
    p.along.push_back((z * rotate).real());
    p.across.push_back((z * rotate).imag() / p.amplitude);
  }
  return p;
}

double error_of(const std::vector<double>& v) { return engine::mean_and_error(v).standard_error; }

std::vector<double> difference(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  return d;
}

// n^3 / <F>^3 / R: times a bin's sum of triple products it gives the normalised triple product
// (1 for a perfect point source), as bin_norm does for V^2.
double triple_norm(const engine::BinSums& b, std::size_t flux_index, int beams) {
  const double f = b.sums[flux_index] / b.realisations, n = beams;
  return n * n * n / (f * f * f) / b.realisations;
}

// Each leak pair's per-bin contribution C (normalised as T3) against the bins' mean own T3 O:
// Im(C conj O) / |O|^2 is its share of the closure phase (radians), Re(C conj O) / |O| of the
// amplitude; their means and errors over the bins. With the bins' own and direct T3 (`own`,
// `direct`), the pairs' joint prediction and the single image's bias.
void leak_breakdown(TriangleClosure& x, const std::vector<engine::BinSums>& bins, std::size_t at, const Triangle& t,
                    int beams, const std::vector<cdouble>& own, const std::vector<cdouble>& direct) {
  constexpr double kDegrees = 180 / std::numbers::pi;
  const Phasor o = phasor_of(own), d = phasor_of(direct);
  const cdouble mean_own = std::polar(o.amplitude, o.phase);
  std::vector<cdouble> predicted = own;
  for (std::size_t l = 0; l < t.leak_pairs.size(); ++l, at += 2) {
    const ClosingTerms& c = t.leak_pairs[l];
    std::vector<double> phase, amplitude;
    cdouble mean(0, 0);
    for (std::size_t b = 0; b < bins.size(); ++b) {
      const cdouble z = cdouble(bins[b].sums[at], bins[b].sums[at + 1]) * triple_norm(bins[b], 0, beams);
      predicted[b] += z;
      mean += z / static_cast<double>(bins.size());
      phase.push_back((z * std::conj(mean_own)).imag() / std::norm(mean_own));
      amplitude.push_back((z * std::conj(mean_own)).real() / o.amplitude);
    }
    TriangleLeak leak = leak_of(c);
    leak.t3_real = mean.real(), leak.t3_imag = mean.imag();
    const auto ph = engine::mean_and_error(phase), am = engine::mean_and_error(amplitude);
    leak.closure_phase_deg = ph.mean * kDegrees, leak.closure_phase_stderr_deg = ph.standard_error * kDegrees;
    leak.t3_amplitude = am.mean, leak.t3_amplitude_stderr = am.standard_error;
    x.leaks.push_back(leak);
  }
  const Phasor p = phasor_of(predicted);
  x.closure_phase_bias_pairs_deg = std::remainder(p.phase - o.phase, 2 * std::numbers::pi) * kDegrees;
  x.closure_phase_bias_pairs_stderr_deg = error_of(difference(p.across, o.across)) * kDegrees;
  x.t3_amplitude_bias_pairs = p.amplitude - o.amplitude;
  x.t3_amplitude_bias_pairs_stderr = error_of(difference(p.along, o.along));
  x.closure_phase_bias_direct_deg = std::remainder(d.phase - o.phase, 2 * std::numbers::pi) * kDegrees;
  x.closure_phase_bias_direct_stderr_deg = error_of(difference(d.across, o.across)) * kDegrees;
}

}  // namespace

void object_terms(const std::vector<engine::BinSums>& bins, std::size_t first, const ObjectGroups& groups,
                  std::vector<TriangleClosure>& triangles) {
  const double count = static_cast<double>(bins.size());
  for (auto& t : triangles) {
    t.object_terms.assign(groups.count, cdouble(0, 0));
    t.object_terms_per_bin.assign(bins.size(), std::vector<cdouble>(groups.count));
  }
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const double norm = triple_norm(bins[b], 0, groups.beams);
    const double* s = bins[b].sums.data() + first;
    for (auto& t : triangles)
      for (std::size_t g = 0; g < groups.count; ++g, s += 2) {
        t.object_terms_per_bin[b][g] = cdouble(s[0], s[1]) * norm;
        t.object_terms[g] += t.object_terms_per_bin[b][g] / count;
      }
  }
}

std::vector<TriangleClosure> closure_figures(const std::vector<engine::BinSums>& bins, std::size_t first,
                                             const std::vector<Triangle>& triangles, int beams) {
  constexpr double kDegrees = 180 / std::numbers::pi;
  std::vector<TriangleClosure> out;
  std::size_t pairs_at = first + kTriangleSums * triangles.size();
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const std::size_t at = first + t * kTriangleSums;
    std::vector<cdouble> averaged, own, direct;
    for (const auto& b : bins) {
      averaged.push_back(cdouble(b.sums[at], b.sums[at + 1]) * triple_norm(b, 0, beams));
      own.push_back(cdouble(b.sums[at + 2], b.sums[at + 3]) * triple_norm(b, 0, beams));
      direct.push_back(cdouble(b.sums[at + 4], b.sums[at + 5]) * triple_norm(b, 1, beams));
    }
    const Phasor m = phasor_of(averaged), o = phasor_of(own), d = phasor_of(direct);
    TriangleClosure x;
    x.beam_i = triangles[t].i, x.beam_j = triangles[t].j, x.beam_k = triangles[t].k;
    x.independent = triangles[t].independent;
    x.closure_phase_deg = m.phase * kDegrees;
    x.closure_phase_stderr_deg = error_of(m.across) * kDegrees;
    x.closure_phase_own_deg = o.phase * kDegrees;
    x.closure_phase_own_stderr_deg = error_of(o.across) * kDegrees;
    x.closure_phase_bias_deg = std::remainder(m.phase - o.phase, 2 * std::numbers::pi) * kDegrees;
    x.closure_phase_bias_stderr_deg = error_of(difference(m.across, o.across)) * kDegrees;
    x.t3_amplitude = m.amplitude, x.t3_amplitude_stderr = error_of(m.along);
    x.t3_amplitude_own = o.amplitude, x.t3_amplitude_own_stderr = error_of(o.along);
    x.t3_amplitude_bias = m.amplitude - o.amplitude;
    x.t3_amplitude_bias_stderr = error_of(difference(m.along, o.along));
    x.closure_phase_direct_deg = d.phase * kDegrees;
    x.closure_phase_direct_stderr_deg = error_of(d.across) * kDegrees;
    x.t3_amplitude_direct = d.amplitude, x.t3_amplitude_direct_stderr = error_of(d.along);
    leak_breakdown(x, bins, pairs_at, triangles[t], beams, own, direct);
    pairs_at += 2 * triangles[t].leak_pairs.size();
    out.push_back(std::move(x));
  }
  return out;
}

}  // namespace pupilxt::evaluate

namespace pupilxt {

std::vector<std::complex<double>> triple_product_weights(int n, const std::vector<std::complex<double>>& v) {
  using combination::Combiner;
  std::vector<std::complex<double>> w(1, 1.0);
  for (const auto& x : v) w.push_back(std::norm(x));
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) {
        const auto t = v[Combiner::pair_index(i, j, n)] * v[Combiner::pair_index(j, k, n)] * std::conj(v[Combiner::pair_index(i, k, n)]);
        w.push_back(t), w.push_back(std::conj(t));
      }
  return w;
}

std::vector<TriangleLeak> closing_leak_pairs(int i, int j, int k, int beams) {
  std::vector<TriangleLeak> out;
  for (const evaluate::ClosingTerms& c : evaluate::closing_combinations(i, j, k, beams))
    if (c.own >= 0) out.push_back(evaluate::leak_of(c));
  return out;
}

}  // namespace pupilxt
