// Benchmarks of the contact queries and the stability search (MODEL.md §4.6–4.9).
//
//   bench_sim_contact --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
//
// TouchingParts/<object>/approach: one per-step query with the palm moving (the approach: no
// palm cache); .../closing: the palm still (the enclosure: the palm answer is cached).
#include <benchmark/benchmark.h>

#include "../../tests/sim/hand_fixture.hpp"
#include "ilgm/sim/contact.hpp"
#include "ilgm/sim/stability.hpp"

namespace ilgm::sim {
namespace {

struct Scene {
  Config config;
  ContactModel model;
  ContactData data;
  HandPose hand;
  HandPose hand_moved;  // the same hand 0.1 mu further along the approach

  Scene(const std::string& object, ContactEngine engine, double flex_rad)
      : config(make_config(object)), model(make_contact_model(config, engine)), data(model) {
    data.set_object_pose(ObjectPose{Vec3(900, 0, -300), Mat3::Identity()});
    const Vec3 o = data.object_pose().p_centre_W;
    const Vec3 palm_offset =
        test::make_hand(config, Vec3::Zero(), test::palm_down()).palm.p_centre_W;
    // The palm centre a little above the object's top, fingers half closed: about half of the
    // parts are inside the bounding-sphere cull and need the exact test.
    const double top = model.object.shape == ObjectShape::kSphere ? model.object.radius_mu
                       : model.object.shape == ObjectShape::kBox  ? model.object.half_extents_mu.z()
                       : model.object.name == "coin"              ? model.object.half_length_mu
                                                                  : model.object.radius_mu;
    const Vec3 wrist = o + Vec3(0, 0, top + model.palm_half_thickness_mu + 2.0) - palm_offset;
    test::FingerAngles q;
    q.thumb = {flex_rad, 0.5 * flex_rad};
    for (auto& f : q.fingers) f = {flex_rad, 0.5 * flex_rad};
    hand = test::make_hand(config, wrist, test::palm_down(), q);
    hand_moved = test::make_hand(config, wrist - Vec3(0, 0, 0.1), test::palm_down(), q);
  }
  static Config make_config(const std::string& object) {
    Config c;
    c.object = object;
    return c;
  }
  int near_parts() const {
    int n = 0;
    const Vec3& o = data.object_pose().p_centre_W;
    for (const SegmentPose& s : hand.segments) {
      const double reach = model.object.bounding_radius_mu +
                           0.5 * (s.p_end_W - s.p_start_W).norm() + model.phalanx_radius_mu +
                           model.contact_tolerance_mu;
      n += (0.5 * (s.p_start_W + s.p_end_W) - o).norm() <= reach;
    }
    return n;
  }
};

void touching_parts_bench(benchmark::State& state, const char* object, ContactEngine engine,
                          bool palm_moves) {
  Scene scene(object, engine, 0.6);
  bool flip = false;
  TouchMask mask = 0;
  for (auto _ : state) {
    const HandPose& h = (palm_moves && flip) ? scene.hand_moved : scene.hand;
    flip = !flip;
    mask = touching_parts(scene.model, scene.data, h);
    benchmark::DoNotOptimize(mask);
  }
  state.counters["near_segments"] = scene.near_parts();
  state.counters["touching"] = __builtin_popcount(mask);
}

BENCHMARK_CAPTURE(touching_parts_bench, sphere / approach, "sphere", ContactEngine::kAnalytic,
                  true);
BENCHMARK_CAPTURE(touching_parts_bench, sphere / closing, "sphere", ContactEngine::kAnalytic,
                  false);
BENCHMARK_CAPTURE(touching_parts_bench, cylinder / approach, "cylinder", ContactEngine::kAnalytic,
                  true);
BENCHMARK_CAPTURE(touching_parts_bench, cylinder / closing, "cylinder", ContactEngine::kAnalytic,
                  false);
BENCHMARK_CAPTURE(touching_parts_bench, coin / approach, "coin", ContactEngine::kAnalytic, true);
BENCHMARK_CAPTURE(touching_parts_bench, cube / approach, "cube", ContactEngine::kAnalytic, true);
BENCHMARK_CAPTURE(touching_parts_bench, sphere / approach_fcl, "sphere", ContactEngine::kFcl, true);
BENCHMARK_CAPTURE(touching_parts_bench, cylinder / approach_fcl, "cylinder", ContactEngine::kFcl,
                  true);

/// One attempt's worth of touch queries: the palm-down hand (fingers slightly flexed) descends
/// on the object from 300 mu above its top in 4 mu steps until something touches (at most 80
/// steps, the approach), then the fingers close by the reflex for at most 40 steps (the
/// enclosure, palm still). Reports the queries made.
void BM_AttemptQueries(benchmark::State& state, const char* object) {
  Config c;
  c.object = object;
  const ContactModel m = make_contact_model(c);
  ContactData data(m);
  data.set_object_pose(ObjectPose{Vec3(900, 0, -300), Mat3::Identity()});
  const Vec3 o = data.object_pose().p_centre_W;
  const Vec3 palm_offset = test::make_hand(c, Vec3::Zero(), test::palm_down()).palm.p_centre_W;
  const double top = m.object.shape == ObjectShape::kBox ? m.object.half_extents_mu.z()
                     : m.object.name == "coin"           ? m.object.half_length_mu
                                                         : m.object.radius_mu;
  const Vec3 start = o + Vec3(-40, 0, top + m.palm_half_thickness_mu + 300) - palm_offset;
  int queries = 0;
  for (auto _ : state) {
    queries = 0;
    test::FingerAngles q;
    for (auto& f : q.fingers) f = {0.3, 0.1};
    Vec3 wrist = start;
    HandPose h = test::make_hand(c, wrist, test::palm_down(), q);
    for (int step = 0; step < 80; ++step, ++queries) {
      if (touching_parts(m, data, h) != 0) break;
      wrist.z() -= 4.0;
      h = test::make_hand(c, wrist, test::palm_down(), q);
    }
    for (int it = 0; it < c.enclose_max_steps; ++it, ++queries) {
      const TouchMask touching = touching_parts(m, data, h);
      bool moved = false;
      auto flex = [&](double& angle, Joint j, double rate) {
        if ((touching & blocking_mask(j)) != 0 || angle >= 1.88) return;
        angle = std::min(1.88, angle + rate * c.enclose_step);
        moved = true;
      };
      flex(q.thumb[0], kThumbCmcFlex, c.enclose_rates_thumb[0]);
      flex(q.thumb[1], kThumbMcp, c.enclose_rates_thumb[2]);
      for (int f = 0; f < 4; ++f) {
        flex(q.fingers[f][0], static_cast<Joint>(kIndexMcp + 2 * f), c.enclose_rates_other[0]);
        flex(q.fingers[f][1], static_cast<Joint>(kIndexDistal + 2 * f), c.enclose_rates_other[1]);
      }
      if (!moved) break;
      h = test::make_hand(c, wrist, test::palm_down(), q);
    }
    benchmark::DoNotOptimize(h);
  }
  state.counters["queries"] = queries;
}
/// The test fixture's hand builder alone (part of every BM_AttemptQueries step, not of the
/// contact code): subtract queries × this from BM_AttemptQueries for the contact cost.
void BM_FixtureMakeHand(benchmark::State& state) {
  Config c;
  test::FingerAngles q;
  for (auto& f : q.fingers) f = {0.3, 0.1};
  Vec3 wrist(700, 0, -100);
  for (auto _ : state) {
    wrist.z() -= 1e-3;
    HandPose h = test::make_hand(c, wrist, test::palm_down(), q);
    benchmark::DoNotOptimize(h);
  }
}
BENCHMARK(BM_FixtureMakeHand);

BENCHMARK_CAPTURE(BM_AttemptQueries, sphere, "sphere");
BENCHMARK_CAPTURE(BM_AttemptQueries, cylinder, "cylinder");
BENCHMARK_CAPTURE(BM_AttemptQueries, coin, "coin");
BENCHMARK_CAPTURE(BM_AttemptQueries, cube, "cube");

/// The fixture hand with its palm on the sphere and the fingers closed by the reflex.
HandPose enclosed_sphere_hand(const Config& c, const ContactModel& m, ContactData& data) {
  const Vec3 o = data.object_pose().p_centre_W;
  const Vec3 palm_offset = test::make_hand(c, Vec3::Zero(), test::palm_down()).palm.p_centre_W;
  const Vec3 wrist = o + Vec3(-60, 0, 110 + m.palm_half_thickness_mu + 0.5) - palm_offset;
  test::FingerAngles q;
  HandPose h = test::make_hand(c, wrist, test::palm_down(), q);
  for (int it = 0; it < c.enclose_max_steps; ++it) {
    const TouchMask touching = touching_parts(m, data, h);
    auto flex = [&](double& angle, Joint j, double rate) {
      if ((touching & blocking_mask(j)) == 0) angle = std::min(1.88, angle + rate * c.enclose_step);
    };
    flex(q.thumb[0], kThumbCmcFlex, c.enclose_rates_thumb[0]);
    flex(q.thumb[1], kThumbMcp, c.enclose_rates_thumb[2]);
    for (int f = 0; f < 4; ++f) {
      flex(q.fingers[f][0], static_cast<Joint>(kIndexMcp + 2 * f), c.enclose_rates_other[0]);
      flex(q.fingers[f][1], static_cast<Joint>(kIndexDistal + 2 * f), c.enclose_rates_other[1]);
    }
    h = test::make_hand(c, wrist, test::palm_down(), q);
  }
  return h;
}

void BM_ContactList_EnclosedSphere(benchmark::State& state) {
  Config c;
  const ContactModel m = make_contact_model(c);
  ContactData data(m);
  data.set_object_pose(ObjectPose{Vec3(900, 0, -300), Mat3::Identity()});
  const HandPose h = enclosed_sphere_hand(c, m, data);
  int count = 0;
  for (auto _ : state) {
    const ContactList l = contact_list(m, data, h);
    count = l.count;
    benchmark::DoNotOptimize(l);
  }
  state.counters["contacts"] = count;
}
BENCHMARK(BM_ContactList_EnclosedSphere);

/// Five contacts on a sphere of radius 110 about the origin: three fingers and the thumb, and a
/// palm on top. Easy: the fingers on the lower half push up, the palm balances them (the
/// stochastic search soon reaches E <= 0.5). Hard: the fingers on the upper half push down like
/// the palm, E stays above 0.5 and the stochastic search runs all newton_MAX_IT iterations.
ForceSystem five_contacts(const StabilityModel& m, bool hard) {
  ContactList l;
  const Vec3 normals[4] = {Vec3(0.6, 0.3, -0.74), Vec3(0.5, -0.4, -0.77), Vec3(-0.7, 0.5, -0.5),
                           Vec3(0.1, -0.9, -0.42)};
  for (int k = 0; k < 4; ++k) {
    Contact& c = l.contacts[l.count++];
    c.part = k == 3 ? kThumbDistal : kIndexDistalSeg + 2 * k;
    c.n_W =
        Vec3(normals[k].x(), normals[k].y(), hard ? -normals[k].z() : normals[k].z()).normalized();
    c.p_W = 110 * c.n_W;
    c.u_force_W = (-c.n_W + 0.2 * Vec3(0.3, 0.7, 0.2)).normalized();
  }
  Contact& palm = l.contacts[l.count++];
  palm.part = kPalm;
  palm.n_W = Vec3::UnitZ();
  palm.p_W = 110 * palm.n_W;
  palm.u_force_W = -Vec3::UnitZ();
  palm.min_magnitude = 0.0;
  palm.slips = false;
  return make_force_system(m, l, Vec3::Zero());
}

void BM_Stability(benchmark::State& state, ForceSearch search, bool hard) {
  StabilityModel m = make_stability_model(Config{});
  m.search = search;
  const ForceSystem s = five_contacts(m, hard);
  Rng rng(1);
  StabilityResult r;
  double iterations = 0;
  std::int64_t runs = 0;
  for (auto _ : state) {
    r = search == ForceSearch::kStochastic ? stochastic_force_search(m, s, rng)
                                           : deterministic_force_search(m, s);
    benchmark::DoNotOptimize(r);
    iterations += r.iterations;
    ++runs;
  }
  state.counters["E"] = r.cost.E;
  state.counters["iterations"] = iterations / std::max<std::int64_t>(runs, 1);
}
BENCHMARK_CAPTURE(BM_Stability, stochastic / easy, ForceSearch::kStochastic, false);
BENCHMARK_CAPTURE(BM_Stability, stochastic / hard, ForceSearch::kStochastic, true);
BENCHMARK_CAPTURE(BM_Stability, deterministic / easy, ForceSearch::kDeterministic, false);
BENCHMARK_CAPTURE(BM_Stability, deterministic / hard, ForceSearch::kDeterministic, true);

}  // namespace
}  // namespace ilgm::sim
