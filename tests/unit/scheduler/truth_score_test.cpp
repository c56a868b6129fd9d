// The pairing and scoring of published assessments against the truth, on hand-made samples.
#include "iwm/scheduler/truth_score.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace iwm::truth_score {
namespace {

TEST(TruthSeries, InterpolatesWhileDryingAndHoldsAcrossAnIrrigation) {
  TruthSeries s;
  s.add({0.0, 80.0, 0.25});
  s.add({600.0, 79.0, 0.249});
  s.add({900.0, 100.0, 0.27});  // an irrigation between 600 and 900
  EXPECT_FALSE(s.at(-1.0).has_value());
  EXPECT_NEAR(s.at(300.0)->aw_pct, 79.5, 1e-9);
  EXPECT_NEAR(s.at(800.0)->aw_pct, 79.0, 1e-9);  // before the water reached the pot
  EXPECT_NEAR(s.at(1000.0)->aw_pct, 100.0, 1e-9);
  EXPECT_FALSE(s.at(900.0 + 1801.0).has_value());  // too long after the last sample
  s.add({500.0, 10.0, 0.1});  // out of order: ignored
  EXPECT_NEAR(s.at(300.0)->aw_pct, 79.5, 1e-9);
}

Published make(const std::string& id, double t, double aw, double sigma, double conf,
               std::map<std::string, ModalityValue> m = {}) {
  Published p;
  p.container_id = id;
  p.texture = "medium";
  p.t_s = t;
  p.aw_pct = aw;
  p.sigma_pct = sigma;
  p.confidence = conf;
  p.band = band_of(aw);
  p.modalities = std::move(m);
  return p;
}

TEST(Score, CountsErrorsBandsAndConfidentMistakes) {
  std::map<std::string, TruthSeries> truths;
  truths["a"].add({0.0, 60.0, 0.2});
  truths["a"].add({10000.0, 50.0, 0.19});
  truths["b"].add({0.0, 30.0, 0.1});
  std::vector<Published> pub{
      make("a", 5000.0, 58.0, 3.0, 0.9, {{"probe", {true, 56.0, 2.0}}, {"feel", {true, 70.0, 8.0}}}),
      make("b", 100.0, 52.0, 5.0, 0.8, {{"probe", {true, 31.0, 2.0}}, {"feel", {false, 0.0, 0.0}}}),
      make("a", 9000.0, 52.0, 3.0, 0.5),
      make("zz", 100.0, 50.0, 3.0, 0.9),  // no truth: not paired
  };
  const auto pairs = pair_all(pub, truths);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0].a.container_id, "b");  // in time order
  EXPECT_EQ(pairs[2].visit_number, 2);      // the second of container a
  const Score s = score(pairs, static_cast<int>(pub.size()));
  EXPECT_EQ(s.published, 4);
  EXPECT_EQ(s.paired, 3);
  // errors: b +22 (truth 30), a -3 (truth 55), a +1 (truth 51)
  EXPECT_NEAR(s.fused.rmse_pct, std::sqrt((22.0 * 22.0 + 9.0 + 1.0) / 3.0), 1e-9);
  EXPECT_NEAR(s.max_abs_error_pct, 22.0, 1e-9);
  EXPECT_EQ(s.wrong_band_confident, 1);  // b: 50-75 at 0.8 while the truth is 25-50
  EXPECT_NEAR(s.band_right, 2.0 / 3.0, 1e-9);
  EXPECT_NEAR(s.fused.within_2sigma, 2.0 / 3.0, 1e-9);
  EXPECT_EQ(s.modality.at("probe").n, 2);
  EXPECT_EQ(s.modality.at("feel").n, 1);  // the invalid one is left out
  EXPECT_EQ(s.best_single, "probe");
  ASSERT_EQ(s.rmse_by_visit_number.size(), 2u);
  EXPECT_EQ(s.fused_from_third.n, 0);
}

}  // namespace
}  // namespace iwm::truth_score
