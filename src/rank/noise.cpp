// rank's detector side: the total error of each candidate at the magnitudes asked for.
#include "rank/noise.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <numeric>
#include <string>

#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"

namespace pupilxt::rank {

std::vector<double> scored_magnitudes(const RankOptions& o) {
  if (!o.detector) return {};
  std::vector<double> m{o.detector->magnitude};
  m.insert(m.end(), o.magnitudes.begin(), o.magnitudes.end());
  return m;
}

std::vector<CandidateNoise> candidate_noise(const LayoutEvaluation& e, const RankOptions& o) {
  std::vector<CandidateNoise> out;
  for (const double magnitude : scored_magnitudes(o)) {
    Detector d = *o.detector;
    d.magnitude = magnitude;
    const LayoutError error = layout_error(e, d, false);
    CandidateNoise n{magnitude, error.worst_total(), error.largest_sigma()};
    if (!error.baselines.empty()) {
      n.worst_beam_i = error.baselines[error.worst].beam_i;
      n.worst_beam_j = error.baselines[error.worst].beam_j;
    }
    out.push_back(n);
  }
  return out;
}

NoiseRecord noise_record(const LayoutEvaluation& e, const RankOptions& o) {
  const std::vector<CandidateNoise> noise = candidate_noise(e, o);
  NoiseRecord record{{}, noise.size()};
  std::copy(noise.begin(), noise.end(), record.noise.begin());
  return record;
}

void validate_noise_options(const RankOptions& o) {
  if (!o.detector) {
    if (o.rank_by_total_error) throw InputError("rank_by_total_error", "needs a detector", "a detector (--magnitude M)");
    if (!o.magnitudes.empty()) throw InputError("magnitudes", "need a detector", "a detector (--magnitudes FROM:TO:COUNT)");
    return;
  }
  o.detector->validate("detector.");
  if (o.assignment)
    throw InputError("detector", "is given with an observation (--array, --target)",
                     "one of them: the total error is a point source's, the assignment's score its own");
  if (o.magnitudes.size() > kMaxMagnitudes)
    throw InputError("magnitudes", "holds " + std::to_string(o.magnitudes.size()) + " magnitudes",
                     "at most " + std::to_string(kMaxMagnitudes));
  const Field<Detector>& magnitude = *fields::find(Detector::field_table(), "magnitude");
  for (std::size_t k = 0; k < o.magnitudes.size(); ++k)
    magnitude.range.check("magnitudes[" + std::to_string(k) + "]", o.magnitudes[k]);
}

namespace {

// a is at least as good as b in all three and better in one.
bool dominates(const CandidateSummary& a, const CandidateSummary& b) {
  const double la = a.layout.length_in_beam_diameters(), lb = b.layout.length_in_beam_diameters();
  const double sa = a.noise.front().worst_sigma_v2, sb = b.noise.front().worst_sigma_v2;
  const bool no_worse = la <= lb && a.worst_delta_v2 <= b.worst_delta_v2 && sa <= sb;
  return no_worse && (la < lb || a.worst_delta_v2 < b.worst_delta_v2 || sa < sb);
}

bool equal_figures(const CandidateSummary& a, const CandidateSummary& b) {
  return a.layout.length_in_beam_diameters() == b.layout.length_in_beam_diameters() &&
         a.worst_delta_v2 == b.worst_delta_v2 && a.noise.front().worst_sigma_v2 == b.noise.front().worst_sigma_v2;
}

}  // namespace

std::vector<int> pareto_noise_front(const std::vector<CandidateSummary>& all) {
  if (all.empty() || all.front().noise.empty()) return {};
  // By length, then bias, then sigma: a candidate can only be dominated by one before it (or equal).
  std::vector<int> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const CandidateSummary &x = all[a], &y = all[b];
    if (x.layout.length_in_beam_diameters() != y.layout.length_in_beam_diameters())
      return x.layout.length_in_beam_diameters() < y.layout.length_in_beam_diameters();
    if (x.worst_delta_v2 != y.worst_delta_v2) return x.worst_delta_v2 < y.worst_delta_v2;
    return x.noise.front().worst_sigma_v2 < y.noise.front().worst_sigma_v2;
  });
  std::vector<int> front;
  for (const int i : order) {
    const bool beaten = std::any_of(front.begin(), front.end(), [&](int f) {
      return dominates(all[f], all[i]) || equal_figures(all[f], all[i]);
    });
    if (!beaten) front.push_back(i);
  }
  return front;
}

namespace {

// A candidate's noise at every scored magnitude, as keys of its entry.
void add_candidate_noise(const CandidateSummary& c, nlohmann::json& entry) {
  const CandidateNoise& n = c.noise.front();
  entry["worst_total_error"] = finite(n.worst_total_error);
  entry["worst_total_beams"] = {n.worst_beam_i, n.worst_beam_j};
  entry["worst_sigma_v2"] = finite(n.worst_sigma_v2);
  if (c.noise.size() < 2) return;
  nlohmann::json totals = nlohmann::json::array();
  for (std::size_t k = 1; k < c.noise.size(); ++k) totals.push_back(finite(c.noise[k].worst_total_error));
  entry["total_error_at_magnitudes"] = totals;
}

nlohmann::json front_entry(const CandidateSummary& c) {
  nlohmann::json e{{"length", c.layout.length_in_beam_diameters()}, {"worst_delta_v2", finite(c.worst_delta_v2)},
                   {"positions", c.layout.positions_in_beam_diameters()}, {"rank", c.rank}, {"verified", c.verified}};
  add_candidate_noise(c, e);
  return e;
}

}  // namespace

void add_noise_json(const RankResult& r, nlohmann::json& j) {
  const RankOptions& o = r.options;
  if (!o.detector) return;
  for (std::size_t i = 0; i < r.all.size(); ++i) add_candidate_noise(r.all[i], j["all_candidates"][i]);
  for (std::size_t k = 0; k < r.pareto.size(); ++k) add_candidate_noise(r.all[r.pareto[k]], j["pareto"][k]);
  for (std::size_t k = 0; k < r.ranking.size(); ++k) j["ranking"][k]["detector"] = r.ranking[k].error->to_json();
  nlohmann::json front = nlohmann::json::array();
  for (const int i : r.pareto_noise) front.push_back(front_entry(r.all[i]));
  j["pareto_noise"] = front;
  nlohmann::json winners = nlohmann::json::array();
  for (std::size_t k = 0; k < r.winners.size(); ++k) {
    const CandidateSummary& c = r.all[r.winners[k]];
    nlohmann::json w = front_entry(c);
    w["magnitude"] = o.magnitudes[k];
    w["worst_total_error"] = finite(c.noise[k + 1].worst_total_error);
    w["worst_total_beams"] = {c.noise[k + 1].worst_beam_i, c.noise[k + 1].worst_beam_j};
    w["worst_sigma_v2"] = finite(c.noise[k + 1].worst_sigma_v2);
    w.erase("total_error_at_magnitudes");
    winners.push_back(w);
  }
  j["detector"] = {{"detector", o.detector->to_json()},
                   {"frames", o.detector->frames_per_observation()},
                   {"ranked_by", o.rank_by_total_error ? "worst_total_error" : "worst_delta_v2"},
                   {"magnitudes", o.magnitudes},
                   {"winners", winners}};
}

std::string noise_report(const RankResult& r) {
  const RankOptions& o = r.options;
  if (!o.detector) return "";
  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line, "detector: %s band, R = %g, read noise %g e-; ranked by %s\n",
                band_zero_point(o.detector->band).name, o.detector->resolution, o.detector->read_noise_e,
                o.rank_by_total_error ? ("worst total error at magnitude " + std::to_string(o.detector->magnitude).substr(0, 5)).c_str()
                                      : "worst delta V2");
  s << line;
  if (r.winners.empty()) return s.str();
  s << "  magnitude  winner: length  worst total  worst sigma(V2)  worst dV2   verified  positions\n";
  for (std::size_t k = 0; k < r.winners.size(); ++k) {
    const CandidateSummary& c = r.all[r.winners[k]];
    std::string positions;
    for (const double p : c.layout.positions_in_beam_diameters())
      positions += (positions.empty() ? "" : ",") + number_text(p);
    std::snprintf(line, sizeof line, "  %9g  %14g  %.4e   %.4e       %.4e  %-8s  %s\n", o.magnitudes[k],
                  c.layout.length_in_beam_diameters(), c.noise[k + 1].worst_total_error, c.noise[k + 1].worst_sigma_v2,
                  c.worst_delta_v2, c.verified ? "yes" : "no", positions.c_str());
    s << line;
  }
  return s.str();
}

}  // namespace pupilxt::rank
