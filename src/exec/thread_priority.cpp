// src/exec/thread_priority.cpp — see ilgm/exec/thread_priority.hpp.
#include "ilgm/exec/thread_priority.hpp"

#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace ilgm::engine {

pid_t current_thread_id() { return static_cast<pid_t>(syscall(SYS_gettid)); }

int scheduling_policy(pid_t tid) { return sched_getscheduler(tid); }

void ThreadPriority::attach() {
  const pid_t tid = current_thread_id();
  std::lock_guard<std::mutex> lock(mutex_);
  tid_ = tid;
}

bool ThreadPriority::set(int policy) {
  if (tid_ == 0) return false;
  sched_param param{};
  param.sched_priority = 0;  // the only one SCHED_IDLE and SCHED_OTHER have
  if (sched_setscheduler(tid_, policy, &param) != 0) return false;
  lowered_ = policy == SCHED_IDLE;
  return true;
}

bool ThreadPriority::lower() {
  std::lock_guard<std::mutex> lock(mutex_);
  return !kept_raised_ && set(SCHED_IDLE);
}

bool ThreadPriority::raise() {
  std::lock_guard<std::mutex> lock(mutex_);
  return !lowered_ || set(SCHED_OTHER);
}

bool ThreadPriority::keep_raised() {
  std::lock_guard<std::mutex> lock(mutex_);
  kept_raised_ = true;
  return !lowered_ || set(SCHED_OTHER);
}

bool ThreadPriority::lowered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lowered_;
}

}  // namespace ilgm::engine
