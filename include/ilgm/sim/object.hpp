// ilgm/sim/object.hpp — the rigid target objects of MODEL.md §3 and their exact geometry.
//
// An ObjectModel is the immutable description of one object (shape, sizes in mu, rest
// orientation), built once from Config and shared read-only by every learner. An
// ObjectPose places it in the world for one input condition (centre o and tilt about the
// forward axis x). The queries below are analytic: the signed distance function (SDF) of a
// sphere, a capped cylinder or a box and its gradient, from which the closest surface point, the
// outward normal, ray entry and the exact distance to a line segment follow.
//
// Object frame O (origin at the object centre):
//   sphere    any orientation.
//   cylinder  the axis is local z (FCL's convention); length along z, radius in the x-y plane.
//             Rod ("cylinder"): at tilt 0 its axis is the world y axis (left–right), R_rest =
//             Rx(−90°) maps local z to world +y. Coin: at tilt 0 it lies flat, axis = world z
//             (vertical), R_rest = identity.
//   box       half extents along local x, y, z; at tilt 0 the local axes are the world axes, so
//             plate_size (forward, left, up) = (150, 150, 30) is a plate lying flat; cube side 66.
// Tilt: R_WO = Rx(tilt) · R_rest, a right-handed rotation about the forward axis x. A tilt of
// +90° turns the rod's left (+y) end up, so the rod stands vertical; it stands the coin on edge
// with its axis along −y.
//
// All shapes are convex, so the SDF is a convex, 1-Lipschitz function: its minimum along a
// segment (the capsule axis of a phalanx) is found exactly by a one-dimensional convex search.
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "ilgm/core/config.hpp"
#include "ilgm/sim/environment.hpp"
#include "ilgm/sim/types.hpp"

namespace fcl {
template <typename S>
class CollisionGeometry;
}  // namespace fcl

namespace ilgm::sim {

/// The geometric primitive of an object.
enum class ObjectShape : std::int8_t { kSphere = 0, kCylinder = 1, kBox = 2 };

/// Immutable description of one target object (MODEL.md §3). Lengths in mu.
struct ObjectModel {
  std::string name;  ///< Config::object: sphere, cylinder, coin, plate, cube
  ObjectShape shape = ObjectShape::kSphere;
  double radius_mu = 0.0;               ///< sphere and cylinder radius
  double half_length_mu = 0.0;          ///< cylinder: half its length along local z
  Vec3 half_extents_mu = Vec3::Zero();  ///< box: half sides along local x, y, z
  Mat3 R_rest_WO = Mat3::Identity();    ///< orientation at tilt 0 (object frame -> world)
  double bounding_radius_mu = 0.0;      ///< smallest sphere about the centre holding the object
};

/// Builds the object named by `config.object` with its sizes from `config` (sphere_radius,
/// cylinder_radius/cylinder_length, coin_radius/coin_thickness, plate_size, cube_side).
/// Throws InputError (key "object") for an unknown name.
ObjectModel make_object_model(const Config& config);

/// A new FCL shape for the object (fcl::Sphered, fcl::Cylinderd or fcl::Boxd) in frame O. Each
/// learner makes its own: fcl::CollisionObject's constructor writes into its geometry (the local
/// AABB), so one geometry must not be shared between threads.
std::shared_ptr<fcl::CollisionGeometry<double>> make_fcl_geometry(const ObjectModel& object);

/// Placement of an object in the world for one condition: p_W = p_centre_W + R_WO · p_O.
struct ObjectPose {
  Vec3 p_centre_W = Vec3::Zero();  ///< the object centre o, mu
  Mat3 R_WO = Mat3::Identity();    ///< object frame -> world
};

/// The object centre o (mu) of a condition: distance · u(azimuth, elevation) from the shoulder,
/// u(a, b) = (cos b cos a, −cos b sin a, sin b) (MODEL.md §1).
Vec3 object_centre_W(const Condition& condition);

/// The pose of `object` for `condition`: centre object_centre_W(condition), orientation
/// Rx(condition.tilt_rad) · object.R_rest_WO.
ObjectPose place_object(const ObjectModel& object, const Condition& condition);

/// Signed distance (mu) from p_W to the object surface: > 0 outside, < 0 inside.
double signed_distance(const ObjectModel& object, const ObjectPose& pose, const Vec3& p_W);

/// The SDF at a point together with its geometry.
struct SurfacePoint {
  double signed_distance_mu = 0.0;  ///< signed distance of the query point
  Vec3 p_surface_W = Vec3::Zero();  ///< the closest point of the object surface
  /// Outward unit normal: the SDF gradient at the query point. Outside it points from
  /// p_surface_W to the query point; inside (or on the surface) it is the normal of the nearest
  /// face (the side of a cylinder, a cap, a box face).
  Vec3 n_outward_W = Vec3::UnitZ();
};

/// Closest surface point, signed distance and outward normal for the query point p_W.
SurfacePoint closest_surface_point(const ObjectModel& object, const ObjectPose& pose,
                                   const Vec3& p_W);

/// Outward unit normal at a point of the surface (within rounding). On an edge (a cylinder rim,
/// a box edge or corner) it is the normal of one adjacent face.
Vec3 outward_normal(const ObjectModel& object, const ObjectPose& pose, const Vec3& p_surface_W);

/// Support point: the point of the object farthest along the direction u_W (not necessarily
/// unit, must be non-zero).
Vec3 support_point(const ObjectModel& object, const ObjectPose& pose, const Vec3& u_W);

/// Distance t >= 0 (mu) along the unit direction u_W from p_origin_W to where the ray enters the
/// object; 0 when the origin is inside; empty when the ray misses.
std::optional<double> ray_entry_distance(const ObjectModel& object, const ObjectPose& pose,
                                         const Vec3& p_origin_W, const Vec3& u_W);

/// Where the SDF is least along the segment a..b (the axis of a capsule).
struct SegmentProximity {
  double signed_distance_mu = 0.0;   ///< min over the segment of the SDF (to ~1e-12 relative)
  double t = 0.0;                    ///< the minimizer, p_axis = a + t (b − a), t in [0, 1]
  Vec3 p_axis_W = Vec3::Zero();      ///< the segment point closest to (deepest into) the object
  Vec3 p_surface_W = Vec3::Zero();   ///< closest surface point of p_axis_W
  Vec3 n_outward_W = Vec3::UnitZ();  ///< SDF gradient at p_axis_W (outward normal)
};

/// Exact minimum of the SDF along the segment p_a_W..p_b_W. A capsule of radius r on that axis
/// is at signed distance (signed_distance_mu − r) from the object. Where the minimum is attained
/// on a whole stretch (a segment lying flat on a face) t is the middle of that stretch.
SegmentProximity segment_proximity(const ObjectModel& object, const ObjectPose& pose,
                                   const Vec3& p_a_W, const Vec3& p_b_W);

/// True when some point of the segment p_a_W..p_b_W has SDF <= threshold_mu. Same answer as
/// segment_proximity(...).signed_distance_mu <= threshold_mu, but stops as soon as a bound
/// decides it (the per-step contact query).
bool segment_within(const ObjectModel& object, const ObjectPose& pose, const Vec3& p_a_W,
                    const Vec3& p_b_W, double threshold_mu);

/// An oriented box in the world (the palm slab): centre, axes (columns of R_WB) and half extents.
struct OrientedBox {
  Vec3 p_centre_W = Vec3::Zero();
  Mat3 R_WB = Mat3::Identity();
  Vec3 half_extents_mu = Vec3::Zero();
};

/// Bounds on min over the box of the object's SDF (the signed box–object distance when they do
/// not overlap): lower_mu <= min <= upper_mu, p_upper_W the box point where the SDF is upper_mu.
/// Alternating projections between box and object, with a separating-axis lower bound from
/// each iterate; they meet at the distance (to ~1e-12 relative) unless stopped early: as soon as
/// upper_mu <= decide_mu or lower_mu > decide_mu (the touch query; NaN: never), when the box
/// overlaps the object (then lower_mu stays −∞), or after a fixed number of iterations
/// (slow convergence where box and object meet at a small angle). Exact, closed form, for a sphere.
struct BoxProximityBounds {
  double lower_mu = 0.0;
  double upper_mu = 0.0;
  Vec3 p_upper_W = Vec3::Zero();
};
BoxProximityBounds box_proximity_bounds(
    const ObjectModel& object, const ObjectPose& pose, const OrientedBox& box,
    double decide_mu = std::numeric_limits<double>::quiet_NaN());

}  // namespace ilgm::sim
