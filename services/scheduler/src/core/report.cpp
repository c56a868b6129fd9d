#include "iwm/scheduler/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "iwm/common/plot.hpp"

namespace iwm::scheduler {

namespace {
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), f, v);
  return b;
}
std::string day(double s) { return s < 0 ? "-" : fmt("%.2f", s / 86400.0); }

/// The truth of a container at time t: the latest sample at or before t (within 30 min).
const TruthPoint* truth_at(const std::vector<TruthPoint>& truth, const std::string& id, double t) {
  const TruthPoint* best = nullptr;
  for (const auto& p : truth) {
    if (p.container_id != id || p.time_s > t + 1e-6 || t - p.time_s > 1800.0) continue;
    if (best == nullptr || p.time_s >= best->time_s) best = &p;
  }
  return best;
}
}  // namespace

std::vector<TruthPoint> read_truth_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the truth file");
  std::vector<TruthPoint> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#' || (n == 1 && line.rfind("container_id", 0) == 0)) continue;
    std::stringstream ss(line);
    std::string id, t, aw;
    TruthPoint p;
    try {
      if (!std::getline(ss, id, ',') || !std::getline(ss, t, ',') || !std::getline(ss, aw, ',')) {
        throw std::invalid_argument("fields");
      }
      p = {id, std::stod(t), std::stod(aw)};
    } catch (const std::exception&) {
      throw std::runtime_error(path + ":" + std::to_string(n) +
                               ": expected container_id,time_s,available_water_pct");
    }
    if (!std::isfinite(p.time_s) || !std::isfinite(p.available_water_pct)) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": values must be finite");
    }
    out.push_back(p);
  }
  return out;
}

std::string status_table(const Scheduler& s) {
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof(line), "%-12s %-6s %-18s %-11s %8s %8s %7s %7s %6s %9s %8s\n", "container",
                "slot", "texture", "location", "D_r mm", "sigma", "RAW mm", "AW %", "visits",
                "last day", "next day");
  os << line;
  for (const auto& c : s.greenhouse().containers) {
    const auto& b = s.belief(c.id);
    const auto& r = s.row(c.id);
    std::snprintf(line, sizeof(line), "%-12s %-6s %-18s %-11s %8.2f %8.2f %7.2f %7.1f %6d %9s %8s\n",
                  c.id.c_str(), c.slot.c_str(), common::texture_name(c.texture), r.location.c_str(),
                  b.state().depletion_mm, b.sigma_mm(), c.raw_mm(), b.available_water_pct(),
                  r.visits, day(r.last_visit_s).c_str(),
                  day(b.time_reaching_raw_s(s.params().planner.k_sigma)).c_str());
    os << line;
  }
  return os.str();
}

std::string history_table(const Store& store, const std::string& container_id) {
  std::ostringstream os;
  os << "visits of " << container_id << ":\n";
  for (const auto& v : store.visits(container_id)) {
    os << "  " << v.id << "  day " << day(v.started_s) << " -> " << day(v.ended_s) << "  "
       << v.status << (v.reason.empty() ? "" : " (" + v.reason + ")") << "\n";
  }
  os << "assessments:\n";
  for (const auto& a : store.assessments(container_id)) {
    os << "  day " << day(a.time_s) << "  AW " << fmt("%.1f", a.available_water_pct) << " %  band "
       << a.band << "  confidence " << fmt("%.2f", a.confidence) << "  (" << a.visit_id << ")\n";
  }
  os << "irrigations:\n";
  for (const auto& i : store.irrigations(container_id)) {
    os << "  day " << day(i.time_s) << "  " << fmt("%.3f", i.volume_l) << " l  " << i.status
       << "  " << i.command_id << "\n";
  }
  return os.str();
}

std::string plan_table(const Scheduler& s, double now_s, double horizon_s) {
  std::ostringstream os;
  os << "plan from day " << day(now_s) << " for " << fmt("%.1f", horizon_s / 86400.0) << " days:\n";
  for (const auto& v : s.plan(now_s, horizon_s)) {
    os << "  day " << day(v.start_s) << "  " << v.container_id << "  (due day " << day(v.due_s)
       << ": " << v.reason << ")\n";
  }
  // Capacity over the next three days, one visit at a time (as the node checks it).
  const auto risk = s.at_risk(now_s, s.visit_period_s());
  if (risk.empty()) {
    os << "capacity: every container is reached before its belief reaches RAW (one visit per "
       << fmt("%.0f", s.visit_period_s()) << " s)\n";
  } else {
    os << "capacity short: " << risk.size() << " container(s) at risk (one visit per "
       << fmt("%.0f", s.visit_period_s()) << " s):\n";
    for (const auto& a : risk) {
      os << "  " << a.container_id << "  reaches RAW day " << day(a.reaches_raw_s)
         << ", earliest visit day " << day(a.earliest_visit_s) << "\n";
    }
  }
  return os.str();
}

bool write_water_plot(const Scheduler& s, const Store& store, const std::string& path,
                      const std::vector<TruthPoint>& truth) {
  std::vector<plot::Panel> panels;
  for (const auto& c : s.greenhouse().containers) {
    const auto log = store.water_samples(c.id);
    if (log.size() < 2) continue;
    plot::Panel p{c.id + " (" + common::texture_name(c.texture) + ")", "day",
                  "depletion D_r [mm]", {}};
    plot::Series d, hi;
    d.color = {180, 90, 20};  // BGR: blue
    hi.color = {230, 190, 150};
    hi.dashed = true;
    hi.thickness = 1;
    d.label = "belief";
    hi.label = "belief + 1 sigma";
    for (const auto& w : log) {
      d.x.push_back(w.time_s / 86400.0);
      d.y.push_back(w.depletion_mm);
      hi.x.push_back(w.time_s / 86400.0);
      hi.y.push_back(w.depletion_mm + w.sigma_mm);
    }
    const double t0 = d.x.front(), t1 = d.x.back();
    plot::Series raw{{t0, t1}, {c.raw_mm(), c.raw_mm()}, {40, 40, 220}, 1, true, false, "RAW"};
    plot::Series taw{{t0, t1}, {c.taw_mm(), c.taw_mm()}, {60, 60, 60}, 1, true, false, "TAW"};
    plot::Series zero{{t0, t1}, {0.0, 0.0}, {200, 200, 200}, 1, false, false, ""};
    p.series = {zero, taw, raw, hi, d};
    plot::Series tr;
    tr.color = {170, 40, 170};  // BGR: purple, apart from the grey TAW line
    tr.thickness = 1;
    tr.label = "world's truth";
    for (const auto& x : truth) {
      if (x.container_id != c.id || x.time_s / 86400.0 < t0 || x.time_s / 86400.0 > t1) continue;
      tr.x.push_back(x.time_s / 86400.0);
      tr.y.push_back(c.taw_mm() * (1.0 - x.available_water_pct / 100.0));
    }
    if (tr.x.size() >= 2) p.series.push_back(tr);
    bool first = true;
    for (const auto& a : store.assessments(c.id)) {
      const double dep = c.taw_mm() * (1.0 - a.available_water_pct / 100.0);
      const double x = a.time_s / 86400.0, dx = 0.01 * std::max(0.5, t1 - t0);
      p.series.push_back({{x - dx, x + dx}, {dep, dep}, {40, 160, 40}, 3, false, false,
                          first ? "assessment" : ""});
      first = false;
    }
    first = true;
    for (const auto& i : store.irrigations(c.id)) {
      if (i.status != "applied") continue;
      const double x = i.time_s / 86400.0;
      const double mm = i.volume_l / c.soil_area_m2();
      p.series.push_back({{x, x}, {0.0, mm}, {0, 140, 255}, 3, false, false,  // BGR orange
                          first ? "irrigation, mm" : ""});
      first = false;
    }
    panels.push_back(std::move(p));
  }
  return plot::write_png(path, panels, 480, 320, 2);
}

std::string markdown_report(const Scheduler& s, const Store& store, const std::string& title,
                            const std::string& plot_file, const std::vector<TruthPoint>& truth) {
  const bool with_truth = !truth.empty();
  std::ostringstream os;
  const auto visits = store.visits();
  int completed = 0;
  for (const auto& v : visits) completed += v.status == "completed" ? 1 : 0;
  os << "# " << title << "\n\n";
  os << visits.size() << " visit(s), " << completed << " completed; "
     << fmt("%.3f", store.applied_litres()) << " l of water applied.\n\n";
  os << "## Containers\n\n```\n" << status_table(s) << "```\n\n";
  if (!plot_file.empty()) {
    os << "![water of each container](" << plot_file << ")\n\n"
       << "Blue: the scheduler's believed root-zone depletion D_r (light dashed: D_r + 1 sigma); "
          "red dashed: readily available water (RAW, irrigate before it); grey dashed: total "
          "available water (TAW); green bars: depletion implied by each visit's assessment; "
          "orange bars: irrigation (mm added)"
       << (with_truth ? "; purple: the simulated world's true depletion (simulation only)" : "")
       << ".\n\n";
  }
  os << "## Visits\n\n";
  os << "| visit | container | start day | end day | outcome | available water | band | "
        "confidence | irrigated |"
     << (with_truth ? " true available water | error |" : "") << "\n|---|---|---|---|---|---|---|---|---|"
     << (with_truth ? "---|---|" : "") << "\n";
  double se = 0.0;
  int n_err = 0;
  for (const auto& v : visits) {
    std::string aw = "-", band = "-", conf = "-", irr = "0", true_aw = "-", err = "-";
    for (const auto& a : store.assessments(v.container_id)) {
      if (a.visit_id == v.id) {
        aw = fmt("%.1f %%", a.available_water_pct);
        band = a.band;
        conf = fmt("%.2f", a.confidence);
        if (const auto* t = truth_at(truth, v.container_id, a.time_s)) {
          true_aw = fmt("%.1f %%", t->available_water_pct);
          err = fmt("%+.1f pp", a.available_water_pct - t->available_water_pct);
          se += std::pow(a.available_water_pct - t->available_water_pct, 2);
          ++n_err;
        }
      }
    }
    for (const auto& i : store.irrigations(v.container_id)) {
      if (i.visit_id == v.id && i.status == "applied") irr = fmt("%.3f l", i.volume_l);
    }
    os << "| " << v.id << " | " << v.container_id << " | " << day(v.started_s) << " | "
       << day(v.ended_s) << " | " << v.status << (v.reason.empty() ? "" : " (" + v.reason + ")")
       << " | " << aw << " | " << band << " | " << conf << " | " << irr << " |";
    if (with_truth) os << " " << true_aw << " | " << err << " |";
    os << "\n";
  }
  os << "\n";
  if (n_err > 0) {
    os << "Against the simulated world's truth: " << n_err << " assessment(s), RMSE "
       << fmt("%.1f", std::sqrt(se / n_err)) << " pp of available water.\n\n";
  }
  return os.str();
}

}  // namespace iwm::scheduler
