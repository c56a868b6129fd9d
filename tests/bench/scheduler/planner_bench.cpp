// Planning time of the greenhouse planner: N containers over a 7-day horizon, against the
// cost of forecasting each container once (the floor of any planner that looks at them all).
//   build/tests/bench/scheduler/iwm_bench_planner --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <random>

#include "iwm/scheduler/planner.hpp"

namespace {

using namespace iwm;

struct Setup {
  std::vector<scheduler::WaterBalance> beliefs;
  std::vector<const scheduler::WaterBalance*> ptr;
  std::vector<double> last;
  explicit Setup(int n) {
    const auto gh = common::make_greenhouse(n, 11);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    for (const auto& c : gh.containers) {
      beliefs.emplace_back(c, scheduler::WaterBalanceParams{},
                           scheduler::WaterState{frac(rng) * c.raw_mm(), 4.0, 0.0});
    }
    for (const auto& b : beliefs) {
      ptr.push_back(&b);
      last.push_back(-1.0);
    }
  }
};

void BM_Plan7Days(benchmark::State& state) {
  Setup s(static_cast<int>(state.range(0)));
  scheduler::Planner planner(scheduler::PlannerParams{}, scheduler::WaterBalanceParams{});
  std::size_t planned = 0;
  for (auto _ : state) {
    auto plan = planner.plan(s.ptr, s.last, 0.0, 7 * 86400.0, [](const std::string&) { return 600.0; });
    planned = plan.size();
    benchmark::DoNotOptimize(plan);
  }
  state.counters["visits_planned"] = static_cast<double>(planned);
}
BENCHMARK(BM_Plan7Days)->Arg(24)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// Baseline: one forecast per container.
void BM_ForecastEachOnce(benchmark::State& state) {
  Setup s(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    double acc = 0;
    for (const auto* b : s.ptr) acc += b->time_reaching_raw_s(1.5);
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_ForecastEachOnce)->Arg(24)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
