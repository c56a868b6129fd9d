#include "iwm/scheduler/visit.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace iwm::scheduler {

const char* step_name(VisitStep s) {
  switch (s) {
    case VisitStep::Fetch: return "fetch";
    case VisitStep::Capture: return "capture";
    case VisitStep::Sample: return "sample";
    case VisitStep::Decide: return "decide";
    case VisitStep::Irrigate: return "irrigate";
    case VisitStep::Return: return "return";
    case VisitStep::Done: return "done";
  }
  return "?";
}

Visit::Visit(std::string visit_id, common::ContainerSpec container, VisitParams params,
             Decider decide)
    : id_(std::move(visit_id)),
      container_(std::move(container)),
      params_(params),
      decide_(std::move(decide)) {}

std::string Visit::next_id(const char* what) {
  return id_ + "/" + id_tag_ + instance_tag_ + what + "-" + std::to_string(++serial_);
}

ResumePoint resume_point(const VisitRecordSummary& r) {
  ResumePoint p;
  const VisitRecordSummary::Mission* fetch = nullptr;
  const VisitRecordSummary::Mission* ret = nullptr;
  for (const auto& m : r.missions) {
    if (m.type == "fetch") fetch = &m;
    if (m.type == "return") ret = &m;
  }
  p.decided = r.decided_volume_l.has_value();
  for (const auto& i : r.irrigations) {
    if (i.status == "applied") p.irrigated_l += i.volume_l;
  }
  if (ret != nullptr) {
    if (ret->state == "succeeded") {
      p.step = VisitStep::Done;
      p.outcome = p.decided ? "completed" : "abandoned";
      p.why = "the container was already returned (" + ret->id + ")";
      return p;
    }
    p.step = VisitStep::Return;
    const bool pending = ret->state == "sent" || ret->state == "active";
    if (pending) p.resend_id = ret->id;
    p.why = pending ? "the return " + ret->id + " was not confirmed: re-sending it"
                    : "the return " + ret->id + " " + ret->state + ": returning again";
    return p;
  }
  for (auto it = r.irrigations.rbegin(); it != r.irrigations.rend(); ++it) {
    if (it->status == "commanded") {
      p.step = VisitStep::Irrigate;
      p.resend_id = it->id;
      p.volume_l = it->volume_l;
      p.why = "the irrigation " + it->id + " was not confirmed: re-sending it";
      return p;
    }
    p.step = VisitStep::Return;
    p.why = "the irrigation " + it->id + " was " + it->status + ": returning the container";
    return p;
  }
  if (r.decided_volume_l) {
    if (*r.decided_volume_l > 0) {
      p.step = VisitStep::Irrigate;
      p.volume_l = *r.decided_volume_l;
      p.why = "decided but not yet irrigated";
    } else {
      p.step = VisitStep::Return;
      p.why = "decided not to irrigate: returning the container";
    }
    return p;
  }
  if ((fetch != nullptr && fetch->state == "succeeded") || r.at_workstation) {
    p.step = VisitStep::Capture;
    p.why = "the container is at the workstation: measuring again";
    return p;
  }
  p.step = VisitStep::Fetch;
  if (fetch != nullptr && (fetch->state == "sent" || fetch->state == "active")) {
    p.resend_id = fetch->id;
    p.why = "the fetch " + fetch->id + " was not confirmed: re-sending it";
  } else {
    p.why = fetch == nullptr ? "nothing was sent yet" : "the fetch " + fetch->id + " " + fetch->state;
  }
  return p;
}

std::vector<Command> Visit::resume(const ResumePoint& p, int generation, double now_s,
                                   const std::string& after) {
  id_tag_ = "r" + std::to_string(generation) + ".";
  attempt_ = 0;
  at_workstation_ = p.step != VisitStep::Fetch;
  irrigated_l_ = p.irrigated_l;  // what was applied before the interruption counts
  note("resumed after " + after + ": " + p.why);
  if (p.decided) decision_ = Decision{p.volume_l, "decided before the restart"};
  if (p.step == VisitStep::Irrigate && !decision_) decision_ = Decision{p.volume_l, "resumed"};
  if (p.step == VisitStep::Irrigate) decision_->volume_l = p.volume_l;
  // Returned without a decision: the container comes home unmeasured.
  if (p.step == VisitStep::Return && !p.decided) abandoning_ = true;
  if (p.resend_id.empty()) {
    if (p.step == VisitStep::Done) {
      step_ = VisitStep::Done;
      outcome_ = p.outcome;
      return {};
    }
    step_ = VisitStep::Fetch;  // so enter() counts a fresh attempt for the resumed step
    return enter(p.step, now_s);
  }
  step_ = p.step;
  attempt_ = 1;
  pending_id_ = p.resend_id;
  switch (p.step) {
    case VisitStep::Fetch:
      deadline_s_ = now_s + params_.mission_timeout_s;
      return {MissionCommand{pending_id_, MissionKind::Fetch, container_.id, container_.slot, 0}};
    case VisitStep::Return:
      deadline_s_ = now_s + params_.mission_timeout_s;
      return {MissionCommand{pending_id_, MissionKind::Return, container_.id, container_.slot, 0}};
    case VisitStep::Irrigate:
      deadline_s_ = now_s + params_.irrigation_timeout_s;
      return {IrrigateCommand{pending_id_, container_.id, p.volume_l}};
    default:
      return enter(p.step, now_s);
  }
}

void Visit::note(const std::string& text, bool failure) { notes_.push_back({step_, text, failure}); }

std::vector<VisitNote> Visit::take_notes() {
  std::vector<VisitNote> out;
  out.swap(notes_);
  return out;
}

std::vector<Command> Visit::start(double now_s) {
  attempt_ = 0;
  return enter(VisitStep::Fetch, now_s);
}

std::vector<Command> Visit::enter(VisitStep s, double now_s) {
  if (s != step_) attempt_ = 0;
  step_ = s;
  ++attempt_;
  switch (s) {
    case VisitStep::Fetch: {
      deadline_s_ = now_s + params_.mission_timeout_s;
      pending_id_ = next_id("fetch");
      note("UGV fetches " + container_.id + " from slot " + container_.slot);
      return {MissionCommand{pending_id_, MissionKind::Fetch, container_.id, container_.slot, 0}};
    }
    case VisitStep::Capture: {
      deadline_s_ = now_s + params_.capture_timeout_s;
      pending_id_ = next_id("capture");
      note(params_.views > 1
               ? "camera captures " + std::to_string(params_.views) + " views, attempt " +
                     std::to_string(attempt_)
               : "camera captures " + std::to_string(params_.frames) + " frame(s), attempt " +
                     std::to_string(attempt_));
      return {CaptureCommand{pending_id_, container_.id, params_.frames, container_.pot_height_m,
                             container_.pot_top_diameter_m, params_.views}};
    }
    case VisitStep::Sample: {
      deadline_s_ = now_s + params_.sample_timeout_s;
      pending_id_ = next_id("sample");
      probe_id_.clear();
      probe_done_ = false;
      findings_.sample.reset();
      const auto& surf = *findings_.surface;
      std::ostringstream os;
      os.precision(3);
      os << "arm inserts the probe at (" << surf.target.x() << ", " << surf.target.y() << ", "
         << surf.target.z() << ") m with " << params_.force_n << " N";
      if (surf.approach_yaw_rad != 0.0) {
        os << ", the flange turned " << surf.approach_yaw_rad * 180.0 / M_PI
           << " deg (camera clear of the plant)";
      }
      note(os.str());
      return {SampleCommand{pending_id_, container_.id, surf.target, surf.normal, params_.force_n,
                            params_.max_depth_m, params_.hold_s, surf.approach_yaw_rad}};
    }
    case VisitStep::Decide: {
      decision_ = decide_(findings_);
      std::ostringstream os;
      os.precision(3);
      if (decision_->volume_l > 0) {
        os << "decision: irrigate " << decision_->volume_l << " l (" << decision_->reason << ")";
        note(os.str());
        return enter(VisitStep::Irrigate, now_s);
      }
      note("decision: no irrigation (" + decision_->reason + ")");
      return enter(VisitStep::Return, now_s);
    }
    case VisitStep::Irrigate: {
      deadline_s_ = now_s + params_.irrigation_timeout_s;
      pending_id_ = next_id("irrigate");
      return {IrrigateCommand{pending_id_, container_.id, decision_->volume_l}};
    }
    case VisitStep::Return: {
      deadline_s_ = now_s + params_.mission_timeout_s;
      pending_id_ = next_id("return");
      note("UGV returns " + container_.id + " to slot " + container_.slot);
      return {MissionCommand{pending_id_, MissionKind::Return, container_.id, container_.slot, 0}};
    }
    case VisitStep::Done:
      pending_id_.clear();
      return {};
  }
  return {};
}

void Visit::lose_vehicle(const std::string& why) {
  if (step_ != VisitStep::Fetch) {
    throw std::logic_error("Visit::lose_vehicle: the container is on the UGV past the fetch");
  }
  note(why, true);
  vehicle_lost_ = true;
  step_ = VisitStep::Done;
  outcome_ = "failed";
  outcome_reason_ = why;
  pending_id_.clear();
}

std::vector<Command> Visit::abandon(const std::string& why, double now_s) {
  note(std::string(step_name(step_)) + " failed: " + why, true);
  if (outcome_reason_.empty()) outcome_reason_ = std::string(step_name(step_)) + ": " + why;
  abandoning_ = true;
  if (at_workstation_ && step_ != VisitStep::Return) return enter(VisitStep::Return, now_s);
  outcome_ = at_workstation_ ? "failed" : (step_ == VisitStep::Fetch ? "failed" : "abandoned");
  step_ = VisitStep::Done;
  pending_id_.clear();
  return {};
}

std::vector<Command> Visit::retry_or_abandon(const std::string& why, double now_s) {
  int limit = 1;
  switch (step_) {
    case VisitStep::Fetch:
    case VisitStep::Return: limit = params_.mission_attempts; break;
    case VisitStep::Capture: limit = params_.capture_attempts; break;
    case VisitStep::Sample: limit = params_.sample_attempts; break;
    default: break;
  }
  if (attempt_ < limit) {
    note(std::string(step_name(step_)) + " attempt " + std::to_string(attempt_) + " failed (" +
             why + "), retrying",
         true);
    return enter(step_, now_s);
  }
  if (step_ == VisitStep::Sample) {
    // Without a sample the visit still has the camera's appearance and the water balance:
    // decide on what there is, with the lower confidence the assessment reports.
    note("sample failed: " + why + "; deciding without it", true);
    if (outcome_reason_.empty()) outcome_reason_ = "sample: " + why;
    abandoning_ = true;
    return enter(VisitStep::Decide, now_s);
  }
  return abandon(why, now_s);
}

std::vector<Command> Visit::after_sample(double now_s) { return enter(VisitStep::Decide, now_s); }

std::vector<Command> Visit::on_event(const Event& e, double now_s) {
  if (step_ == VisitStep::Done) return {};
  if (const auto* m = std::get_if<MissionEvent>(&e)) {
    if (m->mission_id != pending_id_) return {};
    if (m->outcome == MissionOutcome::Succeeded) {
      if (step_ == VisitStep::Fetch) {
        at_workstation_ = true;
        note(container_.id + " is at the workstation");
        return enter(VisitStep::Capture, now_s);
      }
      if (step_ == VisitStep::Return) {
        at_workstation_ = false;
        note(container_.id + " is back in slot " + container_.slot);
        outcome_ = abandoning_ ? "abandoned" : "completed";
        step_ = VisitStep::Done;
        pending_id_.clear();
      }
      return {};
    }
    if (m->outcome == MissionOutcome::Failed || m->outcome == MissionOutcome::Rejected) {
      return retry_or_abandon("UGV: " + m->reason, now_s);
    }
    return {};
  }
  if (const auto* s = std::get_if<SurfaceEvent>(&e)) {
    if (step_ != VisitStep::Capture || s->request_id != pending_id_) return {};
    if (s->status == "no_clear_path") {
      // The plant covers every probe path: capturing again would not move it. The appearance
      // stands; the visit decides on it and the water balance, without a sample.
      findings_.surface = *s;
      note("no probe path clear of the plant (" + s->reason + "); deciding without a sample",
           true);
      if (outcome_reason_.empty()) outcome_reason_ = "no_clear_path: " + s->reason;
      abandoning_ = true;
      return enter(VisitStep::Decide, now_s);
    }
    if (s->status != "ok") return retry_or_abandon("soil surface " + s->status + ": " + s->reason, now_s);
    if (!s->target.allFinite() || !s->normal.allFinite()) {
      return retry_or_abandon("soil surface target is not finite", now_s);
    }
    findings_.surface = *s;
    std::ostringstream os;
    os.precision(3);
    os << "soil surface found: centre z " << s->center.z() << " m, " << s->inliers << " inliers";
    note(os.str());
    return enter(VisitStep::Sample, now_s);
  }
  if (const auto* h = std::get_if<HoldEvent>(&e)) {
    if (step_ != VisitStep::Sample || h->request_id != pending_id_ || !probe_id_.empty()) return {};
    probe_id_ = next_id("probe");
    // The probe's window must fit in the hold: extend the step deadline by the probe timeout.
    deadline_s_ = std::max(deadline_s_, now_s + params_.probe_timeout_s);
    note("arm holds at the set force; probe reads");
    return {ProbeCommand{probe_id_, container_.id, h->depth_m, params_.probe_window_s}};
  }
  if (const auto* p = std::get_if<ProbeEvent>(&e)) {
    if (step_ != VisitStep::Sample || p->request_id != probe_id_ || probe_done_) return {};
    probe_done_ = true;
    findings_.probe = *p;
    std::ostringstream os;
    os.precision(3);
    os << "probe: VWC " << p->vwc << " m3/m3 (" << p->quality << ")";
    note(os.str(), p->quality != "ok");
    if (findings_.sample) return after_sample(now_s);
    return {};
  }
  if (const auto* r = std::get_if<SampleEvent>(&e)) {
    if (step_ != VisitStep::Sample || r->request_id != pending_id_ || findings_.sample) return {};
    findings_.sample = *r;
    std::ostringstream os;
    os.precision(3);
    os << "sample " << r->status << ": final force " << r->final_force_n << " N, depth "
       << r->depth_m * 100 << " cm, compliance " << r->compliance_m_per_n << " m/N";
    const bool measured = r->status == "ok" || r->status == "rigid_obstacle";
    note(os.str(), !measured);
    if (!measured && !findings_.probe) {
      findings_.sample.reset();
      return retry_or_abandon("arm " + r->status + ": " + r->reason, now_s);
    }
    if (!probe_id_.empty() && !probe_done_) return {};  // the reading is on its way
    return after_sample(now_s);
  }
  if (const auto* i = std::get_if<IrrigationEvent>(&e)) {
    if (step_ != VisitStep::Irrigate || i->command_id != pending_id_) return {};
    if (i->status == "applied") {
      irrigated_l_ += i->volume_l;
      std::ostringstream os;
      os.precision(3);
      os << "irrigation applied: " << i->volume_l << " l";
      note(os.str());
    } else {
      // Not retried with a new id: the first command may have run. Go home instead.
      note("irrigation " + i->status + ": " + i->reason, true);
      if (outcome_reason_.empty()) outcome_reason_ = "irrigation " + i->status + ": " + i->reason;
    }
    return enter(VisitStep::Return, now_s);
  }
  return {};
}

std::vector<Command> Visit::on_tick(double now_s) {
  if (step_ == VisitStep::Done || now_s < deadline_s_) return {};
  switch (step_) {
    case VisitStep::Fetch:
    case VisitStep::Return:
    case VisitStep::Irrigate: {
      // Re-send the same id: if the first one arrived, the executor republishes its status
      // instead of running it again; if it did not, this one runs.
      const int limit = step_ == VisitStep::Irrigate ? 2 : params_.mission_attempts;
      if (attempt_ < limit) {
        ++attempt_;
        deadline_s_ = now_s + (step_ == VisitStep::Irrigate ? params_.irrigation_timeout_s
                                                            : params_.mission_timeout_s);
        note(std::string(step_name(step_)) + " timed out; re-sending " + pending_id_, true);
        if (step_ == VisitStep::Irrigate) {
          return {IrrigateCommand{pending_id_, container_.id, decision_->volume_l}};
        }
        return {MissionCommand{pending_id_,
                               step_ == VisitStep::Fetch ? MissionKind::Fetch : MissionKind::Return,
                               container_.id, container_.slot, 0}};
      }
      if (step_ == VisitStep::Irrigate) {
        note("irrigation timed out; returning the container", true);
        if (outcome_reason_.empty()) outcome_reason_ = "irrigation timed out";
        return enter(VisitStep::Return, now_s);
      }
      if (step_ == VisitStep::Return) {
        note("return timed out: " + container_.id + " may still be at the workstation", true);
        if (outcome_reason_.empty()) outcome_reason_ = "return timed out";
        outcome_ = "failed";
        step_ = VisitStep::Done;
        return {};
      }
      return abandon("timed out after " + std::to_string(attempt_) + " attempts", now_s);
    }
    case VisitStep::Capture: return retry_or_abandon("no soil surface within the timeout", now_s);
    case VisitStep::Sample:
      if (findings_.sample) {
        note("probe reading did not arrive; deciding without it", true);
        return after_sample(now_s);
      }
      return retry_or_abandon("no sample result within the timeout", now_s);
    default: return {};
  }
}

}  // namespace iwm::scheduler
