#include <gtest/gtest.h>

#include <cmath>

#include "iwm/arm/impedance.hpp"

namespace iwm::arm {
namespace {

TEST(ImplicitSecondOrder, ReachesStaticGainAndStaysStableWhenStiff) {
  // 1e7 N/m with 1 kg at 1 kHz: explicit Euler would blow up; backward Euler must not.
  ImplicitSecondOrder s(1.0, 10.0, 1e7, 1e-3);
  for (int i = 0; i < 20000; ++i) s.step(5.0);
  EXPECT_NEAR(s.y(), 5.0 / 1e7, 1e-10);
  EXPECT_TRUE(std::isfinite(s.y_dot()));
}

TEST(ImpedanceFilter, SteadyStateIsForceErrorOverStiffness) {
  ImpedanceFilter::Gains g;
  g.mass = {5, 5, 5};
  g.damping = {2500, 2500, 2500};
  g.stiffness = {50000, 20000, 12500};
  ImpedanceFilter f(g, 1e-3);
  const Eigen::Vector3d E(1.0, -2.0, 10.0);
  for (int i = 0; i < 20000; ++i) f.step(E);
  EXPECT_NEAR(f.delta().x(), 1.0 / 50000, 1e-9);
  EXPECT_NEAR(f.delta().y(), -2.0 / 20000, 1e-9);
  EXPECT_NEAR(f.delta().z(), 10.0 / 12500, 1e-9);
}

TEST(ImpedanceFilter, ZeroErrorRelaxesToReference) {
  ImpedanceFilter f(ImpedanceFilter::Gains{}, 1e-3);
  f.reset(Eigen::Vector3d(0.01, 0.01, 0.01));
  for (int i = 0; i < 20000; ++i) f.step(Eigen::Vector3d::Zero());
  EXPECT_LT(f.delta().norm(), 1e-6);
}

TEST(ComplianceAdaptation, StartsAtZeroAndGrowsWhenForceIsShort) {
  ComplianceAdaptation::Gains g;
  ComplianceAdaptation a(g, 1e-3);
  a.reset();
  EXPECT_EQ(a.kappa(), 0.0);
  // F below F_r: e = (F - F_r)/F_r < 0 -> kappa grows (move deeper).
  for (int i = 0; i < 100; ++i) {
    a.propose(-1.0, 0.0);
    a.commit();
  }
  EXPECT_GT(a.kappa(), 0.0);
  const double k1 = a.kappa();
  // Too much force: kappa shrinks, never below zero.
  for (int i = 0; i < 5000; ++i) {
    a.propose(1.0, 0.0);
    a.commit();
  }
  EXPECT_LT(a.kappa(), k1);
  EXPECT_GE(a.kappa(), 0.0);
}

TEST(ComplianceAdaptation, RateIsNormalisedByTheLoopCompliance) {
  // Same relative error, kappa ten times larger -> about ten times the rate (log-compliance).
  ComplianceAdaptation::Gains g;
  ComplianceAdaptation a(g, 1e-3), b(g, 1e-3);
  a.reset(1e-4);
  b.reset(1e-3);
  for (int i = 0; i < 50; ++i) {
    a.propose(-0.1, 0.0);
    a.commit();
    b.propose(-0.1, 0.0);
    b.commit();
  }
  const double ra = a.kappa() - 1e-4, rb = b.kappa() - 1e-3;
  const double sa = 1e-4 + 1.0 / g.impedance_stiffness, sb = 1e-3 + 1.0 / g.impedance_stiffness;
  EXPECT_NEAR(rb / ra, sb / sa, 0.05 * sb / sa);
}

TEST(ComplianceAdaptation, HoldAndSetDoNotWindUp) {
  ComplianceAdaptation a(ComplianceAdaptation::Gains{}, 1e-3);
  a.reset(0.002);
  for (int i = 0; i < 1000; ++i) {
    a.propose(-1.0, 0.0);
    a.hold();
  }
  EXPECT_DOUBLE_EQ(a.kappa(), 0.002);
  a.set(-1.0);
  EXPECT_EQ(a.kappa(), 0.0);
}

TEST(LowPass, ConvergesAndDifferentiates) {
  LowPass f(50.0, 1e-3);
  for (int i = 0; i < 1000; ++i) f.step(2.0);
  EXPECT_NEAR(f.value(), 2.0, 1e-9);
  for (int i = 0; i < 2000; ++i) f.step(2.0 + 3.0 * i * 1e-3);
  EXPECT_NEAR(f.derivative(), 3.0, 1e-3);
}

}  // namespace
}  // namespace iwm::arm
