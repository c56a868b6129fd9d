#pragma once
// Scores published assessments against the simulated world's truth: every
// SoilAssessment paired with the container's available water at that moment. Pure (no DDS):
// iwm_graph_eval feeds it from DDS, simulate-season from its visits, the unit tests from
// hand-made samples.

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace iwm::truth_score {

/// The world's truth of one container at one sim time (SimTruth).
struct TruthSample {
  double t_s = 0.0;     ///< sim time, s
  double aw_pct = 0.0;  ///< available water, % of TAW
  double vwc = 0.0;     ///< m3/m3
  double kc = 0.0;      ///< the world's crop coefficient (0: not published)
  double leaf_area_m2 = 0.0;  ///< the plant's leaf area (0: plants do not grow)
};

/// The truth of one container over time, in arrival order (sim time non-decreasing).
class TruthSeries {
 public:
  void add(const TruthSample& s);
  /// The truth at time t: linear between the samples around t while the container only dried
  /// between them; the sample at or before t when water was added in between (an irrigation
  /// right after the assessment belongs to the next visit). nullopt when t is before the first
  /// sample, or more than `max_hold_s` after the last.
  std::optional<TruthSample> at(double t_s, double max_hold_s = 1800.0) const;
  const std::vector<TruthSample>& samples() const { return samples_; }

 private:
  std::vector<TruthSample> samples_;
};

struct ModalityValue {
  bool valid = false;
  double aw_pct = 0.0;
  double sigma_pct = 0.0;
};

/// One published SoilAssessment.
struct Published {
  std::string container_id;
  std::string texture;
  std::string visit_id;
  double t_s = 0.0;  ///< header stamp, sim time
  double aw_pct = 0.0;
  double sigma_pct = 0.0;
  double confidence = 0.0;
  std::string band;
  std::map<std::string, ModalityValue> modalities;  ///< probe, feel, appearance, prior
};

struct Pair {
  Published a;
  TruthSample truth;
  int visit_number = 0;  ///< 1 for the container's first assessment seen, 2 for the next...
};

/// "0-25", "25-50", "50-75", "75-100" (the same edges as the assessment).
std::string band_of(double aw_pct);

struct ModalityScore {
  int n = 0;
  double rmse_pct = 0.0;
  double bias_pct = 0.0;
  double within_2sigma = 0.0;  ///< share of visits with |error| <= 2 sigma
};

struct Score {
  int published = 0;  ///< assessments seen
  int paired = 0;     ///< with a truth at their time
  ModalityScore fused;
  std::map<std::string, ModalityScore> modality;
  double band_right = 0.0;      ///< share of paired visits whose band is the truth's
  double max_abs_error_pct = 0.0;
  int wrong_band_confident = 0;  ///< band wrong at confidence >= 0.7
  std::string best_single;       ///< the measured modality (probe, feel, appearance) of lowest RMSE
  double best_single_rmse_pct = 0.0;
  ModalityScore fused_from_third;  ///< fused, visits 3.. of each container
  std::map<std::string, ModalityScore> by_texture;
  std::vector<double> rmse_by_visit_number;  ///< index 0: first visits
};

Score score(const std::vector<Pair>& pairs, int published);

/// The score as JSON: published, paired, fused {n, rmse_pct, bias_pct, within_2sigma},
/// modalities, by_texture, band_right, within_2sigma, wrong_band_confident, max_abs_error_pct,
/// best_single, best_single_rmse_pct, fused_below_best_single, fused_from_third_visit,
/// rmse_by_visit_number (the keys of docs/graph-eval.md).
nlohmann::json to_json(const Score& s);

/// Pairs assessments with the truths (one TruthSeries per container id); assessments without
/// a truth at their time are left out. Visit numbers count per container in time order.
std::vector<Pair> pair_all(const std::vector<Published>& published,
                           const std::map<std::string, TruthSeries>& truths);

}  // namespace iwm::truth_score
