// Hand–object contacts: the per-step touch query and the contact list (MODEL.md §4.6–4.8).
#include "ilgm/sim/contact.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iterator>

#include "ilgm/core/error.hpp"

namespace ilgm::sim {

// ---- hand topology --------------------------------------------------------------------------

const char* part_name(int part) {
  static const char* const names[] = {
      "thumb_metacarpal", "thumb_proximal",  "thumb_distal",  "index_proximal",
      "index_distal",     "middle_proximal", "middle_distal", "ring_proximal",
      "ring_distal",      "little_proximal", "little_distal", "palm"};
  static_assert(std::size(names) == kNumHandParts, "one name per hand part");
  return part >= 0 && part < kNumHandParts ? names[part] : "?";
}

Finger finger_of(Segment segment) {
  switch (segment) {
    case kThumbMetacarpal:
    case kThumbProximal:
    case kThumbDistal:
      return Finger::kThumb;
    case kIndexProximal:
    case kIndexDistalSeg:
      return Finger::kIndex;
    case kMiddleProximal:
    case kMiddleDistalSeg:
      return Finger::kMiddle;
    case kRingProximal:
    case kRingDistalSeg:
      return Finger::kRing;
    default:
      return Finger::kLittle;
  }
}

TouchMask distal_chain_mask(Segment segment) {
  TouchMask mask = 0;
  const Finger finger = finger_of(segment);
  for (int s = segment; s < kNumSegments && finger_of(static_cast<Segment>(s)) == finger; ++s)
    mask |= part_bit(s);
  return mask;
}

Segment segment_of_joint(Joint joint) {
  ILGM_DEMAND(joint >= kThumbCmcFlex && joint < kNumJoints, "not a finger joint");
  switch (joint) {
    case kThumbCmcFlex:
    case kThumbCmcAbd:
      return kThumbMetacarpal;
    case kThumbMcp:
      return kThumbProximal;
    case kIndexMcp:
      return kIndexProximal;
    case kIndexDistal:
      return kIndexDistalSeg;
    case kMiddleMcp:
      return kMiddleProximal;
    case kMiddleDistal:
      return kMiddleDistalSeg;
    case kRingMcp:
      return kRingProximal;
    case kRingDistal:
      return kRingDistalSeg;
    case kLittleMcp:
      return kLittleProximal;
    default:
      return kLittleDistalSeg;
  }
}

TouchMask blocking_mask(Joint joint) { return distal_chain_mask(segment_of_joint(joint)); }

// ---- model and per-learner data -------------------------------------------------------------

ContactModel make_contact_model(const Config& config, ContactEngine engine) {
  ContactModel m;
  m.object = make_object_model(config);
  m.phalanx_radius_mu = config.phalanx_radius;
  m.palm_half_thickness_mu = 0.5 * config.palm_thickness;
  m.contact_tolerance_mu = config.contact_tolerance;
  m.palm_threshold_mu = config.palmThreshold;
  m.palm_min_force = config.palm_min_force;
  m.palm_rule = config_choice<PalmRule>(
      "palm_rule", config.palm_rule,
      {{"counteract", PalmRule::kCounteract}, {"push", PalmRule::kPush}, {"geometric", PalmRule::kGeometric}});
  m.engine = engine;
  return m;
}

struct ContactData::Impl {
  std::unique_ptr<fcl::CollisionObjectd> object;
  // The palm slab for FCL; its box is rebuilt only when the slab's size changes.
  std::shared_ptr<fcl::Boxd> palm_box;
  std::unique_ptr<fcl::CollisionObjectd> palm;
  // Capsules for the kFcl engine, one per segment, rebuilt when a length changes.
  std::array<std::shared_ptr<fcl::Capsuled>, kNumSegments> capsules{};
  std::array<std::unique_ptr<fcl::CollisionObjectd>, kNumSegments> capsule_objects{};
  // Palm cache: the last palm pose queried and what is known about it.
  PalmPose cached_palm;
  bool palm_touch_known = false;
  bool palm_touching = false;
  bool palm_proximity_known = false;
  PartProximity palm_proximity;

  void invalidate_palm() { palm_touch_known = palm_proximity_known = false; }
  bool same_palm(const PalmPose& p) const {
    return p.p_wrist_W == cached_palm.p_wrist_W &&
           p.p_index_knuckle_W == cached_palm.p_index_knuckle_W &&
           p.p_little_knuckle_W == cached_palm.p_little_knuckle_W &&
           p.p_centre_W == cached_palm.p_centre_W && p.u_distal_W == cached_palm.u_distal_W &&
           p.u_radial_W == cached_palm.u_radial_W && p.n_palmar_W == cached_palm.n_palmar_W;
  }
  void use_palm(const PalmPose& p) {
    if (!same_palm(p)) {
      cached_palm = p;
      invalidate_palm();
    }
  }
};

ContactData::ContactData(const ContactModel& model) : impl_(std::make_unique<Impl>()) {
  impl_->object = std::make_unique<fcl::CollisionObjectd>(make_fcl_geometry(model.object));
  set_object_pose(ObjectPose{});
}
ContactData::~ContactData() = default;
ContactData::ContactData(ContactData&&) noexcept = default;
ContactData& ContactData::operator=(ContactData&&) noexcept = default;

void ContactData::set_object_pose(const ObjectPose& pose) {
  object_pose_ = pose;
  impl_->object->setTransform(pose.R_WO, pose.p_centre_W);
  impl_->object->computeAABB();
  impl_->invalidate_palm();
}

// ---- FCL helpers ----------------------------------------------------------------------------

namespace {

struct FclDistance {
  double distance_mu;
  Vec3 p_first_W;   // nearest point on the hand part
  Vec3 p_second_W;  // nearest point on the object
};

FclDistance fcl_signed_distance(const fcl::CollisionObjectd& part,
                                const fcl::CollisionObjectd& object) {
  fcl::DistanceRequestd request(/*enable_nearest_points=*/true, /*enable_signed_distance=*/true);
  fcl::DistanceResultd result;
  fcl::distance(&part, &object, request, result);
  return {result.min_distance, result.nearest_points[0], result.nearest_points[1]};
}

/// The point of segment a..b nearest to q.
Vec3 nearest_on_segment(const Vec3& a, const Vec3& b, const Vec3& q) {
  const Vec3 e = b - a;
  const double ee = e.squaredNorm();
  const double t = ee > 0.0 ? std::clamp((q - a).dot(e) / ee, 0.0, 1.0) : 0.0;
  return a + t * e;
}

fcl::CollisionObjectd& fcl_capsule(ContactData::Impl& impl, int segment, const SegmentPose& seg,
                                   double radius) {
  const Vec3 e = seg.p_end_W - seg.p_start_W;
  const double length = e.norm();
  auto& capsule = impl.capsules[segment];
  if (!capsule || std::abs(capsule->lz - length) > 1e-12 * (1.0 + length) ||
      capsule->radius != radius) {
    capsule = std::make_shared<fcl::Capsuled>(radius, length);
    impl.capsule_objects[segment] = std::make_unique<fcl::CollisionObjectd>(capsule);
  }
  // FCL's capsule is centred at its origin along local z.
  const Eigen::Quaterniond q = length > 0.0
                                   ? Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), e / length)
                                   : Eigen::Quaterniond::Identity();
  auto& object = *impl.capsule_objects[segment];
  object.setTransform(q.toRotationMatrix(), 0.5 * (seg.p_start_W + seg.p_end_W));
  object.computeAABB();
  return object;
}

fcl::CollisionObjectd& fcl_palm(ContactData::Impl& impl, const OrientedBox& slab) {
  const Vec3 sides = 2.0 * slab.half_extents_mu;
  if (!impl.palm_box || !impl.palm_box->side.isApprox(sides, 1e-12)) {
    impl.palm_box = std::make_shared<fcl::Boxd>(sides);
    impl.palm = std::make_unique<fcl::CollisionObjectd>(impl.palm_box);
  }
  impl.palm->setTransform(slab.R_WB, slab.p_centre_W);
  impl.palm->computeAABB();
  return *impl.palm;
}

/// Quick rejection: the part's bounding sphere (centre c, radius r_part) is farther than
/// `tolerance` from the object's bounding sphere.
bool beyond_bounding_spheres(const ContactModel& model, const ContactData& data, const Vec3& c,
                             double r_part) {
  const double reach = model.object.bounding_radius_mu + r_part + model.contact_tolerance_mu;
  return (c - data.object_pose().p_centre_W).squaredNorm() > reach * reach;
}

bool capsule_touches(const ContactModel& model, ContactData& data, int segment,
                     const SegmentPose& seg) {
  const double r = model.phalanx_radius_mu;
  const Vec3 mid = 0.5 * (seg.p_start_W + seg.p_end_W);
  const double half = 0.5 * (seg.p_end_W - seg.p_start_W).norm();
  if (beyond_bounding_spheres(model, data, mid, half + r)) return false;
  if (model.engine == ContactEngine::kFcl) {
    auto& impl = data.impl();
    return fcl_signed_distance(fcl_capsule(impl, segment, seg, r), *impl.object).distance_mu <=
           model.contact_tolerance_mu;
  }
  return segment_within(model.object, data.object_pose(), seg.p_start_W, seg.p_end_W,
                        r + model.contact_tolerance_mu);
}

PartProximity palm_proximity_uncached(const ContactModel& model, ContactData& data,
                                      const PalmPose& palm) {
  const OrientedBox slab = palm_slab(model, palm);
  PartProximity out;
  Vec3 p_part_W;
  bool exact = false;
  if (model.engine == ContactEngine::kAnalytic) {
    // Exact for the sphere; for the other shapes when the alternating projections converged
    // with the slab clear of the object (else FCL, whose signed distance handles overlap).
    const BoxProximityBounds b = box_proximity_bounds(model.object, data.object_pose(), slab);
    exact = model.object.shape == ObjectShape::kSphere ||
            (b.upper_mu > 0.0 && b.upper_mu - b.lower_mu <= 1e-9 * (1.0 + b.upper_mu));
    out.distance_mu = b.upper_mu;
    p_part_W = b.p_upper_W;
  }
  if (!exact) {
    auto& impl = data.impl();
    const FclDistance d = fcl_signed_distance(fcl_palm(impl, slab), *impl.object);
    out.distance_mu = d.distance_mu;
    p_part_W = d.p_first_W;
  }
  const SurfacePoint s = closest_surface_point(model.object, data.object_pose(), p_part_W);
  out.touching = out.distance_mu <= model.contact_tolerance_mu;
  out.p_surface_W = s.p_surface_W;
  out.n_outward_W = s.n_outward_W;
  out.p_part_W = p_part_W;
  return out;
}

bool palm_touches(const ContactModel& model, ContactData& data, const PalmPose& palm) {
  auto& impl = data.impl();
  impl.use_palm(palm);
  if (impl.palm_touch_known) return impl.palm_touching;
  const OrientedBox slab = palm_slab(model, palm);
  bool touching = false;
  if (!beyond_bounding_spheres(model, data, slab.p_centre_W, slab.half_extents_mu.norm())) {
    const double tol = model.contact_tolerance_mu;
    if (model.engine == ContactEngine::kAnalytic) {
      const BoxProximityBounds b =
          box_proximity_bounds(model.object, data.object_pose(), slab, tol);
      if (b.upper_mu <= tol)
        touching = true;
      else if (b.lower_mu > tol)
        touching = false;
      else
        touching = palm_proximity(model, data, palm).touching;  // FCL decides
    } else {
      touching = palm_proximity(model, data, palm).touching;
    }
  }
  impl.palm_touch_known = true;
  impl.palm_touching = touching;
  return touching;
}

/// Side of a phalanx that touches (see ContactSide).
ContactSide contact_side(const SegmentPose& seg, const PalmPose& palm, const Vec3& n_object_W) {
  const Vec3 e = seg.p_end_W - seg.p_start_W;
  const Vec3 along = e.norm() > 0.0 ? Vec3(e.normalized()) : palm.u_distal_W;
  // The palmar side of a phalanx is where flexion moves it: its joint axis × its direction
  // (the hand's p at zero posture; it turns with the phalanx as the finger curls).
  Vec3 palmar = seg.u_joint_axis_W.cross(along);
  if (palmar.norm() < 1e-6) palmar = palm.n_palmar_W - palm.n_palmar_W.dot(along) * along;
  palmar.normalize();
  const Vec3 radial = along.cross(palmar);
  const Vec3 toward_object = -n_object_W;
  const double c_tip = toward_object.dot(along), c_rad = toward_object.dot(radial),
               c_pal = toward_object.dot(palmar);
  const std::array<std::pair<double, ContactSide>, 5> sides{{{c_pal, ContactSide::kPalmar},
                                                             {-c_pal, ContactSide::kDorsal},
                                                             {c_rad, ContactSide::kRadial},
                                                             {-c_rad, ContactSide::kUlnar},
                                                             {c_tip, ContactSide::kTip}}};
  return std::max_element(sides.begin(), sides.end(),
                          [](const auto& x, const auto& y) { return x.first < y.first; })
      ->second;
}

}  // namespace

// ---- queries --------------------------------------------------------------------------------

OrientedBox palm_slab(const ContactModel& model, const PalmPose& palm) {
  const Vec3& d = palm.u_distal_W;
  const Vec3& r = palm.u_radial_W;
  // Extent of wrist, index knuckle and little knuckle along d and r (relative to the wrist).
  const Vec3 ki = palm.p_index_knuckle_W - palm.p_wrist_W;
  const Vec3 kl = palm.p_little_knuckle_W - palm.p_wrist_W;
  const double d_lo = std::min({0.0, ki.dot(d), kl.dot(d)}),
               d_hi = std::max({0.0, ki.dot(d), kl.dot(d)});
  const double r_lo = std::min({0.0, ki.dot(r), kl.dot(r)}),
               r_hi = std::max({0.0, ki.dot(r), kl.dot(r)});
  OrientedBox box;
  box.p_centre_W = palm.p_wrist_W + 0.5 * (d_lo + d_hi) * d + 0.5 * (r_lo + r_hi) * r;
  box.R_WB.col(0) = d;
  box.R_WB.col(1) = r;
  box.R_WB.col(2) = d.cross(r);  // right-handed; the box is symmetric about the palm plane
  box.half_extents_mu =
      Vec3(0.5 * (d_hi - d_lo), 0.5 * (r_hi - r_lo), model.palm_half_thickness_mu);
  return box;
}

PartProximity capsule_proximity(const ContactModel& model, ContactData& data, Segment segment,
                                const SegmentPose& seg) {
  const double r = model.phalanx_radius_mu;
  PartProximity out;
  Vec3 p_axis_W;
  if (model.engine == ContactEngine::kFcl) {
    auto& impl = data.impl();
    const FclDistance d = fcl_signed_distance(fcl_capsule(impl, segment, seg, r), *impl.object);
    out.distance_mu = d.distance_mu;
    p_axis_W = nearest_on_segment(seg.p_start_W, seg.p_end_W, d.p_second_W);
    const SurfacePoint s = closest_surface_point(model.object, data.object_pose(), p_axis_W);
    out.p_surface_W = s.p_surface_W;
    out.n_outward_W = s.n_outward_W;
  } else {
    const SegmentProximity p =
        segment_proximity(model.object, data.object_pose(), seg.p_start_W, seg.p_end_W);
    out.distance_mu = p.signed_distance_mu - r;
    p_axis_W = p.p_axis_W;
    out.p_surface_W = p.p_surface_W;
    out.n_outward_W = p.n_outward_W;
  }
  out.touching = out.distance_mu <= model.contact_tolerance_mu;
  out.p_part_W = p_axis_W;
  return out;
}

PartProximity palm_proximity(const ContactModel& model, ContactData& data, const PalmPose& palm) {
  auto& impl = data.impl();
  impl.use_palm(palm);
  if (!impl.palm_proximity_known) {
    impl.palm_proximity = palm_proximity_uncached(model, data, palm);
    impl.palm_proximity_known = true;
    if (!impl.palm_touch_known) {  // a decision already taken by the bounds stands
      impl.palm_touch_known = true;
      impl.palm_touching = impl.palm_proximity.touching;
    }
  }
  return impl.palm_proximity;
}

TouchMask touching_parts(const ContactModel& model, ContactData& data, const HandPose& hand) {
  TouchMask mask = 0;
  for (int s = 0; s < kNumSegments; ++s)
    if (capsule_touches(model, data, s, hand.segments[s])) mask |= part_bit(s);
  if (palm_touches(model, data, hand.palm)) mask |= part_bit(kPalm);
  return mask;
}

ContactList contact_list(const ContactModel& model, ContactData& data, const HandPose& hand) {
  ContactList list;
  const PalmPose& palm = hand.palm;
  const Vec3& o = data.object_pose().p_centre_W;
  if ((o - palm.p_centre_W).dot(palm.n_palmar_W) < 0.0) {
    list.object_behind_palm = true;
    return list;
  }
  Vec3 net_finger_force_W = Vec3::Zero();
  for (int s = 0; s < kNumSegments; ++s) {
    const SegmentPose& seg = hand.segments[s];
    // The per-step query decides (so the list agrees with touching_parts()), then the exact
    // proximity gives the geometry.
    if (!capsule_touches(model, data, s, seg)) continue;
    const PartProximity p = capsule_proximity(model, data, static_cast<Segment>(s), seg);
    Contact& c = list.contacts[list.count++];
    c.part = s;
    c.p_W = p.p_surface_W;
    c.n_W = p.n_outward_W;
    // The lever runs from the joint to the contact's point on the phalanx's skeleton (the
    // capsule axis), not to the object surface: the capsule radius is thickness "for contact
    // purposes" only (MODEL.md §2), the finger's kinematics is its axis. Measured to the
    // surface point, a pad contact near the joint had a lever pointing mostly across the
    // finger, so u_i came out nearly tangential and the slip ratio exploded (an artefact of
    // the 16 mu radius, absent from the original's line-segment fingers).
    const Vec3 lever = p.p_part_W - seg.p_joint_W;
    const Vec3 u = seg.u_joint_axis_W.cross(lever);
    c.u_force_W = u.norm() > 1e-9 * (1.0 + lever.norm()) ? Vec3(u.normalized()) : Vec3(-c.n_W);
    c.min_magnitude = 1.0;
    c.slips = true;
    c.side = contact_side(seg, palm, c.n_W);
    list.touching |= part_bit(s);
    net_finger_force_W += c.n_W.dot(c.u_force_W) * c.n_W;
  }
  // The palm: touching slab, or virtual finger (see PalmRule).
  const double push_along_normal = net_finger_force_W.dot(palm.n_palmar_W);
  list.finger_push_along_palm = push_along_normal;
  const bool counteract = model.palm_rule == PalmRule::kCounteract;
  Contact palm_contact;
  palm_contact.part = kPalm;
  palm_contact.u_force_W =
      counteract && push_along_normal > 0.0 ? Vec3(-palm.n_palmar_W) : palm.n_palmar_W;
  palm_contact.min_magnitude = model.palm_min_force;
  palm_contact.slips = false;
  if (model.palm_rule == PalmRule::kGeometric) {
    // The original simulator's test (Hand.java:275-292): where the line through o along
    // n_palmar leaves the object toward the palm (a ray from beyond the object enters it
    // there), within palmThreshold of the palm centre.
    const bool slab = palm_touches(model, data, palm);
    if (slab) list.touching |= part_bit(kPalm);
    const Vec3& n = palm.n_palmar_W;
    const Vec3 from = o - (model.object.bounding_radius_mu + 1.0) * n;
    if (const auto t = ray_entry_distance(model.object, data.object_pose(), from, n)) {
      const Vec3 g = from + *t * n;
      if ((g - palm.p_centre_W).norm() < model.palm_threshold_mu) {
        palm_contact.p_W = g;
        palm_contact.n_W = outward_normal(model.object, data.object_pose(), g);
        palm_contact.u_force_W = n;
        palm_contact.virtual_palm = !slab;
        list.palm_contact = true;
      }
    }
  } else if (palm_touches(model, data, palm)) {
    const PartProximity pp = palm_proximity(model, data, palm);
    palm_contact.p_W = pp.p_surface_W;
    palm_contact.n_W = pp.n_outward_W;
    list.touching |= part_bit(kPalm);
    list.palm_contact = true;
  } else if (push_along_normal < 0.0 || (counteract && push_along_normal > 0.0)) {
    const auto t =
        ray_entry_distance(model.object, data.object_pose(), palm.p_centre_W, palm.n_palmar_W);
    if (t && *t <= model.palm_threshold_mu) {
      palm_contact.p_W = palm.p_centre_W + *t * palm.n_palmar_W;
      palm_contact.n_W = outward_normal(model.object, data.object_pose(), palm_contact.p_W);
      palm_contact.virtual_palm = true;
      list.palm_contact = true;
    }
  }
  if (list.palm_contact) list.contacts[list.count++] = palm_contact;
  return list;
}

}  // namespace ilgm::sim
