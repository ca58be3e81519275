// The assign verb's front door: what the command line and the Python function both asked of it
// (the calibrator's envelope, its count, the sampling's seed and threads) said once.
#include "pupilxt/assign.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

std::vector<Condition> AssignTelescopesOptions::calibrator() const {
  if (!calibrator_alpha_factor.empty() && !calibrator_envelope.empty())
    throw InputError("calibrator_alpha_factor", "excludes calibrator_conditions", "one of the two");
  const std::vector<Condition> out =
      calibrator_alpha_factor.empty() ? calibrator_envelope : calibrator_conditions(envelope, calibrator_alpha_factor);
  if (!out.empty() && out.size() != envelope.size())
    throw InputError("calibrator_conditions", "has " + std::to_string(out.size()) + " conditions",
                     "as many as the target's (" + std::to_string(envelope.size()) + ")");
  return out;
}

AssignOptions AssignTelescopesOptions::observation() const {
  AssignOptions o = assignment;
  o.seed = sampling.seed;
  o.threads = sampling.threads;
  o.validate(layout.beam_count());
  return o;
}

AssignResult run(const AssignTelescopesOptions& options, const Control& control) {
  return assign_telescopes(options.layout, options.envelope, options.calibrator(), options.sampling, options.observation(),
                           control, options.name);
}

}  // namespace pupilxt
