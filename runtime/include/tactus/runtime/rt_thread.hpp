// Real-time setup for the calling thread: SCHED_FIFO where permitted, mlockall, optional CPU
// pinning. Every request is checked and what was actually granted is reported; where SCHED_FIFO is
// refused the thread stays on normal scheduling with 1 ns timer slack, and the report says so.
#pragma once

#include <string>

namespace tactus::runtime {

struct RealtimeRequest {
  bool fifo = true;
  int priority = 80;        // SCHED_FIFO priority, 1..99
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;             // pin to this CPU; -1 = no pinning
};

struct RealtimeGrant {
  std::string scheduling;  // "SCHED_FIFO:80" or "SCHED_OTHER"
  bool fifo = false;
  int priority = 0;
  bool memory_locked = false;
  long timer_slack_ns = -1;  // as read back from prctl(PR_GET_TIMERSLACK)
  int pinned_cpu = -1;       // -1 when not pinned
  std::string affinity;      // CPU list the thread may run on, e.g. "0-1"
  std::string notes;         // what was refused and why, "; "-separated
};

/// Applies `req` to the calling thread and reports what the kernel granted.
RealtimeGrant apply_realtime(const RealtimeRequest& req);

/// Reads the current thread's policy back ("SCHED_FIFO:80", "SCHED_OTHER", ...).
std::string current_scheduling();

}  // namespace tactus::runtime
