// Objects of MODEL.md §3: construction, placement and the analytic SDF queries.
#include "ilgm/sim/object.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ilgm/core/error.hpp"
#include "ilgm/core/units.hpp"

namespace ilgm::sim {
namespace {


Mat3 rotation_x(double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  Mat3 R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}

double sign_of(double x) { return x < 0.0 ? -1.0 : 1.0; }

/// SDF value and a subgradient (a unit vector) in the object frame.
struct LocalEval {
  double sdf;
  Vec3 grad;
};

LocalEval eval_sphere(double radius, const Vec3& p) {
  const double r = p.norm();
  if (r > 0.0) return {r - radius, p / r};
  return {-radius, Vec3::UnitZ()};
}

// Capped cylinder, axis z: sdf = |max(d, 0)| + min(max(d_r, d_z), 0), d = (rho − R, |z| − H).
LocalEval eval_cylinder(double radius, double half_length, const Vec3& p) {
  // sqrt(x² + y²), not std::hypot: ~5× faster, and these magnitudes cannot overflow.
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  const Vec3 radial = rho > 0.0 ? Vec3(p.x() / rho, p.y() / rho, 0.0) : Vec3::UnitX();
  const double d_r = rho - radius;
  const double d_z = std::abs(p.z()) - half_length;
  const Vec3 axial(0.0, 0.0, sign_of(p.z()));
  if (d_r > 0.0 || d_z > 0.0) {
    const double a = std::max(d_r, 0.0), b = std::max(d_z, 0.0);
    const double out = std::sqrt(a * a + b * b);
    return {out, (a * radial + b * axial) / out};
  }
  if (d_r >= d_z) return {d_r, radial};
  return {d_z, axial};
}

// Box: sdf = |max(q, 0)| + min(max_k q_k, 0), q = |p| − h.
LocalEval eval_box(const Vec3& half, const Vec3& p) {
  const Vec3 q = p.cwiseAbs() - half;
  const Vec3 sgn(sign_of(p.x()), sign_of(p.y()), sign_of(p.z()));
  const Vec3 q_pos = q.cwiseMax(0.0);
  const double out = q_pos.norm();
  if (out > 0.0) return {out, sgn.cwiseProduct(q_pos) / out};
  int k = 0;
  q.maxCoeff(&k);
  Vec3 g = Vec3::Zero();
  g[k] = sgn[k];
  return {q[k], g};
}

/// Dispatches on the shape once; `fn` is called with the shape's evaluator so the inner loops
/// of the searches are specialized per shape.
template <typename Fn>
auto with_local_sdf(const ObjectModel& object, Fn&& fn) {
  switch (object.shape) {
    case ObjectShape::kSphere: {
      const double r = object.radius_mu;
      return fn([r](const Vec3& p) { return eval_sphere(r, p); });
    }
    case ObjectShape::kCylinder: {
      const double r = object.radius_mu, h = object.half_length_mu;
      return fn([r, h](const Vec3& p) { return eval_cylinder(r, h, p); });
    }
    case ObjectShape::kBox:
    default: {
      const Vec3 half = object.half_extents_mu;
      return fn([half](const Vec3& p) { return eval_box(half, p); });
    }
  }
}

LocalEval eval_local(const ObjectModel& object, const Vec3& p_O) {
  return with_local_sdf(object, [&](auto&& sdf) { return sdf(p_O); });
}

Vec3 to_object(const ObjectPose& pose, const Vec3& p_W) {
  return pose.R_WO.transpose() * (p_W - pose.p_centre_W);
}

// ---- exact convex minimization of f(t) = sdf(a + t e) over t in [0, 1] ------------------------
//
// f is convex and |e|-Lipschitz, f'(t) = grad·e is a subgradient. The search keeps a bracket
// [lo, hi] with f'(lo) < 0 < f'(hi); the tangents at its ends meet below the minimum, which gives
// a lower bound; the least value seen is an upper bound. The next point is the tangents'
// intersection (exact in one step where f is piecewise linear), safeguarded by bisection.

struct SearchPoint {
  double t;
  double f;
  double slope;  // f'(t)
};

enum class SearchGoal { kMinimize, kBelowThreshold };

struct SearchResult {
  SearchPoint best;   // least f seen (the minimizer when minimizing)
  double lower;       // lower bound on min f
  bool flat_at_best;  // f' vanished at `best`: a stretch of minima may surround it
};

constexpr double kValueTolerance = 1e-12;  // relative to (1 + |f|): stop when the gap is below
constexpr double kSlopeZero = 1e-12;       // relative to (1 + |e|): f' this small counts as 0
constexpr int kMaxSearchIterations = 100;
constexpr int kMaxBoxIterations = 200;

template <typename Sdf>
SearchResult convex_segment_search(const Sdf& sdf, const Vec3& a, const Vec3& e, SearchGoal goal,
                                   double threshold) {
  const double len = e.norm();
  const double slope_zero = kSlopeZero * (1.0 + len);
  auto at = [&](double t) {
    const LocalEval ev = sdf(a + t * e);
    return SearchPoint{t, ev.sdf, ev.grad.dot(e)};
  };
  SearchPoint p0 = at(0.0);
  if (len == 0.0) return {p0, p0.f, false};
  if (goal == SearchGoal::kBelowThreshold && p0.f <= threshold) return {p0, -HUGE_VAL, false};
  if (p0.slope >= -slope_zero) return {p0, p0.f, std::abs(p0.slope) <= slope_zero};
  SearchPoint p1 = at(1.0);
  if (goal == SearchGoal::kBelowThreshold && p1.f <= threshold) return {p1, -HUGE_VAL, false};
  if (p1.slope <= slope_zero) return {p1, p1.f, std::abs(p1.slope) <= slope_zero};

  SearchPoint lo = p0, hi = p1;
  SearchPoint best = p0.f <= p1.f ? p0 : p1;
  double lower = -HUGE_VAL;
  double previous_width = 2.0;  // the first step takes the cut
  for (int it = 0; it < kMaxSearchIterations; ++it) {
    // Tangent lines f(lo) + s_lo (t − lo) and f(hi) + s_hi (t − hi) meet at t_cut.
    const double denom = hi.slope - lo.slope;  // > 0
    double t_cut = (lo.f - hi.f + hi.slope * hi.t - lo.slope * lo.t) / denom;
    t_cut = std::clamp(t_cut, lo.t, hi.t);
    lower = std::max(lower, lo.f + lo.slope * (t_cut - lo.t));
    if (goal == SearchGoal::kBelowThreshold && lower > threshold) break;
    if (best.f - lower <= kValueTolerance * (1.0 + std::abs(best.f))) break;
    const double width = hi.t - lo.t;
    if (width <= 1e-15) break;
    // Safeguard: bisect when the last step did not halve the bracket; keep off its ends.
    const double margin = 0.01 * width;
    const double t_next = std::clamp(width > 0.5 * previous_width ? 0.5 * (lo.t + hi.t) : t_cut,
                                     lo.t + margin, hi.t - margin);
    previous_width = width;
    const SearchPoint m = at(t_next);
    if (m.f < best.f) best = m;
    if (goal == SearchGoal::kBelowThreshold && m.f <= threshold) return {m, -HUGE_VAL, false};
    if (std::abs(m.slope) <= slope_zero) return {m, m.f, true};
    if (m.slope < 0.0)
      lo = m;
    else
      hi = m;
  }
  return {best, lower, false};
}

/// Where f' vanishes on a whole stretch around t_in (a segment lying flat on a face), the
/// middle of that stretch. f' is nondecreasing, so each end is found by bisection on its sign.
template <typename Sdf>
double flat_stretch_middle(const Sdf& sdf, const Vec3& a, const Vec3& e, double t_in,
                           double slope_zero) {
  auto slope = [&](double t) { return sdf(a + t * e).grad.dot(e); };
  // Left end: the least t with f'(t) >= −slope_zero; right end: the largest with f' <= slope_zero.
  double left = 0.0;
  if (slope(0.0) < -slope_zero) {
    double lo = 0.0, hi = t_in;
    for (int i = 0; i < 60 && hi - lo > 1e-14; ++i) {
      const double m = 0.5 * (lo + hi);
      (slope(m) < -slope_zero ? lo : hi) = m;
    }
    left = hi;
  }
  double right = 1.0;
  if (slope(1.0) > slope_zero) {
    double lo = t_in, hi = 1.0;
    for (int i = 0; i < 60 && hi - lo > 1e-14; ++i) {
      const double m = 0.5 * (lo + hi);
      (slope(m) > slope_zero ? hi : lo) = m;
    }
    right = lo;
  }
  return 0.5 * (left + right);
}

}  // namespace

// ---- construction and placement -------------------------------------------------------------

ObjectModel make_object_model(const Config& config) {
  ObjectModel m;
  m.name = config.object;
  if (config.object == "sphere") {
    m.shape = ObjectShape::kSphere;
    m.radius_mu = config.sphere_radius;
    m.bounding_radius_mu = m.radius_mu;
  } else if (config.object == "cylinder" || config.object == "coin") {
    const bool rod = config.object == "cylinder";
    m.shape = ObjectShape::kCylinder;
    m.radius_mu = rod ? config.cylinder_radius : config.coin_radius;
    m.half_length_mu = 0.5 * (rod ? config.cylinder_length : config.coin_thickness);
    m.R_rest_WO = rod ? rotation_x(-0.5 * kPi) : Mat3::Identity();
    m.bounding_radius_mu = std::hypot(m.radius_mu, m.half_length_mu);
  } else if (config.object == "plate" || config.object == "cube") {
    m.shape = ObjectShape::kBox;
    const Vec3 sides = config.object == "plate"
                           ? Vec3(config.plate_size[0], config.plate_size[1], config.plate_size[2])
                           : Vec3::Constant(config.cube_side);
    m.half_extents_mu = 0.5 * sides;
    m.bounding_radius_mu = m.half_extents_mu.norm();
  } else {
    throw InputError(
        SourceLocation{"", 0, "object"},
        "unknown object '" + config.object + "' (expected sphere, cylinder, coin, plate or cube)");
  }
  return m;
}

std::shared_ptr<fcl::CollisionGeometry<double>> make_fcl_geometry(const ObjectModel& object) {
  switch (object.shape) {
    case ObjectShape::kSphere:
      return std::make_shared<fcl::Sphered>(object.radius_mu);
    case ObjectShape::kCylinder:
      return std::make_shared<fcl::Cylinderd>(object.radius_mu, 2.0 * object.half_length_mu);
    case ObjectShape::kBox:
      break;
  }
  return std::make_shared<fcl::Boxd>(2.0 * object.half_extents_mu);
}

Vec3 object_centre_W(const Condition& condition) {
  const double a = condition.azimuth_rad, b = condition.elevation_rad;
  return condition.distance_mu *
         Vec3(std::cos(b) * std::cos(a), -std::cos(b) * std::sin(a), std::sin(b));
}

ObjectPose place_object(const ObjectModel& object, const Condition& condition) {
  return ObjectPose{object_centre_W(condition), rotation_x(condition.tilt_rad) * object.R_rest_WO};
}

// ---- point queries ---------------------------------------------------------------------------

double signed_distance(const ObjectModel& object, const ObjectPose& pose, const Vec3& p_W) {
  return eval_local(object, to_object(pose, p_W)).sdf;
}

SurfacePoint closest_surface_point(const ObjectModel& object, const ObjectPose& pose,
                                   const Vec3& p_W) {
  const Vec3 p_O = to_object(pose, p_W);
  const LocalEval ev = eval_local(object, p_O);
  // For a convex shape the closest surface point lies along the gradient: p − sdf · grad.
  const Vec3 q_O = p_O - ev.sdf * ev.grad;
  return SurfacePoint{ev.sdf, pose.p_centre_W + pose.R_WO * q_O, pose.R_WO * ev.grad};
}

Vec3 outward_normal(const ObjectModel& object, const ObjectPose& pose, const Vec3& p_surface_W) {
  // Step a hair inside along the centre direction so that the face rule (not the outside
  // distance rule, undefined at distance 0) picks the normal.
  const Vec3 p_O = to_object(pose, p_surface_W);
  const double scale = 1.0 + object.bounding_radius_mu;
  const Vec3 p_in = p_O * (1.0 - 1e-9 * scale / std::max(p_O.norm(), 1e-300));
  return pose.R_WO * eval_local(object, p_O.norm() > 0.0 ? p_in : p_O).grad;
}

Vec3 support_point(const ObjectModel& object, const ObjectPose& pose, const Vec3& u_W) {
  const Vec3 u_O = pose.R_WO.transpose() * u_W;
  Vec3 s_O = Vec3::Zero();
  switch (object.shape) {
    case ObjectShape::kSphere:
      s_O = object.radius_mu * u_O.normalized();
      break;
    case ObjectShape::kCylinder: {
      const double rho = std::sqrt(u_O.x() * u_O.x() + u_O.y() * u_O.y());
      if (rho > 0.0) s_O.head<2>() = object.radius_mu * u_O.head<2>() / rho;
      s_O.z() = u_O.z() < 0.0 ? -object.half_length_mu : object.half_length_mu;
      break;
    }
    case ObjectShape::kBox:
      for (int k = 0; k < 3; ++k)
        s_O[k] = u_O[k] < 0.0 ? -object.half_extents_mu[k] : object.half_extents_mu[k];
      break;
  }
  return pose.p_centre_W + pose.R_WO * s_O;
}

namespace {
/// Intersects [t_lo, t_hi] with the slab |o_k + t u_k| <= h (one axis of a box or a cylinder).
bool clip_slab(double o, double u, double h, double& t_lo, double& t_hi) {
  if (u == 0.0) return std::abs(o) <= h;
  double t0 = (-h - o) / u, t1 = (h - o) / u;
  if (t0 > t1) std::swap(t0, t1);
  t_lo = std::max(t_lo, t0);
  t_hi = std::min(t_hi, t1);
  return t_lo <= t_hi;
}
}  // namespace

std::optional<double> ray_entry_distance(const ObjectModel& object, const ObjectPose& pose,
                                         const Vec3& p_origin_W, const Vec3& u_W) {
  const Vec3 o = to_object(pose, p_origin_W);
  const Vec3 u = pose.R_WO.transpose() * u_W;
  double t_lo = 0.0, t_hi = HUGE_VAL;  // the ray is t >= 0
  switch (object.shape) {
    case ObjectShape::kSphere: {
      // |o + t u|^2 = R^2 with |u| = 1.
      const double b = o.dot(u), c = o.squaredNorm() - object.radius_mu * object.radius_mu;
      const double disc = b * b - c;
      if (disc < 0.0) return std::nullopt;
      const double sq = std::sqrt(disc);
      t_lo = std::max(t_lo, -b - sq);
      t_hi = std::min(t_hi, -b + sq);
      break;
    }
    case ObjectShape::kCylinder: {
      if (!clip_slab(o.z(), u.z(), object.half_length_mu, t_lo, t_hi)) return std::nullopt;
      // Radial: |o_xy + t u_xy|^2 <= R^2.
      const double a = u.head<2>().squaredNorm();
      const double b = o.head<2>().dot(u.head<2>());
      const double c = o.head<2>().squaredNorm() - object.radius_mu * object.radius_mu;
      if (a == 0.0) {
        if (c > 0.0) return std::nullopt;
      } else {
        const double disc = b * b - a * c;
        if (disc < 0.0) return std::nullopt;
        const double sq = std::sqrt(disc);
        t_lo = std::max(t_lo, (-b - sq) / a);
        t_hi = std::min(t_hi, (-b + sq) / a);
      }
      break;
    }
    case ObjectShape::kBox:
      for (int k = 0; k < 3; ++k)
        if (!clip_slab(o[k], u[k], object.half_extents_mu[k], t_lo, t_hi)) return std::nullopt;
      break;
  }
  if (t_lo > t_hi) return std::nullopt;
  return t_lo;
}

// ---- segment queries ------------------------------------------------------------------------

SegmentProximity segment_proximity(const ObjectModel& object, const ObjectPose& pose,
                                   const Vec3& p_a_W, const Vec3& p_b_W) {
  const Vec3 a = to_object(pose, p_a_W);
  const Vec3 e = pose.R_WO.transpose() * (p_b_W - p_a_W);
  double t = 0.0;
  if (object.shape == ObjectShape::kSphere) {
    // Closed form: the segment point nearest the centre.
    const double ee = e.squaredNorm();
    t = ee > 0.0 ? std::clamp(-a.dot(e) / ee, 0.0, 1.0) : 0.0;
  } else {
    t = with_local_sdf(object, [&](auto&& sdf) {
      const SearchResult r = convex_segment_search(sdf, a, e, SearchGoal::kMinimize, 0.0);
      if (!r.flat_at_best) return r.best.t;
      return flat_stretch_middle(sdf, a, e, r.best.t, kSlopeZero * (1.0 + e.norm()));
    });
  }
  const Vec3 p_axis_O = a + t * e;
  const LocalEval ev = eval_local(object, p_axis_O);
  SegmentProximity out;
  out.signed_distance_mu = ev.sdf;
  out.t = t;
  out.p_axis_W = pose.p_centre_W + pose.R_WO * p_axis_O;
  out.p_surface_W = pose.p_centre_W + pose.R_WO * (p_axis_O - ev.sdf * ev.grad);
  out.n_outward_W = pose.R_WO * ev.grad;
  return out;
}

bool segment_within(const ObjectModel& object, const ObjectPose& pose, const Vec3& p_a_W,
                    const Vec3& p_b_W, double threshold_mu) {
  const Vec3 a = to_object(pose, p_a_W);
  const Vec3 e = pose.R_WO.transpose() * (p_b_W - p_a_W);
  if (object.shape == ObjectShape::kSphere) {
    const double ee = e.squaredNorm();
    const double t = ee > 0.0 ? std::clamp(-a.dot(e) / ee, 0.0, 1.0) : 0.0;
    return (a + t * e).norm() - object.radius_mu <= threshold_mu;
  }
  return with_local_sdf(object, [&](auto&& sdf) {
    const SearchResult r =
        convex_segment_search(sdf, a, e, SearchGoal::kBelowThreshold, threshold_mu);
    return r.best.f <= threshold_mu;
  });
}

// ---- box (palm slab) bounds -----------------------------------------------------------------

namespace {
/// Support function of the object in its own frame: max over the object of u·p.
double local_support(const ObjectModel& object, const Vec3& u) {
  switch (object.shape) {
    case ObjectShape::kSphere:
      return object.radius_mu * u.norm();
    case ObjectShape::kCylinder:
      return object.radius_mu * std::sqrt(u.x() * u.x() + u.y() * u.y()) +
             object.half_length_mu * std::abs(u.z());
    case ObjectShape::kBox:
      break;
  }
  return object.half_extents_mu.dot(u.cwiseAbs());
}
}  // namespace

BoxProximityBounds box_proximity_bounds(const ObjectModel& object, const ObjectPose& pose,
                                        const OrientedBox& box, double decide_mu) {
  // Work in the object frame O; the box has centre c, axes R_OB (columns) and half extents h.
  const Mat3 R_OB = pose.R_WO.transpose() * box.R_WB;
  const Vec3 c = to_object(pose, box.p_centre_W);
  const Vec3& h = box.half_extents_mu;
  auto to_world = [&](const Vec3& p_O) { return Vec3(pose.p_centre_W + pose.R_WO * p_O); };
  auto project_on_box = [&](const Vec3& p_O) {
    const Vec3 q_B = (R_OB.transpose() * (p_O - c)).cwiseMax(-h).cwiseMin(h);
    return Vec3(c + R_OB * q_B);
  };
  if (object.shape == ObjectShape::kSphere) {
    // Exact: the box point nearest the sphere centre.
    const Vec3 q = project_on_box(Vec3::Zero());
    const double d = q.norm() - object.radius_mu;
    return {d, d, to_world(q)};
  }
  return with_local_sdf(object, [&](auto&& sdf) {
    BoxProximityBounds out{-HUGE_VAL, HUGE_VAL, box.p_centre_W};
    // Alternating projections between the box and the object converge to a closest pair. Each
    // box point x gives an upper bound sdf(x); the direction n from the object's closest point
    // to x gives a separating-axis lower bound: min over the box of n·x' − max over the object
    // of n·y' (exact at the closest pair).
    Vec3 x = project_on_box(Vec3::Zero());
    for (int it = 0; it < kMaxBoxIterations; ++it) {
      const LocalEval ev = sdf(x);
      if (ev.sdf < out.upper_mu) {
        out.upper_mu = ev.sdf;
        out.p_upper_W = to_world(x);
      }
      if (ev.sdf <= 0.0 || out.upper_mu <= decide_mu) break;  // touching (or penetrating)
      const Vec3& n = ev.grad;
      const double box_min = n.dot(c) - h.dot((R_OB.transpose() * n).cwiseAbs());
      out.lower_mu = std::max(out.lower_mu, box_min - local_support(object, n));
      if (out.lower_mu > decide_mu) break;
      if (out.upper_mu - out.lower_mu <= kValueTolerance * (1.0 + std::abs(out.upper_mu))) break;
      const Vec3 x_next = project_on_box(x - ev.sdf * ev.grad);
      if ((x_next - x).squaredNorm() == 0.0) break;  // a fixed point: x is a closest point
      x = x_next;
    }
    return out;
  });
}

}  // namespace ilgm::sim
