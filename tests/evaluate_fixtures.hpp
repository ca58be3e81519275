#pragma once
// Small, fast evaluation settings shared by the evaluate and rank tests.
#include <string>

#include "pupilxt/evaluate.hpp"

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

}  // namespace pupilxt::testing
