// Test-only hand poses built by hand (not the project's kinematics): a planar model of each
// finger in the hand frame (d distal, r radial, p palmar), joints flexing about fixed axes, with
// the knuckle positions and phalanx lengths of Config.
#pragma once

#include <array>

#include "ilgm/core/config.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::sim::test {

/// Flexion angles (rad): thumb (CMC flexion, MCP), then (MCP, distal) for index..little.
struct FingerAngles {
  std::array<double, 2> thumb{0.0, 0.0};
  std::array<std::array<double, 2>, 4> fingers{};  ///< index, middle, ring, little
};

/// A hand whose wrist is at p_wrist_W with hand frame columns (d, r, p) = R_WH.
/// Fingers flex about +r (positive rotation turns d toward p); the thumb points along +r at zero
/// flexion and flexes about −d (turning r toward p); IP is coupled to the thumb MCP.
inline HandPose make_hand(const Config& c, const Vec3& p_wrist_W, const Mat3& R_WH,
                          const FingerAngles& q = {}) {
  const Vec3 d = R_WH.col(0), r = R_WH.col(1), p = R_WH.col(2);
  auto at = [&](const std::array<double, 2>& rd) {
    return Vec3(p_wrist_W + rd[0] * r + rd[1] * d);
  };
  HandPose h;
  const std::array<std::array<double, 2>, 4> knuckles{c.knuckle_index_rd, c.knuckle_middle_rd,
                                                      c.knuckle_ring_rd, c.knuckle_little_rd};
  const std::array<std::array<double, 2>, 4> lengths{c.phalanges_index, c.phalanges_middle,
                                                     c.phalanges_ring, c.phalanges_little};
  for (int f = 0; f < 4; ++f) {
    const Vec3 k = at(knuckles[f]);
    const double a1 = q.fingers[f][0], a2 = q.fingers[f][0] + q.fingers[f][1];
    const Vec3 dir1 = std::cos(a1) * d + std::sin(a1) * p;
    const Vec3 dir2 = std::cos(a2) * d + std::sin(a2) * p;
    SegmentPose& prox = h.segments[kIndexProximal + 2 * f];
    SegmentPose& dist = h.segments[kIndexProximal + 2 * f + 1];
    prox.p_start_W = prox.p_joint_W = k;
    prox.p_end_W = k + lengths[f][0] * dir1;
    prox.u_joint_axis_W = r;
    dist.p_start_W = dist.p_joint_W = prox.p_end_W;
    dist.p_end_W = prox.p_end_W + lengths[f][1] * dir2;
    dist.u_joint_axis_W = r;
  }
  const Vec3 base = at(c.thumb_base_rd);
  const double t1 = q.thumb[0], t2 = t1 + q.thumb[1], t3 = t2 + q.thumb[1];
  const Vec3 dirs[3] = {std::cos(t1) * r + std::sin(t1) * p, std::cos(t2) * r + std::sin(t2) * p,
                        std::cos(t3) * r + std::sin(t3) * p};
  Vec3 start = base;
  for (int s = 0; s < 3; ++s) {
    SegmentPose& seg = h.segments[kThumbMetacarpal + s];
    seg.p_start_W = seg.p_joint_W = start;
    seg.p_end_W = start + c.phalanges_thumb[s] * dirs[s];
    seg.u_joint_axis_W = -d;
    start = seg.p_end_W;
  }
  PalmPose& palm = h.palm;
  palm.p_wrist_W = p_wrist_W;
  palm.p_index_knuckle_W = at(c.knuckle_index_rd);
  palm.p_little_knuckle_W = at(c.knuckle_little_rd);
  palm.p_centre_W = (palm.p_wrist_W + palm.p_index_knuckle_W + palm.p_little_knuckle_W) / 3.0;
  palm.u_distal_W = d;
  palm.u_radial_W = r;
  palm.n_palmar_W = p;
  return h;
}

/// The zero-posture hand frame of MODEL.md §1: d = +x, r = +y, p = −z.
inline Mat3 palm_down() {
  Mat3 R;
  R.col(0) = Vec3::UnitX();
  R.col(1) = Vec3::UnitY();
  R.col(2) = -Vec3::UnitZ();
  return R;
}

}  // namespace ilgm::sim::test
