// The triple product's variance in closed form: the unbiased T of a frame is a polynomial of degree 3
// in the pixels' deviations e_p = D_p - mu_p, through zero-mean linear forms l = sum_p w_p e_p. For
// independent pixels the joint cumulant of linear forms is sum_p kappa_k(p) prod w_p (kappa_2 =
// F^2 mu + sigma^2, kappa_k = F^(2k-2) mu for k >= 3: Poisson's cumulants with an excess noise factor
// F, read noise only in the second), and a
// moment of products is the sum over the set partitions (no singletons: zero means) of the products
// of those cumulants (Leonov & Shiryaev 1959) — the moment method of Gordon & Buscher 2012 carried
// to the third order in the counts.
//
// Which partitions, which blocks and which products of weights occur depends on the polynomials'
// shapes alone, not on the frame: each expectation is compiled once (a MomentPlan), and a frame costs
// one pass over its pixels for the distinct weight products (every block's weights are a product of
// the base weights w1, w2, conj w3 and their conjugates) and then sums of products of numbers — fast
// enough to evaluate on every realisation's image (the pixel detector's closed form on the images).
#include <algorithm>
#include <array>
#include <map>

#include "pupilxt/detector.hpp"

namespace pupilxt {

namespace {

using cdouble = std::complex<double>;

// Powers of the base weights b_0..b_5 in a product of weights: b_0..2 and their conjugates b_3..5.
using Powers = std::array<int, 6>;
constexpr std::size_t kBases = 6;

Powers conjugate(const Powers& p) { return {p[3], p[4], p[5], p[0], p[1], p[2]}; }
Powers sum(const Powers& a, const Powers& b) {
  Powers out{};
  for (std::size_t i = 0; i < kBases; ++i) out[i] = a[i] + b[i];
  return out;
}

// Every block any plan meets: its weight product and its size (k forms: the cumulant F^(2k-2) mu,
// plus sigma^2 for a pair). The weight products form a tree (each one a smaller one times a base),
// so a frame computes each of them with one multiplication per pixel.
class Blocks {
 public:
  int block(const Powers& powers, int size) {
    const auto key = std::make_pair(product(powers), size);
    const auto found = ids_.find(key);
    if (found != ids_.end()) return found->second;
    blocks_.push_back(key);
    return ids_[key] = static_cast<int>(blocks_.size()) - 1;
  }
  // Each block's cumulant for the frame of means `mu` and the base weights.
  std::vector<cdouble> cumulants(const std::vector<double>& mu, double read2, double f2,
                                 const std::array<const std::vector<cdouble>*, kBases>& base) const {
    const std::size_t n = parent_.size();
    std::vector<cdouble> value(n), with_mu(n, 0.0), plain(n, 0.0);
    for (std::size_t p = 0; p < mu.size(); ++p) {
      value[0] = 1;
      for (std::size_t i = 1; i < n; ++i) {
        value[i] = value[parent_[i]] * (*base[by_[i]])[p];
        with_mu[i] += value[i] * mu[p];
        plain[i] += value[i];
      }
    }
    std::vector<cdouble> out;
    for (const auto& [product, size] : blocks_) {
      double gain = 1;  // F^(2k-2) for a block of k forms
      for (int k = 1; k < size; ++k) gain *= f2;
      out.push_back(gain * with_mu[product] + (size == 2 ? read2 * plain[product] : cdouble(0)));
    }
    return out;
  }

 private:
  // The product's index in the tree, adding its ancestors (fewer powers of the last base first).
  int product(const Powers& powers) {
    const auto found = product_ids_.find(powers);
    if (found != product_ids_.end()) return found->second;
    std::size_t b = kBases;
    while (b > 0 && powers[b - 1] == 0) --b;
    if (b == 0) return 0;  // the empty product (the root)
    Powers smaller = powers;
    --smaller[b - 1];
    const int parent = product(smaller);
    parent_.push_back(parent);
    by_.push_back(b - 1);
    return product_ids_[powers] = static_cast<int>(parent_.size()) - 1;
  }

  std::map<std::pair<int, int>, int> ids_;
  std::vector<std::pair<int, int>> blocks_;  // (weight product, size)
  std::map<Powers, int> product_ids_{{Powers{}, 0}};
  std::vector<int> parent_{0};
  std::vector<std::size_t> by_{0};
};

// A polynomial's shape: per term, the forms (weight powers) whose product it is; its coefficients
// come with each frame.
using Shape = std::vector<std::vector<Powers>>;

// E[A conj(B)] (conjugate) or E[A B] of two polynomials of these shapes, for any coefficients: per
// pair of terms the partitions of their forms into blocks of two or more (ids in `blocks`).
class MomentPlan {
 public:
  MomentPlan(Blocks& blocks, const Shape& a, const Shape& b, bool conjugate_b) : conjugate_(conjugate_b), width_(b.size()) {
    std::map<std::vector<Powers>, int> moment_of;  // the same multiset of forms: the same moment
    for (const auto& x : a)
      for (const auto& y : b) {
        std::vector<Powers> forms = x;
        for (const Powers& f : y) forms.push_back(conjugate_b ? conjugate(f) : f);
        std::vector<Powers> key = forms;
        std::sort(key.begin(), key.end());
        const auto found = moment_of.find(key);
        if (found != moment_of.end()) {
          moment_.push_back(found->second);
          continue;
        }
        moment_.push_back(moment_of[key] = static_cast<int>(moments_.size()));
        moments_.emplace_back();
        std::vector<int> blocks_so_far;
        partitions(blocks, forms, blocks_so_far, moments_.back());
      }
  }
  cdouble evaluate(const std::vector<cdouble>& cumulants, const std::vector<cdouble>& a, const std::vector<cdouble>& b) const {
    std::vector<cdouble> moment;
    for (const auto& partition_list : moments_) {
      cdouble m = 0;
      for (const auto& partition : partition_list) {
        cdouble product = 1;
        for (const int block : partition) product *= cumulants[static_cast<std::size_t>(block)];
        m += product;
      }
      moment.push_back(m);
    }
    cdouble total = 0;
    for (std::size_t x = 0; x < a.size(); ++x)
      for (std::size_t y = 0; y < width_; ++y)
        total += a[x] * (conjugate_ ? std::conj(b[y]) : b[y]) * moment[static_cast<std::size_t>(moment_[x * width_ + y])];
    return total;
  }

 private:
  // Every partition of `rest` into blocks of two or more: the first form's block is it and any
  // subset of the others.
  static void partitions(Blocks& blocks, const std::vector<Powers>& rest, std::vector<int>& so_far,
                         std::vector<std::vector<int>>& out) {
    if (rest.empty()) {
      out.push_back(so_far);
      return;
    }
    if (rest.size() == 1) return;
    const std::size_t others = rest.size() - 1;
    for (unsigned mask = 1; mask < (1u << others); ++mask) {
      Powers product = rest.front();
      std::vector<Powers> left;
      int size = 1;
      for (std::size_t i = 0; i < others; ++i) {
        if ((mask >> i) & 1u) {
          product = sum(product, rest[i + 1]);
          ++size;
        } else {
          left.push_back(rest[i + 1]);
        }
      }
      if (left.size() == 1) continue;
      so_far.push_back(blocks.block(product, size));
      partitions(blocks, left, so_far, out);
      so_far.pop_back();
    }
  }

  bool conjugate_;
  std::size_t width_;
  std::vector<int> moment_;                             // per pair of terms (x * |B| + y): its moment
  std::vector<std::vector<std::vector<int>>> moments_;  // per distinct moment: its partitions' blocks
};

// The forms of the triple product: l1, l2, l3 (weights w1, w2, u3 = conj w3), q12, q13, q23 (their
// pairwise products), tau (u1 u2 u3).
constexpr Powers kL1{1, 0, 0, 0, 0, 0}, kL2{0, 1, 0, 0, 0, 0}, kL3{0, 0, 1, 0, 0, 0};
constexpr Powers kQ12{1, 1, 0, 0, 0, 0}, kQ13{1, 0, 1, 0, 0, 0}, kQ23{0, 1, 1, 0, 0, 0}, kTau{1, 1, 1, 0, 0, 0};
// Y = T - m1 m2 conj(m3), expanded about the means (docs/detector.md): E Y = 0; its terms' forms in
// the order of bispectrum_noise's coefficients.
const Shape kTriple = {{}, {kL3}, {kL2}, {kL1}, {kQ12}, {kQ13}, {kQ23}, {kTau},
                       {kL2, kL3}, {kL1, kL3}, {kL1, kL2}, {kQ12, kL3}, {kQ13, kL2}, {kQ23, kL1}, {kL1, kL2, kL3}};
// The power spectrum's Q - |m|^2: forms l (w), conj l and a (|w|^2).
constexpr Powers kL{1, 0, 0, 0, 0, 0}, kLc{0, 0, 0, 1, 0, 0}, kA{1, 0, 0, 1, 0, 0};
const Shape kPower = {{}, {kL}, {kLc}, {kL, kLc}, {kA}};

struct Plans {
  Blocks triple, power;  // the blocks of each polynomial's plans
  MomentPlan triple_mean{triple, kTriple, {{}}, false}, triple_variance{triple, kTriple, kTriple, true},
      triple_pseudo{triple, kTriple, kTriple, false};
  MomentPlan power_mean{power, kPower, {{}}, false}, power_variance{power, kPower, kPower, false};
};
const Plans& plans() {
  static const Plans compiled;  // thread-safe initialisation; read-only after
  return compiled;
}

cdouble weighted_sum(const std::vector<cdouble>& w, const std::vector<double>& values, double add = 0) {
  cdouble s = 0;
  for (std::size_t p = 0; p < w.size(); ++p) s += w[p] * (values[p] + add);
  return s;
}

std::vector<cdouble> product(const std::vector<cdouble>& a, const std::vector<cdouble>& b) {
  std::vector<cdouble> out(a.size());
  for (std::size_t p = 0; p < a.size(); ++p) out[p] = a[p] * b[p];
  return out;
}

std::vector<cdouble> conjugated(const std::vector<cdouble>& w) {
  std::vector<cdouble> out(w.size());
  for (std::size_t p = 0; p < w.size(); ++p) out[p] = std::conj(w[p]);
  return out;
}

}  // namespace

BispectrumNoise bispectrum_noise(const std::vector<double>& mu, double read_noise_e, const std::vector<cdouble>& w1,
                                 const std::vector<cdouble>& w2, const std::vector<cdouble>& w3, double excess_noise) {
  const double read2 = read_noise_e * read_noise_e, f2 = excess_noise * excess_noise;
  // The excess noise's effective photon counter: the counts' second cumulant F^2 mu, the third F^4 mu.
  std::vector<double> mu2(mu.size());
  for (std::size_t p = 0; p < mu.size(); ++p) mu2[p] = f2 * mu[p];
  const std::vector<cdouble> u3 = conjugated(w3), c1 = conjugated(w1), c2 = conjugated(w2);
  const std::vector<cdouble> u12 = product(w1, w2), u13 = product(w1, u3), u23 = product(w2, u3), u123 = product(u12, u3);
  const cdouble m1 = weighted_sum(w1, mu), m2 = weighted_sum(w2, mu), m3 = weighted_sum(u3, mu);
  const cdouble s12 = weighted_sum(u12, mu2, read2), s13 = weighted_sum(u13, mu2, read2), s23 = weighted_sum(u23, mu2, read2);
  // sum u1 u2 u3 (2 F^4 mu + 3 F^2 sigma^2)
  const cdouble c0 = weighted_sum(u123, mu, 1.5 * read2 / f2) * (2 * f2 * f2);
  // The frame's S_ab = s_ab + F^2 q_ab and its triple term sum u1 u2 u3 (2 F^4 D + 3 F^2 sigma^2) = c0 + 2 F^4 tau.
  const cdouble g(f2, 0), g2(2 * f2 * f2, 0);
  const std::vector<cdouble> y = {c0 - s12 * m3 - s13 * m2 - s23 * m1,
                                  m1 * m2 - s12, m1 * m3 - s13, m2 * m3 - s23,
                                  -g * m3, -g * m2, -g * m1, g2,
                                  m1, m2, m3, -g, -g, -g, 1.0};
  const Plans& plan = plans();
  const std::vector<cdouble> cumulants = plan.triple.cumulants(mu, read2, f2, {&w1, &w2, &u3, &c1, &c2, &w3});
  BispectrumNoise out;
  out.value = m1 * m2 * m3;
  out.mean_residual = plan.triple_mean.evaluate(cumulants, y, {1.0});
  out.variance = plan.triple_variance.evaluate(cumulants, y, y).real();
  const double pseudo = plan.triple_pseudo.evaluate(cumulants, y, y).real();  // Re E[Y^2]
  out.variance_real = 0.5 * (out.variance + pseudo);
  out.variance_imag = 0.5 * (out.variance - pseudo);
  return out;
}

PowerSpectrumCheck power_spectrum_by_partitions(const std::vector<double>& mu, double read_noise_e,
                                                const std::vector<cdouble>& w, double excess_noise) {
  // Q - |m|^2 = 2 Re(conj(m) l) + |l|^2 - sum |w|^2 (F^2 mu + sigma^2) - F^2 sum |w|^2 e.
  const double read2 = read_noise_e * read_noise_e, f2 = excess_noise * excess_noise;
  std::vector<double> mu2(mu.size()), w2(w.size());
  for (std::size_t p = 0; p < mu.size(); ++p) mu2[p] = f2 * mu[p];
  for (std::size_t p = 0; p < w.size(); ++p) w2[p] = std::norm(w[p]);
  const std::vector<cdouble> wc = conjugated(w);
  const cdouble m = weighted_sum(w, mu);
  double bias = 0;
  for (std::size_t p = 0; p < w.size(); ++p) bias += w2[p] * (mu2[p] + read2);
  const std::vector<cdouble> y = {-bias, std::conj(m), m, 1.0, -f2};
  const Plans& plan = plans();
  const std::vector<cdouble> cumulants = plan.power.cumulants(mu, read2, f2, {&w, &w, &w, &wc, &wc, &wc});
  // Every form here is real or comes with its conjugate, so Y is real: E Y^2 is its variance.
  PowerSpectrumCheck out;
  out.mean_residual = plan.power_mean.evaluate(cumulants, y, {1.0}).real();
  out.variance = plan.power_variance.evaluate(cumulants, y, y).real();
  return out;
}

}  // namespace pupilxt
