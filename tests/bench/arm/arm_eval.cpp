// Evaluation harness of the arm (issue 4): the paper's experiment (moist 5x, dry 5x, rigid
// collision 3x with different seeds and surface-estimate errors), the stiffness sweep
// 200-200,000 N/m with one gain set against a non-adaptive impedance controller, and the period
// jitter of the service's 1 kHz loop. Prints Markdown tables; writes CSV traces and PNG plots
// like the paper's Figs. 5-6 into the output directory.
//
//   iwm_arm_eval [OUT_DIR] [--no-jitter]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "arm_node.hpp"
#include "iwm/arm/params.hpp"
#include "iwm/arm/simulate.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/plot.hpp"

namespace {

using namespace iwm::arm;

struct Run {
  std::string name;
  Scenario scenario;
  SimOutcome out;
};

void write_csv(const std::string& path, const SampleResult& r) {
  std::ofstream f(path);
  f << "t_s,force_n,force_ref_n,x_c_m,x_r_m,kappa_m_per_n\n";
  for (std::size_t i = 0; i < r.trace.size(); i += 10) {
    const auto& p = r.trace[i];
    f << p.t << ',' << p.force_n << ',' << p.force_ref_n << ',' << p.x_c << ',' << p.x_r << ','
      << p.kappa << '\n';
  }
}

std::string num(double v, const char* fmt = "%.3g") {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

void print_row(const Run& r) {
  const auto& x = r.out.result;
  const double kerr = r.out.true_compliance_m_per_n > 0
                          ? 100.0 * (x.soil_compliance_m_per_n - r.out.true_compliance_m_per_n) /
                                r.out.true_compliance_m_per_n
                          : NAN;
  std::printf(
      "| %s | %u | %+.3f | %s | %.3f | %.3f | %.3f | %s | %.2f | %.4f | %.2f | %.3g | %.3g | "
      "%s | %.3g | %+.4f |\n",
      r.name.c_str(), r.scenario.seed, r.scenario.surface_error_m, x.status.c_str(),
      x.final_force_n, x.peak_force_n, r.out.true_peak_force_n,
      x.settling_time_s < 0 ? "-" : num(x.settling_time_s).c_str(), x.overshoot_pct,
      x.steady_state_error_n, 1000.0 * x.insertion_depth_m, x.soil_compliance_m_per_n,
      r.out.true_compliance_m_per_n, num(kerr, "%+.1f").c_str(), x.kappa_total_m_per_n,
      x.surface_offset_m);
}

const cv::Scalar kColors[] = {
    {200, 60, 20}, {30, 140, 30}, {20, 20, 200}, {160, 40, 160}, {20, 150, 200}};

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir = ".";
  bool jitter = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-jitter")
      jitter = false;
    else
      out_dir = a;
  }
  iwm::common::init_logging("arm_eval", "warn");
  const ArmConfig cfg = default_arm_config();

  // 1. The paper's experiment.
  std::vector<Run> runs;
  const double errors5[] = {0.0, 0.01, -0.01, 0.02, -0.02};
  const double errors3[] = {0.0, 0.01, -0.01};
  for (const char* name : {"moist", "dry", "rock"}) {
    const int n = std::string(name) == "rock" ? 3 : 5;
    for (int i = 0; i < n; ++i) {
      Run r;
      r.name = name;
      r.scenario = scenario_preset(name);
      r.scenario.seed = static_cast<unsigned>(i + 1);
      r.scenario.surface_error_m = n == 5 ? errors5[i] : errors3[i];
      r.out = run_scenario(r.scenario, cfg.sampler, cfg.sim);
      write_csv(out_dir + "/arm-trace-" + name + "-" + std::to_string(i + 1) + ".csv",
                r.out.result);
      runs.push_back(std::move(r));
    }
  }
  std::printf("## Paper experiment (F_r = 10 N, same gains)\n\n");
  std::printf(
      "| scenario | seed | surface error m | status | final N | peak N | true peak N | "
      "settling s | overshoot %% | ss error N | depth mm | compliance m/N | true m/N | "
      "err %% | paper kappa m/N | surface offset m |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : runs) print_row(r);

  std::vector<iwm::plot::Panel> force_panels, kappa_panels;
  for (const char* name : {"moist", "dry", "rock"}) {
    iwm::plot::Panel pf{std::string("force: ") + name, "t [s]", "F [N]", {}};
    iwm::plot::Panel pk{std::string("compliance kappa: ") + name, "t [s]", "kappa [m/N]", {}};
    int c = 0;
    for (const auto& r : runs) {
      if (r.name != name) continue;
      iwm::plot::Series sf, sk;
      sf.color = sk.color = kColors[c++ % 5];
      for (std::size_t i = 0; i < r.out.result.trace.size(); i += 5) {
        const auto& p = r.out.result.trace[i];
        sf.x.push_back(p.t);
        sf.y.push_back(p.force_n);
        sk.x.push_back(p.t);
        sk.y.push_back(p.kappa);
      }
      pf.series.push_back(sf);
      pk.series.push_back(sk);
    }
    iwm::plot::Series ref;
    ref.x = {0.0, pf.series.empty() ? 1.0 : pf.series.front().x.back()};
    ref.y = {10.0, 10.0};
    ref.color = cv::Scalar(0, 0, 0);
    ref.thickness = 1;
    pf.series.push_back(ref);
    force_panels.push_back(pf);
    kappa_panels.push_back(pk);
  }
  iwm::plot::write_png(out_dir + "/arm-force.png", force_panels);
  iwm::plot::write_png(out_dir + "/arm-compliance.png", kappa_panels);

  // 2. Stiffness sweep: adaptive vs non-adaptive (x_r = x_e + F_r / 2,000 N/m).
  std::printf("\n## Stiffness sweep, exact surface estimate, seed 1\n\n");
  std::printf(
      "| k N/m | adaptive status | final N | ss error %% F_r | settling s | overshoot %% "
      "| true peak N | compliance err %% | baseline status | baseline final N | "
      "baseline ss error %% F_r | baseline true peak N |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  SamplerConfig base = cfg.sampler;
  base.adaptive = false;
  base.nominal_stiffness_n_per_m = 2000.0;
  base.descend_timeout_s = 10.0;
  iwm::plot::Panel sweep{
      "sweep: steady-state error vs stiffness", "log10 k [N/m]", "|F - F_r| / F_r [%]", {}};
  iwm::plot::Series sa, sb;
  sa.color = kColors[0];
  sb.color = kColors[2];
  for (double k :
       {200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0, 20000.0, 50000.0, 100000.0, 200000.0}) {
    Scenario s;
    s.soil_stiffness_n_per_m = k;
    const SimOutcome a = run_scenario(s, cfg.sampler, cfg.sim);
    const SimOutcome b = run_scenario(s, base, cfg.sim);
    const double kerr = 100.0 * (a.result.soil_compliance_m_per_n - a.true_compliance_m_per_n) /
                        a.true_compliance_m_per_n;
    std::printf(
        "| %.0f | %s | %.3f | %.2f | %s | %.2f | %.3f | %+.1f | %s | %.3f | %.1f | %.3f |\n", k,
        a.result.status.c_str(), a.result.final_force_n,
        100.0 * a.result.steady_state_error_n / s.force_n,
        a.result.settling_time_s < 0 ? "-" : num(a.result.settling_time_s).c_str(),
        a.result.overshoot_pct, a.true_peak_force_n, kerr, b.result.status.c_str(),
        b.result.final_force_n, 100.0 * std::abs(b.result.final_force_n - s.force_n) / s.force_n,
        b.true_peak_force_n);
    sa.x.push_back(std::log10(k));
    sa.y.push_back(100.0 * a.result.steady_state_error_n / s.force_n);
    sb.x.push_back(std::log10(k));
    sb.y.push_back(100.0 * std::abs(b.result.final_force_n - s.force_n) / s.force_n);
  }
  sweep.series = {sa, sb};
  iwm::plot::write_png(out_dir + "/arm-sweep.png", {sweep}, 640, 400);

  // 3. Period jitter of the service loop (idle at the observation pose, DDS up, domain 168):
  // SCHED_OTHER and the configured SCHED_FIFO priority in the same run, 9 s each.
  if (jitter) {
    const iwm::common::Workstation ws;
    std::printf("\n## Service loop period (1 kHz target), 9 s per policy, same run\n\n");
    std::printf("| policy | ticks | p50 us | p99 us | max us | overruns |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (int prio : {0, cfg.service.realtime_priority > 0 ? cfg.service.realtime_priority : 40}) {
      ArmConfig c = cfg;
      c.service.realtime_priority = prio;
      ArmNode node(c, ws, {168, "iwm_arm_eval", ""});
      node.start();
      std::this_thread::sleep_for(std::chrono::seconds(9));
      node.stop();
      const LoopStats s = node.loop_stats();
      std::printf("| %s | %ld | %.1f | %.1f | %.1f | %ld |\n",
                  prio > 0 ? ("SCHED_FIFO " + std::to_string(prio)).c_str() : "SCHED_OTHER",
                  s.ticks, s.p50_us, s.p99_us, s.max_us, s.overruns);
    }
  }
  return 0;
}
