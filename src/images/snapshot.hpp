#pragma once
// Pictures of one realisation for `--save-images`: the combiner's pupil plane (intensity, phase)
// after propagation and the stop, the PSF with the pinhole disc, and the caller's mean MTF curve, as
// FITS files whose headers record the parameters and the pixel scales (docs/images.md). For looking
// at, not for the estimator: the PSF here is a separate matrix Fourier transform in double.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "images/fits.hpp"
#include "pupilxt/conditions.hpp"

namespace pupilxt::images {

// Writes into `directory` (created if missing) pupil_intensity.fits, pupil_phase.fits, psf.fits
// and, with a pinhole, pinhole_mask.fits for realisation `realisation` of the stream `seed` (the
// same screens the simulation draws). `parameters` are the caller's header cards (alpha, beta,
// delta, gamma, T, layout, ...), copied into every file after the geometry cards this function
// writes itself; they must not reuse those keys (docs/images.md lists them).
// psf_half_width_px: half width of the PSF in the engine's image pixels (lambda / (image_grid pupil
// px)); 0 = 3 lambda/d. Above 511 the PSF is sampled every ceil(half / 511) image pixels, so it stays
// at most 1023 x 1023; CDELT records the actual step.
// Throws InputError("save_images", ...) when the folder cannot be created, std::runtime_error when a
// file cannot be written.
void write_realisation_images(const engine::Engine& engine, std::uint64_t seed, long realisation,
                              const std::string& directory, const std::vector<FitsCard>& parameters,
                              int psf_half_width_px = 0);

// The header cards of one condition for `beams` beams: CONDITN (its label), MODEL, ALPHA, BETA,
// TIPTILT, L0_D, DELTA0.. (each beam's delta, up to 100 beams); the pinhole is among the geometry
// cards every snapshot file gets.
std::vector<FitsCard> condition_cards(const Condition& condition, int beams);

// A 1-D curve on a uniform frequency grid (spatial_frequency in beam diameters, i.e. baseline / d):
// NAXIS1 = count, CRPIX1 = 1, CRVAL1 = first frequency, CDELT1 = step. bunit: the values' unit
// ("" for V^2 or the MTF). Throws std::invalid_argument for mismatched sizes or a non-uniform grid.
void write_mtf_image(const std::string& path, const std::vector<double>& spatial_frequency,
                     const std::vector<double>& values, const std::vector<FitsCard>& parameters,
                     const std::string& bunit);

}  // namespace pupilxt::images
