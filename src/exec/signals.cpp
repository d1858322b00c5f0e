#include "ilgm/exec/signals.hpp"

#include <csignal>

namespace ilgm::engine {
namespace {

std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int signal_number) {
  g_signal = signal_number;
  g_stop.store(true);
  std::signal(signal_number, SIG_DFL);  // a second signal acts as usual
}

}  // namespace

std::atomic<bool>& install_stop_handlers() {
  static_assert(std::atomic<bool>::is_always_lock_free, "stop flag must be lock-free");
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  return g_stop;
}

int stop_signal() { return g_signal; }

}  // namespace ilgm::engine
