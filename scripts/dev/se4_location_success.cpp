// Scratch driver (docs/EXPERIMENTS.md, SE4): random-plan success per SE4 object location.
// Build: g++ -O2 -std=c++17 -DNDEBUG -Iinclude -Ibuild/generated -isystem /usr/include/eigen3 \
//   scripts/dev/se4_location_success.cpp build/src/sim/libilgm_sim.a build/src/core/libilgm_core.a -lfcl -lccd
#include <cstdio>
#include "ilgm/core/config.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/sim/world.hpp"
using namespace ilgm;
int main() {
  Config c = preset("SE4"); sim::WorldModel wm(c); sim::GraspWorld w(wm); Rng rng(3);
  const double D = M_PI / 180;
  printf("object distance %.0f\n", c.object_distance);
  for (int ie = 9; ie >= 0; --ie) { for (int ia = 0; ia < 10; ++ia) {
    sim::Condition cond = wm.default_condition(); cond.azimuth_rad = (-45 + 10.0 * ia) * D; cond.elevation_rad = (-45 + 10.0 * ie) * D;
    w.set_condition(cond); int ok = 0, n = 0, r1 = 0;
    for (int k = 0; k < 400; ++k) { sim::HandPositionPlan h; h.azimuth_rad = rng.uniform(-30, 90) * D; h.elevation_rad = rng.uniform(-60, 60) * D; h.radius_mu = 400;
      if (!w.reach_via_point(h)) { r1++; continue; }
      sim::WristPlan r; r.bank_rad = rng.uniform(-180, 10) * D; r.pitch_rad = rng.uniform(-90, 90) * D; r.heading_rad = rng.uniform(-45, 45) * D;
      auto res = w.grasp(r, rng.uniform01(), rng); n++; ok += res.outcome == sim::Outcome::kSuccess; }
    printf(" %4.1f/%3d", 100.0 * ok / 400, r1); } printf("\n"); }
}
