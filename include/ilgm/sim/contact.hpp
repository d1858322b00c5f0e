// ilgm/sim/contact.hpp — which parts of the hand touch the object, and the contact list.
//
// The hand is 11 phalanx capsules (radius phalanx_radius around the segment p_start..p_end of
// each SegmentPose) and the palm slab: the box spanned by the wrist and the index and little
// knuckles along d and r, palm_thickness thick along the palm normal, centred on the palm plane
// (so its palmar face is palm_thickness/2 toward n_palmar). A part touches the object when its
// distance to the object is <= contact_tolerance (penetration included).
//
// Two uses (MODEL.md §4.6–4.8):
//   * touching_parts(): the per-step query of the approach and the enclosure reflex, one
//     bitmask per HandPose. It culls with bounding spheres, then decides each remaining part
//     exactly: closed forms for the sphere, an exact convex line search on the analytic SDF for
//     capsules against a cylinder or a box, and for the palm slab alternating projections with
//     separating-axis bounds, falling back to FCL (fcl::distance on fcl::CollisionObjectd) in
//     the rare cases they do not decide (about 0.1–0.3% of approach steps near the object).
//     The palm result is cached while the palm does not move (the closing phase).
//   * contact_list(): the contacts of a final hand posture, each with point, the object's
//     analytic outward normal and the force direction of MODEL.md §4.8, plus the palm as a
//     virtual finger.
// ContactModel is immutable and shared; ContactData is one learner's mutable query state.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "ilgm/core/config.hpp"
#include "ilgm/sim/object.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::sim {

/// Index of the palm in touch masks and contact lists (after the 11 segments).
inline constexpr int kPalm = kNumSegments;
inline constexpr int kNumHandParts = kNumSegments + 1;

/// Bit i set: hand part i (a Segment, or kPalm) touches the object.
using TouchMask = std::uint32_t;
constexpr TouchMask part_bit(int part) { return TouchMask{1} << part; }
inline constexpr TouchMask kAllSegmentsMask = (TouchMask{1} << kNumSegments) - 1;

/// The name of hand part `part` (a Segment, or kPalm): "thumb_metacarpal", ..., "little_distal",
/// "palm"; "?" out of range.
const char* part_name(int part);

/// The finger a segment belongs to.
Finger finger_of(Segment segment);
/// `segment` and every segment distal to it on the same finger.
TouchMask distal_chain_mask(Segment segment);
/// The segment a finger joint rotates first (thumb CMC flexion and abduction -> metacarpal,
/// thumb MCP -> proximal, index MCP -> index proximal, index distal -> index distal, ...).
/// Precondition: `joint` is a finger joint (>= kThumbCmcFlex).
Segment segment_of_joint(Joint joint);
/// The enclosure reflex (MODEL.md §4.7) blocks `joint` when any part in this mask touches:
/// distal_chain_mask(segment_of_joint(joint)).
TouchMask blocking_mask(Joint joint);

/// How the per-segment query is answered. Both give the same touches; kFcl sends every
/// capsule and palm query to FCL (the reference path, 10–1000× slower), kAnalytic uses the
/// exact analytic searches and FCL only where they do not decide (see the file comment).
enum class ContactEngine : std::int8_t { kAnalytic = 0, kFcl = 1 };

/// How the palm joins the contact list as a virtual finger (Config::palm_rule).
enum class PalmRule : std::int8_t {
  kCounteract = 0,  ///< within palmThreshold, against the fingers' net push along n_palmar
  kPush = 1,        ///< only when the fingers push toward the palm; the palm pushes back
  kGeometric = 2,   ///< the original simulator's: by distance alone, pushing along n_palmar
};

/// Immutable contact model built from Config.
struct ContactModel {
  ObjectModel object;
  double phalanx_radius_mu = 16.0;
  double palm_half_thickness_mu = 15.0;
  double contact_tolerance_mu = 1.0;
  double palm_threshold_mu = 125.0;  ///< palmThreshold
  double palm_min_force = 0.0;       ///< palm_min_force: the palm's force magnitude is >= this
  PalmRule palm_rule = PalmRule::kCounteract;
  ContactEngine engine = ContactEngine::kAnalytic;
};

/// Reads object, phalanx_radius, palm_thickness, contact_tolerance, palmThreshold and
/// palm_rule (InputError naming the key for an unknown rule).
ContactModel make_contact_model(const Config& config,
                                ContactEngine engine = ContactEngine::kAnalytic);

/// One learner's query state: the placed object, its FCL collision objects and the palm cache.
/// Not shared between threads. Movable, not copyable.
class ContactData {
 public:
  explicit ContactData(const ContactModel& model);
  ~ContactData();
  ContactData(ContactData&&) noexcept;
  ContactData& operator=(ContactData&&) noexcept;
  ContactData(const ContactData&) = delete;
  ContactData& operator=(const ContactData&) = delete;

  /// Places the object (one call per condition; invalidates the palm cache).
  void set_object_pose(const ObjectPose& pose);
  const ObjectPose& object_pose() const { return object_pose_; }

  struct Impl;  // FCL objects and caches (contact.cpp)
  Impl& impl() { return *impl_; }

 private:
  ObjectPose object_pose_;
  std::unique_ptr<Impl> impl_;
};

/// Proximity of one hand part to the object.
struct PartProximity {
  bool touching = false;             ///< distance_mu <= contact_tolerance
  double distance_mu = 0.0;          ///< signed distance part surface <-> object surface
  Vec3 p_surface_W = Vec3::Zero();   ///< the object surface point nearest the part
  Vec3 n_outward_W = Vec3::UnitZ();  ///< the object's outward normal there (toward the part)
  Vec3 p_part_W = Vec3::Zero();      ///< the capsule-axis or palm-slab point nearest the object
};

/// Proximity of the capsule of `segment` at `pose` (the contact list's query): exact analytic
/// distance (kAnalytic) or FCL's signed distance (kFcl); the surface point and normal are the
/// analytic ones at the capsule-axis point nearest the object.
PartProximity capsule_proximity(const ContactModel& model, ContactData& data, Segment segment,
                                const SegmentPose& pose);
/// Proximity of the palm slab. kAnalytic: distance_mu exact (closed form for the sphere,
/// converged alternating projections otherwise), FCL's signed distance where those did not
/// converge or the slab overlaps the object; kFcl: FCL's signed distance.
PartProximity palm_proximity(const ContactModel& model, ContactData& data, const PalmPose& palm);
/// The palm slab of a palm pose: the box over the wrist and the index and little knuckles
/// along d and r, palm_thickness thick along d × r (= −n_palmar). Precondition: u_distal_W and
/// u_radial_W orthonormal.
OrientedBox palm_slab(const ContactModel& model, const PalmPose& palm);

/// The per-step query: bit s set when segment s touches, bit kPalm when the palm slab touches.
TouchMask touching_parts(const ContactModel& model, ContactData& data, const HandPose& hand);

/// Which side of a phalanx touches (for grasp types, MODEL.md §6): the largest component of
/// the direction toward the object (−n) along the segment direction a (tip), along
/// palmar = normalize(joint axis × a) (palmar/dorsal: flexion moves the phalanx toward its
/// palmar side) and along a × palmar (radial/ulnar: for the four fingers this is the hand's r).
enum class ContactSide : std::int8_t { kPalmar, kDorsal, kRadial, kUlnar, kTip };

/// One contact of MODEL.md §4.8.
struct Contact {
  int part = 0;                    ///< Segment, or kPalm
  Vec3 p_W = Vec3::Zero();         ///< contact point on the object surface, mu
  Vec3 n_W = Vec3::UnitZ();        ///< object's outward unit normal at p_W
  Vec3 u_force_W = Vec3::UnitZ();  ///< unit direction of the force the part applies
  double min_magnitude = 1.0;      ///< f_i >= this: 1 for phalanges, 0 for the palm
  bool slips = true;               ///< false for the palm (its force is not split, §4.9)
  bool virtual_palm = false;       ///< palm contact from the virtual-finger rule, not touching
  ContactSide side = ContactSide::kPalmar;
};

/// The contact list of a final hand posture.
struct ContactList {
  std::array<Contact, kNumHandParts> contacts{};
  int count = 0;                    ///< contacts[0..count): phalanges in Segment order, palm last
  TouchMask touching = 0;           ///< parts that touch the object (palm bit: slab touches)
  bool palm_contact = false;        ///< the list holds a palm contact (touching or virtual)
  bool object_behind_palm = false;  ///< failure (kObjectBehindPalm); then count == 0
  /// N·n_palmar, N the fingers' net normal force at unit magnitudes (see contact_list): > 0
  /// when the fingers push the object away from the palm. 0 when object_behind_palm.
  double finger_push_along_palm = 0.0;
  const Contact* begin() const { return contacts.data(); }
  const Contact* end() const { return contacts.data() + count; }
};

/// Builds the contact list of MODEL.md §4.8 for `hand`:
/// * the object centre o behind the palm plane ((o − palm centre)·n_palmar < 0) is a failure:
///   object_behind_palm, no contacts;
/// * every touching phalanx gives a contact at its nearest object surface point p_i with the
///   analytic normal n_i and the force direction u_i = normalize(axis × (a_i − joint centre))
///   of its own joint, a_i the point of the phalanx's axis nearest the object (the capsule
///   radius is thickness for contact detection only, MODEL.md §2; if a_i lies on the joint
///   axis, u_i = −n_i);
/// * the palm. Let N = sum of (n_i·u_i) n_i, the fingers' net normal force at unit magnitudes.
///   - kPush (MODEL.md's text): if the slab touches, a contact at its nearest object point;
///     otherwise, as a virtual finger, if the ray from the palm centre along n_palmar enters
///     the object within palmThreshold and N pushes the object toward the palm
///     (N·n_palmar < 0), a contact where the ray enters. Its force is along n_palmar.
///   - kCounteract (the paper's "to counteract the force exerted by the fingers"): the same
///     contact, touching or virtual, whenever N·n_palmar != 0 (touching: always), with its
///     force along −sign(N·n_palmar)·n_palmar, against the fingers' push (n_palmar when
///     N·n_palmar <= 0, as kPush).
///   - kGeometric (the original simulator, Hand.java:275-292): the line through the object
///     centre o along n_palmar meets the object's surface nearest the palm at g = o − t·n_palmar;
///     if g is within palmThreshold of the palm centre (a Euclidean distance, lateral offset
///     included), the palm is a contact at g pushing along n_palmar; the fingers' forces play no
///     part, nor whether the slab touches.
///   The palm's magnitude is >= palm_min_force (0: free, MODEL.md §4.8; the original's 1, the
///   minimum of every contact there, ContactList.java MIN_FTOR). The palm never slips.
ContactList contact_list(const ContactModel& model, ContactData& data, const HandPose& hand);

}  // namespace ilgm::sim
