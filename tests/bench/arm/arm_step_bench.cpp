// Cost of one 1 kHz controller step (the Sampler in contact: filters, adaptation, impedance,
// guard, detector, trace) and of the simulated backend step, on this machine.
#include <benchmark/benchmark.h>

#include "iwm/arm/impedance.hpp"
#include "iwm/arm/sampler.hpp"
#include "iwm/arm/sim_backend.hpp"

namespace {

using namespace iwm::arm;

// Drives a sampling on 2,000 N/m soil into the hold, then times Sampler::step alone.
void BM_SamplerStepInContact(benchmark::State& state) {
  SamplerConfig cfg;
  SoilSpec soil;
  soil.stiffness_n_per_m = 2000.0;
  soil.surface_z = 0.15;
  SimArm sim(SimArmParams{}, soil);
  const Eigen::Vector3d home(0.0, 0.43, 0.35);
  sim.reset_to(home);
  SampleRequest req;
  req.request_id = "bench";
  req.target = {0.0, 0.48, 0.15};
  req.hold_s = 60.0;
  Sampler s(cfg);
  s.set_home(home);
  s.hold_at(home);
  std::string why;
  if (!s.start(req, sim.measure(), &why)) state.SkipWithError(why.c_str());
  ArmMeasurement m = sim.measure();
  for (int i = 0; i < 20000 && s.phase() != Phase::Hold; ++i) m = sim.exchange(s.step(m), cfg.dt);
  if (s.phase() != Phase::Hold) state.SkipWithError("did not reach the hold");
  for (auto _ : state) {
    m.force_seq++;  // a fresh estimate each step, so the watchdog stays quiet
    benchmark::DoNotOptimize(s.step(m));
  }
}
// A fixed count keeps every timed step inside the 60 s hold (the trace grows by one point each).
BENCHMARK(BM_SamplerStepInContact)->Iterations(50000)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_AdaptationAndImpedance(benchmark::State& state) {
  ImpedanceFilter f(ImpedanceFilter::Gains{}, 1e-3);
  ComplianceAdaptation a(ComplianceAdaptation::Gains{}, 1e-3);
  a.reset(1e-3);
  double e = -0.01;
  for (auto _ : state) {
    a.propose(e, 0.0);
    a.commit();
    benchmark::DoNotOptimize(f.step(Eigen::Vector3d(0.0, 0.0, -e * 10.0)));
    e = -e;
  }
}
BENCHMARK(BM_AdaptationAndImpedance);

void BM_SimArmExchange(benchmark::State& state) {
  SoilSpec soil;
  soil.surface_z = 0.15;
  SimArm sim(SimArmParams{}, soil);
  sim.reset_to({0.0, 0.48, 0.145});
  for (auto _ : state) benchmark::DoNotOptimize(sim.exchange({0.0, 0.48, 0.145}, 1e-3));
}
BENCHMARK(BM_SimArmExchange);

}  // namespace

BENCHMARK_MAIN();
