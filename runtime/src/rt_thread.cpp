#include "tactus/runtime/rt_thread.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace tactus::runtime {
namespace {

void add_note(RealtimeGrant& g, const std::string& note) {
  if (!g.notes.empty()) g.notes += "; ";
  g.notes += note;
}

std::string affinity_list() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof(set), &set) != 0) return "?";
  std::string out;
  int run_start = -1;
  for (int c = 0; c <= CPU_SETSIZE; ++c) {
    const bool in = c < CPU_SETSIZE && CPU_ISSET(c, &set);
    if (in && run_start < 0) run_start = c;
    if (!in && run_start >= 0) {
      if (!out.empty()) out += ",";
      out += std::to_string(run_start);
      if (c - 1 > run_start) out += "-" + std::to_string(c - 1);
      run_start = -1;
    }
  }
  return out;
}

}  // namespace

std::string current_scheduling() {
  int policy = 0;
  sched_param sp{};
  if (pthread_getschedparam(pthread_self(), &policy, &sp) != 0) return "unknown";
  switch (policy) {
    case SCHED_FIFO: return "SCHED_FIFO:" + std::to_string(sp.sched_priority);
    case SCHED_RR: return "SCHED_RR:" + std::to_string(sp.sched_priority);
    case SCHED_OTHER: return "SCHED_OTHER";
    case SCHED_BATCH: return "SCHED_BATCH";
    case SCHED_IDLE: return "SCHED_IDLE";
    default: return "policy" + std::to_string(policy);
  }
}

RealtimeGrant apply_realtime(const RealtimeRequest& req) {
  RealtimeGrant g;
  if (req.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      g.memory_locked = true;
    } else {
      add_note(g, std::string("mlockall refused: ") + std::strerror(errno));
    }
  }
  if (req.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(req.cpu, &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc == 0) {
      g.pinned_cpu = req.cpu;
    } else {
      add_note(g, "pinning to CPU " + std::to_string(req.cpu) + " refused: " + std::strerror(rc));
    }
  }
  if (req.fifo) {
    sched_param sp{};
    sp.sched_priority = req.priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc != 0) add_note(g, "SCHED_FIFO:" + std::to_string(req.priority) + " refused: " + std::strerror(rc));
  }
  g.scheduling = current_scheduling();
  g.fifo = g.scheduling.rfind("SCHED_FIFO", 0) == 0;
  if (g.fifo) {
    int policy = 0;
    sched_param sp{};
    pthread_getschedparam(pthread_self(), &policy, &sp);
    g.priority = sp.sched_priority;
  } else {
    // Normal scheduling: make timer wake-ups as precise as the kernel allows.
    if (prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0) != 0)
      add_note(g, std::string("timer slack not set: ") + std::strerror(errno));
  }
  const int slack = prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
  g.timer_slack_ns = slack;
  g.affinity = affinity_list();
  return g;
}

}  // namespace tactus::runtime
