#include "combination/combiner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace pupilxt::combination {

using fft::cdouble;
using fft::cfloat;

namespace {
constexpr double kPi = std::numbers::pi;

// exp(i pi step m^2 / N) with step m^2 reduced modulo 2N first, so the phase is exact for any m.
cdouble chirp(long m, long n, double sign, int step = 1) {
  const long long r = (static_cast<long long>(step) * m * m) % (2LL * n);
  const double phase = sign * kPi * static_cast<double>(r) / static_cast<double>(n);
  return {std::cos(phase), std::sin(phase)};
}
}  // namespace

struct ImagePlane {
  int half = 0, side = 0;                              // pixels i = 0 .. side - 1, u = step (i - half)
  std::unique_ptr<propagation::ToeplitzBatch> x, y;    // the chirp-z passes along x, then y
  std::vector<std::vector<cfloat>> phase;              // [beam][i: position and propagation along x, side + i: along y]

  // Beam b's value at pixel (i, v) of its transformed field e ([i][v]), its phases applied.
  cfloat value(const cfloat* e, int b, int i, int v) const {
    const cfloat* f = phase[b].data();
    return fft::cmul(fft::cmul(e[static_cast<std::size_t>(i) * side + v], f[i]), f[side + v]);
  }
  // Every beam's field onto the square: e[b] ([i][v]); t, wx, wy: the passes' zeroed scratch.
  void transform(const std::vector<const cfloat*>& fields, int n, cfloat* t, cfloat* wx, cfloat* wy,
                 std::vector<fft::aligned_vector<cfloat>>& e) const {
    for (std::size_t b = 0; b < fields.size(); ++b) {
      // Along x for every row y (written [u][y]), then along y for every u.
      x->apply(fields[b], n, 1, t, 1, n, wx);
      y->apply(t, n, 1, e[b].data(), side, 1, wy);
    }
  }
};

// Beam i's pupil correlated with beam j's pupil propagated by lambda_z_j - lambda_z_i (no stop):
// C_ij(t) = sum_{x,y} p_i(x + t, y) conj(B(x, y)) for t in [t_lo, t_hi].
struct Combiner::RelativePair {
  int i, j;
  long t_lo, t_hi;
  int nb;       // B window width
  int length;   // correlation FFT length
  std::unique_ptr<propagation::FresnelPropagator> propagator;
  std::unique_ptr<fft::BatchPlanF> forward;
  std::unique_ptr<fft::PlanD> backward;
};

struct Combiner::Workspace {
  fft::aligned_vector<cfloat> spectra;             // beams x n x corr_length
  std::vector<float> auto_spec;
  std::vector<std::vector<cfloat>> cross;          // per direct pair
  fft::aligned_vector<cdouble> corr;
  std::vector<cdouble> r;                          // assembled autocorrelation, per lag
  // Relative pairs.
  fft::aligned_vector<cfloat> rel_in, rel_b, rel_p, rel_bs;
  std::vector<fft::aligned_vector<cfloat>> rel_work;  // per pair: each keeps its own zero padding
  std::vector<cfloat> rel_acc;
  // Pinhole.
  fft::aligned_vector<cfloat> czt_work_x, czt_work_y, czt_t;  // separate: each keeps its zero padding
  std::vector<fft::aligned_vector<cfloat>> e;
  std::vector<double> lsf, re, im;
  std::vector<cdouble> term_lsf;                    // one term's LSF, per u
  std::vector<cfloat> row_values;                   // every beam's phased values on one pixel row, [b][v]
  std::vector<cdouble> pair_lsf;                    // image_terms: every pair's LSF, [pair][u]
};

Combiner::Combiner(const CombinerConfig& config)
    : config_(config), n_(2 * config.half + 1), beams_(static_cast<int>(config.positions_px.size())) {
  const int k_count = config_.frequencies;
  for (int lag : config_.term_lags)
    if (lag < 0 || lag >= k_count) throw std::invalid_argument("term lag outside the frequency range");
  if (!config_.pair_weights.empty() &&
      config_.pair_weights.size() != static_cast<std::size_t>(beams_) * (beams_ - 1) / 2)
    throw std::invalid_argument("pair weights: one per pair of beams, or none");
  for (const cdouble& w : config_.pair_weights)
    if (!std::isfinite(w.real()) || !std::isfinite(w.imag())) throw std::invalid_argument("pair weight not finite");
  if (config_.pinhole) {
    setup_pinhole();
    return;
  }
  corr_length_ = fft::fast_length(2L * n_ - 1);
  row_forward_ = std::make_unique<fft::BatchPlanF>(corr_length_, n_, corr_length_, FFTW_FORWARD);
  corr_backward_ = std::make_unique<fft::PlanD>(corr_length_, FFTW_BACKWARD);
  for (int i = 0; i < beams_; ++i)
    for (int j = i + 1; j < beams_; ++j) {
      const bool relative = config_.no_stop && config_.lambda_z[i] != config_.lambda_z[j];
      if (!relative) {
        direct_pairs_.push_back({i, j});
        continue;
      }
      auto pair = std::make_unique<RelativePair>();
      pair->i = i;
      pair->j = j;
      const long o = config_.positions_px[i] - config_.positions_px[j];
      pair->t_lo = -(k_count - 1) - o;
      pair->t_hi = (k_count - 1) - o;
      const int h = config_.half;
      const long xb_lo = -h - pair->t_hi, xb_hi = h - pair->t_lo;
      pair->nb = static_cast<int>(xb_hi - xb_lo + 1);
      pair->length = fft::fast_length(static_cast<long>(n_) + pair->nb - 1);
      pair->propagator = std::make_unique<propagation::FresnelPropagator>(
          h, -h, h, xb_lo, xb_hi, config_.lambda_z[j] - config_.lambda_z[i], config_.grid);
      pair->forward = std::make_unique<fft::BatchPlanF>(pair->length, n_, pair->length, FFTW_FORWARD);
      pair->backward = std::make_unique<fft::PlanD>(pair->length, FFTW_BACKWARD);
      relative_pairs_.push_back(std::move(pair));
    }
}

void Combiner::setup_pinhole() {
  // Pinhole: the disc u^2 + v^2 < r^2 on the image pixels.
  const int k_count = config_.frequencies;
  const double r = config_.pinhole_radius_px;
  if (!(r > 0)) throw std::invalid_argument("pinhole radius must be positive");
  pin_half_ = pinhole_half_of(r);
  for (int u = -pin_half_; u <= pin_half_; ++u) {
    int v = pin_half_;
    while (v > 0 && !inside_pinhole(u, v, r)) --v;
    pin_rows_.push_back(v);
  }
  pin_plane_ = image_plane(pin_half_, 1);
  const long big_n = config_.image_grid;
  cos_table_.resize(static_cast<std::size_t>(pin_half_) * k_count);
  sin_table_.resize(cos_table_.size());
  for (int u = 1; u <= pin_half_; ++u)
    for (int k = 0; k < k_count; ++k) {
      const long long uk = (static_cast<long long>(u) * k) % big_n;
      const double phase = 2 * kPi * static_cast<double>(uk) / static_cast<double>(big_n);
      cos_table_[static_cast<std::size_t>(u - 1) * k_count + k] = std::cos(phase);
      sin_table_[static_cast<std::size_t>(u - 1) * k_count + k] = std::sin(phase);
    }
}

Combiner::~Combiner() = default;

std::unique_ptr<ImagePlane> Combiner::image_plane(int half, int step) const {
  // exp(-2 pi i u x / N), u = step i', as chirps: exp(-i pi step (i'^2 + x^2 - (i' - x)^2) / N).
  auto p = std::make_unique<ImagePlane>();
  p->half = half;
  p->side = 2 * half + 1;
  const int nu = p->side, h = config_.half;
  const long big_n = config_.image_grid;
  std::vector<cdouble> kernel(static_cast<std::size_t>(n_ + nu - 1));
  for (int m = 0; m < n_ + nu - 1; ++m) kernel[m] = chirp(-half - h + m, big_n, +1, step);
  std::vector<cdouble> pre(n_), post(nu);
  for (int j = 0; j < n_; ++j) pre[j] = chirp(j - h, big_n, -1, step);
  for (int i = 0; i < nu; ++i) post[i] = chirp(i - half, big_n, -1, step);
  p->x = std::make_unique<propagation::ToeplitzBatch>(n_, nu, n_, kernel, pre, post);
  p->y = std::make_unique<propagation::ToeplitzBatch>(n_, nu, nu, kernel, pre, post);
  for (int b = 0; b < beams_; ++b) {
    std::vector<cfloat> factors(2 * static_cast<std::size_t>(nu));
    for (int i = 0; i < nu; ++i) {
      const long u = static_cast<long>(step) * (i - half);
      const long long xu = ((static_cast<long long>(u) * config_.positions_px[b]) % big_n + big_n) % big_n;
      const double ramp_phase = -2 * kPi * static_cast<double>(xu) / static_cast<double>(big_n);
      double h_phase = 0;
      if (config_.no_stop) {
        const double f = static_cast<double>(u) / static_cast<double>(big_n);
        h_phase = -kPi * config_.lambda_z[b] * f * f;
      }
      factors[i] = cfloat(std::polar(1.0, ramp_phase + h_phase));
      factors[nu + i] = cfloat(std::polar(1.0, h_phase));
    }
    p->phase.push_back(std::move(factors));
  }
  return p;
}

std::vector<float> Combiner::picture(const std::vector<const cfloat*>& fields, int half, int step) const {
  const std::unique_ptr<ImagePlane> p = image_plane(half, step);
  const int side = p->side;
  fft::aligned_vector<cfloat> wx(p->x->workspace_size(), cfloat(0, 0)), wy(p->y->workspace_size(), cfloat(0, 0));
  fft::aligned_vector<cfloat> t(static_cast<std::size_t>(side) * n_, cfloat(0, 0));
  std::vector<fft::aligned_vector<cfloat>> e(beams_);
  for (auto& image : e) image.assign(static_cast<std::size_t>(side) * side, cfloat(0, 0));
  p->transform(fields, n_, t.data(), wx.data(), wy.data(), e);
  std::vector<float> out(static_cast<std::size_t>(side) * side);
  for (int u = 0; u < side; ++u)
    for (int v = 0; v < side; ++v) {
      cfloat total(0, 0);  // as the pinhole's image sums its beams (image())
      for (int b = 0; b < beams_; ++b) total += p->value(e[b].data(), b, u, v);
      out[static_cast<std::size_t>(v) * side + u] =
          static_cast<float>(static_cast<double>(total.real()) * total.real() + static_cast<double>(total.imag()) * total.imag());
    }
  return out;
}


std::size_t Combiner::workspace_bytes(const CombinerConfig& c) {
  const std::size_t n = 2 * static_cast<std::size_t>(c.half) + 1;
  const std::size_t beams = c.positions_px.size();
  const std::size_t k = static_cast<std::size_t>(c.frequencies);
  std::size_t bytes = 16 * k;  // r
  if (!c.pinhole) {
    const std::size_t l = fft::fast_length(2L * static_cast<long>(n) - 1);
    bytes += beams * n * l * 8 + l * 4 + beams * beams * l * 8 + l * 16;
    if (c.no_stop) {
      const std::size_t nb = n + 2 * static_cast<std::size_t>(c.frequencies);
      const std::size_t lr = fft::fast_length(static_cast<long>(n + nb));
      bytes += 8 * (n * n + 2 * n * nb + 3 * n * lr) + 16 * lr;
    }
    return bytes;
  }
  // make_workspace(): the two chirp-z batches' padded rows and spectra, the transposed rows, every
  // beam's image on the pinhole square, the LSF and its transforms, one row of every beam's phased
  // values and every pair's LSF (image_terms).
  const int ni = static_cast<int>(n), nu = 2 * pinhole_half_of(c.pinhole_radius_px) + 1;
  const std::size_t u = static_cast<std::size_t>(nu);
  bytes += sizeof(cfloat) * (propagation::ToeplitzBatch::workspace_size_for(ni, nu, ni) +
                             propagation::ToeplitzBatch::workspace_size_for(ni, nu, nu) + u * n + beams * u * u);
  return bytes + 8 * u + 16 * k + 16 * u + 8 * beams * u + 16 * beams * (beams - 1) / 2 * u;
}

std::size_t Combiner::shared_bytes(const CombinerConfig& c) {
  if (!c.pinhole) return 0;
  const int n = 2 * c.half + 1, half = pinhole_half_of(c.pinhole_radius_px), nu = 2 * half + 1;
  const std::size_t tables = 2 * sizeof(double) * static_cast<std::size_t>(half) * static_cast<std::size_t>(c.frequencies);
  return tables + 2 * propagation::ToeplitzBatch::shared_bytes_for(n, nu) +
         c.positions_px.size() * 2 * sizeof(cfloat) * static_cast<std::size_t>(nu);
}

void Combiner::WorkspaceDeleter::operator()(Workspace* w) const { delete w; }

Combiner::WorkspacePtr Combiner::make_workspace() const {
  WorkspacePtr w(new Workspace());
  const int k_count = config_.frequencies;
  w->r.assign(k_count, cdouble(0, 0));
  if (!config_.pinhole) {
    w->spectra.assign(static_cast<std::size_t>(beams_) * n_ * corr_length_, cfloat(0, 0));
    w->auto_spec.assign(corr_length_, 0.0f);
    w->cross.assign(direct_pairs_.size(), std::vector<cfloat>(corr_length_));
    std::size_t corr = corr_length_;
    for (const auto& p : relative_pairs_) {
      corr = std::max<std::size_t>(corr, p->length);
      w->rel_in.resize(static_cast<std::size_t>(n_) * n_);
      w->rel_b.resize(std::max<std::size_t>(w->rel_b.size(), static_cast<std::size_t>(n_) * p->nb));
      w->rel_work.emplace_back(p->propagator->workspace_size(), cfloat(0, 0));
      w->rel_p.resize(std::max<std::size_t>(w->rel_p.size(), static_cast<std::size_t>(n_) * p->length));
      w->rel_bs.resize(std::max<std::size_t>(w->rel_bs.size(), static_cast<std::size_t>(n_) * p->length));
      w->rel_acc.resize(std::max<std::size_t>(w->rel_acc.size(), p->length));
    }
    w->corr.assign(corr, cdouble(0, 0));
  } else {
    const int nu = 2 * pin_half_ + 1;
    w->czt_work_x.assign(pin_plane_->x->workspace_size(), cfloat(0, 0));
    w->czt_work_y.assign(pin_plane_->y->workspace_size(), cfloat(0, 0));
    w->czt_t.assign(static_cast<std::size_t>(nu) * n_, cfloat(0, 0));
    // One beam at a time: assign(beams, prototype) would hold a zeroed prototype of nu^2 besides
    // them (1.25 GB at pupil 8, pinhole 10: the peak the memory estimate missed, issue #21).
    w->e.resize(beams_);
    for (auto& image : w->e) image.assign(static_cast<std::size_t>(nu) * nu, cfloat(0, 0));
    w->lsf.assign(nu, 0.0);
    w->re.assign(k_count, 0.0);
    w->im.assign(k_count, 0.0);
    w->term_lsf.assign(nu, cdouble(0, 0));
    w->row_values.assign(static_cast<std::size_t>(beams_) * nu, cfloat(0, 0));
    w->pair_lsf.assign(static_cast<std::size_t>(beams_) * (beams_ - 1) / 2 * nu, cdouble(0, 0));
  }
  return w;
}

double Combiner::mtf2(const std::vector<const cfloat*>& fields, Workspace& work, double* out) const {
  return combine(fields, work, {out, nullptr});
}

double Combiner::combine(const std::vector<const cfloat*>& fields, Workspace& work, const CombinerOutput& out) const {
  if (out.terms) std::fill(out.terms, out.terms + static_cast<std::size_t>(term_count()) * config_.term_lags.size(), cdouble(0, 0));
  if (config_.pinhole) {
    beam_images(fields, work);
    if (out.terms) image_terms(work, out.terms);
    if (out.mtf2) {
      image(fields, work, out.mtf2, out.slice);
      return std::sqrt(out.mtf2[0]);
    }
    double f = 0;  // MTF(0) = the flux inside the pinhole: the LSF's sum
    image(fields, work, nullptr, out.slice);
    for (double v : work.lsf) f += v;
    return std::abs(f);
  }
  correlations(fields, work, out.terms);
  if (out.slice) std::copy(work.r.begin(), work.r.end(), out.slice);
  if (out.mtf2)
    for (int k = 0; k < config_.frequencies; ++k) out.mtf2[k] = std::norm(work.r[k]);
  return std::abs(work.r[0]);
}

template <typename ValueAt>
void Combiner::deposit(int pair, long o, long t_lo, long t_hi, ValueAt value_at, Workspace& work, cdouble* terms) const {
  // C(t) lands at k = t + o (the mirror term, centred at o = x_i - x_j < 0) and, conjugated, at
  // k = -t - o (the baseline term).
  // A resolved object weights the baseline landing by w and the mirror by conj(w); a point source
  // adds C as it is.
  const int k_count = config_.frequencies;
  const bool weighted = !config_.pair_weights.empty();
  const cdouble w = weighted ? config_.pair_weights[pair] : cdouble(1, 0);
  for (long t = t_lo; t <= t_hi; ++t) {
    const cdouble c = value_at(t);
    const long k1 = t + o, k2 = -t - o;
    if (k1 >= 0 && k1 < k_count) work.r[k1] += weighted ? std::conj(w) * c : c;
    if (k2 >= 0 && k2 < k_count) work.r[k2] += weighted ? w * std::conj(c) : std::conj(c);
  }
  if (!terms) return;
  const std::size_t q_count = config_.term_lags.size();
  cdouble* plus = terms + static_cast<std::size_t>(beams_ + 2 * pair) * q_count;
  cdouble* minus = plus + q_count;
  for (std::size_t q = 0; q < q_count; ++q) {
    const long k = config_.term_lags[q];
    if (-k - o >= t_lo && -k - o <= t_hi) plus[q] = std::conj(value_at(-k - o));
    if (k - o >= t_lo && k - o <= t_hi) minus[q] = value_at(k - o);
  }
}

void Combiner::correlations(const std::vector<const cfloat*>& fields, Workspace& work, cdouble* terms) const {
  std::fill(work.r.begin(), work.r.end(), cdouble(0, 0));
  row_spectra(fields, work);
  own_terms(work, terms);
  // Cross terms C_ij(t) = sum A_i(x + t) conj(A_j(x)).
  for (std::size_t p = 0; p < direct_pairs_.size(); ++p) direct_pair(p, work, terms);
  // Pairs with different propagation and no stop.
  for (std::size_t p = 0; p < relative_pairs_.size(); ++p) relative_pair(p, fields, work, terms);
}

void Combiner::row_spectra(const std::vector<const cfloat*>& fields, Workspace& work) const {
  const int l = corr_length_;
  for (int b = 0; b < beams_; ++b) {
    cfloat* s = work.spectra.data() + static_cast<std::size_t>(b) * n_ * l;
    for (int y = 0; y < n_; ++y) {
      cfloat* row = s + static_cast<std::size_t>(y) * l;
      std::copy(fields[b] + static_cast<std::size_t>(y) * n_, fields[b] + static_cast<std::size_t>(y + 1) * n_, row);
      std::fill(row + n_, row + l, cfloat(0, 0));
    }
    row_forward_->execute(s);
  }
}

void Combiner::own_terms(Workspace& work, cdouble* terms) const {
  // Auto terms sit at lag 0: summed into one transform, or one per beam when the terms are wanted.
  const int l = corr_length_;
  const int k_count = config_.frequencies;
  const std::size_t q_count = config_.term_lags.size();
  const double scale = 1.0 / l;
  const int auto_groups = terms ? beams_ : 1;
  for (int g = 0; g < auto_groups; ++g) {
    std::fill(work.auto_spec.begin(), work.auto_spec.end(), 0.0f);
    for (int b = terms ? g : 0; b < (terms ? g + 1 : beams_); ++b) {
      const cfloat* s = work.spectra.data() + static_cast<std::size_t>(b) * n_ * l;
      for (int y = 0; y < n_; ++y) {
        const cfloat* row = s + static_cast<std::size_t>(y) * l;
        float* a = work.auto_spec.data();
        for (int f = 0; f < l; ++f) a[f] += row[f].real() * row[f].real() + row[f].imag() * row[f].imag();
      }
    }
    for (int f = 0; f < l; ++f) work.corr[f] = cdouble(work.auto_spec[f], 0.0);
    corr_backward_->execute(work.corr.data());
    for (int t = 0; t < n_ && t < k_count; ++t) work.r[t] += work.corr[t] * scale;
    if (terms)
      for (std::size_t q = 0; q < q_count; ++q)
        if (config_.term_lags[q] < n_) terms[g * q_count + q] = work.corr[config_.term_lags[q]] * scale;
  }
}

void Combiner::direct_pair(std::size_t p, Workspace& work, cdouble* terms) const {
  const int l = corr_length_;
  const double scale = 1.0 / l;
  const auto [i, j] = direct_pairs_[p];
  const cfloat* si = work.spectra.data() + static_cast<std::size_t>(i) * n_ * l;
  const cfloat* sj = work.spectra.data() + static_cast<std::size_t>(j) * n_ * l;
  cfloat* acc = work.cross[p].data();
  std::fill(acc, acc + l, cfloat(0, 0));
  for (int y = 0; y < n_; ++y) {
    const cfloat* ri = si + static_cast<std::size_t>(y) * l;
    const cfloat* rj = sj + static_cast<std::size_t>(y) * l;
    for (int f = 0; f < l; ++f) acc[f] += fft::cmulc(ri[f], rj[f]);
  }
  for (int f = 0; f < l; ++f) work.corr[f] = cdouble(acc[f]);
  corr_backward_->execute(work.corr.data());
  const long o = config_.positions_px[i] - config_.positions_px[j];
  deposit(pair_index(i, j, beams_), o, -(n_ - 1), n_ - 1,
          [&](long t) { return work.corr[(t + l) % l] * scale; }, work, terms);
}

void Combiner::relative_pair(std::size_t pi, const std::vector<const cfloat*>& fields, Workspace& work,
                             cdouble* terms) const {
  const auto& pair = relative_pairs_[pi];
  const int lr = pair->length;
  // Beam j's pupil, [y][x] -> [x][y], propagated by lambda_z_j - lambda_z_i.
  for (int y = 0; y < n_; ++y)
    for (int x = 0; x < n_; ++x) work.rel_in[static_cast<std::size_t>(x) * n_ + y] = fields[pair->j][y * n_ + x];
  pair->propagator->apply(work.rel_in.data(), work.rel_b.data(), work.rel_work[pi].data());
  for (int y = 0; y < n_; ++y) {
    cfloat* prow = work.rel_p.data() + static_cast<std::size_t>(y) * lr;
    std::copy(fields[pair->i] + static_cast<std::size_t>(y) * n_, fields[pair->i] + static_cast<std::size_t>(y + 1) * n_, prow);
    std::fill(prow + n_, prow + lr, cfloat(0, 0));
    cfloat* brow = work.rel_bs.data() + static_cast<std::size_t>(y) * lr;
    const cfloat* b = work.rel_b.data() + static_cast<std::size_t>(y) * pair->nb;
    std::copy(b, b + pair->nb, brow);
    std::fill(brow + pair->nb, brow + lr, cfloat(0, 0));
  }
  pair->forward->execute(work.rel_p.data());
  pair->forward->execute(work.rel_bs.data());
  std::fill(work.rel_acc.begin(), work.rel_acc.begin() + lr, cfloat(0, 0));
  for (int y = 0; y < n_; ++y) {
    const cfloat* prow = work.rel_p.data() + static_cast<std::size_t>(y) * lr;
    const cfloat* brow = work.rel_bs.data() + static_cast<std::size_t>(y) * lr;
    for (int f = 0; f < lr; ++f) work.rel_acc[f] += fft::cmulc(prow[f], brow[f]);
  }
  for (int f = 0; f < lr; ++f) work.corr[f] = cdouble(work.rel_acc[f]);
  pair->backward->execute(work.corr.data());
  const double rscale = 1.0 / lr;
  const long o = config_.positions_px[pair->i] - config_.positions_px[pair->j];
  const long t_hi = pair->t_hi;
  deposit(pair_index(pair->i, pair->j, beams_), o, pair->t_lo, t_hi,
          [&](long t) { return work.corr[((t - t_hi) % lr + lr) % lr] * rscale; }, work, terms);
}

void Combiner::beam_images(const std::vector<const cfloat*>& fields, Workspace& work) const {
  pin_plane_->transform(fields, n_, work.czt_t.data(), work.czt_work_x.data(), work.czt_work_y.data(), work.e);
}

void Combiner::image(const std::vector<const cfloat*>&, Workspace& work, double* out, cdouble* slice) const {
  const int nu = 2 * pin_half_ + 1;
  const int k_count = config_.frequencies;
  if (!config_.pair_weights.empty()) {
    weighted_lsf(work);
  } else {
    for (int i = 0; i < nu; ++i) {
      const int vmax = pin_rows_[i];
      double sum = 0;
      for (int vv = -vmax; vv <= vmax; ++vv) {
        const int v = vv + pin_half_;
        cfloat total(0, 0);
        for (int b = 0; b < beams_; ++b) total += pin_plane_->value(work.e[b].data(), b, i, v);
        sum += static_cast<double>(total.real()) * total.real() + static_cast<double>(total.imag()) * total.imag();
      }
      work.lsf[i] = sum;
    }
  }
  if (!out && !slice) return;
  // MTF(k) = |sum_u LSF(u) exp(-2 pi i u k / N)| from the symmetric and antisymmetric parts.
  std::fill(work.re.begin(), work.re.end(), work.lsf[pin_half_]);
  std::fill(work.im.begin(), work.im.end(), 0.0);
  for (int u = 1; u <= pin_half_; ++u) {
    const double even = work.lsf[pin_half_ + u] + work.lsf[pin_half_ - u];
    const double odd = work.lsf[pin_half_ - u] - work.lsf[pin_half_ + u];
    const double* c = cos_table_.data() + static_cast<std::size_t>(u - 1) * k_count;
    const double* s = sin_table_.data() + static_cast<std::size_t>(u - 1) * k_count;
    double* re = work.re.data();
    double* im = work.im.data();
    for (int k = 0; k < k_count; ++k) {
      re[k] += even * c[k];
      im[k] += odd * s[k];
    }
  }
  if (out)
    for (int k = 0; k < k_count; ++k) out[k] = work.re[k] * work.re[k] + work.im[k] * work.im[k];
  if (slice)
    for (int k = 0; k < k_count; ++k) slice[k] = cdouble(work.re[k], work.im[k]);
}

void Combiner::phase_row(Workspace& work, int i) const {
  const int nu = 2 * pin_half_ + 1;
  for (int b = 0; b < beams_; ++b)
    for (int vv = -pin_rows_[i]; vv <= pin_rows_[i]; ++vv)
      work.row_values[static_cast<std::size_t>(b) * nu + vv + pin_half_] = pin_plane_->value(work.e[b].data(), b, i, vv + pin_half_);
}

void Combiner::weighted_lsf(Workspace& work) const {
  // The object's image on the pinhole: I = sum_b |e_b|^2 + 2 Re sum_{i<j} w_ij e_i conj(e_j), in
  // double from the same products as image_terms (pair (i < j): e_i conj(e_j) is the baseline term),
  // so the slice is sum_t w_t X_t to rounding.
  const int nu = 2 * pin_half_ + 1;
  const auto value = [&](int b, int v) { return cdouble(work.row_values[static_cast<std::size_t>(b) * nu + v]); };
  for (int i = 0; i < nu; ++i) {
    phase_row(work, i);
    double sum = 0;
    for (int vv = -pin_rows_[i]; vv <= pin_rows_[i]; ++vv) {
      const int v = vv + pin_half_;
      double own = 0;
      for (int b = 0; b < beams_; ++b) own += std::norm(work.e[b][static_cast<std::size_t>(i) * nu + v]);
      double fringes = 0;
      for (int bi = 0; bi < beams_; ++bi)
        for (int bj = bi + 1; bj < beams_; ++bj)
          fringes += (config_.pair_weights[pair_index(bi, bj, beams_)] * value(bi, v) * std::conj(value(bj, v))).real();
      sum += own + 2 * fringes;
    }
    work.lsf[i] = sum;
  }
}

void Combiner::image_terms(Workspace& work, cdouble* terms) const {
  const int nu = 2 * pin_half_ + 1;
  const std::size_t q_count = config_.term_lags.size();
  // Own terms: LSF = sum over the pinhole column of |E_b|^2 (real, so its mirror is itself).
  for (int b = 0; b < beams_; ++b) {
    for (int i = 0; i < nu; ++i) {
      double sum = 0;
      for (int vv = -pin_rows_[i]; vv <= pin_rows_[i]; ++vv) sum += std::norm(work.e[b][static_cast<std::size_t>(i) * nu + vv + pin_half_]);
      work.term_lsf[i] = cdouble(sum, 0);
    }
    lsf_transform(work.term_lsf.data(), terms + b * q_count, nullptr);
  }
  // Pair (i < j): LSF = sum E_i conj(E_j), centred at +(x_j - x_i); its conjugate gives the mirror.
  // Row by row: every beam's phased values along row i once, then each pair's sum over them (each
  // pair phasing both of its beams at every pixel was most of a pinhole evaluation's time).
  for (int i = 0; i < nu; ++i) {
    phase_row(work, i);
    for (int bi = 0; bi < beams_; ++bi)
      for (int bj = bi + 1; bj < beams_; ++bj) {
        const cfloat* ei = work.row_values.data() + static_cast<std::size_t>(bi) * nu + pin_half_;
        const cfloat* ej = work.row_values.data() + static_cast<std::size_t>(bj) * nu + pin_half_;
        cdouble sum(0, 0);
        for (int vv = -pin_rows_[i]; vv <= pin_rows_[i]; ++vv) sum += cdouble(ei[vv]) * std::conj(cdouble(ej[vv]));
        work.pair_lsf[static_cast<std::size_t>(pair_index(bi, bj, beams_)) * nu + i] = sum;
      }
  }
  for (int p = 0; p < beams_ * (beams_ - 1) / 2; ++p) {
    cdouble* plus = terms + static_cast<std::size_t>(beams_ + 2 * p) * q_count;
    lsf_transform(work.pair_lsf.data() + static_cast<std::size_t>(p) * nu, plus, plus + q_count);
  }
}

void Combiner::lsf_transform(const cdouble* lsf, cdouble* plus, cdouble* minus) const {
  const int k_count = config_.frequencies;
  const std::size_t q_count = config_.term_lags.size();
  const int* lags = config_.term_lags.data();
  for (std::size_t q = 0; q < q_count; ++q) {
    plus[q] = lsf[pin_half_];
    if (minus) minus[q] = std::conj(lsf[pin_half_]);
  }
  // sum_u c(u) e^{-i theta u} = c(0) + sum_{u>0} [(c(u) + c(-u)) cos - i (c(u) - c(-u)) sin]; the
  // conjugate LSF gives conj(even) cos - i conj(odd) sin from the same two products.
  for (int u = 1; u <= pin_half_; ++u) {
    const cdouble even = lsf[pin_half_ + u] + lsf[pin_half_ - u];
    const cdouble odd = lsf[pin_half_ + u] - lsf[pin_half_ - u];
    const double* c = cos_table_.data() + static_cast<std::size_t>(u - 1) * k_count;
    const double* s = sin_table_.data() + static_cast<std::size_t>(u - 1) * k_count;
    for (std::size_t q = 0; q < q_count; ++q) {
      const cdouble a = even * c[lags[q]], b = odd * s[lags[q]];
      plus[q] += cdouble(a.real() + b.imag(), a.imag() - b.real());
      if (minus) minus[q] += cdouble(a.real() - b.imag(), -a.imag() - b.real());
    }
  }
}

}  // namespace pupilxt::combination
