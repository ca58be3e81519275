#pragma once
// FITS images (the format ds9 and astropy open) through cfitsio: one float image per file in the
// primary HDU, with header cards. Files are written atomically (temporary file in the same folder,
// then rename), so a viewer never opens half an image. Reading is for the tests and the tools.
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace pupilxt::images {

// One header card. Keys are upper-cased; they must be 1-8 characters of A-Z 0-9 _ - (standard
// FITS, no HIERARCH). A non-finite double is written as the string 'inf' / '-inf' / 'nan' (FITS
// has no such numbers); a string longer than 68 characters uses the CONTINUE convention.
struct FitsCard {
  std::string key;
  std::variant<double, long long, bool, std::string> value;
  std::string comment;
};

// Writes a 32-bit float image: data is row-major [y][x], width * height values (NaN allowed).
// height == 1 writes a 1-D image (NAXIS = 1). Throws std::invalid_argument for a bad shape, key or
// duplicate key, std::runtime_error (with cfitsio's message) when the file cannot be written; on
// failure no temporary file is left behind and an existing file at `path` is untouched.
void write_fits_image(const std::string& path, int width, int height, const std::vector<float>& data,
                      const std::vector<FitsCard>& cards);

// A primary-HDU image read back. cards: every keyword's value as text: numbers and logicals as
// written in the header ("4.16666666666667E-02", "T"), strings without quotes, trailing blanks and
// CONTINUE joined. COMMENT, HISTORY and blank cards are skipped.
struct FitsImage {
  int width = 0, height = 0;            // height 1 for a 1-D image
  int naxis = 0;
  std::vector<float> data;              // row-major [y][x]
  std::map<std::string, std::string> cards;

  bool has(const std::string& key) const { return cards.count(key) != 0; }
  // The card's value; throws std::out_of_range when absent, std::invalid_argument when it is not
  // a number (number) or not T/F (flag).
  double number(const std::string& key) const;
  std::string text(const std::string& key) const;
  bool flag(const std::string& key) const;
  float at(int x, int y) const { return data[static_cast<std::size_t>(y) * width + x]; }
};

// Throws std::runtime_error (cfitsio's message) when the file cannot be read or is not a 1-D/2-D
// image.
FitsImage read_fits_image(const std::string& path);

// cfitsio's status text plus its error-message stack, which it clears (with cfitsio only; also
// the OIFITS writer's).
std::string cfitsio_message(int status);

}  // namespace pupilxt::images
