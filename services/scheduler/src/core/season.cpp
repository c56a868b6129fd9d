#include "iwm/scheduler/season.hpp"

#include <cmath>
#include <map>
#include <random>

#include "iwm/probe/soil_models.hpp"

namespace iwm::scheduler {

namespace {

// The simulated sensors' scatter, as in the assessment's world visits
// (tests/bench/assessment/world_visits.hpp, from which docs/assessment.md fits the model): part
// of each container's feel and appearance differs persistently (its soil is a little stiffer or
// darker than its texture's, for the whole season), part from visit to visit.
constexpr double kStiffnessContainerSigmaLog = 0.15;
constexpr double kStiffnessVisitSigmaLog = 0.08;
constexpr double kLightnessContainerSigma = 1.5;  // L*
constexpr double kLightnessVisitSigma = 1.0;      // L*

struct ContainerVariation {
  double stiffness_log = 0.0;
  double lightness = 0.0;
};

// Measurements of one visit from the truth, with the scatter of the simulated sensors.
// The arm reports the compliance it adapted to, the soil's plus its own (robot compliance); the
// probe's error through its reader and calibration is about proportional to the VWC
// (docs/assessment.md: fitted on simulated world visits).
VisitFindings measure(const sim::ContainerTruth& t, const common::ContainerSpec& spec,
                      const ContainerVariation& var, const probe::AssessmentParams& ap,
                      std::mt19937& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const double a = (t.vwc - t.wilting_point) / (t.field_capacity - t.wilting_point);
  VisitFindings f;
  ProbeEvent p;
  p.quality = "ok";
  p.vwc = std::max(0.0, t.vwc * (1.0 + ap.probe_sigma_rel * n01(rng)) +
                            ap.probe_sigma_vwc * n01(rng));
  p.vwc_std = 0.003;
  f.probe = p;
  SampleEvent s;
  s.status = "ok";
  const double k = probe::expected_stiffness_n_per_m(spec.texture, a) *
                   std::exp(var.stiffness_log + kStiffnessVisitSigmaLog * n01(rng));
  s.soil_compliance_m_per_n = 1.0 / k;
  s.compliance_m_per_n = s.soil_compliance_m_per_n + ap.robot_compliance_m_per_n;
  f.sample = s;
  SurfaceEvent v;
  v.status = "ok";
  v.lightness =
      probe::expected_lightness(spec.texture, a) + var.lightness + kLightnessVisitSigma * n01(rng);
  v.soil_pixels = 5000;
  f.surface = v;
  return f;
}

double travel_km(const common::Greenhouse& gh, const std::string& id) {
  const auto* c = gh.find(id);
  const auto it = gh.layout.slots.find(c->slot);
  if (it == gh.layout.slots.end()) return 0.0;
  return 2.0 * (it->second - gh.layout.workstation).norm() / 1000.0;
}

}  // namespace

SeasonResult simulate_season(const SeasonOptions& o, const SchedulerParams& base) {
  if (o.containers <= 0 || !(o.days > 0) || !(o.step_s > 0)) {
    throw std::invalid_argument("simulate_season: containers, days and step must be positive");
  }
  const common::Greenhouse gh = common::make_greenhouse(o.containers, o.seed);
  sim::WorldParams wp;
  wp.eto_mm_per_day = o.eto_mm_per_day;
  sim::World world(gh, wp, o.seed);
  SchedulerParams params = base;
  params.water.eto_mm_per_day = o.eto_mm_per_day;
  Store store(":memory:");
  Scheduler sched(gh, params, store);
  std::mt19937 rng(o.seed * 7919u + 17u);
  // Each container's persistent variation, from its own stream: the same for every policy.
  std::map<std::string, ContainerVariation> variation;
  {
    std::mt19937 vrng(o.seed * 104729u + 3u);
    std::normal_distribution<double> n01(0.0, 1.0);
    for (const auto& c : gh.containers) {
      variation[c.id] = {kStiffnessContainerSigmaLog * n01(vrng), kLightnessContainerSigma * n01(vrng)};
    }
  }

  SeasonResult r;
  r.policy = o.policy;
  const double end = world.now_s() + o.days * 86400.0;
  double busy_until = world.now_s();
  double next_timer = world.now_s();
  int serial = 0;
  double se = 0;
  int n_assessed = 0;
  // Timer depth: generous enough for the peak crop demand over one interval (as a grower sets
  // a fixed schedule so the hottest week does not stress the plants).
  const double timer_mm = params.timer_volume_mm > 0
                              ? params.timer_volume_mm
                              : 1.3 * 1.05 * o.eto_mm_per_day * params.timer_interval_s / 86400.0;

  while (world.now_s() < end) {
    const double now = world.now_s();
    if (o.policy == "planner") {
      sched.advance(now);
      if (now >= busy_until) {
        if (auto id = sched.due_now(now)) {
          const auto& spec = *gh.find(*id);
          const std::string vid = "v" + std::to_string(++serial);
          sched.begin_visit(vid, *id, now);
          const auto truth = world.truth(*id);
          const VisitFindings f = measure(truth, spec, variation.at(*id), params.assessment, rng);
          const VisitRecord rec = sched.assess_and_decide(vid, *id, f, now);
          se += std::pow(rec.assessment.available_water_pct - truth.available_water_pct, 2);
          ++n_assessed;
          if (rec.decision.volume_l > 0) {
            world.apply_irrigation(*id, rec.decision.volume_l);
            store.upsert_irrigation({vid + "/irrigate", vid, *id, rec.decision.volume_l, "commanded", "", now});
            sched.record_irrigation({vid + "/irrigate", vid, *id, rec.decision.volume_l, "applied", "", now});
            ++r.irrigations;
          }
          sched.end_visit(vid, *id, now, "completed", "");
          ++r.visits;
          r.ugv_km += travel_km(gh, *id);
          busy_until = now + sched.visit_duration_s(*id);
        }
      }
    } else if (o.policy == "timer") {
      if (now >= next_timer) {
        for (const auto& c : gh.containers) {
          world.apply_irrigation(c.id, c.litres_for_mm(timer_mm));
          ++r.irrigations;
        }
        next_timer += params.timer_interval_s;
      }
    } else if (o.policy == "oracle") {
      if (now >= busy_until) {
        // The most depleted container past the trigger, refilled exactly.
        const sim::ContainerTruth* pick = nullptr;
        std::vector<sim::ContainerTruth> truths = world.truths();
        double worst = 0;
        for (const auto& t : truths) {
          const double frac = t.depletion_mm / t.raw_mm;
          if (frac >= o.oracle_margin_raw_frac && frac > worst) {
            worst = frac;
            pick = &t;
          }
        }
        if (pick != nullptr) {
          const auto& spec = *gh.find(pick->container_id);
          world.apply_irrigation(pick->container_id, spec.litres_for_mm(pick->depletion_mm));
          ++r.irrigations;
          ++r.visits;
          r.ugv_km += travel_km(gh, pick->container_id);
          busy_until = now + sched.visit_duration_s(pick->container_id);
        }
      }
    } else {
      throw std::invalid_argument("unknown policy '" + o.policy + "' (planner, timer, oracle)");
    }
    world.step(std::min(o.step_s, end - now));
    for (const auto& t : world.truths()) {
      r.min_available_water_pct = std::min(r.min_available_water_pct, t.available_water_pct);
    }
  }
  const auto totals = world.totals();
  r.water_l = totals.water_applied_l;
  r.stress_days = totals.stress_days;
  r.drainage_l = totals.drained_l;
  r.assessment_rmse_pct = n_assessed > 0 ? std::sqrt(se / n_assessed) : 0.0;
  return r;
}

}  // namespace iwm::scheduler
