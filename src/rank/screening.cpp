// Screening curves: every beam of the condition stacked at one position (a term depends only on
// its beams' fields, and moving a beam only shifts its terms), all terms resolved at every lag,
// estimated per bin like the evaluation; cached on disk as JSON keyed by everything they depend on.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>

#include "combination/combiner.hpp"
#include "engine/lowering.hpp"
#include "engine/runner.hpp"
#include "engine/stacked.hpp"
#include "rank/cache.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/version.hpp"

namespace pupilxt::rank {

namespace {

// What the checksum of an entry covers: every number it holds.
nlohmann::json cache_payload(const ScreeningCurves& c) {
  return {{"realisations", c.realisations}, {"pair_v2", c.pair_v2}, {"pair_v2_stderr", c.pair_v2_stderr},
          {"dc_v2", c.dc_v2}, {"dc_v2_stderr", c.dc_v2_stderr}};
}

// An estimate n^2 <|X|^2> / <F>^2 over N realisations lies in [0, n^2 N] (|X| <= F in each
// exposure, and <F^2> <= N <F>^2); its standard error is finite and not negative. Anything
// else is damage, edited or not, and is simulated again.
bool plausible(const std::vector<double>& v2, const std::vector<double>& error, double bound) {
  for (std::size_t k = 0; k < v2.size(); ++k)
    if (!(v2[k] >= 0 && v2[k] <= bound) || !(error[k] >= 0 && std::isfinite(error[k]))) return false;
  return true;
}

}  // namespace

std::string cache_checksum(const nlohmann::json& doc) {
  nlohmann::json payload = doc;
  for (const char* head : {"format", "key", "checksum"}) payload.erase(head);
  return engine::checkpoint_checksum(payload);
}

nlohmann::json cache_document(const nlohmann::json& key, const ScreeningCurves& c) {
  nlohmann::json doc = cache_payload(c);
  doc["format"] = "pupilxt-screening-curves";
  doc["key"] = key;
  doc["checksum"] = cache_checksum(doc);
  return doc;
}

bool curves_from_cache_document(const nlohmann::json& doc, const nlohmann::json& key, ScreeningCurves& c) {
  try {
    if (doc.value("format", "") != "pupilxt-screening-curves" || doc.at("key") != key) return false;
    if (doc.at("checksum") != cache_checksum(doc)) return false;
    c.pair_v2 = doc.at("pair_v2").get<std::vector<std::vector<double>>>();
    c.pair_v2_stderr = doc.at("pair_v2_stderr").get<std::vector<std::vector<double>>>();
    c.dc_v2 = doc.at("dc_v2").get<std::vector<double>>();
    c.dc_v2_stderr = doc.at("dc_v2_stderr").get<std::vector<double>>();
    // A count is a JSON integer: a real such as 1e300 would not fit the long it is read into.
    if (!doc.at("realisations").is_number_integer()) return false;
    c.realisations = doc.at("realisations").get<long>();
  } catch (const std::exception&) {
    return false;  // a damaged entry is simulated again and overwritten
  }
  // Valid JSON of the wrong shape is damaged too: every curve has one value per lag, one per pair.
  const int n = key.at("beams").get<int>();
  const std::size_t lags = key.at("lags").get<std::size_t>(), pairs = static_cast<std::size_t>(n) * (n - 1) / 2;
  // As many realisations as the key asks for (1 for a condition without randomness).
  const long realisations = engine::is_random(c.condition) ? key.at("realisations").get<long>() : 1;
  const double bound = static_cast<double>(n) * n * static_cast<double>(realisations);
  auto shaped = [&](const std::vector<double>& curve) { return curve.size() == lags; };
  bool intact = c.pair_v2.size() == pairs && c.pair_v2_stderr.size() == pairs && shaped(c.dc_v2) &&
                shaped(c.dc_v2_stderr) && c.realisations == realisations && plausible(c.dc_v2, c.dc_v2_stderr, bound);
  for (std::size_t p = 0; intact && p < pairs; ++p)
    intact = shaped(c.pair_v2[p]) && shaped(c.pair_v2_stderr[p]) && plausible(c.pair_v2[p], c.pair_v2_stderr[p], bound);
  return intact;
}

}  // namespace pupilxt::rank

namespace pupilxt {

namespace {


double at(const std::vector<double>& curve, const ScreeningCurves& c, long offset) {
  return engine::curve_at(curve, offset, c.periodic, c.image_grid);
}

// The image grid of the longest candidate (its length is half the largest offset), by the lowering's rule.
int image_grid_of(const Sampling& o, const ScreeningRequest& r) {
  return engine::image_grid(o, static_cast<int>(r.max_offset_px / 2));
}

int curve_lags(const Condition& condition, const Sampling& o, const ScreeningRequest& r) {
  return engine::stacked_lags(condition, o, r.max_offset_px, image_grid_of(o, r));
}

nlohmann::json cache_key(const Condition& condition, const Sampling& o, const ScreeningRequest& r, int lags) {
  // The sampling's fields that move numbers (Sampling::numbers_key), flat beside the rest: the key
  // of the entries already written (JSON objects keep their keys sorted, so the text is the same).
  nlohmann::json key = o.numbers_key();
  // Without a pinhole the terms do not depend on the image grid: one entry serves any length range.
  key["image_grid"] = condition.pinhole ? image_grid_of(o, r) : 0;
  key.update({{"condition", condition.to_json(r.beams)}, {"beams", r.beams}, {"lags", lags}, {"version", kVersion}});
  return key;
}

// The root reads the entry and every process checks the same text, so all agree on a hit.
bool read_cache(const std::string& path, const nlohmann::json& key, ScreeningCurves& c,
                const cluster::Communicator& processes) {
  // A damaged entry is simulated again and overwritten.
  const std::string text = engine::read_entry_on_root(path, processes, true, "cache");
  if (text.empty()) return false;
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const std::exception&) {
    return false;  // a damaged entry is simulated again and overwritten
  }
  if (!rank::curves_from_cache_document(doc, key, c)) return false;
  c.from_cache = true;
  c.cache_file = path;
  return true;
}

void write_cache(const std::string& path, const nlohmann::json& key, const ScreeningCurves& c) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  write_text_atomically(path, json_text(rank::cache_document(key, c)) + "\n");
}

void simulate_curves(ScreeningCurves& c, const Sampling& o, const ScreeningRequest& r, int lags,
                     const Control& control) {
  const auto t0 = std::chrono::steady_clock::now();
  engine::RunControl rc;
  if (control.progress) rc.progress = [&](long done, long total) { control.progress("screening curves", done, total); };
  rc.cancel = control.cancel;
  rc.communicator = control.communicator;
  engine::StackedCurves s = engine::stacked_term_curves(c.condition, o, r.beams, c.image_grid, lags, rc);
  c.dc_v2 = std::move(s.dc_v2);
  c.dc_v2_stderr = std::move(s.dc_v2_stderr);
  c.pair_v2 = std::move(s.pair_v2);
  c.pair_v2_stderr = std::move(s.pair_v2_stderr);
  c.realisations = s.realisations;
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The triangles of i < j < k and their closing pairs of leaks (one enumeration per layout).
struct ScreenedTriangle {
  int i, j, k;
  std::vector<TriangleLeak> pairs;
};

// Enumerated once per thread and beam count: screening calls this for every candidate.
const std::vector<ScreenedTriangle>& triangles_of_beams(int n) {
  thread_local int beams = -1;
  thread_local std::vector<ScreenedTriangle> out;
  if (beams != n) {
    out.clear();
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        for (int k = j + 1; k < n; ++k) out.push_back({i, j, k, closing_leak_pairs(i, j, k, n)});
    beams = n;
  }
  return out;
}

// The screening model of one condition's triangles (rank.hpp): each closing pair of leaks' share
// sqrt(leak_1 leak_2 / (own_1 own_2)) radians, from the term curves at the layout's offsets, summed
// (`detail`: each pair's share listed too).
std::vector<TriangleClosure> screened_triangles(const std::vector<ScreenedTriangle>& triangles, const std::vector<int>& px,
                                                const ScreeningCurves& c, bool detail) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), degrees = 180 / std::acos(-1.0);
  const int n = static_cast<int>(px.size());
  // The power of the term carrying phi_v - phi_u (u < 0: the DC term) at the peak of baseline (a, b).
  auto power = [&](int u, int v, int a, int b) {
    const long f = px[b] - px[a];
    if (u < 0) return c.dc_at(f);
    return c.pair_at(combination::Combiner::pair_index(std::min(u, v), std::max(u, v), n), f - (px[v] - px[u]));
  };
  std::vector<TriangleClosure> out;
  for (const ScreenedTriangle& t : triangles) {
    TriangleClosure x;
    for (double* unscreened : {&x.closure_phase_deg, &x.closure_phase_stderr_deg, &x.closure_phase_bias_stderr_deg,
                               &x.closure_phase_own_deg, &x.closure_phase_own_stderr_deg, &x.t3_amplitude,
                               &x.t3_amplitude_stderr, &x.t3_amplitude_own, &x.t3_amplitude_own_stderr, &x.t3_amplitude_bias,
                               &x.t3_amplitude_bias_stderr, &x.closure_phase_direct_deg, &x.closure_phase_direct_stderr_deg,
                               &x.t3_amplitude_direct, &x.t3_amplitude_direct_stderr, &x.closure_phase_bias_pairs_deg,
                               &x.closure_phase_bias_pairs_stderr_deg, &x.t3_amplitude_bias_pairs,
                               &x.t3_amplitude_bias_pairs_stderr, &x.closure_phase_bias_direct_deg,
                               &x.closure_phase_bias_direct_stderr_deg})
      *unscreened = nan;
    x.beam_i = t.i, x.beam_j = t.j, x.beam_k = t.k;
    x.independent = t.i == 0;
    const int peak[3][2] = {{t.i, t.j}, {t.j, t.k}, {t.i, t.k}};
    double total = 0;
    for (TriangleLeak l : t.pairs) {  // a copy: its figures are this layout's
      double share = 1;
      for (int p = 0; p < 3; ++p)
        if (p != l.own) share *= std::sqrt(power(l.term_u[p], l.term_v[p], peak[p][0], peak[p][1]) /
                                           power(peak[p][0], peak[p][1], peak[p][0], peak[p][1]));
      l.t3_real = l.t3_imag = l.closure_phase_stderr_deg = l.t3_amplitude = l.t3_amplitude_stderr = nan;
      l.closure_phase_deg = share * degrees;
      total += share;
      if (detail) x.leaks.push_back(l);
    }
    x.closure_phase_bias_deg = total * degrees;
    out.push_back(std::move(x));
  }
  return out;
}

}  // namespace

double ScreeningCurves::pair_at(int pair, long offset) const { return at(pair_v2[pair], *this, offset); }
double ScreeningCurves::pair_stderr_at(int pair, long offset) const { return at(pair_v2_stderr[pair], *this, offset); }
double ScreeningCurves::dc_at(long offset) const { return at(dc_v2, *this, offset); }
double ScreeningCurves::dc_stderr_at(long offset) const { return at(dc_v2_stderr, *this, offset); }

std::string default_cache_directory() {
  if (const char* p = std::getenv("PUPILXT_CACHE"); p && *p) return p;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (std::filesystem::path(x) / "pupilxt").string();
  if (const char* h = std::getenv("HOME"); h && *h) return (std::filesystem::path(h) / ".cache" / "pupilxt").string();
  return "";
}

std::string cache_directory_of(bool use, const std::string& folder) {
  if (!use) return "";
  return folder.empty() ? default_cache_directory() : folder;
}

ScreeningCurves screening_curves(const Condition& condition, const Sampling& o, const ScreeningRequest& r,
                                 const Control& control) {
  o.validate();
  condition.validate(r.beams);
  ScreeningCurves c;
  c.condition = condition;
  c.beams = r.beams;
  c.pupil_px = o.pupil_px;
  c.image_grid = image_grid_of(o, r);
  c.periodic = condition.pinhole;
  const int lags = curve_lags(condition, o, r);
  const nlohmann::json key = cache_key(condition, o, r, lags);
  const std::string path = r.cache_directory.empty() ? "" : rank::cache_file_name(r.cache_directory, "curves", key);
  const cluster::Communicator& processes = cluster::or_single(control.communicator);
  if (!path.empty() && read_cache(path, key, c, processes)) return c;
  simulate_curves(c, o, r, lags, control);
  if (!path.empty() && processes.is_root()) {
    try {
      write_cache(path, key, c);
      c.cache_file = path;
    } catch (const std::exception&) {
      // An unwritable cache costs time on the next run, never a result.
    }
  }
  return c;
}

LayoutEvaluation screen_layout(const Layout& layout, const std::vector<ScreeningCurves>& curves,
                               const Sampling& o, bool detail, bool closure) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LayoutEvaluation e;
  e.layout = layout;
  e.sampling = o;
  e.method = "screened";
  e.positions_px = positions_in_pixels(layout, o.pupil_px);
  const auto& px = e.positions_px;
  const int n = layout.beam_count();
  const auto baselines = layout.baselines();
  static const std::vector<ScreenedTriangle> kNone;
  const std::vector<ScreenedTriangle>& triangles = closure ? triangles_of_beams(n) : kNone;
  for (const auto& c : curves) {
    ConditionEvaluation ce;
    ce.condition = c.condition;
    ce.realisations = c.realisations;
    ce.image_grid = c.image_grid;
    for (const auto& q : baselines) {
      const int own = combination::Combiner::pair_index(q.beam_i, q.beam_j, n);
      const long f = px[q.beam_j] - px[q.beam_i];
      BaselineCrosstalk x;
      x.beam_i = q.beam_i;
      x.beam_j = q.beam_j;
      x.spatial_frequency = layout.to_beam_diameters(q.separation_in_steps);
      x.v2_own = c.pair_at(own, 0);
      x.v2_own_stderr = c.pair_stderr_at(own, 0);
      x.dc = c.dc_at(f);
      x.dc_stderr = c.dc_stderr_at(f);
      double leak = x.dc, var = x.dc_stderr * x.dc_stderr;
      for (const auto& t : baselines) {
        const int p = combination::Combiner::pair_index(t.beam_i, t.beam_j, n);
        const long g = px[t.beam_j] - px[t.beam_i];
        const double centre = layout.to_beam_diameters(t.separation_in_steps);
        for (int mirror = 0; mirror < 2; ++mirror) {
          if (p == own && !mirror) continue;
          const long offset = mirror ? f + g : f - g;
          const double v = c.pair_at(p, offset), se = c.pair_stderr_at(p, offset);
          leak += v;
          var += se * se;
          if (detail)
            (mirror ? x.mirrored : x.baselines)
                .push_back({t.beam_i, t.beam_j, mirror ? -centre : centre,
                            (mirror ? -centre : centre) - x.spatial_frequency, v, se});
        }
      }
      x.delta_v2 = leak;
      x.delta_v2_stderr = std::sqrt(var);
      x.v2_measured = x.v2_own + leak;
      x.v2_measured_stderr = std::sqrt(var + x.v2_own_stderr * x.v2_own_stderr);
      x.relative_delta_v2 = x.v2_own != 0 ? leak / x.v2_own : 0;
      x.v2_measured_direct = x.v2_measured_direct_stderr = x.delta_v2_direct = x.delta_v2_direct_stderr = nan;
      x.interference = x.interference_stderr = nan;
      auto larger = [](const TermLeak& a, const TermLeak& b) { return a.delta_v2 > b.delta_v2; };
      std::stable_sort(x.baselines.begin(), x.baselines.end(), larger);
      std::stable_sort(x.mirrored.begin(), x.mirrored.end(), larger);
      ce.baselines.push_back(std::move(x));
    }
    ce.triangles = screened_triangles(triangles, px, c, detail);
    e.per_condition.push_back(std::move(ce));
  }
  summarise_worst(e);
  return e;
}

}  // namespace pupilxt
