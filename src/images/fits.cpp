#include "images/fits.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <unistd.h>

#ifdef PUPILXT_HAVE_CFITSIO
#include <fitsio.h>
#endif

#include "pupilxt/io.hpp"

namespace pupilxt::images {

namespace fs = std::filesystem;

namespace {

// Standard FITS keyword: 1-8 characters of A-Z 0-9 _ - (lower case is upper-cased).
std::string checked_key(const std::string& key) {
  std::string k = key;
  std::transform(k.begin(), k.end(), k.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  const bool ok = !k.empty() && k.size() <= 8 &&
                  std::all_of(k.begin(), k.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)) ||
                                                                       (c >= 'A' && c <= 'Z') || c == '_' || c == '-'; });
  if (!ok) throw std::invalid_argument("FITS keyword '" + key + "': 1-8 characters of A-Z 0-9 _ - expected");
  return k;
}

// Keywords cfitsio writes itself from the image shape.
bool structural(const std::string& k) {
  return k == "SIMPLE" || k == "BITPIX" || k == "EXTEND" || k == "END" || k.rfind("NAXIS", 0) == 0;
}

void check_cards(const std::vector<FitsCard>& cards) {
  std::set<std::string> seen;
  for (const auto& c : cards) {
    const std::string k = checked_key(c.key);
    if (structural(k)) throw std::invalid_argument("FITS keyword " + k + " is written from the image shape");
    if (!seen.insert(k).second) throw std::invalid_argument("FITS keyword " + k + " given twice");
  }
}

}  // namespace

double FitsImage::number(const std::string& key) const {
  const std::string& t = cards.at(key);
  std::string s = t;
  std::replace(s.begin(), s.end(), 'D', 'E');   // FITS allows a Fortran-style D exponent
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) throw std::invalid_argument("FITS card " + key + " is not a number: " + t);
  return v;
}

std::string FitsImage::text(const std::string& key) const { return cards.at(key); }

bool FitsImage::flag(const std::string& key) const {
  const std::string& t = cards.at(key);
  if (t == "T") return true;
  if (t == "F") return false;
  throw std::invalid_argument("FITS card " + key + " is not a logical: " + t);
}

#ifdef PUPILXT_HAVE_CFITSIO

std::string cfitsio_message(int status) {
  char text[FLEN_STATUS] = {};
  fits_get_errstatus(status, text);
  std::string message = std::string(text) + " (cfitsio status " + std::to_string(status) + ")";
  // cfitsio stacks a long message as pieces of FLEN_ERRMSG - 1 characters and a path as its own
  // message after "...file:"; each layer of a failed write says the same again. One line, each
  // message whole and once.
  std::vector<std::string> said;
  char line[FLEN_ERRMSG] = {};
  bool continues = false;
  while (fits_read_errmsg(line)) {
    if (continues) said.back() += line;
    else if (!said.empty() && !said.back().empty() && said.back().back() == ':') said.back() += std::string(" ") + line;
    else said.emplace_back(line);
    continues = std::strlen(line) == FLEN_ERRMSG - 1;
  }
  for (auto m = said.begin(); m != said.end(); ++m)
    if (std::find(said.begin(), m, *m) == m) message += "; " + *m;
  return message;
}

namespace {

// Open files are closed by the deleter on every error path; the success path closes explicitly
// (close_checked) because closing flushes the last buffer and can fail.
struct FitsCloser {
  void operator()(fitsfile* f) const {
    int status = 0;
    fits_close_file(f, &status);
  }
};
using FitsPtr = std::unique_ptr<fitsfile, FitsCloser>;

// A failed write is an OutputError (exit 4: a full disk, an unwritable folder); a failed read of a
// file pupilxt did not write is the caller's input.
void check(int status, const std::string& path, const char* action) {
  if (!status) return;
  const std::string problem = std::string("cannot ") + action + ": " + cfitsio_message(status);
  if (std::string(action).find("read") != std::string::npos || std::string(action).find("open") != std::string::npos)
    throw InputError(path, problem, "a readable FITS image");
  throw OutputError(path, problem);
}

void close_checked(FitsPtr& file, const std::string& path) {
  int status = 0;
  fits_close_file(file.release(), &status);
  check(status, path, "close FITS file");
}

void write_card(fitsfile* f, const FitsCard& card, const std::string& path) {
  const std::string key = checked_key(card.key);
  char* comment = const_cast<char*>(card.comment.c_str());   // cfitsio's API is not const-correct
  int status = 0;
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) {
          if (std::isfinite(v)) {
            fits_write_key_dbl(f, key.c_str(), v, -15, comment, &status);   // 15 significant digits
          } else {
            std::string s = std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
            fits_write_key_str(f, key.c_str(), s.data(), comment, &status);
          }
        } else if constexpr (std::is_same_v<T, long long>) {
          fits_write_key_lng(f, key.c_str(), static_cast<LONGLONG>(v), comment, &status);
        } else if constexpr (std::is_same_v<T, bool>) {
          fits_write_key_log(f, key.c_str(), v ? 1 : 0, comment, &status);
        } else {
          std::string s = v;
          if (s.size() > 68) fits_write_key_longwarn(f, &status);   // once is enough; repeats are harmless
          fits_write_key_longstr(f, key.c_str(), s.data(), comment, &status);
        }
      },
      card.value);
  check(status, path, ("write FITS card " + key).c_str());
}

// The whole file, at `target` (a fresh temporary name).
void write_file(const std::string& target, const std::string& path, int width, int height, const std::vector<float>& data,
                const std::vector<FitsCard>& cards) {
  fitsfile* raw = nullptr;
  int status = 0;
  // The disk-file variant takes the name literally (no cfitsio extended syntax: '[', '!' ...).
  fits_create_diskfile(&raw, target.c_str(), &status);
  check(status, path, "create FITS file");
  FitsPtr file(raw);
  long axes[2] = {width, height};
  fits_create_img(file.get(), FLOAT_IMG, height == 1 ? 1 : 2, axes, &status);
  check(status, path, "create FITS image");
  for (const auto& card : cards) write_card(file.get(), card, path);
  fits_write_img(file.get(), TFLOAT, 1, static_cast<LONGLONG>(data.size()), const_cast<float*>(data.data()), &status);
  check(status, path, "write FITS data");
  close_checked(file, path);
}

std::string temporary_name(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  // Hidden, unique per process and call; appended piecewise (GCC 12 warns falsely on "." + s).
  std::string name(".");
  name.append(path.filename().string()).append(".tmp-").append(std::to_string(::getpid()));
  name.append("-").append(std::to_string(counter.fetch_add(1)));
  return (dir / name).string();
}

// A string value: quotes removed, doubled quotes undone, trailing blanks dropped; CONTINUE joined.
std::string string_value(fitsfile* f, const std::string& key, const std::string& raw) {
  if (raw.empty() || raw.front() != '\'') return raw;
  char* long_value = nullptr;
  int status = 0;
  fits_read_key_longstr(f, key.c_str(), &long_value, nullptr, &status);
  std::string value = long_value ? long_value : "";
  if (long_value) fits_free_memory(long_value, &status);
  while (!value.empty() && value.back() == ' ') value.pop_back();
  return value;
}

}  // namespace

void write_fits_image(const std::string& path, int width, int height, const std::vector<float>& data,
                      const std::vector<FitsCard>& cards) {
  if (width < 1 || height < 1 || data.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    throw std::invalid_argument(path + ": FITS image of " + std::to_string(width) + " x " + std::to_string(height) +
                                " needs that many values, got " + std::to_string(data.size()));
  check_cards(cards);
  const std::string temporary = temporary_name(path);
  try {
    write_file(temporary, path, width, height, data, cards);
    fs::rename(temporary, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

FitsImage read_fits_image(const std::string& path) {
  fitsfile* raw = nullptr;
  int status = 0;
  fits_open_diskfile(&raw, path.c_str(), READONLY, &status);
  check(status, path, "open FITS file");
  FitsPtr file(raw);
  FitsImage image;
  fits_get_img_dim(file.get(), &image.naxis, &status);
  check(status, path, "read FITS image shape");
  if (image.naxis < 1 || image.naxis > 2) throw std::runtime_error(path + ": not a 1-D or 2-D FITS image");
  long axes[2] = {1, 1};
  fits_get_img_size(file.get(), 2, axes, &status);
  check(status, path, "read FITS image shape");
  image.width = static_cast<int>(axes[0]);
  image.height = image.naxis == 2 ? static_cast<int>(axes[1]) : 1;
  image.data.assign(static_cast<std::size_t>(image.width) * image.height, 0.0f);
  int any_null = 0;
  fits_read_img(file.get(), TFLOAT, 1, static_cast<LONGLONG>(image.data.size()), nullptr, image.data.data(), &any_null,
                &status);
  check(status, path, "read FITS data");
  int count = 0;
  fits_get_hdrspace(file.get(), &count, nullptr, &status);
  check(status, path, "read FITS header");
  for (int i = 1; i <= count; ++i) {
    char key[FLEN_KEYWORD] = {}, value[FLEN_VALUE] = {}, comment[FLEN_COMMENT] = {};
    fits_read_keyn(file.get(), i, key, value, comment, &status);
    check(status, path, "read FITS header");
    const std::string k = key;
    if (k.empty() || k == "COMMENT" || k == "HISTORY" || k == "CONTINUE") continue;
    image.cards.emplace(k, string_value(file.get(), k, value));
  }
  return image;
}

#else  // !PUPILXT_HAVE_CFITSIO

void write_fits_image(const std::string&, int, int, const std::vector<float>&, const std::vector<FitsCard>& cards) {
  check_cards(cards);
  throw std::runtime_error("pupilxt was built without cfitsio");
}

FitsImage read_fits_image(const std::string&) { throw std::runtime_error("pupilxt was built without cfitsio"); }

#endif

}  // namespace pupilxt::images
