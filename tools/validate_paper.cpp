// validate_paper: runs every published curve in the reference folder with the parameters in its
// file name and compares our V^2 with the paper's at the DC term and at fixed offsets from the peak.
// Criteria (issue 3): paper V^2 > 1e-6: within max(3 combined standard errors, 7 %) (45 % for pinhole
// curves with atmosphere more than one unit from a peak); paper V^2 < 1e-20: ours < 1e-9;
// deterministic curves: within 1 % beyond the rounding of the files' three significant figures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pupilxt/io.hpp"
#include "pupilxt/simulate.hpp"

namespace fs = std::filesystem;

namespace {

struct Curve {
  std::vector<double> v2_mean, v2_se;
  std::vector<std::vector<double>> v;  // V per row, per filled column
  int columns = 0;
  double step = 0;
};

Curve read_curve(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw pupilxt::InputError(path.string(), "cannot be read", "a readable CSV file");
  std::string line;
  std::getline(in, line);
  Curve c;
  std::vector<double> x;
  while (std::getline(in, line)) {
    line.erase(std::remove(line.begin(), line.end(), '\r'), line.end());  // the files use CRLF
    if (line.empty()) continue;
    std::stringstream s(line);
    std::string cell;
    std::getline(s, cell, ',');
    x.push_back(std::stod(cell));
    std::vector<double> row;
    while (std::getline(s, cell, ','))
      if (!cell.empty()) row.push_back(std::stod(cell));
    c.v.push_back(row);
  }
  c.columns = c.v.empty() ? 0 : static_cast<int>(c.v[0].size());
  c.step = x.size() > 1 ? x[1] - x[0] : 0;
  for (const auto& row : c.v) {
    double mean = 0;
    for (double v : row) mean += v * v;
    mean /= row.size();
    double var = 0;
    for (double v : row) var += (v * v - mean) * (v * v - mean);
    c.v2_mean.push_back(mean);
    c.v2_se.push_back(row.size() > 1 ? std::sqrt(var / (row.size() - 1) / row.size()) : 0.0);
  }
  return c;
}

double field_value(const std::string& name, const std::string& key) {
  std::smatch m;
  const std::regex re(key + "_([0-9.]+)");
  if (std::regex_search(name, m, re)) {
    std::string v = m[1];
    if (!v.empty() && v.back() == '.') v.pop_back();
    return std::stod(v);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// The options of a run, as given on the command line.
struct Settings {
  std::string reference = std::string(PUPILXT_SOURCE_DIR) + "/../shared/reference/paper-curves";
  long realisations = 10000;
  int bins = 20, threads = 0;
  long grid = 3000;
  double pinhole_radius_no_atm = 57.0 * 120.0 / 5480.0 - 1e-6;  // pixelated disc r < 57 px at N = 5480
  double pinhole_radius_atm = 1.22;
  // The no-atmosphere pinhole file is the ideal case (no propagation, no stop) seen through the pinhole.
  double psf_beta = std::numeric_limits<double>::infinity(), psf_delta = 0;
  std::string only, json_out;
  std::uint64_t seed = 1;
};

// The paper's two-beam reference, then every parameter the file's name gives.
pupilxt::Condition condition_of(const std::string& name, const Settings& s) {
  pupilxt::Condition c = pupilxt::Condition::paper_two_beam();
  if (name.rfind("Ideal_case", 0) == 0) {
    c.alpha = 0;  // no phase screens
    c.delta = 0;
    c.beta = std::numeric_limits<double>::infinity();
    c.gamma = 1;
  } else if (name.rfind("PSF_truncation", 0) == 0) {
    c.pinhole = true;
    const bool atmosphere = name.find("no_atm") == std::string::npos;
    c.pinhole_radius = atmosphere ? s.pinhole_radius_atm : s.pinhole_radius_no_atm;
    // Parameters named in the file win; otherwise the ideal-case ones.
    auto named = [&](const char* key, double fallback) {
      const double v = field_value(name, key);
      return std::isnan(v) ? fallback : v;
    };
    c.beta = named("Beta", s.psf_beta);
    c.delta = named("Delta", s.psf_delta);
    c.gamma = named("Gamma", 1.0);
    c.tiptilt = named("Tip_tilt", 0.0);
    c.alpha = atmosphere ? named("Alpha", 0.0) : 0;
  } else {
    const bool atmosphere = name.rfind("Atm_off", 0) != 0;
    c.alpha = atmosphere ? field_value(name, "Alpha") : 0;
    c.beta = field_value(name, "Beta");
    c.delta = field_value(name, "Delta");
    c.gamma = field_value(name, "Gamma");
    c.tiptilt = field_value(name, "Tip_tilt");
  }
  return c;
}

// The criteria of the file's header comment at one point: PASS, FAIL or info (too small to judge).
std::string status_at(const Curve& curve, long k, double paper, double ours, double se, double offset,
                      const std::string& label, bool deterministic, bool pinhole, bool atmosphere) {
  const double diff = ours - paper;
  if (paper < 1e-20) return ours < 1e-9 ? "PASS" : "FAIL";
  if (deterministic) {
    const double vp = curve.v[k][0];
    const double half = 0.5 * std::pow(10.0, std::floor(std::log10(vp)) - 2);
    const double lo = (vp - half) * (vp - half) * 0.99, hi = (vp + half) * (vp + half) * 1.01;
    return (ours >= lo && ours <= hi) ? "PASS" : "FAIL";
  }
  if (paper > 1e-6) {
    double tolerance = 0.07;
    const bool far = std::abs(offset) > 1.0 && label != "DC";
    if (pinhole && atmosphere && far) tolerance = 0.45;
    const double allowed = std::max(3 * se, tolerance * paper);
    return std::abs(diff) <= allowed ? "PASS" : "FAIL";
  }
  return "info";
}

// The DC term and fixed offsets (beam diameters) from the peak, as lags of d px per beam diameter.
std::vector<std::pair<std::string, long>> points_of(long peak, int d) {
  std::vector<std::pair<std::string, long>> points{{"DC", 0}};
  for (double off : {-3.0, -2.0, -1.5, -1.3, -1.0, -0.5, 0.0, 0.5, 1.0, 1.3, 1.5, 2.0, 3.0}) {
    char label[16];
    std::snprintf(label, sizeof label, "pk%+.1f", off);
    points.push_back({label, peak + std::lround(off * d)});
  }
  return points;
}

struct Tally {
  int passes = 0, fails = 0;
  nlohmann::json table = nlohmann::json::array();
};

// One curve file: simulated with its parameters, each point judged, printed and tallied.
void validate_file(const fs::path& path, const Settings& s, Tally& tally) {
  const std::string name = path.stem().string();
  const Curve curve = read_curve(path);
  pupilxt::Condition c = condition_of(name, s);
  pupilxt::Sampling o;
  o.realisations = s.realisations;
  o.bins = s.bins;
  o.threads = s.threads;
  o.seed = s.seed;
  o.propagation_grid = s.grid;
  o.pupil_px = static_cast<int>(std::lround(1.0 / curve.step));
  const bool deterministic = curve.columns == 1;
  const bool pinhole = c.pinhole;
  const bool atmosphere = c.alpha > 0;  // alpha 0: one deterministic realisation
  if (!atmosphere) o.realisations = o.bins;  // ignored
  if (std::isinf(c.beta) || o.propagation_grid < c.beta * o.pupil_px) o.propagation_grid = 0;
  pupilxt::SimulationResult r;
  try {
    r = pupilxt::simulate(c, o);
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << "\n";
    ++tally.fails;
    return;
  }
  std::fprintf(stderr, "%s: d=%d G=%ld%s N=%d realisations=%ld (%.1f s)\n", name.c_str(), o.pupil_px,
               r.propagation_grid, r.propagation_grid_forced ? " (forced)" : "", r.image_grid, r.realisations,
               r.timing.total_wall);
  if (static_cast<std::size_t>(r.image_grid / 2) != curve.v2_mean.size())
    std::fprintf(stderr, "  note: %zu rows in the file, image grid N/2 = %d\n", curve.v2_mean.size(), r.image_grid / 2);
  const int d = o.pupil_px;
  const long peak = r.separation_px;
  for (const auto& [label, k] : points_of(peak, d)) {
    if (k < 0 || k >= static_cast<long>(curve.v2_mean.size()) || k >= static_cast<long>(r.v2.size())) continue;
    const double paper = curve.v2_mean[k], ours = r.v2[k];
    const double se = std::sqrt(curve.v2_se[k] * curve.v2_se[k] + r.v2_stderr[k] * r.v2_stderr[k]);
    const double dse = se > 0 ? (ours - paper) / se : std::numeric_limits<double>::quiet_NaN();
    const double off = static_cast<double>(k - peak) / d;
    const std::string status = status_at(curve, k, paper, ours, se, off, label, deterministic, pinhole, atmosphere);
    if (status == "PASS") ++tally.passes;
    if (status == "FAIL") ++tally.fails;
    std::printf("%-60s %-9s %6ld %8.4f %11.4e %11.4e %8.4f %8.2f %s\n", name.c_str(), label.c_str(), k,
                static_cast<double>(k) / d, paper, ours, paper > 0 ? ours / paper : 0.0, dse, status.c_str());
    tally.table.push_back({{"curve", name}, {"point", label}, {"k", k}, {"frequency", static_cast<double>(k) / d},
                           {"paper_v2", paper}, {"paper_v2_se", curve.v2_se[k]}, {"ours_v2", ours},
                           {"ours_v2_se", r.v2_stderr[k]}, {"status", status}});
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Compare pupilxt simulate with the paper's published curves"};
  Settings s;
  app.add_option("--reference", s.reference, "folder of the paper's curves");
  app.add_option("--realisations", s.realisations, "realisations per atmospheric curve");
  app.add_option("--bins", s.bins, "bins");
  app.add_option("--threads", s.threads, "threads (0 = all)");
  app.add_option("--seed", s.seed, "seed");
  app.add_option("--propagation-grid", s.grid, "propagation grid (paper: 3000; 0 = automatic)");
  app.add_option("--pinhole-radius-no-atm", s.pinhole_radius_no_atm, "pinhole radius for the no-atmosphere pinhole file, lambda/d");
  app.add_option("--pinhole-radius-atm", s.pinhole_radius_atm, "pinhole radius for pinhole files with atmosphere, lambda/d");
  app.add_option("--psf-beta", s.psf_beta, "beta of the PSF_truncation (pinhole) files");
  app.add_option("--psf-delta", s.psf_delta, "delta of the PSF_truncation (pinhole) files");
  app.add_option("--only", s.only, "only files whose name contains this");
  app.add_option("--json", s.json_out, "write the table as JSON");
  CLI11_PARSE(app, argc, argv);

  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(s.reference, ec))
    if (e.path().extension() == ".csv" && e.path().filename().string().find(s.only) != std::string::npos)
      files.push_back(e.path());
  if (ec || files.empty()) {
    std::cerr << "validate_paper: no curves found in " << s.reference << "\n";
    return 2;
  }
  std::sort(files.begin(), files.end());
  Tally tally;
  std::printf("%-60s %-9s %6s %8s %11s %11s %8s %8s %s\n", "curve", "point", "k", "freq", "paper_V2", "ours_V2",
              "ratio", "dSE", "status");
  for (const auto& path : files) validate_file(path, s, tally);
  std::printf("validate_paper: %d PASS, %d FAIL\n", tally.passes, tally.fails);
  if (!s.json_out.empty()) pupilxt::write_json_atomically(s.json_out, tally.table);
  return tally.fails == 0 ? 0 : 1;
}
