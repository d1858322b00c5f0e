#include "ilgm/learn/memory_sink.hpp"

#include <cstdarg>
#include <cstdio>

#include "ilgm/core/units.hpp"

namespace ilgm::learn {

namespace {

void appendf(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& out, const char* format, ...) {
  char line[256];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(line, sizeof line, format, args);
  va_end(args);
  if (n > 0)
    out.append(line, static_cast<std::size_t>(n < int(sizeof line) ? n : int(sizeof line) - 1));
}

}  // namespace

std::string format_curves(const std::vector<BlockStats>& blocks,
                          const std::vector<TestPoint>& tests) {
  std::string out;
  out += "learning curve (babbling)\n";
  appendf(out, "%6s %10s %8s %8s %8s %8s %8s %8s %8s %6s %9s %6s %6s\n", "block", "first",
          "attempts", "success", "reward", "mean_E", "reach1_f", "no_cont", "inside", "power",
          "precision", "side", "other");
  for (const auto& b : blocks) {
    appendf(out, "%6lld %10lld %8lld %8.4f %8.4f %8.4f %8lld %8lld %8lld %6lld %9lld %6lld %6lld\n",
            static_cast<long long>(b.block), static_cast<long long>(b.first_attempt),
            static_cast<long long>(b.attempts), b.success_rate, b.mean_reward, b.mean_E,
            static_cast<long long>(b.reach1_failures), static_cast<long long>(b.no_contact),
            static_cast<long long>(b.hand_in_object),
            static_cast<long long>(b.grasp_counts[0]), static_cast<long long>(b.grasp_counts[1]),
            static_cast<long long>(b.grasp_counts[2]), static_cast<long long>(b.grasp_counts[3]));
  }
  out += "test curve (alpha = 0, learning off)\n";
  appendf(out, "%10s %8s %8s %8s %6s %9s %6s %6s\n", "attempt", "trials", "success", "mean_E",
          "power", "precision", "side", "other");
  for (const auto& t : tests) {
    appendf(out, "%10lld %8lld %8.4f %8.4f %6lld %9lld %6lld %6lld\n",
            static_cast<long long>(t.attempt), static_cast<long long>(t.trials), t.success_rate,
            t.mean_E, static_cast<long long>(t.grasp_counts[0]),
            static_cast<long long>(t.grasp_counts[1]), static_cast<long long>(t.grasp_counts[2]),
            static_cast<long long>(t.grasp_counts[3]));
  }
  if (!tests.empty() && tests.back().conditions.size() > 1) {
    const TestPoint& last = tests.back();
    constexpr double kDeg = kDegPerRad;
    if (last.offgrid_trials > 0) {
      appendf(out, "off-grid test success %.4f over %lld trials (on the grid: %.4f)\n",
              last.offgrid_success_rate, static_cast<long long>(last.offgrid_trials),
              last.success_rate);
    }
    out += "final test per condition (angles in deg; R given the H and V modes)\n";
    appendf(out, "%9s %5s %6s %8s %8s %8s %6s %8s %9s %9s %8s %8s\n", "condition", "grid", "tilt",
            "azimuth", "elevat.", "trials", "succ.", "H_az", "H_elev", "R_bank", "R_pitch",
            "R_mode_p");
    for (std::size_t c = 0; c < last.conditions.size(); ++c) {
      const ConditionResult& r = last.conditions[c];
      const LearnedModes& m = r.modes;
      appendf(out, "%9zu %5s %6.1f %8.1f %8.1f %8lld %6.3f %8.1f %9.1f %9.1f %8.1f %8.3f\n", c,
              r.on_grid ? "on" : "off", r.placement.tilt_rad * kDeg,
              r.placement.azimuth_rad * kDeg, r.placement.elevation_rad * kDeg,
              static_cast<long long>(r.trials), r.success_rate, m.h_mode.azimuth_rad * kDeg,
              m.h_mode.elevation_rad * kDeg, m.r_mean.bank_rad * kDeg, m.r_mean.pitch_rad * kDeg,
              m.r_mode_p);
    }
  }
  return out;
}

}  // namespace ilgm::learn
