#include "iwm/scheduler/truth_score.hpp"

#include <algorithm>
#include <cmath>

namespace iwm::truth_score {

void TruthSeries::add(const TruthSample& s) {
  if (!samples_.empty() && s.t_s < samples_.back().t_s) return;  // out of order: ignore
  if (!samples_.empty() && s.t_s == samples_.back().t_s) {
    samples_.back() = s;  // republished at the same time (a change): the newer value counts
    return;
  }
  samples_.push_back(s);
}

std::optional<TruthSample> TruthSeries::at(double t, double max_hold_s) const {
  if (samples_.empty() || t < samples_.front().t_s) return std::nullopt;
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                             [](double x, const TruthSample& s) { return x < s.t_s; });
  const TruthSample& before = *(it - 1);
  if (it == samples_.end()) {
    if (t - before.t_s > max_hold_s) return std::nullopt;
    return before;
  }
  const TruthSample& after = *it;
  // Water added between the two samples (an irrigation): the state before it is the truth.
  if (after.aw_pct > before.aw_pct + 0.05 || after.t_s <= before.t_s) return before;
  const double w = (t - before.t_s) / (after.t_s - before.t_s);
  return TruthSample{t, before.aw_pct + w * (after.aw_pct - before.aw_pct),
                     before.vwc + w * (after.vwc - before.vwc), before.kc + w * (after.kc - before.kc),
                     before.leaf_area_m2 + w * (after.leaf_area_m2 - before.leaf_area_m2)};
}

std::string band_of(double aw) {
  if (aw < 25.0) return "0-25";
  if (aw < 50.0) return "25-50";
  if (aw < 75.0) return "50-75";
  return "75-100";
}

namespace {

struct Acc {
  int n = 0;
  double se = 0.0, sum = 0.0;
  int in2 = 0;
  void add(double err, double sigma) {
    ++n;
    se += err * err;
    sum += err;
    in2 += std::abs(err) <= 2.0 * sigma ? 1 : 0;
  }
  ModalityScore done() const {
    ModalityScore s;
    s.n = n;
    if (n > 0) {
      s.rmse_pct = std::sqrt(se / n);
      s.bias_pct = sum / n;
      s.within_2sigma = static_cast<double>(in2) / n;
    }
    return s;
  }
};

}  // namespace

Score score(const std::vector<Pair>& pairs, int published) {
  Score s;
  s.published = published;
  s.paired = static_cast<int>(pairs.size());
  Acc fused, third;
  std::map<std::string, Acc> mod, tex;
  std::vector<Acc> by_visit;
  int band_right = 0;
  for (const auto& p : pairs) {
    const double err = p.a.aw_pct - p.truth.aw_pct;
    fused.add(err, p.a.sigma_pct);
    tex[p.a.texture].add(err, p.a.sigma_pct);
    if (p.visit_number >= 3) third.add(err, p.a.sigma_pct);
    if (p.visit_number >= 1) {
      if (by_visit.size() < static_cast<std::size_t>(p.visit_number)) by_visit.resize(p.visit_number);
      by_visit[static_cast<std::size_t>(p.visit_number - 1)].add(err, p.a.sigma_pct);
    }
    s.max_abs_error_pct = std::max(s.max_abs_error_pct, std::abs(err));
    const bool right = p.a.band == band_of(p.truth.aw_pct);
    band_right += right ? 1 : 0;
    if (!right && p.a.confidence >= 0.7) ++s.wrong_band_confident;
    for (const auto& [name, m] : p.a.modalities) {
      // A modality's own estimate is clipped to 0..100 like the truth.
      if (m.valid) mod[name].add(m.aw_pct - p.truth.aw_pct, m.sigma_pct);
    }
  }
  s.fused = fused.done();
  s.fused_from_third = third.done();
  for (const auto& [name, a] : mod) s.modality[name] = a.done();
  for (const auto& [name, a] : tex) s.by_texture[name] = a.done();
  for (const auto& a : by_visit) s.rmse_by_visit_number.push_back(a.done().rmse_pct);
  s.band_right = pairs.empty() ? 0.0 : static_cast<double>(band_right) / pairs.size();
  for (const char* m : {"probe", "feel", "appearance"}) {
    auto it = s.modality.find(m);
    if (it == s.modality.end() || it->second.n == 0) continue;
    if (s.best_single.empty() || it->second.rmse_pct < s.best_single_rmse_pct) {
      s.best_single = m;
      s.best_single_rmse_pct = it->second.rmse_pct;
    }
  }
  return s;
}

std::vector<Pair> pair_all(const std::vector<Published>& published,
                           const std::map<std::string, TruthSeries>& truths) {
  std::vector<const Published*> order;
  for (const auto& p : published) order.push_back(&p);
  std::stable_sort(order.begin(), order.end(),
                   [](const Published* a, const Published* b) { return a->t_s < b->t_s; });
  std::map<std::string, int> visits;
  std::vector<Pair> out;
  for (const Published* p : order) {
    auto it = truths.find(p->container_id);
    if (it == truths.end()) continue;
    const auto truth = it->second.at(p->t_s);
    if (!truth) continue;
    out.push_back(Pair{*p, *truth, ++visits[p->container_id]});
  }
  return out;
}

namespace {
nlohmann::json to_json(const ModalityScore& m) {
  return {{"n", m.n}, {"rmse_pct", m.rmse_pct}, {"bias_pct", m.bias_pct},
          {"within_2sigma", m.within_2sigma}};
}
}  // namespace

nlohmann::json to_json(const Score& s) {
  nlohmann::json mods = nlohmann::json::object();
  for (const auto& [k, v] : s.modality) mods[k] = to_json(v);
  nlohmann::json tex = nlohmann::json::object();
  for (const auto& [k, v] : s.by_texture) tex[k] = to_json(v);
  return {{"published", s.published},
          {"paired", s.paired},
          {"fused", to_json(s.fused)},
          {"modalities", mods},
          {"by_texture", tex},
          {"band_right", s.band_right},
          {"within_2sigma", s.fused.within_2sigma},
          {"wrong_band_confident", s.wrong_band_confident},
          {"max_abs_error_pct", s.max_abs_error_pct},
          {"best_single", s.best_single},
          {"best_single_rmse_pct", s.best_single_rmse_pct},
          {"fused_below_best_single", s.fused.n > 0 && !s.best_single.empty() &&
                                          s.fused.rmse_pct < s.best_single_rmse_pct},
          {"fused_from_third_visit", to_json(s.fused_from_third)},
          {"rmse_by_visit_number", s.rmse_by_visit_number}};
}

}  // namespace iwm::truth_score
