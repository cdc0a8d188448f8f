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
  long tid = 0;              // the thread's kernel id (gettid)
  std::string notes;         // what was refused and why, "; "-separated
};

/// What `keep_other_threads_off` did.
struct Isolation {
  int moved = 0;           // threads of this process moved off the CPU
  std::string others;      // the CPU list they run on now, e.g. "0"; empty when nothing was moved
  std::string notes;       // what could not be done and why
};

/// Moves every thread of this process except `keep_tid` off `cpu`, onto the other CPUs the
/// calling thread may run on, so that a pinned real-time thread shares its CPU only with the
/// kernel and other processes: on a kernel without full preemption a thread of ours inside a
/// system call on that CPU (a page fault, a free, a GL driver's worker) would otherwise delay its
/// wake-up until the call reaches a preemption point. Threads created later inherit the mask of
/// the thread that creates them. Nothing is moved when no other CPU is left.
Isolation keep_other_threads_off(int cpu, long keep_tid);

/// Applies `req` to the calling thread and reports what the kernel granted.
RealtimeGrant apply_realtime(const RealtimeRequest& req);

/// Reads the current thread's policy back ("SCHED_FIFO:80", "SCHED_OTHER", ...).
std::string current_scheduling();

}  // namespace tactus::runtime
