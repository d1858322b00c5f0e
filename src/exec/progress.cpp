#include "ilgm/exec/progress.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace ilgm::engine {
namespace {

std::string with_thousands(std::int64_t n) {
  std::string digits = std::to_string(n < 0 ? -n : n);
  std::string out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return (n < 0 ? "-" : "") + out;
}

}  // namespace

ProgressReporter::ProgressReporter(std::ostream& out, std::int64_t runs_total,
                                   std::int64_t attempts_total, bool live, double log_interval_s)
    : out_(out),
      runs_total_(runs_total),
      attempts_total_(attempts_total),
      live_(live),
      log_interval_s_(log_interval_s),
      start_(std::chrono::steady_clock::now()) {
  thread_ = std::thread([this] { loop(); });
}

ProgressReporter::~ProgressReporter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ProgressReporter::run_finished(bool failed, std::int64_t attempts_not_done) {
  running_.fetch_sub(1, std::memory_order_relaxed);
  runs_done_.fetch_add(1, std::memory_order_relaxed);
  if (failed) failed_.fetch_add(1, std::memory_order_relaxed);
  if (attempts_not_done > 0) attempts_total_.fetch_sub(attempts_not_done, std::memory_order_relaxed);
}

void ProgressReporter::run_not_run(bool failed, std::int64_t attempts) {
  runs_done_.fetch_add(1, std::memory_order_relaxed);
  if (failed) failed_.fetch_add(1, std::memory_order_relaxed);
  if (attempts > 0) attempts_total_.fetch_sub(attempts, std::memory_order_relaxed);
}

std::string ProgressReporter::format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<std::int64_t>(std::llround(seconds));
  char buffer[64];
  if (s >= 3600) {
    std::snprintf(buffer, sizeof buffer, "%lldh %02lldm", static_cast<long long>(s / 3600),
                  static_cast<long long>((s % 3600) / 60));
  } else if (s >= 60) {
    std::snprintf(buffer, sizeof buffer, "%lldm %02llds", static_cast<long long>(s / 60),
                  static_cast<long long>(s % 60));
  } else {
    std::snprintf(buffer, sizeof buffer, "%llds", static_cast<long long>(s));
  }
  return buffer;
}

std::string ProgressReporter::line() const {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::int64_t done = attempts_done_.load(std::memory_order_relaxed);
  const std::int64_t total = attempts_total_.load(std::memory_order_relaxed);
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  std::ostringstream line;
  line << "[ilgm] runs " << runs_done_.load() << '/' << runs_total_ << " (" << running_.load()
       << " running) | " << with_thousands(static_cast<std::int64_t>(rate)) << " attempts/s | ";
  if (done >= total) {
    line << "elapsed " << format_duration(elapsed);
  } else if (rate > 0) {
    line << "ETA " << format_duration((total - done) / rate);
  } else {
    line << "ETA ?";
  }
  line << " | failed " << failed_.load();
  return line.str();
}

void ProgressReporter::loop() {
  const auto period = live_ ? std::chrono::milliseconds(500)
                            : std::chrono::milliseconds(static_cast<long>(log_interval_s_ * 1000));
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    if (wake_.wait_for(lock, period, [this] { return stopping_; })) break;
    if (live_) {
      out_ << '\r' << line() << "\033[K" << std::flush;
    } else {
      out_ << line() << '\n' << std::flush;
    }
  }
}

void ProgressReporter::finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  out_ << (live_ ? "\r" : "") << line() << (live_ ? "\033[K\n" : "\n") << std::flush;
}

}  // namespace ilgm::engine
