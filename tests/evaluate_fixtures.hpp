#pragma once
// Small, fast evaluation settings shared by the evaluate and rank tests.
#include <string>

#include "pupilxt/evaluate.hpp"
#include "pupilxt/rank.hpp"

namespace pupilxt::testing {

inline Layout layout_of(const std::string& text) { return Layout::parse(text, Rational{1, 1}, "layout"); }

inline Sampling small_options(long realisations = 200, int pupil_px = 24) {
  Sampling o;
  o.pupil_px = pupil_px;
  o.realisations = realisations;
  o.bins = 4;
  o.threads = 2;
  return o;
}

inline Condition classical(bool pinhole) {
  Condition c;
  c.mode = BeamModel::classical;
  c.beta = 2;
  c.pinhole = pinhole;
  return c;
}

// A small rank of the 4-beam search: 40 realisations of a 16-px pupil, the best `verify` verified,
// three listed, no cache.
inline RankOptions small_rank(int verify = 1) {
  RankOptions o;
  o.search.beams = 4;
  o.sampling = small_options(40, 16);
  o.verify = verify;
  o.top = 3;
  o.cache_directory = "";
  return o;
}

}  // namespace pupilxt::testing
