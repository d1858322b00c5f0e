// src/app/learner.cpp — the real ILGM learner behind `ilgm run` (see learner.hpp).
#include "learner.hpp"

#include "ilgm/learn/session.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm::app {

engine::LearnerFn ilgm_learner() {
  return [](const engine::RunSpec& run, learn::ResultSink& sink, const std::atomic<bool>& stop,
            const std::function<void(std::int64_t)>& progress) {
    const sim::WorldModel model(run.config);
    sim::GraspWorld world(model);
    learn::Learner learner(run.config, run.seed);
    std::int64_t reported = 0;  // the learner reports cumulative attempts, the engine increments
    learner.run(world, sink, &stop, [&](std::int64_t done) {
      if (done > reported && progress) progress(done - reported);
      reported = std::max(reported, done);
    });
  };
}

}  // namespace ilgm::app
