// OIFITS 2 writer: a synthetic file (3 stations, 2 wavelengths, two OI_VIS2 tables) read back
// with cfitsio (every HDU in order, CONTENT, OI_REVN, column formats and units, values bit for
// bit, checksums); descriptions refused before anything is created; an unwritable target leaves
// no temporary. "oifits writes a synthetic file ..." also writes the file the astropy checker reads
// (tests/oifits/test_oifits_file.py sets PUPILXT_OIFITS_OUT).
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#ifdef PUPILXT_HAVE_CFITSIO
#include <fitsio.h>
#endif

#include "cli_runner.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/oifits.hpp"

using namespace pupilxt;
namespace fs = std::filesystem;

namespace {

fs::path oifits_dir(const std::string& name) { return fresh_temp_folder("oifits_" + name + "_" + std::to_string(::getpid())); }

std::vector<std::string> entries(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder)) names.push_back(e.path().filename().string());
  return names;
}

// 3 stations, 2 wavelengths, tables "PUPILXT" and "PUPILXT_TRUE" of 3 rows (the 3 baselines);
// the numbers are not round so that a lost digit shows.
OifitsFile synthetic() {
  OifitsFile f;
  f.date_obs = "2027-03-14";
  f.instrument_mode = "SYNTH_H_K";
  f.procsoft = "pupilxt test";
  f.reference = "2017A&A...597A...8D";
  f.comments = {{"LAYOUT", "0 1 4 (Golomb ruler)"}, {"ALPHA", "3"}};
  f.target = "HD 123456";
  f.ra_deg = 123.456789012345;
  f.dec_deg = -45.6789012345678;
  f.array_name = "SYNTH";
  f.array_xyz_m[0] = -2356789.123456789;
  f.array_xyz_m[1] = -4912345.987654321;
  f.array_xyz_m[2] = 3456789.0123456789;
  const char* names[] = {"S1", "S2", "S3"};
  for (int i = 0; i < 3; ++i) {
    OifitsStation s;
    s.telescope = std::string("T") + std::to_string(i + 1);
    s.station = names[i];
    s.diameter_m = 1.0 + 0.35 * i;
    s.staxyz_m[0] = 10.1 * i;
    s.staxyz_m[1] = -20.3 * i * i;
    s.staxyz_m[2] = 0.7 / (i + 1);
    s.fov_arcsec = 0.8 + 0.01 * i;
    f.stations.push_back(s);
  }
  f.wavelength_m = {1.65e-6, 2.2e-6};
  f.bandwidth_m = {0.3e-6, 0.4e-6};
  const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int t = 0; t < 2; ++t) {
    OifitsFile::Vis2Table table;
    table.insname = t == 0 ? "PUPILXT" : "PUPILXT_TRUE";
    for (int r = 0; r < 3; ++r) {
      OifitsVis2Record rec;
      rec.mjd = 61478.25 + r / 86400.0;
      rec.time_s = 0.0;   // OIFITS 2: TIME is 0 (oitools_rules.py TIME_ZERO)
      rec.int_time_s = 1.5;
      rec.station_a = pairs[r][0];
      rec.station_b = pairs[r][1];
      rec.u_m = 12.345678901 * (r + 1);
      rec.v_m = -7.654321098 / (r + 1);
      for (int w = 0; w < 2; ++w) {
        rec.vis2.push_back(0.1 + 0.7 / (t + r + w + 3.0));
        rec.vis2_err.push_back((t == 0 ? 1e-3 : 1e-5) / (r + w + 7.0));   // > 0: GENERIC_COL_ERR_FIX
      }
      table.records.push_back(rec);
    }
    f.vis2.push_back(table);
  }
  return f;
}

// The values the astropy checker compares (tests/oifits/check_oifits.py --json).
nlohmann::json expected_json(const OifitsFile& f) {
  nlohmann::json tables = nlohmann::json::array();
  for (const auto& t : f.vis2) {
    nlohmann::json vis2 = nlohmann::json::array(), err = nlohmann::json::array(), sta = nlohmann::json::array(),
                   mjd = nlohmann::json::array(), u = nlohmann::json::array(), v = nlohmann::json::array();
    for (const auto& r : t.records) {
      vis2.push_back(r.vis2);
      err.push_back(r.vis2_err);
      sta.push_back({r.station_a + 1, r.station_b + 1});
      mjd.push_back(r.mjd);
      u.push_back(r.u_m);
      v.push_back(r.v_m);
    }
    tables.push_back({{"insname", t.insname}, {"vis2", vis2}, {"vis2_err", err}, {"sta_index", sta},
                      {"mjd", mjd}, {"ucoord", u}, {"vcoord", v}});
  }
  return {{"target", f.target}, {"arrname", f.array_name}, {"eff_wave", f.wavelength_m},
          {"eff_band", f.bandwidth_m}, {"tables", tables}};
}

// what() of the InputError `write` throws; "" (and a failed check) when it throws nothing.
template <typename F>
std::string input_error(F write) {
  try {
    write();
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL_CHECK("no InputError");
  return "";
}

}  // namespace

#ifdef PUPILXT_HAVE_CFITSIO

namespace {

// A FITS file opened for reading; every cfitsio failure fails the test.
class Fits {
 public:
  explicit Fits(const std::string& path) {
    int status = 0;
    fits_open_diskfile(&file_, path.c_str(), READONLY, &status);
    REQUIRE(status == 0);
  }
  ~Fits() {
    int status = 0;
    if (file_) fits_close_file(file_, &status);
  }
  Fits(const Fits&) = delete;
  Fits& operator=(const Fits&) = delete;

  int hdus() {
    int n = 0, status = 0;
    fits_get_num_hdus(file_, &n, &status);
    REQUIRE(status == 0);
    return n;
  }
  void go(int hdu) {
    int status = 0;
    fits_movabs_hdu(file_, hdu, nullptr, &status);
    REQUIRE(status == 0);
  }
  bool has(const std::string& key) {
    char card[FLEN_CARD] = {};
    int status = 0;
    fits_read_card(file_, key.c_str(), card, &status);
    return status == 0;
  }
  std::string text(const std::string& key) {
    char value[FLEN_VALUE] = {};
    int status = 0;
    fits_read_key(file_, TSTRING, key.c_str(), value, nullptr, &status);
    CAPTURE(key);
    REQUIRE(status == 0);
    return value;
  }
  long integer(const std::string& key) { return number<long>(TLONG, key); }
  double real(const std::string& key) { return number<double>(TDOUBLE, key); }
  long rows() {
    long n = 0;
    int status = 0;
    fits_get_num_rows(file_, &n, &status);
    REQUIRE(status == 0);
    return n;
  }
  int column(const std::string& name) {
    int number = 0, status = 0;
    fits_get_colnum(file_, CASESEN, const_cast<char*>(name.c_str()), &number, &status);
    CAPTURE(name);
    REQUIRE(status == 0);
    return number;
  }
  std::string form(const std::string& name) { return text("TFORM" + std::to_string(column(name))); }
  std::string unit(const std::string& name) {
    const std::string key = "TUNIT" + std::to_string(column(name));
    return has(key) ? text(key) : "";
  }
  template <typename T>
  std::vector<T> values(int type, const std::string& name, long count) {
    std::vector<T> out(static_cast<std::size_t>(count));
    int status = 0, any_null = 0;
    fits_read_col(file_, type, column(name), 1, 1, count, nullptr, out.data(), &any_null, &status);
    CAPTURE(name);
    REQUIRE(status == 0);
    return out;
  }
  std::vector<std::string> strings(const std::string& name, long count) {
    std::vector<std::vector<char>> storage(static_cast<std::size_t>(count), std::vector<char>(FLEN_VALUE));
    std::vector<char*> pointers;
    for (auto& s : storage) pointers.push_back(s.data());
    int status = 0, any_null = 0;
    fits_read_col(file_, TSTRING, column(name), 1, 1, count, nullptr, pointers.data(), &any_null, &status);
    REQUIRE(status == 0);
    return std::vector<std::string>(pointers.begin(), pointers.end());
  }
  // DATASUM and CHECKSUM both present and right.
  bool checksums_valid() {
    int data_ok = 0, hdu_ok = 0, status = 0;
    fits_verify_chksum(file_, &data_ok, &hdu_ok, &status);
    return status == 0 && data_ok == 1 && hdu_ok == 1;
  }

 private:
  template <typename T>
  T number(int type, const std::string& key) {
    T value{};
    int status = 0;
    fits_read_key(file_, type, key.c_str(), &value, nullptr, &status);
    CAPTURE(key);
    REQUIRE(status == 0);
    return value;
  }

  fitsfile* file_ = nullptr;
};

struct ColumnSpec {
  const char* name;
  std::string form, unit;
};

void check_columns(Fits& fits, const std::vector<ColumnSpec>& columns) {
  for (const auto& c : columns) {
    CAPTURE(c.name);
    CHECK(fits.form(c.name) == c.form);
    CHECK(fits.unit(c.name) == c.unit);
  }
}

}  // namespace

TEST_CASE("oifits: a synthetic file read back with cfitsio, HDU by HDU, bit for bit") {
  const fs::path dir = oifits_dir("roundtrip");
  const std::string path = (dir / "synthetic.fits").string();
  const OifitsFile f = synthetic();
  write_oifits(path, f);
  write_oifits(path, f);   // replacing a file is fine
  CHECK(entries(dir) == std::vector<std::string>{"synthetic.fits"});
  CHECK(fs::file_size(path) % 2880 == 0);
  CHECK((fs::status(path).permissions() & fs::perms::others_write) == fs::perms::none);

  Fits fits(path);
  REQUIRE(fits.hdus() == 7);
  const std::vector<std::string> order = {"OI_TARGET", "OI_ARRAY", "OI_WAVELENGTH", "OI_WAVELENGTH", "OI_VIS2", "OI_VIS2"};

  // The primary header: no data, CONTENT, the mandatory keywords of an atomic file.
  fits.go(1);
  CHECK(fits.checksums_valid());
  CHECK(fits.integer("NAXIS") == 0);
  CHECK(fits.text("CONTENT") == "OIFITS2");
  CHECK(fits.text("ORIGIN") == "pupilxt");
  CHECK(fits.text("DATE").size() >= 10);
  CHECK(fits.text("DATE-OBS") == "2027-03-14");
  CHECK(fits.text("TELESCOP") == "SYNTH");   // empty telescope: the array's name
  CHECK(fits.text("INSTRUME") == "pupilxt");
  CHECK(fits.text("OBSERVER") == "pupilxt simulation");
  CHECK(fits.text("OBJECT") == "HD 123456");
  CHECK(fits.text("INSMODE") == "SYNTH_H_K");
  CHECK(fits.text("REFERENC") == "2017A&A...597A...8D");
  CHECK(fits.text("PROCSOFT") == "pupilxt test");
  CHECK(fits.text("OBSTECH") == "SCAN, PHASED");
  CHECK_FALSE(fits.has("EXTNAME"));
  CHECK(fits.real("RA") == f.ra_deg);
  CHECK(fits.integer("NUM_CHAN") == 2);

  for (int h = 2; h <= 7; ++h) {
    fits.go(h);
    CAPTURE(h);
    CHECK(fits.text("EXTNAME") == order[h - 2]);
    CHECK(fits.integer("OI_REVN") == 2);
    CHECK(fits.checksums_valid());
  }

  fits.go(2);   // OI_TARGET
  REQUIRE(fits.rows() == 1);
  check_columns(fits, {{"TARGET_ID", "1I", ""}, {"TARGET", "32A", ""}, {"RAEP0", "1D", "deg"}, {"DECEP0", "1D", "deg"},
                       {"EQUINOX", "1E", "yr"}, {"RA_ERR", "1D", "deg"}, {"DEC_ERR", "1D", "deg"},
                       {"SYSVEL", "1D", "m/s"}, {"VELTYP", "8A", ""}, {"VELDEF", "8A", ""},
                       {"PMRA", "1D", "deg/yr"}, {"PMDEC", "1D", "deg/yr"}, {"PMRA_ERR", "1D", "deg/yr"},
                       {"PMDEC_ERR", "1D", "deg/yr"}, {"PARALLAX", "1E", "deg"}, {"PARA_ERR", "1E", "deg"},
                       {"SPECTYP", "32A", ""}, {"CATEGORY", "3A", ""}});
  CHECK(fits.values<short>(TSHORT, "TARGET_ID", 1)[0] == 1);
  CHECK(fits.strings("TARGET", 1)[0] == "HD 123456");
  CHECK(fits.values<double>(TDOUBLE, "RAEP0", 1)[0] == f.ra_deg);
  CHECK(fits.values<double>(TDOUBLE, "DECEP0", 1)[0] == f.dec_deg);
  CHECK(fits.values<float>(TFLOAT, "EQUINOX", 1)[0] == 2000.0f);
  CHECK(fits.strings("CATEGORY", 1)[0] == "SCI");

  fits.go(3);   // OI_ARRAY
  REQUIRE(fits.rows() == 3);
  CHECK(fits.text("ARRNAME") == "SYNTH");
  CHECK(fits.text("FRAME") == "GEOCENTRIC");
  CHECK(fits.real("ARRAYX") == f.array_xyz_m[0]);
  CHECK(fits.real("ARRAYY") == f.array_xyz_m[1]);
  CHECK(fits.real("ARRAYZ") == f.array_xyz_m[2]);
  check_columns(fits, {{"TEL_NAME", "16A", ""}, {"STA_NAME", "16A", ""}, {"STA_INDEX", "1I", ""},
                       {"DIAMETER", "1E", "m"}, {"STAXYZ", "3D", "m"}, {"FOV", "1D", "arcsec"}, {"FOVTYPE", "6A", ""}});
  CHECK(fits.strings("STA_NAME", 3) == std::vector<std::string>{"S1", "S2", "S3"});
  CHECK(fits.strings("TEL_NAME", 3) == std::vector<std::string>{"T1", "T2", "T3"});
  CHECK(fits.strings("FOVTYPE", 3) == std::vector<std::string>{"FWHM", "FWHM", "FWHM"});
  CHECK(fits.values<short>(TSHORT, "STA_INDEX", 3) == std::vector<short>{1, 2, 3});
  const auto diameter = fits.values<float>(TFLOAT, "DIAMETER", 3);
  const auto staxyz = fits.values<double>(TDOUBLE, "STAXYZ", 9);
  const auto fov = fits.values<double>(TDOUBLE, "FOV", 3);
  for (int i = 0; i < 3; ++i) {
    CHECK(diameter[i] == static_cast<float>(f.stations[i].diameter_m));
    CHECK(fov[i] == f.stations[i].fov_arcsec);
    for (int k = 0; k < 3; ++k) CHECK(staxyz[3 * i + k] == f.stations[i].staxyz_m[k]);
  }

  for (int t = 0; t < 2; ++t) {
    CAPTURE(t);
    fits.go(4 + t);   // OI_WAVELENGTH, one per INSNAME, in the order of the tables
    CHECK(fits.text("INSNAME") == f.vis2[t].insname);
    REQUIRE(fits.rows() == 2);
    check_columns(fits, {{"EFF_WAVE", "1E", "m"}, {"EFF_BAND", "1E", "m"}});
    const auto wave = fits.values<float>(TFLOAT, "EFF_WAVE", 2), band = fits.values<float>(TFLOAT, "EFF_BAND", 2);
    for (int w = 0; w < 2; ++w) {
      CHECK(wave[w] == static_cast<float>(f.wavelength_m[w]));
      CHECK(band[w] == static_cast<float>(f.bandwidth_m[w]));
    }

    fits.go(6 + t);   // OI_VIS2
    const auto& table = f.vis2[t];
    CHECK(fits.text("INSNAME") == table.insname);
    CHECK(fits.text("ARRNAME") == "SYNTH");
    CHECK(fits.text("DATE-OBS") == "2027-03-14");
    REQUIRE(fits.rows() == 3);
    check_columns(fits, {{"TARGET_ID", "1I", ""}, {"TIME", "1D", "s"}, {"MJD", "1D", "day"}, {"INT_TIME", "1D", "s"},
                         {"VIS2DATA", "2D", ""}, {"VIS2ERR", "2D", ""}, {"UCOORD", "1D", "m"},
                         {"VCOORD", "1D", "m"}, {"STA_INDEX", "2I", ""}, {"FLAG", "2L", ""}});
    const auto target = fits.values<short>(TSHORT, "TARGET_ID", 3);
    const auto time = fits.values<double>(TDOUBLE, "TIME", 3), mjd = fits.values<double>(TDOUBLE, "MJD", 3);
    const auto int_time = fits.values<double>(TDOUBLE, "INT_TIME", 3);
    const auto vis2 = fits.values<double>(TDOUBLE, "VIS2DATA", 6), err = fits.values<double>(TDOUBLE, "VIS2ERR", 6);
    const auto u = fits.values<double>(TDOUBLE, "UCOORD", 3), v = fits.values<double>(TDOUBLE, "VCOORD", 3);
    const auto sta = fits.values<short>(TSHORT, "STA_INDEX", 6);
    const auto flag = fits.values<char>(TLOGICAL, "FLAG", 6);
    for (int r = 0; r < 3; ++r) {
      const auto& rec = table.records[r];
      CAPTURE(r);
      CHECK(target[r] == 1);
      CHECK(time[r] == rec.time_s);
      CHECK(mjd[r] == rec.mjd);
      CHECK(int_time[r] == rec.int_time_s);
      CHECK(u[r] == rec.u_m);
      CHECK(v[r] == rec.v_m);
      CHECK(sta[2 * r] == rec.station_a + 1);
      CHECK(sta[2 * r + 1] == rec.station_b + 1);
      for (int w = 0; w < 2; ++w) {
        CHECK(vis2[2 * r + w] == rec.vis2[w]);
        CHECK(err[2 * r + w] == rec.vis2_err[w]);
        CHECK(flag[2 * r + w] == 0);
      }
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("oifits: long names widen their columns, an empty PROCSOFT names pupilxt") {
  const fs::path dir = oifits_dir("widths");
  const std::string path = (dir / "wide.fits").string();
  OifitsFile f = synthetic();
  f.target = std::string(40, 'x');
  f.stations[1].station = "A_STATION_NAME_OF_20";
  f.procsoft = "";
  f.telescope = "CHARA";
  write_oifits(path, f);
  Fits fits(path);
  fits.go(1);
  CHECK(fits.text("PROCSOFT").rfind("pupilxt ", 0) == 0);
  CHECK(fits.text("TELESCOP") == "CHARA");
  fits.go(2);
  CHECK(fits.form("TARGET") == "40A");
  CHECK(fits.strings("TARGET", 1)[0] == f.target);
  fits.go(3);
  CHECK(fits.form("STA_NAME") == "20A");
  CHECK(fits.strings("STA_NAME", 3)[1] == "A_STATION_NAME_OF_20");
  fs::remove_all(dir);
}

TEST_CASE("oifits: an unwritable target throws OutputError and leaves no temporary file") {
  const fs::path dir = oifits_dir("unwritable");
  // A folder that does not exist.
  CHECK_THROWS_AS(write_oifits((dir / "missing" / "a.fits").string(), synthetic()), OutputError);
  CHECK(entries(dir).empty());
  // The name is taken by a non-empty folder: the rename fails, the temporary goes.
  fs::create_directories(dir / "taken.fits");
  fs::create_directories(dir / "taken.fits" / "keep");
  CHECK_THROWS_AS(write_oifits((dir / "taken.fits").string(), synthetic()), OutputError);
  CHECK(entries(dir) == std::vector<std::string>{"taken.fits"});
  // A read-only folder (root writes anyway: then the file is simply there).
  const fs::path locked = dir / "locked";
  fs::create_directories(locked);
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  if (::geteuid() != 0) {
    CHECK_THROWS_AS(write_oifits((locked / "a.fits").string(), synthetic()), OutputError);
    CHECK(entries(locked).empty());
  }
  fs::permissions(locked, fs::perms::owner_all);
  fs::remove_all(dir);
}

#else  // !PUPILXT_HAVE_CFITSIO

TEST_CASE("oifits: without cfitsio write_oifits refuses with an InputError") {
  const fs::path dir = oifits_dir("no_cfitsio");
  const std::string what = input_error([&] { write_oifits((dir / "a.fits").string(), synthetic()); });
  CHECK(what.find("oifits") != std::string::npos);
  CHECK(what.find("without cfitsio") != std::string::npos);
  CHECK(entries(dir).empty());
  fs::remove_all(dir);
}

#endif

TEST_CASE("oifits: an inconsistent description is refused before anything is created") {
  const fs::path dir = oifits_dir("refused");
  const std::string path = (dir / "a.fits").string();
  auto refused = [&](const char* says, auto change) {
    OifitsFile f = synthetic();
    change(f);
    const std::string what = input_error([&] { write_oifits(path, f); });
    CAPTURE(what);
    CHECK(what.find(says) != std::string::npos);
    CHECK(entries(dir).empty());
  };
  refused("oifits.vis2[0].records[1].station_b: station index 3 does not exist",
          [](OifitsFile& f) { f.vis2[0].records[1].station_b = 3; });
  refused("oifits.vis2[1].records[0].station_a: station index -1", [](OifitsFile& f) { f.vis2[1].records[0].station_a = -1; });
  refused("station_b: is the same station", [](OifitsFile& f) { f.vis2[0].records[0].station_b = 0; });
  refused("oifits.vis2[1].records[2].vis2: 1 values", [](OifitsFile& f) { f.vis2[1].records[2].vis2.pop_back(); });
  refused("oifits.vis2[0].records[0].vis2_err: 3 values", [](OifitsFile& f) { f.vis2[0].records[0].vis2_err.push_back(0); });
  refused("oifits.wavelength_m: no wavelengths", [](OifitsFile& f) {
    f.wavelength_m.clear();
    f.bandwidth_m.clear();
  });
  refused("oifits.bandwidth_m: 1 values", [](OifitsFile& f) { f.bandwidth_m.pop_back(); });
  refused("oifits.stations: no stations", [](OifitsFile& f) { f.stations.clear(); });
  refused("oifits.vis2[1].insname: 'PUPILXT' is the INSNAME of an earlier table",
          [](OifitsFile& f) { f.vis2[1].insname = "PUPILXT"; });
  refused("oifits.vis2: no OI_VIS2 table", [](OifitsFile& f) { f.vis2.clear(); });
  refused("oifits.vis2[0].records: no rows", [](OifitsFile& f) { f.vis2[0].records.clear(); });
  refused("oifits.target: is empty", [](OifitsFile& f) { f.target = ""; });
  refused("oifits.array_name: is empty", [](OifitsFile& f) { f.array_name = "  "; });
  refused("oifits.vis2[0].insname: is empty", [](OifitsFile& f) { f.vis2[0].insname = ""; });
  refused("oifits.stations[2].station: is empty", [](OifitsFile& f) { f.stations[2].station = ""; });
  refused("oifits.target: is 69 characters long", [](OifitsFile& f) { f.target = std::string(69, 't'); });
  refused("oifits.reference: is 69 characters long", [](OifitsFile& f) { f.reference = std::string(67, 'r') + "'"; });
  refused("oifits.observer: contains a character FITS cannot hold", [](OifitsFile& f) { f.observer = "caf\xc3\xa9"; });
  refused("oifits.comments[1].text: contains a character", [](OifitsFile& f) { f.comments[1].second = "a\nb"; });
  refused("oifits.date_obs: '2027-13-01' is not a FITS date", [](OifitsFile& f) { f.date_obs = "2027-13-01"; });
  refused("oifits.date_obs: '14/03/27'", [](OifitsFile& f) { f.date_obs = "14/03/27"; });
  refused("oifits.dec_deg: 91 is out of range", [](OifitsFile& f) { f.dec_deg = 91; });
  refused("oifits.wavelength_m[1]: out of range", [](OifitsFile& f) { f.wavelength_m[1] = 0; });
  refused("oifits.wavelength_m[0]: cannot be stored in single precision", [](OifitsFile& f) { f.wavelength_m[0] = 1e-50; });
  refused("oifits.vis2[0].records[2].vis2[1]: is not a finite number",
          [](OifitsFile& f) { f.vis2[0].records[2].vis2[1] = std::nan(""); });
  refused("oifits.vis2[1].records[0].vis2_err[0]: out of range", [](OifitsFile& f) { f.vis2[1].records[0].vis2_err[0] = -1e-3; });
  refused("oifits.stations[0].diameter_m: out of range", [](OifitsFile& f) { f.stations[0].diameter_m = 0; });
  // 68 characters, a FITS card's worth, are fine (written only where cfitsio is built in).
  OifitsFile fine = synthetic();
  fine.target = std::string(68, 't');
#ifdef PUPILXT_HAVE_CFITSIO
  CHECK_NOTHROW(write_oifits(path, fine));
#endif
  fs::remove_all(dir);
}

TEST_CASE("oifits writes a synthetic file for the astropy checker") {
  // tests/oifits/test_oifits_file.py sets PUPILXT_OIFITS_OUT and checks the file and <file>.json
  // (the numbers it must hold) with check_oifits.py; alone, the case writes to its own folder.
  const char* out = std::getenv("PUPILXT_OIFITS_OUT");
  const fs::path dir = oifits_dir("synthetic");
  const fs::path path = out && *out ? fs::path(out) : dir / "pupilxt-oifits-synthetic.fits";
  const OifitsFile f = synthetic();
#ifdef PUPILXT_HAVE_CFITSIO
  write_oifits(path.string(), f);
  write_json_atomically(path.string() + ".json", expected_json(f));
  CHECK(fs::file_size(path) > 0);
#else
  CHECK(input_error([&] { write_oifits(path.string(), f); }).find("without cfitsio") != std::string::npos);
  CHECK(expected_json(f)["tables"].size() == 2);
#endif
  fs::remove_all(dir);
}
