#pragma once
// The V^2 curve and the MTF normalised to 1 at f = 0 (sqrt(V^2) / n), written next to the
// realisation pictures by simulate and evaluate.
#include <string>
#include <vector>

#include "images/fits.hpp"

namespace pupilxt::images {

void write_curve_images(const std::string& directory, int beams, const std::vector<double>& spatial_frequency,
                        const std::vector<double>& v2, const std::vector<FitsCard>& parameters);

}  // namespace pupilxt::images
