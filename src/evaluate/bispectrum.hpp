#pragma once
// Closure phases of the n-beam simulation: per triangle of beams (i < j < k) the triple product
// B = X(f_ij) X(f_jk) conj(X(f_ik)) of the complex amplitudes at its three baselines' peaks, formed
// from the MTF terms of one realisation three ways (piston-averaged, the single image, the own
// terms alone), and the closure phase and triple amplitude from their per-bin sums (docs/evaluate.md).
#include <array>
#include <complex>
#include <optional>
#include <cstddef>
#include <vector>

#include "engine/runner.hpp"
#include "pupilxt/evaluate.hpp"

namespace pupilxt::evaluate {

using cdouble = std::complex<double>;

// The piston combination a term carries: u < 0 none (the own terms, whose sum is the DC term),
// else phi_v - phi_u (u < v: pair (u, v)'s baseline term; u > v: the mirror of pair (v, u)).
struct PistonClass {
  int u = -1, v = -1;
  bool dc() const { return u < 0; }
  bool operator==(const PistonClass&) const = default;
};
// a + b when it is a class (both none; one none; chained (u,v)+(v,w) = (u,w), (u,v)+(x,u) = (x,v);
// or (u,v)+(v,u) = none), else nullopt.
std::optional<PistonClass> closing_sum(PistonClass a, PistonClass b);

// Three classes at a triangle's peaks (f_ij, f_jk, f_ik) whose pistons close: at[2] = at[0] + at[1].
struct ClosingTerms {
  std::array<PistonClass, 3> at;
  int own = -1;  // for a pair of leaks: the peak that keeps its own term
};

// The breakdown's entry of a pair of leaks (its terms and own peak; contributions 0).
TriangleLeak leak_of(const ClosingTerms& combination);

// A triangle of beams and where its three baselines' peaks sit among the resolved lags.
struct Triangle {
  int i = 0, j = 0, k = 0;
  std::size_t q_ij = 0, q_jk = 0, q_ik = 0;  // indices into the engine's term_lags
  bool independent = false;                  // contains beam 0: (n-1)(n-2)/2 such triangles
  std::vector<ClosingTerms> leak_pairs;      // the closing combinations with exactly two leaks (6n - 9)
};

// Every combination of classes at the three peaks whose pistons close, each with `own` set to the
// peak holding the own term when exactly one does (the own triple itself included, own = -1).
std::vector<ClosingTerms> closing_combinations(int i, int j, int k, int beams);

// Every triangle i < j < k of n beams, in lexicographic order; probe_of_pair[p]: the term-lag index
// of pair p's baseline peak (Combiner::pair_index order).
std::vector<Triangle> triangles_of(int beams, const std::vector<std::size_t>& probe_of_pair);

// One realisation's terms X_t(term_lags[q]) at [t * q_count + q] (Combiner term numbering),
// weighted by a resolved object's visibilities as the image weights them (empty: a point source).
struct TermView {
  const cdouble* terms = nullptr;
  std::size_t q_count = 0;
  int beams = 0;
  const std::vector<cdouble>* object = nullptr;
  cdouble at(int t, std::size_t q) const;
};

// The three triple products of one triangle in one realisation.
struct TripleProducts {
  // The expectation over uniformly random beam pistons: the sum over every combination of three
  // terms whose piston combinations close (the own terms, and the leaks that survive).
  cdouble averaged;
  cdouble own;      // the three baselines' own terms alone: the crosstalk-free reference
  cdouble direct;   // the single image: (sum of the terms) at each peak, multiplied
};
TripleProducts triple_products(const TermView& terms, const Triangle& triangle);
// One closing combination's product Y(f_ij) Y(f_jk) conj(Y(f_ik)) of the classes it names.
cdouble closing_product(const TermView& terms, const Triangle& triangle, const ClosingTerms& combination);

// The per-realisation sums of the triangles: six values each (re, im of averaged, own, direct),
// then per triangle re, im of each of its leak pairs' products.
inline constexpr std::size_t kTriangleSums = 6;
std::size_t triangle_sum_count(const std::vector<Triangle>& triangles);
void accumulate_triangles(const TermView& terms, const std::vector<Triangle>& triangles, double* sums);

// The averaged triple product split by the object's factor of each closing combination of terms
// (triple_product_weights' groups): per triangle, 2 sums (re, im) per group, after the triangles'
// kTriangleSums. loop[(u n + v) n + w]: the group of the combination closing around u -> v -> w.
struct ObjectGroups {
  int beams = 0;
  std::size_t count = 0;     // groups per triangle
  std::vector<int> loop;
  explicit ObjectGroups(int beams);
  int pair(int u, int v) const;   // the |V_uv|^2 group
};
void accumulate_object_terms(const TermView& terms, const std::vector<Triangle>& triangles, const ObjectGroups& groups,
                             double* sums);
// Each triangle's groups, normalised per bin (TriangleClosure::object_terms_per_bin) and their
// bin means (object_terms), from the bins' sums starting at `first`.
void object_terms(const std::vector<engine::BinSums>& bins, std::size_t first, const ObjectGroups& groups,
                  std::vector<TriangleClosure>& triangles);

// Why a checkpointed bin's triangle sums (`values` of them from `first`) cannot be (not finite, or
// beyond n^6 F^3 for the bin's largest flux sum F: every triple is a sum of fewer than n^6 products
// of terms at most F each), or "".
std::string implausible_triangles(const engine::BinSums& bin, std::size_t first, std::size_t values, int beams);

// The closure figures of every triangle from the bins' sums starting at `first`: flux index 0 (the
// DC term at lag 0) normalises the averaged and own products, index 1 (|MTF(0)|) the direct ones.
std::vector<TriangleClosure> closure_figures(const std::vector<engine::BinSums>& bins, std::size_t first,
                                             const std::vector<Triangle>& triangles, int beams);

}  // namespace pupilxt::evaluate
