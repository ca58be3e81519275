// Per-telescope propagation: each telescope's internal path at each snapshot (the delay lines'
// throws for the pointing, sky's DelaySolution), its delta over the legs, and the telescopes'
// term curves stacked at one position with those deltas (one simulation per condition and
// snapshot), laid out per layout so that scoring an assignment stays gathers and dot products.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "assign/internal.hpp"
#include "combination/combiner.hpp"
#include "engine/lowering.hpp"
#include "engine/stacked.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt {

namespace {

constexpr Field<TelescopePathOptions> kPathFields[] = {
    {"delta_model", &TelescopePathOptions::delta_model, {},
     "each beam's propagation delta: per_telescope (its telescope's internal path at each snapshot), per_position "
     "(the condition's deltas by pupil position), or auto (per_telescope where the array gives light paths)",
     R"({"enum": ["auto", "per_telescope", "per_position"], "default": "auto"})"},
    {"common_path_m", &TelescopePathOptions::common_path_m, {.lo = 0, .hi = 1e4, .unit = "m"},
     "path every telescope shares at the light-path beam diameter (an estimate: no public configuration gives it)"},
    {"compressed_beam_diameter_m", &TelescopePathOptions::compressed_beam_diameter_m,
     {.lo = 0, .hi = 1, .lo_open = true, .unit = "m"}, "the combiner's compressed beam diameter"},
    {"compressed_path_m", &TelescopePathOptions::compressed_path_m, {.lo = 0, .hi = 1e4, .unit = "m"},
     "the compressed beam's path to the combiner"},
    {"delta_snapshots", &TelescopePathOptions::delta_snapshots,
     {.lo = 2, .hi = 1000, .special = 0, .special_text = "every hour angle simulated"},
     "hour angles at which the telescopes' curves are simulated, the others interpolated linearly in hour angle "
     "(cheaper, approximate: docs/assign.md)"},
};

bool has_light_paths(const Array& array, const std::vector<int>& telescopes) {
  if (!(array.light_path_beam_diameter_m > 0)) return false;
  for (int t : telescopes)
    if (!array.stations.at(static_cast<std::size_t>(t)).delay_line_fixed_offset_m) return false;
  return true;
}

// The telescopes' path and delta at one hour angle and wavelength.
TelescopePathSnapshot path_snapshot(const AssignOptions& o, const std::vector<int>& pops, double hour_angle_h,
                                    double wavelength_um) {
  TelescopePathSnapshot p;
  p.hour_angle_h = hour_angle_h;
  p.wavelength_um = wavelength_um;
  p.delays = delay_solution(o.array, o.telescopes, hour_angle_h, o.target.declination_deg, pops);
  const double compressed = propagation_delta(wavelength_um, o.paths.compressed_path_m, o.paths.compressed_beam_diameter_m);
  for (std::size_t k = 0; k < o.telescopes.size(); ++k) {
    const double z = o.paths.common_path_m + p.delays.internal_m(k);
    if (z < 0)
      throw InputError("common_path_m", "leaves station " + o.array.stations[o.telescopes[k]].name + " a path of " +
                       number_text(z) + " m at hour angle " + number_text(hour_angle_h) + " h",
                       "a common path that keeps every telescope's path >= 0");
    p.path_m.push_back(z);
    p.delta.push_back(propagation_delta(wavelength_um, z, o.array.light_path_beam_diameter_m) + compressed);
  }
  return p;
}

// The stacked curves of one condition with the snapshot's deltas. The telescopes are stacked in
// station order (`stacked_at[k]`: where telescope k of the options sits in the stack), so each
// telescope's screens are the same whatever order the telescopes were listed in: assign's list
// and evaluate's assignment give one telescope pair the same curve. Returned in the options' order.
TelescopeTermCurves stacked(const Condition& base, const TelescopePathSnapshot& p, const std::vector<int>& stacked_at,
                            const Sampling& sampling, long max_offset_px, int image_grid, const engine::RunControl& rc) {
  const int n = static_cast<int>(p.delta.size());
  Condition c = base;
  c.deltas.assign(p.delta.size(), 0.0);
  for (int k = 0; k < n; ++k) c.deltas[static_cast<std::size_t>(stacked_at[k])] = p.delta[k];
  c.validate(n, "telescope delta: ");
  const int lags = engine::stacked_lags(c, sampling, max_offset_px, image_grid);
  engine::StackedCurves s = engine::stacked_term_curves(c, sampling, n, image_grid, lags, rc);
  TelescopeTermCurves t{{}, {}, std::move(s.dc_v2), std::move(s.dc_v2_stderr), c.pinhole, image_grid, s.realisations};
  for (int a = 0; a < n; ++a)
    for (int z = a + 1; z < n; ++z) {
      const int i = std::min(stacked_at[a], stacked_at[z]), j = std::max(stacked_at[a], stacked_at[z]);
      const int pair = combination::Combiner::pair_index(i, j, n);   // the curves are symmetric in the pair
      t.pair_v2.push_back(s.pair_v2[pair]);
      t.pair_v2_stderr.push_back(s.pair_v2_stderr[pair]);
    }
  return t;
}

// Where each telescope of `telescopes` (station indices) sits in the stack: its rank in station order.
std::vector<int> station_order(const std::vector<int>& telescopes) {
  std::vector<int> sorted = telescopes, at;
  std::sort(sorted.begin(), sorted.end());
  for (int t : telescopes) at.push_back(static_cast<int>(std::lower_bound(sorted.begin(), sorted.end(), t) - sorted.begin()));
  return at;
}

// The hour angles (indices into `count`) whose curves are simulated: every one, or `wanted`
// spread evenly with both ends.
std::vector<std::size_t> simulated_hour_angles(std::size_t count, int wanted) {
  std::vector<std::size_t> nodes;
  if (wanted == 0 || static_cast<std::size_t>(wanted) >= count) {
    for (std::size_t h = 0; h < count; ++h) nodes.push_back(h);
    return nodes;
  }
  for (int k = 0; k < wanted; ++k)
    nodes.push_back(static_cast<std::size_t>(std::lround(static_cast<double>(k) * (count - 1) / (wanted - 1))));
  return nodes;
}

// (1 - t) a + t b, element by element.
std::vector<double> blend(const std::vector<double>& a, const std::vector<double>& b, double t) {
  std::vector<double> out(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = (1 - t) * a[k] + t * b[k];
  return out;
}

TelescopeTermCurves blend(const TelescopeTermCurves& a, const TelescopeTermCurves& b, double t) {
  TelescopeTermCurves c = a;
  for (std::size_t p = 0; p < a.pair_v2.size(); ++p) {
    c.pair_v2[p] = blend(a.pair_v2[p], b.pair_v2[p], t);
    c.pair_v2_stderr[p] = blend(a.pair_v2_stderr[p], b.pair_v2_stderr[p], t);
  }
  c.dc_v2 = blend(a.dc_v2, b.dc_v2, t);
  c.dc_v2_stderr = blend(a.dc_v2_stderr, b.dc_v2_stderr, t);
  return c;
}

}  // namespace

Table<TelescopePathOptions> TelescopePathOptions::field_table() { return kPathFields; }

void TelescopePathOptions::validate(const std::string& prefix) const {
  if (delta_model != "auto" && delta_model != "per_telescope" && delta_model != "per_position")
    throw InputError(prefix + "delta_model", "'" + delta_model + "' is not a model", "auto, per_telescope or per_position");
  fields::check(field_table(), *this, prefix);
}

TelescopePathOptions TelescopePathOptions::from_json(const nlohmann::json& document, const std::string& prefix) {
  const std::string name = prefix.empty() ? "telescope paths" : prefix.substr(0, prefix.size() - 1);
  if (!document.is_object()) throw InputError(name, "must be an object", "an object of " + fields::keys(field_table()));
  TelescopePathOptions o;
  for (const auto& [key, value] : document.items()) {
    const Field<TelescopePathOptions>* f = fields::find(field_table(), key);
    if (!f) throw InputError(prefix + key, "is not a telescope-path option", fields::keys(field_table()));
    fields::read(*f, o, value, prefix + key);
  }
  o.validate(prefix);
  return o;
}

bool TelescopePathOptions::per_telescope(const Array& array, const std::vector<int>& telescopes) const {
  if (delta_model == "per_position") return false;
  const bool available = has_light_paths(array, telescopes);
  if (delta_model == "per_telescope" && !available)
    throw InputError("delta_model", "per_telescope needs light paths, which " + array.name + " does not give for these stations",
                     "light_path_beam_diameter_m and every station's delay_line_fixed_offset_m in the array, or per_position");
  return available;
}

int TelescopeDeltas::out_of_range() const {
  int n = 0;
  for (const auto& s : snapshots) n += s.delays.in_range ? 0 : 1;
  return n;
}

TelescopeDeltas telescope_deltas(const AssignOptions& options, const std::vector<Condition>& envelope,
                                 const std::vector<Condition>& calibrator_envelope, const Sampling& sampling,
                                 long max_offset_px, int image_grid, const Control& control) {
  const auto t0 = std::chrono::steady_clock::now();
  TelescopeDeltas d;
  d.options = options.paths;
  d.enabled = options.paths.per_telescope(options.array, options.telescopes);
  if (!d.enabled) return d;
  d.max_offset_px = max_offset_px;
  d.pupil_px = sampling.pupil_px;
  const std::vector<double> hours = observable_hour_angles(options.array, options.target);
  // One PoP setting for the night, as an observer (and ASPRO2) would choose it.
  const std::vector<int> pops = best_pops(options.array, options.telescopes, hours, options.target.declination_deg);
  for (double h : hours)
    for (double lambda : options.target.wavelengths_um) d.snapshots.push_back(path_snapshot(options, pops, h, lambda));
  // The simulated hour angles (all of them unless delta_snapshots asks for fewer); the others'
  // curves are interpolated between their neighbours, wavelength by wavelength.
  const std::size_t channels = options.target.wavelengths_um.size();
  const std::vector<std::size_t> nodes = simulated_hour_angles(hours.size(), options.paths.delta_snapshots);
  for (std::size_t s = 0; s < d.snapshots.size(); ++s)
    d.snapshots[s].simulated = std::binary_search(nodes.begin(), nodes.end(), s / channels);
  const std::size_t runs = nodes.size() * channels * (envelope.size() + calibrator_envelope.size());
  const std::vector<int> stacked_at = station_order(options.telescopes);
  engine::RunControl rc;
  rc.cancel = control.cancel;
  rc.communicator = control.communicator;
  auto simulate = [&](const std::vector<Condition>& conditions, std::vector<std::vector<TelescopeTermCurves>>& out) {
    for (const Condition& c : conditions) {
      out.emplace_back(d.snapshots.size());
      for (std::size_t s = 0; s < d.snapshots.size(); ++s) {
        if (!d.snapshots[s].simulated) continue;
        const std::string stage = "telescope deltas " + std::to_string(d.engine_runs + 1) + "/" + std::to_string(runs);
        if (control.progress) rc.progress = [&](long done, long total) { control.progress(stage, done, total); };
        out.back()[s] = stacked(c, d.snapshots[s], stacked_at, sampling, max_offset_px, image_grid, rc);
        ++d.engine_runs;
      }
      for (std::size_t k = 0; k + 1 < nodes.size(); ++k)
        for (std::size_t h = nodes[k] + 1; h < nodes[k + 1]; ++h) {
          const double t = (hours[h] - hours[nodes[k]]) / (hours[nodes[k + 1]] - hours[nodes[k]]);
          for (std::size_t w = 0; w < channels; ++w)
            out.back()[h * channels + w] = blend(out.back()[nodes[k] * channels + w], out.back()[nodes[k + 1] * channels + w], t);
        }
    }
  };
  simulate(envelope, d.target);
  simulate(calibrator_envelope, d.calibrator);
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

namespace assign {

TelescopeLeaks::TelescopeLeaks(const Layout& layout, const TelescopeDeltas& deltas) : deltas_(deltas) {
  n_ = layout.beam_count();
  const std::vector<int> px = positions_in_pixels(layout, deltas.pupil_px);
  for (const auto& q : layout.baselines()) {
    position_i_.push_back(q.beam_i);
    position_j_.push_back(q.beam_j);
    frequency_.push_back(layout.to_beam_diameters(q.separation_in_steps));
    offset_px_.push_back(px[q.beam_j] - px[q.beam_i]);
  }
  pairs_ = static_cast<int>(offset_px_.size());
  if (2 * *std::max_element(offset_px_.begin(), offset_px_.end()) > deltas.max_offset_px)
    throw InputError("layout", "is longer than the telescope deltas were simulated for", "a layout within their offsets");
  const std::size_t p2 = static_cast<std::size_t>(pairs_) * pairs_;
  auto lay_out = [&](const TelescopeTermCurves& c) {
    std::vector<double> t(static_cast<std::size_t>(pairs_) * p2);
    auto at = [&](int pair, long offset) { return engine::curve_at(c.pair_v2[pair], offset, c.periodic, c.image_grid); };
    for (int pair = 0; pair < pairs_; ++pair)
      for (int b = 0; b < pairs_; ++b)
        for (int p = 0; p < pairs_; ++p) {
          const long f = offset_px_[b], g = offset_px_[p];
          // LeakMatrix::weight's sum, in its order: (own or baseline term) + mirrored term.
          t[pair * p2 + static_cast<std::size_t>(b) * pairs_ + p] = (b == p ? at(pair, 0) : at(pair, f - g)) + at(pair, f + g);
        }
    return t;
  };
  for (const auto& per_snapshot : deltas.target)
    for (const auto& c : per_snapshot) target_.push_back(lay_out(c));
  for (const auto& per_snapshot : deltas.calibrator)
    for (const auto& c : per_snapshot) calibrator_.push_back(lay_out(c));
}

const TelescopeTermCurves& TelescopeLeaks::curves(int c, int s, bool calibrator) const {
  return (calibrator && !shared() ? deltas_.calibrator : deltas_.target)[static_cast<std::size_t>(c)][static_cast<std::size_t>(s)];
}

const std::vector<double>& TelescopeLeaks::table(int c, int s, bool calibrator) const {
  const std::size_t k = static_cast<std::size_t>(c) * deltas_.snapshots.size() + static_cast<std::size_t>(s);
  return calibrator && !shared() ? calibrator_[k] : target_[k];
}

int TelescopeLeaks::pair_of(const std::vector<int>& order, int p) const {
  const int a = order[position_i_[p]], z = order[position_j_[p]];
  return combination::Combiner::pair_index(std::min(a, z), std::max(a, z), n_);
}

void TelescopeLeaks::gather(int c, int s, bool calibrator, const std::vector<int>& order, DenseLeaks& out) const {
  const std::vector<double>& t = table(c, s, calibrator);
  const TelescopeTermCurves& curve = curves(c, s, calibrator);
  const std::size_t p2 = static_cast<std::size_t>(pairs_) * pairs_;
  out.pairs = pairs_;
  out.weight.resize(p2);
  out.dc.resize(static_cast<std::size_t>(pairs_));
  for (int p = 0; p < pairs_; ++p) {
    const double* column = t.data() + static_cast<std::size_t>(pair_of(order, p)) * p2 + p;
    for (int b = 0; b < pairs_; ++b) out.weight[static_cast<std::size_t>(b) * pairs_ + p] = column[static_cast<std::size_t>(b) * pairs_];
  }
  for (int b = 0; b < pairs_; ++b) out.dc[b] = engine::curve_at(curve.dc_v2, offset_px_[b], curve.periodic, curve.image_grid);
}

LeakMatrix TelescopeLeaks::matrix(int c, int s, bool calibrator, const std::vector<int>& order) const {
  const TelescopeTermCurves& k = curves(c, s, calibrator);
  auto at = [&](const std::vector<double>& curve, long offset) { return engine::curve_at(curve, offset, k.periodic, k.image_grid); };
  LeakMatrix m;
  m.beams = n_, m.pairs = pairs_;
  m.position_i = position_i_, m.position_j = position_j_, m.spatial_frequency = frequency_;
  const std::size_t p = static_cast<std::size_t>(pairs_);
  m.baseline_term.assign(p, std::vector<double>(p, 0.0));
  m.mirrored_term = m.term_variance_baseline = m.term_variance_mirrored = m.baseline_term;
  for (int b = 0; b < pairs_; ++b) {
    const long f = offset_px_[b];
    const int own = pair_of(order, b);
    m.own.push_back(at(k.pair_v2[own], 0));
    m.own_stderr.push_back(at(k.pair_v2_stderr[own], 0));
    m.dc.push_back(at(k.dc_v2, f));
    m.dc_stderr.push_back(at(k.dc_v2_stderr, f));
    for (int q = 0; q < pairs_; ++q) {
      const int t = pair_of(order, q);
      const long g = offset_px_[q];
      if (q != b) {
        m.baseline_term[b][q] = at(k.pair_v2[t], f - g);
        m.term_variance_baseline[b][q] = std::pow(at(k.pair_v2_stderr[t], f - g), 2);
      }
      m.mirrored_term[b][q] = at(k.pair_v2[t], f + g);
      m.term_variance_mirrored[b][q] = std::pow(at(k.pair_v2_stderr[t], f + g), 2);
    }
  }
  return m;
}

AssignmentDetail telescope_detail(const TelescopeLeaks& leaks, const SkyTable& sky, const std::vector<LeakMatrix>& closure_target,
                                  const std::vector<LeakMatrix>& closure_calibrator, const AssignOptions& options,
                                  const std::vector<int>& telescope_of_position, const std::vector<double>& hour_angles_h) {
  const std::vector<int> order = sky.order_of(telescope_of_position);
  auto at = [&](int c, int s, bool calibrator) {
    LeakMatrix m = leaks.matrix(c, s, calibrator, order);
    const auto& closure = calibrator && !closure_calibrator.empty() ? closure_calibrator : closure_target;
    if (!closure.empty()) m.triangles = closure[static_cast<std::size_t>(c)].triangles;   // per position
    return m;
  };
  return calibrate_with(at, leaks.conditions(), leaks.shared(), options, telescope_of_position, hour_angles_h);
}

}  // namespace assign

}  // namespace pupilxt
