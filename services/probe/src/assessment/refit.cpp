#include "iwm/probe/refit.hpp"

#include <algorithm>
#include <cmath>

namespace iwm::probe {

namespace {

struct Line {
  double alpha, beta, sigma_y;
};

Line prior_line(const TextureModel& m, bool feel) {
  if (feel) {
    return {std::log(m.stiffness_dry_n_per_m), -std::log(m.stiffness_dry_n_per_m / m.stiffness_fc_n_per_m),
            m.feel_sigma_log};
  }
  return {m.lightness_dry, -m.lightness_drop_fc, m.appearance_sigma_l};
}

void init(LineBelief& b, const Line& l, double sa, double sb) {
  b = LineBelief{};
  b.j00 = 1.0 / (sa * sa);
  b.j11 = 1.0 / (sb * sb);
  b.h0 = b.j00 * l.alpha;
  b.h1 = b.j11 * l.beta;
}

bool mean(const LineBelief& b, double& alpha, double& beta) {
  const double det = b.j00 * b.j11 - b.j01 * b.j01;
  if (!(det > 0.0) || !std::isfinite(det)) return false;
  alpha = (b.j11 * b.h0 - b.j01 * b.h1) / det;
  beta = (b.j00 * b.h1 - b.j01 * b.h0) / det;
  return std::isfinite(alpha) && std::isfinite(beta);
}

/// Variance of alpha + beta a under the belief.
double predictive_variance(const LineBelief& b, double a) {
  const double det = b.j00 * b.j11 - b.j01 * b.j01;
  // Sigma = J^-1 = [j11 -j01; -j01 j00] / det
  return (b.j11 - 2.0 * a * b.j01 + a * a * b.j00) / det;
}

/// The scatter of the visits about the line beyond what the anchor explains, when enough
/// visits show it (else 0).
double seen_sigma(const LineBelief& b, const RefitParams& rp) {
  if (b.updates < rp.min_updates_for_sigma) return 0.0;
  return std::sqrt(std::max(0.0, (b.residual2_sum - b.anchor2_sum) / b.updates));
}

}  // namespace

void add_refit_keys(common::Schema& schema, const std::string& prefix) {
  const RefitParams d;
  schema.add_bool(prefix + ".enabled", d.enabled,
                  "refit each texture's feel and appearance lines from probe-anchored visits")
      .add_double(prefix + ".feel_intercept_sigma", d.feel_intercept_sigma, "ln(N/m)", 0.01, 10.0,
                  "prior 1-sigma of ln k at the wilting point about the calibration")
      .add_double(prefix + ".feel_slope_sigma", d.feel_slope_sigma, "ln(N/m)", 0.01, 10.0,
                  "prior 1-sigma of the ln k slope over the available water range")
      .add_double(prefix + ".appearance_intercept_sigma", d.appearance_intercept_sigma, "L*", 0.01,
                  50.0, "prior 1-sigma of the dry L* about the calibration")
      .add_double(prefix + ".appearance_slope_sigma", d.appearance_slope_sigma, "L*", 0.01, 50.0,
                  "prior 1-sigma of the L* drop over the available water range")
      .add_double(prefix + ".visits_per_independent", d.visits_per_independent, "", 1.0, 100.0,
                  "visits that count as one independent observation (a container's own offset)")
      .add_double(prefix + ".gate_sigma", d.gate_sigma, "sigma", 1.0, 100.0,
                  "visits this far from the line are not learned from")
      .add_double(prefix + ".max_anchor_frac", d.max_anchor_frac, "", 0.5, 2.0,
                  "anchors (probe available water fraction) above this are not learned from")
      .add_int(prefix + ".min_updates_for_sigma", d.min_updates_for_sigma, "visits", 1, 100000,
               "visits before the scatter about the line may raise the model's sigma")
      .add_int(prefix + ".min_containers", d.min_containers, "containers", 1, 100000,
               "containers of a texture with anchored visits before its line is refitted");
}

RefitParams refit_params_from(const common::Params& p, const std::string& prefix) {
  RefitParams r;
  r.enabled = p.get_bool(prefix + ".enabled");
  r.feel_intercept_sigma = p.get_double(prefix + ".feel_intercept_sigma");
  r.feel_slope_sigma = p.get_double(prefix + ".feel_slope_sigma");
  r.appearance_intercept_sigma = p.get_double(prefix + ".appearance_intercept_sigma");
  r.appearance_slope_sigma = p.get_double(prefix + ".appearance_slope_sigma");
  r.visits_per_independent = p.get_double(prefix + ".visits_per_independent");
  r.gate_sigma = p.get_double(prefix + ".gate_sigma");
  r.max_anchor_frac = p.get_double(prefix + ".max_anchor_frac");
  r.min_updates_for_sigma = static_cast<int>(p.get_int(prefix + ".min_updates_for_sigma"));
  r.min_containers = static_cast<int>(p.get_int(prefix + ".min_containers"));
  return r;
}

AssessmentParams refitted_params(const AssessmentParams& base, const TextureRefits& r,
                                 const RefitParams& rp, const std::array<int, 4>& containers) {
  AssessmentParams out = base;
  if (!rp.enabled) return out;
  int all = 0;
  for (int n : containers) all += n;
  const double feel_shift =
      all >= rp.min_containers && r.feel_shift.updates > 0 ? r.feel_shift.h0 / r.feel_shift.j00 : 0.0;
  const double app_shift = all >= rp.min_containers && r.appearance_shift.updates > 0
                               ? r.appearance_shift.h0 / r.appearance_shift.j00
                               : 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    TextureModel& m = out.texture[i];
    if (containers[i] < rp.min_containers) {
      // The texture's own line is not known yet: the greenhouse-wide shift (ln k, L*).
      m.stiffness_dry_n_per_m *= std::exp(feel_shift);
      m.stiffness_fc_n_per_m *= std::exp(feel_shift);
      m.lightness_dry = std::min(100.0, m.lightness_dry + app_shift);
      continue;
    }
    double a = 0.0, b = 0.0;
    if (r.feel[i].updates > 0 && mean(r.feel[i], a, b) && b < -0.05) {
      m.stiffness_dry_n_per_m = std::exp(a);
      m.stiffness_fc_n_per_m = std::exp(a + b);
      m.feel_sigma_log = std::max(m.feel_sigma_log, seen_sigma(r.feel[i], rp));
    }
    if (r.appearance[i].updates > 0 && mean(r.appearance[i], a, b) && b < -0.5 && a <= 100.0) {
      m.lightness_dry = a;
      m.lightness_drop_fc = -b;
      m.appearance_sigma_l = std::max(m.appearance_sigma_l, seen_sigma(r.appearance[i], rp));
    }
  }
  return out;
}

RefitUpdate update_refits(TextureRefits& r, const VisitFeatures& f, const AssessmentParams& base,
                          const RefitParams& rp, double time_s, double anchor_persistent_sigma_pct) {
  RefitUpdate u;
  if (!rp.enabled) {
    u.note = "refit disabled";
    return u;
  }
  if (!f.probe || f.probe->quality != "ok" || !std::isfinite(f.probe->vwc)) {
    u.note = "no anchor: the probe did not read ok";
    return u;
  }
  const double awc = f.field_capacity - f.wilting_point;
  if (!(awc > 0.0)) return u;
  const double a = (f.probe->vwc - f.wilting_point) / awc;
  if (a < -0.1 || a > rp.max_anchor_frac) {
    u.note = "anchor outside the models' range";
    return u;
  }
  const double sd_vwc = std::hypot(base.probe_sigma_vwc, base.probe_sigma_rel * f.probe->vwc);
  const double sd_a = std::hypot(sd_vwc / awc, anchor_persistent_sigma_pct / 100.0);
  const auto ti = static_cast<std::size_t>(f.texture);
  const TextureModel& m = base.texture[ti];

  auto learn = [&](LineBelief& b, bool feel, double y, double prior_sa, double prior_sb) {
    const Line l0 = prior_line(m, feel);
    if (b.j00 <= 0.0) init(b, l0, prior_sa, prior_sb);
    double alpha = l0.alpha, beta = l0.beta;
    if (!mean(b, alpha, beta)) return false;
    const double r2 = l0.sigma_y * l0.sigma_y + beta * beta * sd_a * sd_a;
    const double resid = y - (alpha + beta * a);
    if (std::abs(resid) > rp.gate_sigma * std::sqrt(r2 + predictive_variance(b, a))) {
      u.note += std::string(u.note.empty() ? "" : "; ") + (feel ? "feel" : "appearance") +
                " too far from the line: not learned";
      return false;
    }
    const double w = 1.0 / (r2 * rp.visits_per_independent);
    b.j00 += w;
    b.j01 += w * a;
    b.j11 += w * a * a;
    b.h0 += w * y;
    b.h1 += w * y * a;
    ++b.updates;
    b.residual2_sum += resid * resid;
    b.anchor2_sum += beta * beta * sd_a * sd_a;
    b.time_s = time_s;
    return true;
  };

  // The shared shift: the residual about the calibrated line, a scalar Kalman step (prior 0
  // with the intercept's prior sigma); visits of one container count as a fraction of one.
  auto learn_shift = [&](LineBelief& b, bool feel, double y, double prior_sigma) {
    const Line l0 = prior_line(m, feel);
    if (b.j00 <= 0.0) {
      b = LineBelief{};
      b.j00 = 1.0 / (prior_sigma * prior_sigma);
    }
    const double r2 = l0.sigma_y * l0.sigma_y + l0.beta * l0.beta * sd_a * sd_a;
    const double z = y - (l0.alpha + l0.beta * a);
    const double shift = b.h0 / b.j00;
    if (std::abs(z - shift) > rp.gate_sigma * std::sqrt(r2 + 1.0 / b.j00)) return;
    const double w = 1.0 / (r2 * rp.visits_per_independent);
    b.j00 += w;
    b.h0 += w * z;
    ++b.updates;
    b.time_s = time_s;
  };

  if (f.feel && f.feel->status == "ok" && std::isfinite(f.feel->compliance_m_per_n)) {
    const double c = f.feel->compliance_m_per_n - base.robot_compliance_m_per_n;
    if (c >= base.min_soil_compliance_m_per_n) {
      u.feel = learn(r.feel[ti], true, std::log(1.0 / c), rp.feel_intercept_sigma, rp.feel_slope_sigma);
      learn_shift(r.feel_shift, true, std::log(1.0 / c), rp.feel_intercept_sigma);
    }
  }
  if (f.appearance && std::isfinite(f.appearance->lightness) &&
      f.appearance->soil_pixels >= base.min_soil_pixels && f.appearance->reference_lightness > 1.0 &&
      f.appearance->reference_lightness < 99.5 && f.appearance->lightness >= base.min_lightness) {
    const double l = normalise_lightness(f.appearance->lightness, f.appearance->reference_lightness,
                                         base.reference_white_l);
    u.appearance = learn(r.appearance[ti], false, l, rp.appearance_intercept_sigma,
                         rp.appearance_slope_sigma);
    learn_shift(r.appearance_shift, false, l, rp.appearance_intercept_sigma);
  }
  return u;
}

}  // namespace iwm::probe
