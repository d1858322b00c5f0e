// ilgm/exec/thread_priority.hpp — the writer thread's CPU priority (Linux scheduling policy).
//
// The writer runs under SCHED_IDLE: it takes the CPU time the learners leave rather than
// preempting one of them whenever it wakes. On 2 cores, a writer at normal priority made the
// default output add +2.2-2.8 % to a 32-run SE1a sweep's CPU time in three series, under
// SCHED_IDLE +1.5-2.0 % (wall time +2.4-3.1 % and +2.4-2.8 %; paired series of whole
// sweeps, the two builds alternating). A lower weight, not the absence of wake-up preemption
// (SCHED_BATCH), is what helps; nice would do too but cannot be undone without privilege. It
// must never hold the learners up for other work on the machine, so it gets the normal policy
// (SCHED_OTHER, at the process's nice value) back as soon as the queue to it reaches its
// high-water mark (half full, in messages or in bytes: ilgm/exec/bounded_queue.hpp), well
// before a learner would wait, and at the end of the sweep, when only it is left; it goes back
// to SCHED_IDLE itself once it has caught up. Switching between the two needs no privilege; where
// the system refuses it anyway, the writer keeps its priority.
#pragma once

#include <sys/types.h>

#include <mutex>

namespace ilgm::engine {

class ThreadPriority {
 public:
  /// Called on the thread itself: this is the thread that lower() and raise() switch.
  void attach();
  /// SCHED_IDLE (no-op before attach() and after keep_raised()). Returns whether the thread
  /// has it now.
  bool lower();
  /// SCHED_OTHER, callable from any thread (no-op unless lower() succeeded last). Returns
  /// whether the thread has it now.
  bool raise();
  /// raise(), and lower() does nothing from now on (the end of the sweep).
  bool keep_raised();
  /// Whether the last successful switch was lower().
  bool lowered() const;

 private:
  bool set(int policy);  // with mutex_ held
  mutable std::mutex mutex_;
  pid_t tid_ = 0;
  bool lowered_ = false;
  bool kept_raised_ = false;
};

/// The scheduling policy of thread `tid` (sched_getscheduler; -1 on error), for tests.
int scheduling_policy(pid_t tid);
/// The calling thread's id (gettid).
pid_t current_thread_id();

}  // namespace ilgm::engine
