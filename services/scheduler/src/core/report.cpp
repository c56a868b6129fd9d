#include "iwm/scheduler/report.hpp"

#include <cstdio>
#include <sstream>

namespace iwm::scheduler {

namespace {
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), f, v);
  return b;
}
std::string day(double s) { return s < 0 ? "-" : fmt("%.2f", s / 86400.0); }
}  // namespace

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
  return os.str();
}

std::string markdown_report(const Scheduler& s, const Store& store, const std::string& title) {
  std::ostringstream os;
  const auto visits = store.visits();
  int completed = 0;
  for (const auto& v : visits) completed += v.status == "completed" ? 1 : 0;
  os << "# " << title << "\n\n";
  os << visits.size() << " visit(s), " << completed << " completed; "
     << fmt("%.3f", store.applied_litres()) << " l of water applied.\n\n";
  os << "## Containers\n\n```\n" << status_table(s) << "```\n\n";
  os << "## Visits\n\n";
  os << "| visit | container | start day | end day | outcome | available water | band | "
        "confidence | irrigated |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& v : visits) {
    std::string aw = "-", band = "-", conf = "-", irr = "0";
    for (const auto& a : store.assessments(v.container_id)) {
      if (a.visit_id == v.id) {
        aw = fmt("%.1f %%", a.available_water_pct);
        band = a.band;
        conf = fmt("%.2f", a.confidence);
      }
    }
    for (const auto& i : store.irrigations(v.container_id)) {
      if (i.visit_id == v.id && i.status == "applied") irr = fmt("%.3f l", i.volume_l);
    }
    os << "| " << v.id << " | " << v.container_id << " | " << day(v.started_s) << " | "
       << day(v.ended_s) << " | " << v.status << (v.reason.empty() ? "" : " (" + v.reason + ")")
       << " | " << aw << " | " << band << " | " << conf << " | " << irr << " |\n";
  }
  os << "\n";
  return os.str();
}

}  // namespace iwm::scheduler
