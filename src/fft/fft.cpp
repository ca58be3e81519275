#include "fft/fft.hpp"

#include <algorithm>
#include <initializer_list>
#include <stdexcept>

namespace pupilxt::fft {

std::mutex& planner_mutex() {
  static std::mutex mutex;
  return mutex;
}

void FloatPlanDeleter::operator()(fftwf_plan plan) const {
  std::lock_guard<std::mutex> lock(planner_mutex());
  fftwf_destroy_plan(plan);
}
void DoublePlanDeleter::operator()(fftw_plan plan) const {
  std::lock_guard<std::mutex> lock(planner_mutex());
  fftw_destroy_plan(plan);
}

int fast_length(long n) {
  long best = 8;
  while (best < n) best *= 2;
  long three = 12;
  while (three < n) three *= 2;
  if (three < best) best = three;
  return static_cast<int>(best);
}

int fast_square_side(long n) {
  for (long m = std::max<long>(n, 8);; ++m) {
    if (m % 2) continue;
    long r = m;
    for (long f : {2L, 3L, 5L})
      while (r % f == 0) r /= f;
    if (r != 1) continue;
    if (m > 64 && (m & (m - 1)) == 0) continue;
    return static_cast<int>(m);
  }
}

BatchPlanF::BatchPlanF(int n, int howmany, int dist, int sign, int stride, bool in_place) : n_(n) {
  std::lock_guard<std::mutex> lock(planner_mutex());
  const std::size_t extent = static_cast<std::size_t>(std::max(dist * (howmany - 1) + stride * (n - 1) + 1, 1));
  auto* scratch = fftwf_alloc_complex(extent);
  auto* target = in_place ? scratch : fftwf_alloc_complex(extent);
  plan_.reset(fftwf_plan_many_dft(1, &n, howmany, scratch, nullptr, stride, dist, target, nullptr, stride, dist,
                                  sign, FFTW_ESTIMATE));
  if (!in_place) fftwf_free(target);
  fftwf_free(scratch);
  if (!plan_) throw std::runtime_error("FFTW could not plan a batched transform");
}
void BatchPlanF::execute(cfloat* data) const {
  auto* p = reinterpret_cast<fftwf_complex*>(data);
  fftwf_execute_dft(plan_.get(), p, p);
}
void BatchPlanF::execute(const cfloat* in, cfloat* out) const {
  // FFTW does not write to the input of an out-of-place complex transform.
  fftwf_execute_dft(plan_.get(), reinterpret_cast<fftwf_complex*>(const_cast<cfloat*>(in)),
                    reinterpret_cast<fftwf_complex*>(out));
}

PlanD::PlanD(int n, int sign) : n_(n) {
  std::lock_guard<std::mutex> lock(planner_mutex());
  auto* scratch = fftw_alloc_complex(static_cast<std::size_t>(n));
  plan_.reset(fftw_plan_dft_1d(n, scratch, scratch, sign, FFTW_ESTIMATE));
  fftw_free(scratch);
  if (!plan_) throw std::runtime_error("FFTW could not plan a transform");
}
void PlanD::execute(cdouble* data) const {
  auto* p = reinterpret_cast<fftw_complex*>(data);
  fftw_execute_dft(plan_.get(), p, p);
}

}  // namespace pupilxt::fft
