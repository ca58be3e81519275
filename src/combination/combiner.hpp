#pragma once
// Beam combination: from each beam's field at the combiner (after the stop) to the MTF slice along
// the baseline axis, |X(k)| at every pupil-pixel lag k (spatial frequency k/d beam diameters).
// Without a pinhole the slice is the zero-vertical-lag autocorrelation of the combined pupil plane,
// built pair by pair from row spectra (no 2-D FFT of the combined plane). With a pinhole the image
// is formed only on the pinhole's pixels (chirp-z / matrix Fourier transform at sampling 1/N),
// masked by the pixelated disc, summed along the fringes (LSF) and Fourier transformed.
// Beams sit at arbitrary integer pixel offsets, so n beams are the same code as two.
// The slice is also available term by term (each beam's own term, each pair's baseline term and its
// mirror), because a term depends only on the fields of its beams: that is what the crosstalk
// breakdown and the screening curves are made of.
#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <vector>

#include "fft/fft.hpp"
#include "propagation/fresnel.hpp"
#include "propagation/toeplitz.hpp"

namespace pupilxt::combination {

// The pinhole: the pixelated disc u^2 + v^2 < r^2 of image pixels (u, v) from the image centre, r
// in image px. The one rule, for the combiner and for the pictures of the image plane.
inline bool inside_pinhole(double u, double v, double radius_px) { return u * u + v * v < radius_px * radius_px; }

// The image plane on a square of image pixels u, v = step (i - half), i = 0 .. 2 half: each beam's
// field carried there by two chirp-z passes (along x, then y) and its position and propagation
// phases. The combiner's one image-forming transform: the pinhole's image (step 1, the disc's
// square) and the pictures of the image plane (Combiner::picture) are both made by it.
struct ImagePlane;

struct CombinerConfig {
  int half{};                        // fields are (2 half + 1)^2, [y][x], centred on their beam, px
  std::vector<int> positions_px;     // beam offsets along the baseline axis, px
  // No stop (beta = infinity): the fields are the unpropagated pupils and each beam's propagation
  // (lambda_z, px^2) is applied exactly where it matters: in the image plane, or between the two
  // beams of a pair through their relative propagation.
  bool no_stop{};
  std::vector<double> lambda_z;
  long grid{};                       // periodic grid of the relative propagation kernels, px
  bool pinhole{};
  double pinhole_radius_px{};        // image pixels; disc u^2 + v^2 < r^2
  int image_grid{};                  // N: image sampling 1/N cycles per pupil px
  int frequencies{};                 // number of lags k = 0 .. frequencies - 1
  std::vector<int> term_lags;        // lags (each < frequencies) at which terms are resolved
  // A resolved object: per pair (pair_index order) the weight w of its interference, i.e. the
  // object's complex visibility on the sky baseline feeding that pair. The slice becomes
  // X(k) = sum_t w_t X_t(k): 1 for the beams' own terms, w for the baseline term, conj(w) for its
  // mirror, applied where the slice (or the pinhole image) is formed. The terms stay unweighted.
  // Empty: a point source (every weight 1), the unweighted code path.
  std::vector<std::complex<double>> pair_weights;
};

// What one combination produces; a null pointer skips that output.
struct CombinerOutput {
  double* mtf2 = nullptr;            // |MTF(k)|^2 for every lag k < frequencies
  fft::cdouble* terms = nullptr;     // X_t(term_lags[q]) at [t * term_lags.size() + q]
  // The complex slice X(k) for every lag k < frequencies (|X|^2 is mtf2): the line-spread
  // function's Fourier series along the fringes, what the pixel detector bins (detector.hpp).
  fft::cdouble* slice = nullptr;
};

class Combiner {
 public:
  explicit Combiner(const CombinerConfig& config);
  ~Combiner();

  struct Workspace;
  struct WorkspaceDeleter {
    void operator()(Workspace* w) const;
  };
  using WorkspacePtr = std::unique_ptr<Workspace, WorkspaceDeleter>;
  WorkspacePtr make_workspace() const;
  // Bytes one workspace takes, and the combiner itself (its tables), for the memory estimate
  // before allocating: the sizes the constructor and make_workspace() use, not a second model.
  static std::size_t workspace_bytes(const CombinerConfig& config);
  static std::size_t shared_bytes(const CombinerConfig& config);

  // fields[j]: beam j's field. Writes |MTF(k)|^2 for every lag, returns F = MTF(0).
  double mtf2(const std::vector<const fft::cfloat*>& fields, Workspace& work, double* out) const;
  // The same with the terms: X(k) = sum over t of X_t(k) exactly. Returns F = |MTF(0)|.
  double combine(const std::vector<const fft::cfloat*>& fields, Workspace& work, const CombinerOutput& out) const;

  // Terms: t < beams is beam t's own term (centred at lag 0; their sum is the DC term); pair
  // p = (i < j), numbered (0,1), (0,2), ..., (n-2,n-1), gives t = beams + 2p, the baseline term
  // centred at +(x_j - x_i), and t = beams + 2p + 1, its mirror centred at -(x_j - x_i).
  int term_count() const { return beams_ * beams_; }
  static int pair_index(int i, int j, int beams) { return i * (2 * beams - i - 1) / 2 + (j - i - 1); }

  // The picture of the image plane (images/snapshot.hpp): |sum_b A_b(u, v)|^2 at the image pixels
  // u, v = step (i - half), i = 0 .. 2 half, [v][u], unnormalised: the beams' fields carried onto
  // those pixels by the transform the pinhole's image uses (ImagePlane), with or without a pinhole.
  std::vector<float> picture(const std::vector<const fft::cfloat*>& fields, int half, int step) const;

  int pinhole_half() const { return pin_half_; }
  // The pinhole's half width in image pixels: the disc u^2 + v^2 < r^2 lies within |u|, |v| <= it.
  static int pinhole_half_of(double radius_px) { return std::max(0, static_cast<int>(std::ceil(radius_px)) - 1); }
  const CombinerConfig& config() const { return config_; }

 private:
  struct RelativePair;
  void setup_pinhole();  // the constructor's pinhole tables: disc rows, chirp-z, beam phases, transforms
  // Adds a pair's correlation C(t), t in [t_lo, t_hi], to the slice and to its two terms.
  template <typename ValueAt>
  void deposit(int pair, long offset, long t_lo, long t_hi, ValueAt value_at, Workspace& work,
               fft::cdouble* terms) const;
  void correlations(const std::vector<const fft::cfloat*>& fields, Workspace& work, fft::cdouble* terms) const;
  // The pieces of correlations(): every beam's row spectra; the beams' own terms at lag 0; one pair
  // at the same propagation (a direct pair) and one with a relative propagation (no stop).
  void row_spectra(const std::vector<const fft::cfloat*>& fields, Workspace& work) const;
  void own_terms(Workspace& work, fft::cdouble* terms) const;
  void direct_pair(std::size_t p, Workspace& work, fft::cdouble* terms) const;
  void relative_pair(std::size_t p, const std::vector<const fft::cfloat*>& fields, Workspace& work,
                     fft::cdouble* terms) const;
  // The pinhole's LSF into work.lsf, then (out or slice non-null) its transform at every lag.
  void image(const std::vector<const fft::cfloat*>& fields, Workspace& work, double* out,
             fft::cdouble* slice = nullptr) const;
  void image_terms(Workspace& work, fft::cdouble* terms) const;
  // The pinhole's LSF of a resolved object (pair_weights), into work.lsf.
  void weighted_lsf(Workspace& work) const;
  // Every beam's image values along pinhole pixel row i, their position and propagation phases
  // applied, into work.row_values.
  void phase_row(Workspace& work, int i) const;
  // The transform onto the image pixels u, v = step (i - half), and every beam carried by it.
  std::unique_ptr<ImagePlane> image_plane(int half, int step) const;
  void beam_images(const std::vector<const fft::cfloat*>& fields, Workspace& work) const;
  // X(lag) = sum_u lsf(u) exp(-2 pi i u lag / N) at every term lag, for lsf and its conjugate.
  void lsf_transform(const fft::cdouble* lsf, fft::cdouble* plus, fft::cdouble* minus) const;

  CombinerConfig config_;
  int n_;            // field side
  int beams_;
  // No pinhole.
  int corr_length_ = 0;
  std::unique_ptr<fft::BatchPlanF> row_forward_;
  std::unique_ptr<fft::PlanD> corr_backward_;
  std::vector<std::pair<int, int>> direct_pairs_;
  std::vector<std::unique_ptr<RelativePair>> relative_pairs_;
  // Pinhole.
  int pin_half_ = 0;
  std::vector<int> pin_rows_;        // per u: largest |v| inside the disc
  std::unique_ptr<ImagePlane> pin_plane_;             // the pinhole's square of image pixels
  std::vector<double> cos_table_, sin_table_;          // [u = 1..half][k]
};

}  // namespace pupilxt::combination
