// Objects of MODEL.md §3: sizes, placement, tilt, and the analytic SDF queries checked against
// hand-computed values, finite differences and brute-force sampling.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "ilgm/core/rng.hpp"
#include "ilgm/core/units.hpp"
#include "ilgm/sim/object.hpp"

namespace ilgm::sim {
namespace {


ObjectModel model_of(const std::string& name) {
  Config c;
  c.object = name;
  return make_object_model(c);
}

Vec3 random_point(Rng& rng, double half_width) {
  return Vec3(rng.uniform(-half_width, half_width), rng.uniform(-half_width, half_width),
              rng.uniform(-half_width, half_width));
}

Vec3 random_unit(Rng& rng) {
  Vec3 v;
  do v = random_point(rng, 1.0);
  while (v.norm() < 0.1 || v.norm() > 1.0);
  return v.normalized();
}

ObjectPose tilted_pose(const ObjectModel& m, double tilt_rad) {
  Condition cond;
  cond.tilt_rad = tilt_rad;
  cond.azimuth_rad = 0.3;
  cond.elevation_rad = -0.2;
  cond.distance_mu = 1000.0;
  return place_object(m, cond);
}

const char* kAllObjects[] = {"sphere", "cylinder", "coin", "plate", "cube"};

TEST(Object, SizesComeFromConfig) {
  Config c;
  c.sphere_radius = 50;
  c.cylinder_radius = 40;
  c.cylinder_length = 300;
  c.coin_radius = 30;
  c.coin_thickness = 8;
  c.plate_size = {10, 20, 4};
  c.cube_side = 12;
  c.object = "sphere";
  EXPECT_DOUBLE_EQ(make_object_model(c).radius_mu, 50);
  c.object = "cylinder";
  const ObjectModel rod = make_object_model(c);
  EXPECT_EQ(rod.shape, ObjectShape::kCylinder);
  EXPECT_DOUBLE_EQ(rod.radius_mu, 40);
  EXPECT_DOUBLE_EQ(rod.half_length_mu, 150);
  EXPECT_DOUBLE_EQ(rod.bounding_radius_mu, std::hypot(40.0, 150.0));
  c.object = "coin";
  EXPECT_DOUBLE_EQ(make_object_model(c).half_length_mu, 4);
  c.object = "plate";
  EXPECT_TRUE(make_object_model(c).half_extents_mu.isApprox(Vec3(5, 10, 2)));
  c.object = "cube";
  EXPECT_TRUE(make_object_model(c).half_extents_mu.isApprox(Vec3(6, 6, 6)));
  c.object = "teapot";
  EXPECT_THROW(make_object_model(c), InputError);
}

TEST(Object, CentreFromSphericalCondition) {
  Condition cond;
  cond.distance_mu = 1300;
  EXPECT_TRUE(object_centre_W(cond).isApprox(Vec3(1300, 0, 0)));
  cond.azimuth_rad = kPi / 2;  // azimuth > 0 turns right: −y
  EXPECT_NEAR((object_centre_W(cond) - Vec3(0, -1300, 0)).norm(), 0, 1e-9);
  cond.azimuth_rad = 0.7;
  cond.elevation_rad = -20 * kPi / 180;  // below the shoulder
  const Vec3 o = object_centre_W(cond);
  EXPECT_NEAR(o.norm(), 1300, 1e-9);
  EXPECT_NEAR(o.z(), 1300 * std::sin(cond.elevation_rad), 1e-9);
  EXPECT_LT(o.y(), 0);
}

// The rod's axis is y at tilt 0 and turns about x: (0, cos t, sin t). Probe it with the SDF:
// points along the axis are inside up to half the length, and outside beyond.
TEST(Object, TiltRotatesTheRodAboutForwardAxis) {
  const ObjectModel rod = model_of("cylinder");
  for (double tilt_deg : {0.0, 30.0, 60.0, 90.0}) {
    const double t = tilt_deg * kPi / 180;
    const ObjectPose pose = tilted_pose(rod, t);
    const Vec3 axis(0, std::cos(t), std::sin(t));
    EXPECT_TRUE((pose.R_WO * Vec3::UnitZ()).isApprox(axis, 1e-12)) << tilt_deg;
    const Vec3& o = pose.p_centre_W;
    EXPECT_NEAR(signed_distance(rod, pose, o + 360 * axis), 10, 1e-9);
    EXPECT_NEAR(signed_distance(rod, pose, o - 340 * axis), -10, 1e-9);
    // Across the axis, in the direction perpendicular to it in the frontal plane.
    const Vec3 across(0, -std::sin(t), std::cos(t));
    EXPECT_NEAR(signed_distance(rod, pose, o + 130 * across), 30, 1e-9);
    EXPECT_NEAR(signed_distance(rod, pose, o + 130 * Vec3::UnitX()), 30, 1e-9);
  }
  // Tilt 90: standing vertical, the top cap 350 above the centre.
  const ObjectPose up = tilted_pose(rod, kPi / 2);
  EXPECT_NEAR(support_point(rod, up, Vec3::UnitZ()).z() - up.p_centre_W.z(), 350, 1e-9);
}

TEST(Object, CoinLiesFlatAndPlateToo) {
  const ObjectModel coin = model_of("coin");
  const ObjectPose pose = tilted_pose(coin, 0.0);
  const Vec3& o = pose.p_centre_W;
  EXPECT_NEAR(signed_distance(coin, pose, o + Vec3(0, 0, 40)), 15, 1e-9);   // thickness 50
  EXPECT_NEAR(signed_distance(coin, pose, o + Vec3(130, 0, 0)), 30, 1e-9);  // radius 100
  const ObjectModel plate = model_of("plate");
  const ObjectPose pp = tilted_pose(plate, 0.0);
  EXPECT_NEAR(signed_distance(plate, pp, pp.p_centre_W + Vec3(0, 0, 20)), 5, 1e-9);
  EXPECT_NEAR(signed_distance(plate, pp, pp.p_centre_W + Vec3(0, 80, 0)), 5, 1e-9);
}

TEST(Object, SignedDistanceKnownValues) {
  const ObjectPose at_origin;
  const ObjectModel sphere = model_of("sphere");
  EXPECT_NEAR(signed_distance(sphere, at_origin, Vec3(0, 200, 0)), 90, 1e-12);
  EXPECT_NEAR(signed_distance(sphere, at_origin, Vec3(10, 0, 0)), -100, 1e-12);
  // Rod in its own frame (pose identity: axis = z), r 100, half length 350.
  const ObjectModel rod = model_of("cylinder");
  EXPECT_NEAR(signed_distance(rod, at_origin, Vec3(0, 130, 0)), 30, 1e-12);
  EXPECT_NEAR(signed_distance(rod, at_origin, Vec3(0, 0, 360)), 10, 1e-12);
  EXPECT_NEAR(signed_distance(rod, at_origin, Vec3(130, 0, 390)), 50, 1e-12);  // rim: 3-4-5
  EXPECT_NEAR(signed_distance(rod, at_origin, Vec3(60, 0, 0)), -40, 1e-12);
  EXPECT_NEAR(signed_distance(rod, at_origin, Vec3(0, 0, 340)), -10, 1e-12);
  const ObjectModel cube = model_of("cube");  // half side 33
  EXPECT_NEAR(signed_distance(cube, at_origin, Vec3(43, 0, 0)), 10, 1e-12);
  EXPECT_NEAR(signed_distance(cube, at_origin, Vec3(36, 37, 0)), 5, 1e-12);   // edge
  EXPECT_NEAR(signed_distance(cube, at_origin, Vec3(35, 35, 34)), 3, 1e-12);  // corner
  EXPECT_NEAR(signed_distance(cube, at_origin, Vec3(30, 0, 0)), -3, 1e-12);
}

// The SDF gradient is the outward normal: unit, equal to the finite-difference gradient away
// from the (measure-zero) medial surface, and the closest point lies at p − sdf · n.
TEST(Object, GradientMatchesFiniteDifferencesAndClosestPointIsOnSurface) {
  Rng rng(7);
  for (const char* name : kAllObjects) {
    const ObjectModel m = model_of(name);
    const ObjectPose pose = tilted_pose(m, 0.4);
    int checked = 0;
    for (int k = 0; k < 400; ++k) {
      const Vec3 p = pose.p_centre_W + random_point(rng, 1.5 * m.bounding_radius_mu);
      const SurfacePoint s = closest_surface_point(m, pose, p);
      EXPECT_NEAR(s.n_outward_W.norm(), 1.0, 1e-12);
      EXPECT_NEAR(signed_distance(m, pose, s.p_surface_W), 0.0, 1e-9) << name;
      EXPECT_NEAR((p - s.p_surface_W).norm(), std::abs(s.signed_distance_mu), 1e-9);
      const double h = 1e-5;
      Vec3 fd;
      for (int i = 0; i < 3; ++i) {
        const Vec3 e = Vec3::Unit(i) * h;
        fd[i] = (signed_distance(m, pose, p + e) - signed_distance(m, pose, p - e)) / (2 * h);
      }
      if (std::abs(fd.norm() - 1.0) > 1e-4) continue;  // on a kink of the SDF (inside ridges)
      ++checked;
      EXPECT_NEAR((fd - s.n_outward_W).norm(), 0.0, 1e-5) << name;
    }
    EXPECT_GT(checked, 300) << name;
  }
}

TEST(Object, NormalsAtSurfacePointsAreUnitAndOutward) {
  Rng rng(8);
  for (const char* name : kAllObjects) {
    const ObjectModel m = model_of(name);
    const ObjectPose pose = tilted_pose(m, 1.1);
    for (int k = 0; k < 200; ++k) {
      const Vec3 p = pose.p_centre_W + random_point(rng, 1.5 * m.bounding_radius_mu);
      const Vec3 q = closest_surface_point(m, pose, p).p_surface_W;
      const Vec3 n = outward_normal(m, pose, q);
      EXPECT_NEAR(n.norm(), 1.0, 1e-12);
      // Outward: a small step along n leaves the object by that much (convex, face normal).
      EXPECT_NEAR(signed_distance(m, pose, q + 0.01 * n), 0.01, 1e-7) << name;
      // A step against n does not leave it (on an edge it may stay on the other face).
      EXPECT_LE(signed_distance(m, pose, q - 0.01 * n), 1e-12) << name;
    }
  }
  // Sphere: the normal is radial.
  const ObjectModel sphere = model_of("sphere");
  const ObjectPose pose;
  EXPECT_TRUE(outward_normal(sphere, pose, Vec3(0, 0, 110)).isApprox(Vec3::UnitZ()));
}

TEST(Object, SupportPointIsFarthestAndWithinBoundingSphere) {
  Rng rng(9);
  for (const char* name : kAllObjects) {
    const ObjectModel m = model_of(name);
    const ObjectPose pose = tilted_pose(m, 0.8);
    for (int k = 0; k < 100; ++k) {
      const Vec3 u = random_unit(rng);
      const Vec3 s = support_point(m, pose, u);
      EXPECT_NEAR(signed_distance(m, pose, s), 0.0, 1e-9);
      EXPECT_LE((s - pose.p_centre_W).norm(), m.bounding_radius_mu + 1e-9);
      // No surface point reaches farther along u.
      for (int j = 0; j < 20; ++j) {
        const Vec3 q = closest_surface_point(
                           m, pose, pose.p_centre_W + random_point(rng, 2 * m.bounding_radius_mu))
                           .p_surface_W;
        EXPECT_LE(u.dot(q), u.dot(s) + 1e-9);
      }
    }
  }
}

// Sphere tracing (step along the ray by the SDF, which never oversteps the surface) is an
// independent way to find where a ray enters.
TEST(Object, RayEntryAgreesWithSphereTracing) {
  Rng rng(10);
  for (const char* name : kAllObjects) {
    const ObjectModel m = model_of(name);
    const ObjectPose pose = tilted_pose(m, 0.3);
    int hits = 0, misses = 0;
    for (int k = 0; k < 300; ++k) {
      const Vec3 origin = pose.p_centre_W + random_point(rng, 1.3 * m.bounding_radius_mu);
      // Aim roughly at the object so that about half the rays hit.
      const Vec3 u =
          (pose.p_centre_W + random_point(rng, m.bounding_radius_mu) - origin).normalized();
      const auto t = ray_entry_distance(m, pose, origin, u);
      double t_trace = 0;
      bool converged = false, escaped = false;
      for (int i = 0; i < 2000; ++i) {
        const double d = signed_distance(m, pose, origin + t_trace * u);
        if (d <= 1e-9) {
          converged = true;
          break;
        }
        if (t_trace > 4 * m.bounding_radius_mu) {
          escaped = true;
          break;
        }
        t_trace += d;
      }
      if (converged) {
        ASSERT_TRUE(t.has_value()) << name;
        EXPECT_NEAR(*t, t_trace, 1e-6) << name;
        ++hits;
      } else if (escaped) {
        EXPECT_FALSE(t.has_value()) << name;
        ++misses;
      }  // else a grazing ray: tracing converges too slowly to judge
    }
    EXPECT_GT(hits, 50) << name;
    EXPECT_GT(misses, 20) << name;
  }
  const ObjectModel sphere = model_of("sphere");
  EXPECT_NEAR(*ray_entry_distance(sphere, ObjectPose{}, Vec3(0, 0, -300), Vec3::UnitZ()), 190,
              1e-12);
  EXPECT_FALSE(ray_entry_distance(sphere, ObjectPose{}, Vec3(0, 0, -300), -Vec3::UnitZ()));
  EXPECT_EQ(*ray_entry_distance(sphere, ObjectPose{}, Vec3(0, 0, 0), Vec3::UnitX()), 0.0);
}

// The exact segment search against dense sampling, and the early-exit query against it.
TEST(Object, SegmentProximityIsTheMinimumAlongTheSegment) {
  Rng rng(11);
  for (const char* name : kAllObjects) {
    const ObjectModel m = model_of(name);
    const ObjectPose pose = tilted_pose(m, 0.6);
    for (int k = 0; k < 150; ++k) {
      const Vec3 a = pose.p_centre_W + random_point(rng, 1.3 * m.bounding_radius_mu);
      const Vec3 b = a + 100 * random_unit(rng);
      const SegmentProximity sp = segment_proximity(m, pose, a, b);
      double sampled = HUGE_VAL;
      for (int i = 0; i <= 2000; ++i)
        sampled = std::min(sampled, signed_distance(m, pose, a + (i / 2000.0) * (b - a)));
      // The sampled minimum is an upper bound; it is within one sampling step (Lipschitz 1).
      EXPECT_LE(sp.signed_distance_mu, sampled + 1e-10 * (1 + std::abs(sampled))) << name;
      EXPECT_GE(sp.signed_distance_mu, sampled - 100.0 / 2000) << name;
      EXPECT_NEAR(signed_distance(m, pose, sp.p_axis_W), sp.signed_distance_mu, 1e-9);
      EXPECT_TRUE(sp.p_axis_W.isApprox(a + sp.t * (b - a), 1e-12));
      EXPECT_NEAR(signed_distance(m, pose, sp.p_surface_W), 0.0, 1e-9);
      for (double offset : {-1e-3, 1e-3, 0.5, -0.5, 5.0})
        EXPECT_EQ(segment_within(m, pose, a, b, sp.signed_distance_mu + offset), offset > 0)
            << name << " offset " << offset;
    }
  }
}

TEST(Object, SegmentLyingFlatOnAFaceTouchesAtTheMiddleOfTheStretch) {
  const ObjectModel cube = model_of("cube");  // half side 33
  const ObjectPose pose;
  // 40 above the top face, from x = −10 to x = 90: over the face for x in [−10, 33].
  const SegmentProximity sp = segment_proximity(cube, pose, Vec3(-10, 0, 73), Vec3(90, 0, 73));
  EXPECT_NEAR(sp.signed_distance_mu, 40, 1e-9);
  EXPECT_NEAR(sp.p_axis_W.x(), 0.5 * (-10 + 33), 1e-6);
  EXPECT_TRUE(sp.n_outward_W.isApprox(Vec3::UnitZ(), 1e-12));
}

TEST(Object, BoxBoundsBracketTheMinimum) {
  Rng rng(12);
  for (const char* name : kAllObjects) {
    const ObjectModel m = model_of(name);
    const ObjectPose pose = tilted_pose(m, 0.9);
    int converged = 0;
    for (int k = 0; k < 60; ++k) {
      OrientedBox box;
      // Half of the boxes anywhere near (many overlap the object), half farther out.
      box.p_centre_W =
          pose.p_centre_W +
          (k % 2 == 0 ? random_point(rng, 1.5 * m.bounding_radius_mu)
                      : Vec3((m.bounding_radius_mu + rng.uniform(60, 160)) * random_unit(rng)));
      const Vec3 ax = random_unit(rng);
      box.R_WB = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), ax).toRotationMatrix();
      box.half_extents_mu = Vec3(78, 75, 15);
      const BoxProximityBounds b = box_proximity_bounds(m, pose, box);
      double sampled = HUGE_VAL;
      const int g = 12;
      for (int i = 0; i <= g; ++i)
        for (int j = 0; j <= g; ++j)
          for (int l = 0; l <= 2; ++l) {
            const Vec3 x(box.half_extents_mu.x() * (2.0 * i / g - 1),
                         box.half_extents_mu.y() * (2.0 * j / g - 1),
                         box.half_extents_mu.z() * (l - 1.0));
            sampled = std::min(sampled, signed_distance(m, pose, box.p_centre_W + box.R_WB * x));
          }
      EXPECT_LE(b.lower_mu, sampled + 1e-9) << name;
      EXPECT_NEAR(signed_distance(m, pose, b.p_upper_W), b.upper_mu, 1e-9);
      // Converged (the box clear of the object): the upper bound is the minimum, which the
      // grid can only miss by its spacing (the SDF is 1-Lipschitz).
      if (b.upper_mu > 0 && b.upper_mu - b.lower_mu < 1e-9) {
        ++converged;
        EXPECT_LE(b.upper_mu, sampled + 1e-9) << name;
        EXPECT_GE(b.upper_mu, sampled - 0.5 * Vec3(2 * 78.0 / g, 2 * 75.0 / g, 15).norm()) << name;
      }
      // With a decision threshold the bounds decide it, or stop no later.
      for (double tau : {b.upper_mu - 0.5, b.upper_mu + 0.5}) {
        const BoxProximityBounds d = box_proximity_bounds(m, pose, box, tau);
        if (d.upper_mu <= tau) {
          EXPECT_LE(sampled - 0.5 * Vec3(2 * 78.0 / g, 2 * 75.0 / g, 15).norm(), tau) << name;
        }
        if (d.lower_mu > tau) {
          EXPECT_GT(sampled + 1e-9, tau) << name;
        }
      }
      if (m.shape == ObjectShape::kSphere) {
        EXPECT_NEAR(b.lower_mu, b.upper_mu, 1e-12);
      }
    }
    EXPECT_GT(converged, 20) << name;
  }
}

}  // namespace
}  // namespace ilgm::sim
