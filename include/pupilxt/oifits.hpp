#pragma once
// OIFITS version 2 (Pauls et al. 2005; Duvert, Young & Hummel 2017, A&A 597, A8) for the
// calibrated V^2 and closure phases a layout would deliver: one file with OI_TARGET, OI_ARRAY,
// OI_WAVELENGTH, OI_VIS2 and OI_T3, written with cfitsio to a temporary file and renamed. The caller fills a plain
// description; this module knows FITS, not physics. Units: metres, seconds, degrees, MJD.
#include <string>
#include <vector>

namespace pupilxt {

struct OifitsStation {
  std::string telescope, station;          // TEL_NAME, STA_NAME
  double diameter_m = 1;                   // DIAMETER
  double staxyz_m[3] = {0, 0, 0};          // STAXYZ: offset from ARRAYX/Y/Z, geocentric frame
  double fov_arcsec = 1;                   // FOV (FOVTYPE "FWHM")
};

struct OifitsVis2Record {                  // one OI_VIS2 row: one baseline at one time
  double mjd = 0;                          // MJD (days)
  double time_s = 0;                       // TIME: 0 (OIFITS 2 deprecates it for MJD)
  double int_time_s = 0;                   // INT_TIME
  int station_a = 0, station_b = 0;        // 0-based indices into OifitsFile::stations
  double u_m = 0, v_m = 0;                 // UCOORD, VCOORD
  std::vector<double> vis2, vis2_err;      // VIS2DATA, VIS2ERR: one per wavelength
};

struct OifitsT3Record {                    // one OI_T3 row: one triangle of stations at one time
  double mjd = 0, time_s = 0, int_time_s = 0;   // as OifitsVis2Record's
  int station_a = 0, station_b = 0, station_c = 0;   // 0-based indices into OifitsFile::stations
  double u1_m = 0, v1_m = 0;               // U1COORD, V1COORD: station a to b
  double u2_m = 0, v2_m = 0;               // U2COORD, V2COORD: station b to c
  std::vector<double> t3amp, t3amp_err;    // T3AMP, T3AMPERR: one per wavelength
  std::vector<double> t3phi_deg, t3phi_err_deg;   // T3PHI, T3PHIERR (degrees)
};

struct OifitsFile {
  // Primary header.
  std::string origin = "pupilxt";          // ORIGIN
  std::string date_obs = "2027-01-01";     // DATE-OBS (YYYY-MM-DD); DATE is the time of writing
  std::string telescope = "";              // TELESCOP (the array's name)
  std::string instrument = "pupilxt";      // INSTRUME
  std::string observer = "pupilxt simulation";  // OBSERVER
  std::string instrument_mode = "";        // INSMODE
  std::string procsoft = "";               // PROCSOFT (program and version)
  std::string obstech = "SCAN, PHASED";    // OBSTECH
  std::string reference = "";              // REFERENC
  double spectral_resolution = 0;          // SPEC_RES (lambda / delta-lambda); 0: not written
  double vis2_err_floor = 0;               // V2ERRFLR, the least VIS2ERR written; 0: not written
  double t3amp_err_floor = 0;              // T3AERFLR, the least T3AMPERR written; 0: not written
  double t3phi_err_floor = 0;              // T3PERFLR, the least T3PHIERR written (deg); 0: not written
  std::vector<std::pair<std::string, std::string>> comments;  // extra HISTORY lines, "KEY: text"
  // OI_TARGET (one target).
  std::string target;                      // TARGET and OBJECT
  double ra_deg = 0, dec_deg = 0;          // RAEP0, DECEP0 (equinox 2000)
  // OI_ARRAY.
  std::string array_name;                  // ARRNAME
  double array_xyz_m[3] = {0, 0, 0};       // ARRAYX/Y/Z, geocentric
  std::vector<OifitsStation> stations;
  // OI_WAVELENGTH.
  std::vector<double> wavelength_m, bandwidth_m;  // EFF_WAVE, EFF_BAND
  // OI_VIS2: one table per instrument name (INSNAME), each with its own OI_WAVELENGTH table
  // holding the same wavelengths: e.g. "PUPILXT" (calibrated V^2 with crosstalk) and
  // "PUPILXT_TRUE" (the object's true V^2).
  struct Vis2Table {
    std::string insname;
    std::vector<OifitsVis2Record> records;
  };
  std::vector<Vis2Table> vis2;
  // OI_T3 (closure phases): one table per INSNAME, each the INSNAME of an OI_VIS2 table (whose
  // OI_WAVELENGTH it shares); none: no OI_T3.
  struct T3Table {
    std::string insname;
    std::vector<OifitsT3Record> records;
  };
  std::vector<T3Table> t3;
};

// Throws InputError for an inconsistent description (a station index out of range, a row whose
// V^2 count differs from the wavelengths, two tables with one INSNAME) and OutputError when the file cannot be written; on any
// failure nothing is left at `path` or beside it.
void write_oifits(const std::string& path, const OifitsFile& file);
// The bytes write_oifits writes (for a batch of outputs, OutputBatch::stage); `path` names the
// file in errors. The same InputError for an inconsistent description; nothing is written.
std::string oifits_bytes(const std::string& path, const OifitsFile& file);

// Days in a month of the proleptic Gregorian calendar (month 1 to 12), for checking dates.
int days_in_month(int year, int month);

}  // namespace pupilxt
