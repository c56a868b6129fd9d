#include "iwm/camera/sim_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace iwm::camera {

namespace {

using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTmin = 1e-6;

enum class Material : std::uint8_t { None, Floor, Table, Wall, Pot, Label, Soil, Stem, Leaf };

struct Hit {
  double t = kInf;
  V3 n = V3::UnitZ();
  Material m = Material::None;
  const struct PotModel* pot = nullptr;
};

/// Soil relief: a sum of plane waves, |h| <= bound().
struct Relief {
  struct Wave {
    double kx, ky, phase, amp;
  };
  std::vector<Wave> waves;
  double height(double x, double y) const {
    double h = 0.0;
    for (const auto& w : waves) h += w.amp * std::cos(w.kx * x + w.ky * y + w.phase);
    return h;
  }
  V2 gradient(double x, double y) const {
    V2 g = V2::Zero();
    for (const auto& w : waves) {
      const double s = -w.amp * std::sin(w.kx * x + w.ky * y + w.phase);
      g += V2(w.kx * s, w.ky * s);
    }
    return g;
  }
  double bound() const {
    double b = 0.0;
    for (const auto& w : waves) b += std::abs(w.amp);
    return b;
  }
};

struct Ellipsoid {
  V3 c;
  Eigen::Matrix3d R;  // columns: local axes in the base frame
  V3 inv_axes;
};

struct PotModel {
  V2 c;
  double z0, ztop, rb, rt, thick, rim_r, rim_h;
  double soil_z;  // nominal (mean-free relief around it)
  double soil_r;  // radius of the soil disk
  Relief relief;
  bool plant = false;
  V2 stem_xy = V2::Zero();
  double stem_r = 0.0, stem_top = 0.0;
  std::vector<Ellipsoid> leaves;
  V3 plant_bs_c = V3::Zero();
  double plant_bs_r = 0.0;
  bool label = false;  // white reference label over the rim (top and band), facing -y
  double label_half_width = 0.0, label_z_lo = 0.0, label_z_hi = 0.0;

  bool on_label(const V3& q) const {
    return label && q.z() >= label_z_lo && q.z() <= label_z_hi && q.y() < c.y() &&
           std::abs(q.x() - c.x()) <= label_half_width;
  }

  double b() const { return (rt - rb) / (ztop - z0); }
  double r_out(double z) const { return rb + b() * (z - z0); }
  double r_in(double z) const { return r_out(z) - thick; }
};

/// Nearest t in (kTmin, tbest) where the ray o + t d meets the surface of revolution
/// r = a + b z about the vertical axis through c, with z in [zlo, zhi].
bool hit_cone(const V3& o, const V3& d, const V2& c, double a, double b, double zlo, double zhi,
              double tbest, double& t_out, V3& n_out) {
  const double X0 = o.x() - c.x(), Y0 = o.y() - c.y(), R0 = a + b * o.z();
  const double A = d.x() * d.x() + d.y() * d.y() - b * b * d.z() * d.z();
  const double B = 2.0 * (X0 * d.x() + Y0 * d.y() - R0 * b * d.z());
  const double C = X0 * X0 + Y0 * Y0 - R0 * R0;
  if (std::abs(A) < 1e-14) return false;
  const double disc = B * B - 4.0 * A * C;
  if (disc < 0.0) return false;
  const double sq = std::sqrt(disc);
  double t1 = (-B - sq) / (2.0 * A), t2 = (-B + sq) / (2.0 * A);
  if (t1 > t2) std::swap(t1, t2);
  for (double t : {t1, t2}) {
    if (t <= kTmin || t >= tbest) continue;
    const double z = o.z() + t * d.z();
    if (z < zlo || z > zhi || a + b * z <= 0.0) continue;
    const double X = X0 + t * d.x(), Y = Y0 + t * d.y();
    n_out = V3(X, Y, -(a + b * z) * b).normalized();
    t_out = t;
    return true;
  }
  return false;
}

/// Horizontal annulus z = zp, r1 <= r <= r2 about c.
bool hit_annulus(const V3& o, const V3& d, const V2& c, double zp, double r1, double r2,
                 double tbest, double& t_out) {
  if (std::abs(d.z()) < 1e-12) return false;
  const double t = (zp - o.z()) / d.z();
  if (t <= kTmin || t >= tbest) return false;
  const double X = o.x() + t * d.x() - c.x(), Y = o.y() + t * d.y() - c.y();
  const double r2x = X * X + Y * Y;
  if (r2x < r1 * r1 || r2x > r2 * r2) return false;
  t_out = t;
  return true;
}

bool hit_ellipsoid(const V3& o, const V3& d, const Ellipsoid& e, double tbest, double& t_out,
                   V3& n_out) {
  const V3 ol = (e.R.transpose() * (o - e.c)).cwiseProduct(e.inv_axes);
  const V3 dl = (e.R.transpose() * d).cwiseProduct(e.inv_axes);
  const double A = dl.squaredNorm(), B = 2.0 * ol.dot(dl), C = ol.squaredNorm() - 1.0;
  const double disc = B * B - 4.0 * A * C;
  if (disc < 0.0) return false;
  const double t = (-B - std::sqrt(disc)) / (2.0 * A);
  if (t <= kTmin || t >= tbest) return false;
  const V3 pl = ol + t * dl;
  n_out = (e.R * pl.cwiseProduct(e.inv_axes)).normalized();
  t_out = t;
  return true;
}

bool ray_near_axis(const V3& o, const V3& d, const V2& c, double r) {
  const double X0 = o.x() - c.x(), Y0 = o.y() - c.y();
  const double dd = d.x() * d.x() + d.y() * d.y();
  if (dd < 1e-14) return X0 * X0 + Y0 * Y0 <= r * r;
  const double ts = -(X0 * d.x() + Y0 * d.y()) / dd;
  const double X = X0 + ts * d.x(), Y = Y0 + ts * d.y();
  return X * X + Y * Y <= r * r;
}

bool hit_sphere(const V3& o, const V3& d, const V3& c, double r) {
  const V3 oc = o - c;
  const double A = d.squaredNorm(), B = 2.0 * oc.dot(d), C = oc.squaredNorm() - r * r;
  return B * B - 4.0 * A * C >= 0.0;
}

bool hit_soil(const V3& o, const V3& d, const PotModel& p, double tbest, double& t_out, V3& n_out) {
  const double bound = p.relief.bound() + 1e-4;
  const double hmax = p.soil_z + bound, hmin = p.soil_z - bound;
  if (d.z() >= 0.0 || o.z() < hmin) return false;
  double ta = o.z() > hmax ? (hmax - o.z()) / d.z() : kTmin;
  const double tb = (hmin - o.z()) / d.z();
  if (ta >= tbest) return false;
  auto f = [&](double t) {
    const V3 q = o + t * d;
    return q.z() - p.soil_z - p.relief.height(q.x() - p.c.x(), q.y() - p.c.y());
  };
  constexpr int kSteps = 10;
  double tprev = ta;
  double fprev = f(ta);
  if (fprev < 0.0) return false;
  for (int i = 1; i <= kSteps; ++i) {
    const double t = ta + (tb - ta) * i / kSteps;
    const double ft = f(t);
    if (ft < 0.0) {
      double lo = tprev, hi = t;
      for (int k = 0; k < 10; ++k) {
        const double mid = 0.5 * (lo + hi);
        (f(mid) >= 0.0 ? lo : hi) = mid;
      }
      const double th = 0.5 * (lo + hi);
      if (th >= tbest) return false;
      const V3 q = o + th * d;
      const double X = q.x() - p.c.x(), Y = q.y() - p.c.y();
      if (X * X + Y * Y > p.soil_r * p.soil_r) return false;
      const V2 g = p.relief.gradient(X, Y);
      n_out = V3(-g.x(), -g.y(), 1.0).normalized();
      t_out = th;
      return true;
    }
    tprev = t;
    fprev = ft;
  }
  return false;
}

void intersect_pot(const V3& o, const V3& d, const PotModel& p, Hit& hit) {
  if (ray_near_axis(o, d, p.c, p.rim_r)) {
    double t;
    V3 n;
    const double zrim = p.ztop - p.rim_h;
    const double b = p.b();
    const double a_out = p.rb - b * p.z0;
    auto pot_or_label = [&](double tt) {
      return p.on_label(o + tt * d) ? Material::Label : Material::Pot;
    };
    if (hit_cone(o, d, p.c, a_out, b, p.z0, zrim, hit.t, t, n)) hit = {t, n, Material::Pot, &p};
    if (hit_cone(o, d, p.c, p.rim_r, 0.0, zrim, p.ztop, hit.t, t, n))
      hit = {t, n, pot_or_label(t), &p};
    if (hit_annulus(o, d, p.c, p.ztop, p.r_in(p.ztop), p.rim_r, hit.t, t))
      hit = {t, V3::UnitZ(), pot_or_label(t), &p};
    if (hit_annulus(o, d, p.c, zrim, p.r_out(zrim), p.rim_r, hit.t, t))
      hit = {t, -V3::UnitZ(), Material::Pot, &p};
    if (hit_cone(o, d, p.c, a_out - p.thick, b, p.soil_z - 0.02, p.ztop, hit.t, t, n))
      hit = {t, n, Material::Pot, &p};
    if (hit_soil(o, d, p, hit.t, t, n)) hit = {t, n, Material::Soil, &p};
  }
  if (p.plant && hit_sphere(o, d, p.plant_bs_c, p.plant_bs_r)) {
    double t;
    V3 n;
    if (hit_cone(o, d, p.stem_xy, p.stem_r, 0.0, p.soil_z - 0.02, p.stem_top, hit.t, t, n))
      hit = {t, n, Material::Stem, &p};
    for (const auto& e : p.leaves) {
      if (hit_ellipsoid(o, d, e, hit.t, t, n)) hit = {t, n, Material::Leaf, &p};
    }
  }
}

Relief make_relief(std::mt19937_64& rng, double peak_to_peak) {
  Relief r;
  constexpr int kWaves = 7;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> amps;
  double sum = 0.0;
  for (int i = 0; i < kWaves; ++i) {
    const double wavelength = 0.02 + 0.08 * u01(rng);  // 2..10 cm
    const double dir = 2.0 * M_PI * u01(rng);
    const double k = 2.0 * M_PI / wavelength;
    const double amp = 0.3 + u01(rng);
    r.waves.push_back({k * std::cos(dir), k * std::sin(dir), 2.0 * M_PI * u01(rng), amp});
    sum += amp;
  }
  for (auto& w : r.waves) w.amp *= 0.5 * peak_to_peak / sum;
  return r;
}

PotModel make_pot(const SceneParams& s, const V2& c, std::mt19937_64& rng, bool with_plant) {
  PotModel p;
  p.c = c;
  p.z0 = s.table_z;
  p.ztop = s.table_z + s.pot.height_m;
  p.rt = 0.5 * s.pot.top_diameter_m;
  p.rb = 0.5 * s.pot.bottom_diameter_m;
  p.thick = s.pot.wall_thickness_m;
  p.rim_r = p.rt + s.pot.rim_width_m;
  p.rim_h = s.pot.rim_height_m;
  p.soil_z = s.table_z + s.soil_surface_height_m;
  p.soil_r = p.r_in(p.soil_z);
  p.relief = make_relief(rng, s.soil_relief_m);
  if (s.reference_patch) {
    p.label = true;
    p.label_half_width = 0.5 * s.reference_patch_width_m;
    p.label_z_hi = p.ztop + 1e-6;
    p.label_z_lo = p.ztop - std::min(p.rim_h, s.reference_patch_height_m);
  }
  if (!with_plant || !s.plant.enabled) return p;
  const auto& pl = s.plant;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  p.plant = true;
  const double ang = 2.0 * M_PI * u01(rng);
  const double off = pl.stem_offset_max_m * std::sqrt(u01(rng));
  p.stem_xy = c + off * V2(std::cos(ang), std::sin(ang));
  p.stem_r = pl.stem_radius_m;
  p.stem_top = p.soil_z + pl.stem_height_m;
  double reach = 0.0;
  for (int i = 0; i < pl.leaves; ++i) {
    const double frac = std::clamp(
        pl.leaf_height_min + (1.0 - pl.leaf_height_min) * (i + 0.5) / std::max(1, pl.leaves) +
            0.05 * (u01(rng) - 0.5),
        0.0, 1.0);
    const double z_att = p.soil_z + frac * pl.stem_height_m;
    const double az = i * 2.39996 + 0.6 * (u01(rng) - 0.5);
    const double droop = -0.1 + 0.6 * u01(rng);
    const double len = pl.leaf_length_m * (0.7 + 0.5 * u01(rng)) * (1.2 - 0.4 * frac);
    const V3 dir(std::cos(az), std::sin(az), 0.0);
    const V3 e1 = (std::cos(droop) * dir - std::sin(droop) * V3::UnitZ()).normalized();
    const V3 e2(-std::sin(az), std::cos(az), 0.0);
    const V3 e3 = e1.cross(e2);
    Ellipsoid e;
    e.R.col(0) = e1;
    e.R.col(1) = e2;
    e.R.col(2) = e3;
    e.c = V3(p.stem_xy.x(), p.stem_xy.y(), z_att) + 0.5 * len * e1;
    e.inv_axes =
        V3(2.0 / len, 2.0 / (pl.leaf_width_m * (0.8 + 0.4 * u01(rng))), 2.0 / pl.leaf_thickness_m);
    p.leaves.push_back(e);
    reach = std::max(reach, len);
  }
  p.plant_bs_c = V3(p.stem_xy.x(), p.stem_xy.y(), p.soil_z + 0.5 * pl.stem_height_m);
  p.plant_bs_r = std::hypot(0.5 * pl.stem_height_m + 0.02, reach + 0.02);
  return p;
}

struct Scene {
  std::vector<PotModel> pots;
  SceneParams params;
};

Scene build_scene(const SceneParams& s) {
  Scene sc;
  sc.params = s;
  std::mt19937_64 rng(0x5eedULL * (static_cast<std::uint64_t>(s.seed) + 1));
  sc.pots.push_back(make_pot(s, s.pot_center, rng, true));
  if (s.neighbour) {
    sc.pots.push_back(make_pot(s, s.pot_center + V2(s.neighbour_offset_x_m, 0.0), rng, true));
  }
  return sc;
}

Hit cast(const Scene& sc, const V3& o, const V3& d) {
  const auto& s = sc.params;
  Hit hit;
  if (std::abs(d.z()) > 1e-12) {
    const double tf = (s.table_z - s.floor_drop_m - o.z()) / d.z();
    if (tf > kTmin && tf < hit.t) hit = {tf, V3::UnitZ(), Material::Floor, nullptr};
    const double tt = (s.table_z - o.z()) / d.z();
    if (tt > kTmin && tt < hit.t) {
      const V3 q = o + tt * d;
      if (std::abs(q.x()) <= s.table_half_width_m && q.y() >= s.table_y_min_m &&
          q.y() <= s.table_y_max_m) {
        hit = {tt, V3::UnitZ(), Material::Table, nullptr};
      }
    }
  }
  if (s.back_wall && d.y() > 1e-12) {
    const double tw = (s.pot_center.y() + s.wall_distance_m - o.y()) / d.y();
    if (tw > kTmin && tw < hit.t) hit = {tw, -V3::UnitY(), Material::Wall, nullptr};
  }
  for (const auto& p : sc.pots) intersect_pot(o, d, p, hit);
  return hit;
}

/// Deterministic value noise in [-1, 1] on a 3 mm lattice (soil texture).
double lattice_noise(double x, double y, std::uint64_t seed) {
  const auto ix = static_cast<std::int64_t>(std::floor(x / 0.003));
  const auto iy = static_cast<std::int64_t>(std::floor(y / 0.003));
  std::uint64_t h = seed ^ (static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ULL) ^
                    (static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4FULL);
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  return static_cast<double>(h % 2001) / 1000.0 - 1.0;
}

/// sRGB transfer function: 8-bit-scale encoded value (0..255) <-> linear (0..1).
double srgb_decode(double c255) {
  const double c = c255 / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double srgb_encode(double lin) {
  const double c = std::clamp(lin, 0.0, 1.0);
  return 255.0 * (c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055);
}
V3 decode(const V3& c255) { return {srgb_decode(c255[0]), srgb_decode(c255[1]), srgb_decode(c255[2])}; }

/// Linear reflectance (0..1 per channel) of a material, before its texture grain. The soil's
/// comes from the world (SceneParams::soil_reflectance) when the scene has it; otherwise from
/// `wetness` as a blend of a dry and a wet colour (the render CLI and the perception benches).
V3 reflectance(Material m, const SceneParams& s) {
  switch (m) {
    case Material::Floor:
      return decode({105, 105, 110});
    case Material::Table:
      return decode({170, 160, 145});
    case Material::Wall:
      return decode({205, 205, 200});
    case Material::Pot:
      return decode({60, 60, 66});
    case Material::Label:
      return decode({240, 240, 238});
    case Material::Soil: {
      if (s.soil_reflectance) {
        return V3((*s.soil_reflectance)[0], (*s.soil_reflectance)[1], (*s.soil_reflectance)[2]);
      }
      const V3 dry(150, 118, 88), wet(62, 45, 33);
      return decode(dry + std::clamp(s.wetness, 0.0, 1.0) * (wet - dry));
    }
    case Material::Stem:
      return decode({80, 125, 55});
    case Material::Leaf:
      return decode({45, 120, 40});
    default:
      return {0, 0, 0};
  }
}

/// The texture grain of a material at point q (a factor on its reflectance).
double grain(Material m, const V3& q, std::uint64_t seed) {
  return m == Material::Soil ? 1.0 + 0.12 * lattice_noise(q.x(), q.y(), seed)  // clods, grains
                             : 1.0;
}

/// Radiance in linear light (reflectance x illuminance x shading), then the camera's sRGB
/// encoding, 0..255.
std::array<float, 3> shade(Material m, double shading, const SceneParams& scene) {
  const V3 lin = reflectance(m, scene) * (scene.light_gain * shading);
  return {static_cast<float>(srgb_encode(lin[0])), static_cast<float>(srgb_encode(lin[1])),
          static_cast<float>(srgb_encode(lin[2]))};
}

std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ULL + b + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// xoshiro256** seeded by splitmix64: fast, reproducible per seed.
class FastRng {
 public:
  explicit FastRng(std::uint64_t seed) {
    for (auto& x : s_) {
      seed += 0x9E3779B97F4A7C15ULL;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      x = z ^ (z >> 31);
    }
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Standard normal (Marsaglia polar method).
  double gauss() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double a, b, s;
    do {
      a = 2.0 * uniform() - 1.0;
      b = 2.0 * uniform() - 1.0;
      s = a * a + b * b;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = b * m;
    has_spare_ = true;
    return a * m;
  }
  /// Unit-variance, zero-mean approximation of a normal (sum of four uniforms, |x| <= 3.46);
  /// used for the 8-bit colour noise.
  float approx_gauss() {
    const std::uint64_t r = next();
    const auto s =
        static_cast<float>((r & 0xFFFF) + ((r >> 16) & 0xFFFF) + ((r >> 32) & 0xFFFF) + (r >> 48));
    return (s * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace

Intrinsics Intrinsics::d435(std::uint32_t width, std::uint32_t height) {
  Intrinsics k;
  if (width == 640 && height == 480) {
    return k;
  }
  if (width == 848 && height == 480) {
    k.width = 848;
    k.fx = k.fy = 424.0;
    k.cx = 423.5;
    k.cy = 240.0;
    return k;
  }
  throw std::invalid_argument("D435 depth intrinsics exist for 640x480 and 848x480 only");
}

double wetness_from_vwc(double vwc, double field_capacity, double wilting_point) {
  if (!(field_capacity > wilting_point) || !std::isfinite(vwc)) return 0.5;
  return std::clamp((vwc - wilting_point) / (field_capacity - wilting_point), 0.0, 1.0);
}

void plant_from_growth(double area, double height, PlantParams& plant) {
  if (!std::isfinite(area) || !(area > 0.0) || !std::isfinite(height) || !(height > 0.0)) return;
  const int n = std::clamp(static_cast<int>(std::lround(4.0 + 100.0 * area)), 3, 14);
  // make_pot draws each leaf's length as L (0.7 + 0.5 u)(1.2 - 0.4 frac) and its width as
  // 0.57 L (0.8 + 0.4 u): the expected area of one is pi/4 x 0.57 x 0.95 x 0.93 L^2.
  constexpr double kWidthRatio = 0.57;
  const double per_leaf = M_PI / 4.0 * kWidthRatio * 0.95 * 0.93;
  const double len = std::sqrt(area / (n * per_leaf));
  plant.enabled = true;
  plant.leaves = n;
  plant.leaf_length_m = len;
  plant.leaf_width_m = kWidthRatio * len;
  plant.stem_height_m = height;
}

std::string apply_container(const ContainerScene& t, SceneParams& s) {
  const double h = t.pot_height_m, top = t.pot_top_diameter_m, bottom = t.pot_bottom_diameter_m,
               soil = t.soil_surface_height_m;
  if (!std::isfinite(h) || !(h > 0.02) || h > 1.0) return "pot_height_m out of range";
  if (!std::isfinite(top) || !(top > 0.02) || top > 1.0) return "pot_top_diameter_m out of range";
  if (!std::isfinite(soil) || soil < 0.0 || soil >= h) return "soil_surface_height_m out of range";
  for (double r : t.soil_reflectance) {
    if (!std::isfinite(r) || r < 0.0 || r > 1.0) return "soil_reflectance out of range";
  }
  const auto& rho = t.soil_reflectance;
  // A world that publishes optics must say how bright the workstation is.
  const bool optics = rho[0] + rho[1] + rho[2] > 0.0;
  if (optics && (!std::isfinite(t.light_gain) || !(t.light_gain > 0.0) || t.light_gain > 3.0)) {
    return "light_gain out of range";
  }
  s.pot.height_m = h;
  s.pot.top_diameter_m = top;
  s.pot.bottom_diameter_m =
      std::isfinite(bottom) && bottom > 0.02 && bottom <= top ? bottom : 0.75 * top;
  s.soil_surface_height_m = soil;
  s.wetness = wetness_from_vwc(t.vwc, t.field_capacity, t.wilting_point);
  if (optics) {
    s.soil_reflectance = rho;
    s.light_gain = t.light_gain;
  }
  if (!std::isfinite(t.leaf_area_m2) || t.leaf_area_m2 < 0.0 || t.leaf_area_m2 > 2.0) {
    return "leaf_area_m2 out of range";
  }
  if (!std::isfinite(t.plant_height_m) || t.plant_height_m < 0.0 || t.plant_height_m > 1.0) {
    return "plant_height_m out of range";
  }
  s.seed = t.seed;
  plant_from_growth(t.leaf_area_m2, t.plant_height_m, s.plant);
  return {};
}

SimRenderer::SimRenderer(Intrinsics intrinsics, NoiseParams noise)
    : intrinsics_(intrinsics), noise_(noise) {
  if (intrinsics_.width == 0 || intrinsics_.height == 0 || !(intrinsics_.fx > 0) ||
      !(intrinsics_.fy > 0)) {
    throw std::invalid_argument("SimRenderer: bad intrinsics");
  }
}

SceneTruth SimRenderer::truth(const SceneParams& s) {
  std::mt19937_64 rng(0x5eedULL * (static_cast<std::uint64_t>(s.seed) + 1));
  const PotModel p = make_pot(s, s.pot_center, rng, true);
  SceneTruth t;
  double sum = 0.0, zmin = kInf, zmax = -kInf;
  int n = 0;
  constexpr int kGrid = 80;
  for (int i = 0; i <= kGrid; ++i) {
    for (int j = 0; j <= kGrid; ++j) {
      const double x = p.soil_r * (2.0 * i / kGrid - 1.0), y = p.soil_r * (2.0 * j / kGrid - 1.0);
      if (x * x + y * y > p.soil_r * p.soil_r) continue;
      const double z = p.soil_z + p.relief.height(x, y);
      sum += z;
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
      ++n;
    }
  }
  const double zmean = sum / std::max(1, n);
  t.soil_center = V3(p.c.x(), p.c.y(), zmean);
  t.g_min = V3(p.c.x(), p.c.y() - p.soil_r, zmean);
  t.soil_radius_m = p.soil_r;
  t.soil_z_min_m = zmin;
  t.soil_z_max_m = zmax;
  t.rim_z_m = p.ztop;
  t.rim_outer_radius_m = p.rim_r;
  t.stem_xy = p.plant ? p.stem_xy : V2::Constant(std::numeric_limits<double>::quiet_NaN());
  t.stem_radius_m = p.plant ? p.stem_r : 0.0;
  if (p.plant) {
    // The stem as intersect_pot casts it, the leaves as the same ellipsoids.
    t.plant.present = true;
    t.plant.stem_xy = p.stem_xy;
    t.plant.stem_radius_m = p.stem_r;
    t.plant.stem_z_lo = p.soil_z - 0.02;
    t.plant.stem_z_hi = p.stem_top;
    for (const auto& e : p.leaves) {
      LeafTruth l;
      l.center = e.c;
      l.axes = e.R;
      l.semi_axes = e.inv_axes.cwiseInverse();
      t.plant.leaves.push_back(l);
    }
  }
  t.wetness = s.wetness;
  return t;
}

CleanFrame SimRenderer::render_clean(const SceneParams& scene,
                                     const Eigen::Isometry3d& T_base_camera) const {
  const Scene sc = build_scene(scene);
  const auto W = intrinsics_.width, H = intrinsics_.height;
  const std::size_t N = static_cast<std::size_t>(W) * H;
  CleanFrame cf;
  cf.width = W;
  cf.height = H;
  cf.T_base_camera = T_base_camera;
  cf.depth.assign(N, 0.0f);
  cf.cos_view.assign(N, 1.0f);
  cf.colour.assign(N, {0.0f, 0.0f, 0.0f});
  cf.material.assign(N, static_cast<std::uint8_t>(Material::None));
  cf.shading.assign(N, 0.0f);
  const V3 o = T_base_camera.translation();
  const Eigen::Matrix3d R = T_base_camera.linear();
  const std::uint64_t tex_seed = mix_seed(scene.seed, 77);
  for (std::uint32_t v = 0; v < H; ++v) {
    for (std::uint32_t u = 0; u < W; ++u) {
      const V3 dc((u - intrinsics_.cx) / intrinsics_.fx, (v - intrinsics_.cy) / intrinsics_.fy,
                  1.0);
      const V3 d = R * dc;  // t along d is the optical-frame depth z
      const Hit h = cast(sc, o, d);
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      if (h.m == Material::None) continue;
      const V3 q = o + h.t * d;
      const double c = std::abs(h.n.dot(d)) / d.norm();
      cf.depth[i] = static_cast<float>(h.t);
      cf.cos_view[i] = static_cast<float>(c);
      // Ambient plus light along the view, on the material's grain.
      const double shading = grain(h.m, q, tex_seed) * (0.6 + 0.4 * c);
      cf.material[i] = static_cast<std::uint8_t>(h.m);
      cf.shading[i] = static_cast<float>(shading);
      cf.colour[i] = shade(h.m, shading, scene);
    }
  }
  cf.truth = truth(scene);
  return cf;
}

Frame SimRenderer::add_noise(const CleanFrame& cf, std::uint64_t scene_seed,
                             std::uint64_t frame_seed) const {
  const auto W = cf.width, H = cf.height;
  const std::size_t N = static_cast<std::size_t>(W) * H;
  if (W != intrinsics_.width || H != intrinsics_.height || cf.depth.size() != N ||
      cf.cos_view.size() != N || cf.colour.size() != N) {
    throw std::invalid_argument("SimRenderer::add_noise: clean frame of another size");
  }
  FastRng rng(mix_seed(scene_seed, frame_seed));
  const bool noisy = noise_.enabled;
  const bool rgb_noise = noisy && noise_.rgb_sigma > 0.0;
  std::vector<Rgb> rgb(N, Rgb{0, 0, 0});
  const float rgb_sigma = static_cast<float>(noise_.rgb_sigma);
  for (std::size_t i = 0; i < N; ++i) {
    if (cf.depth[i] <= 0.0f) continue;
    for (int k = 0; k < 3; ++k) {
      float c = cf.colour[i][k];
      if (rgb_noise) c += rgb_sigma * rng.approx_gauss();
      rgb[i][k] = static_cast<std::uint8_t>(std::clamp(std::lround(c), 0L, 255L));
    }
  }

  const std::vector<float>& depth = cf.depth;
  std::vector<float> out = depth;
  if (noisy) {
    const double f = 0.5 * (intrinsics_.fx + intrinsics_.fy);
    const double k_sigma = noise_.subpixel / (f * noise_.baseline_m);
    const auto hole = static_cast<std::uint64_t>(noise_.hole_probability * 18446744073709551615.0);
    const auto fly =
        static_cast<std::uint64_t>(noise_.flying_pixel_probability * 18446744073709551615.0);
    for (std::uint32_t v = 0; v < H; ++v) {
      for (std::uint32_t u = 0; u < W; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * W + u;
        const float z = depth[i];
        if (z <= 0.0f) continue;
        if (cf.cos_view[i] < noise_.grazing_cos_min || rng.next() < hole) {
          out[i] = 0.0f;
          continue;
        }
        // Flying pixel: a depth edge mixes foreground and background along the ray.
        float znb = z;
        double best = noise_.edge_threshold_m;
        const std::size_t nb[4] = {u > 0 ? i - 1 : i, u + 1 < W ? i + 1 : i, v > 0 ? i - W : i,
                                   v + 1 < H ? i + W : i};
        for (std::size_t j : nb) {
          if (depth[j] > 0.0f && std::abs(depth[j] - z) > best) {
            best = std::abs(depth[j] - z);
            znb = depth[j];
          }
        }
        double zn = z;
        if (znb != z && rng.next() < fly) {
          zn = z + (0.15 + 0.7 * rng.uniform()) * (znb - z);
        }
        out[i] = static_cast<float>(zn + zn * zn * k_sigma * rng.gauss());
      }
    }
  }

  Frame fr;
  fr.intrinsics = intrinsics_;
  fr.T_base_camera = cf.T_base_camera;
  fr.truth = cf.truth;
  fr.cloud.width = W;
  fr.cloud.height = H;
  fr.cloud.xyz.resize(N);
  fr.cloud.rgb = std::move(rgb);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float zmin = static_cast<float>(intrinsics_.depth_min_m);
  const float zmax = static_cast<float>(intrinsics_.depth_max_m);
  const float ifx = static_cast<float>(1.0 / intrinsics_.fx);
  const float ify = static_cast<float>(1.0 / intrinsics_.fy);
  const float cx = static_cast<float>(intrinsics_.cx), cy = static_cast<float>(intrinsics_.cy);
  for (std::uint32_t v = 0; v < H; ++v) {
    const float ry = (static_cast<float>(v) - cy) * ify;
    for (std::uint32_t u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const float z = out[i];
      if (!(z >= zmin) || z > zmax) {
        fr.cloud.xyz[i] = Eigen::Vector3f(nan, nan, nan);
        continue;
      }
      fr.cloud.xyz[i] = Eigen::Vector3f((static_cast<float>(u) - cx) * ifx * z, ry * z, z);
    }
  }
  return fr;
}

std::vector<ShadedPixel> SimRenderer::shaded_pixels(const CleanFrame& clean,
                                                    const std::vector<std::uint32_t>& indices) {
  std::vector<ShadedPixel> out;
  out.reserve(indices.size());
  const std::size_t n = std::min(clean.material.size(), clean.shading.size());
  for (const auto i : indices) {
    if (i < n) out.push_back({i, clean.material[i], clean.shading[i]});
  }
  return out;
}

void SimRenderer::reshade(const std::vector<ShadedPixel>& pixels, const SceneParams& scene,
                          std::uint64_t scene_seed, std::uint64_t frame_seed,
                          std::vector<std::uint8_t>& rgb) const {
  const std::size_t N = static_cast<std::size_t>(intrinsics_.width) * intrinsics_.height;
  if (rgb.size() != 3 * N) {
    throw std::invalid_argument("SimRenderer::reshade: image of another size");
  }
  FastRng rng(mix_seed(scene_seed, frame_seed));
  const bool noisy = noise_.enabled && noise_.rgb_sigma > 0.0;
  const float sigma = static_cast<float>(noise_.rgb_sigma);
  for (const auto& p : pixels) {
    if (p.index >= N || p.material == static_cast<std::uint8_t>(Material::None)) continue;
    const auto c = shade(static_cast<Material>(p.material), p.shading, scene);
    for (int k = 0; k < 3; ++k) {
      const float v = noisy ? c[k] + sigma * rng.approx_gauss() : c[k];
      rgb[3 * static_cast<std::size_t>(p.index) + k] =
          static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
}

Frame SimRenderer::render(const SceneParams& scene, const Eigen::Isometry3d& T_base_camera,
                          std::uint64_t frame_seed) const {
  return add_noise(render_clean(scene, T_base_camera), scene.seed, frame_seed);
}

}  // namespace iwm::camera
