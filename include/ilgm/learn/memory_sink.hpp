// ilgm/learn/memory_sink.hpp — a ResultSink that keeps everything in memory, and a text table of
// the learning and test curves (for a CLI's summary and for tests).
//
// MemorySink is for short runs (tests, one interactive learner): its memory grows with the run,
// unlike the engine's streaming sink.
#pragma once

#include <string>
#include <vector>

#include "ilgm/learn/results.hpp"

namespace ilgm::learn {

class MemorySink final : public ResultSink {
 public:
  void on_block(const BlockStats& block) override { blocks.push_back(block); }
  void on_test(const TestPoint& test) override { tests.push_back(test); }
  void on_snapshot(const WeightSnapshot& snapshot) override { snapshots.push_back(snapshot); }
  void on_attempt(const AttemptRecord& record) override { attempts.push_back(record); }
  void on_posture(const PostureSample& posture) override { postures.push_back(posture); }

  std::vector<BlockStats> blocks;
  std::vector<TestPoint> tests;
  std::vector<WeightSnapshot> snapshots;
  std::vector<AttemptRecord> attempts;
  std::vector<PostureSample> postures;
};

/// The learning curve (one row per block: attempts, babbling success rate, mean reward, mean E,
/// reach-1 failures, no-contact attempts, grasp-type counts) and the test curve (one row per
/// test point: attempt, trials, test success rate, mean E, grasp-type counts) as a plain-text
/// table with a header line each; with more than one test condition also the last test point
/// per condition (placement, trials, success, learned H and R) and its off-grid total.
std::string format_curves(const std::vector<BlockStats>& blocks,
                          const std::vector<TestPoint>& tests);
inline std::string format_curves(const MemorySink& sink) {
  return format_curves(sink.blocks, sink.tests);
}

}  // namespace ilgm::learn
