// src/app/learner.hpp — the real ILGM learner as the engine runs it: one simulated arm/hand
// world (sim) and one learning session (learn) per run.
#pragma once

#include "ilgm/exec/runner.hpp"

namespace ilgm::app {

/// The LearnerFn of `ilgm run`: builds the run's world and Learner from its configuration and
/// seed and runs the session, streaming results to the sink.
engine::LearnerFn ilgm_learner();

}  // namespace ilgm::app
