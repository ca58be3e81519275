#include "images/curves.hpp"

#include <cmath>
#include <filesystem>

#include "images/snapshot.hpp"

namespace pupilxt::images {

void write_curve_images(const std::string& directory, int beams, const std::vector<double>& f,
                        const std::vector<double>& v2, const std::vector<FitsCard>& parameters) {
  if (v2.empty()) return;
  std::vector<double> mtf(v2.size());
  for (std::size_t k = 0; k < v2.size(); ++k) mtf[k] = std::sqrt(std::max(0.0, v2[k])) / beams;
  const std::filesystem::path dir(directory);
  write_mtf_image((dir / "v2.fits").string(), f, v2, parameters, "");
  write_mtf_image((dir / "mtf.fits").string(), f, mtf, parameters, "");
}

}  // namespace pupilxt::images
