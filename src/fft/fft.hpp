#pragma once
// FFTW plans owned by RAII objects, shared read-only between OpenMP threads.
// Plans are created serially under one mutex (FFTW's planner is not thread-safe) with FFTW_ESTIMATE,
// so the chosen algorithm, and therefore every bit of the result, is the same in every run;
// threads execute them with the new-array functions on their own aligned workspaces.
// FFTW's threads libraries are not linked: the work is parallel over realisations (one transform
// per OpenMP thread at a time, never one transform split over threads), and the planner mutex
// here does what fftw_make_planner_thread_safe() would.
#include <complex>
#include <cstddef>
#include <memory>
#include <mutex>
#include <type_traits>
#include <vector>

#include <fftw3.h>

namespace pupilxt::fft {

using cfloat = std::complex<float>;
using cdouble = std::complex<double>;

// Complex products written out: std::complex's operator* carries NaN recovery calls that stop
// GCC from vectorising the hot loops.
inline cfloat cmul(cfloat a, cfloat b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}
// a * conj(b)
inline cfloat cmulc(cfloat a, cfloat b) {
  return {a.real() * b.real() + a.imag() * b.imag(), a.imag() * b.real() - a.real() * b.imag()};
}
inline cdouble cmul(cdouble a, cdouble b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

// The one mutex that serialises every FFTW planner call in the process.
std::mutex& planner_mutex();

// Plan ownership: destroyed under the planner mutex (fftw_destroy_plan is a planner call too).
struct FloatPlanDeleter {
  void operator()(fftwf_plan plan) const;
};
struct DoublePlanDeleter {
  void operator()(fftw_plan plan) const;
};
using FloatPlan = std::unique_ptr<std::remove_pointer_t<fftwf_plan>, FloatPlanDeleter>;
using DoublePlan = std::unique_ptr<std::remove_pointer_t<fftw_plan>, DoublePlanDeleter>;

// Allocator returning FFTW-aligned memory, so any buffer can be passed to any plan.
template <class T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(std::size_t n) {
    void* p = fftw_malloc(n * sizeof(T) + 64);
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) { fftw_free(p); }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const AlignedAllocator<U>&) const { return false; }
};
template <class T>
using aligned_vector = std::vector<T, AlignedAllocator<T>>;

// Smallest FFT length >= n of the form 2^a or 3*2^a (fast with FFTW_ESTIMATE), at least 8.
int fast_length(long n);
// Side of a square 2-D transform >= n: 2^a 3^b 5^c, even, and not a power of two above 64
// (a power-of-two row stride makes FFTW's column pass thrash the cache: 10x slower at 256).
int fast_square_side(long n);

// `howmany` complex float transforms of length n, elements `stride` apart, transforms `dist`
// apart; in place, or out of place into an array of the same layout.
class BatchPlanF {
 public:
  BatchPlanF(int n, int howmany, int dist, int sign, int stride = 1, bool in_place = true);
  void execute(cfloat* data) const;
  void execute(const cfloat* in, cfloat* out) const;  // out-of-place plans only
  int length() const { return n_; }

 private:
  int n_;
  FloatPlan plan_;
};

// In-place 1-D complex double transform of length n.
class PlanD {
 public:
  PlanD(int n, int sign);
  void execute(cdouble* data) const;
  int length() const { return n_; }

 private:
  int n_;
  DoublePlan plan_;
};

}  // namespace pupilxt::fft
