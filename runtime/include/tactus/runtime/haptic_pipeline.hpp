// The haptic tick: read the device sample → map to the world → proxy and force response → safety
// limiter → watchdog → write the force → publish snapshots. Everything it touches is allocated
// before the loop starts: tick() makes no heap allocation, takes no lock, logs nothing and never
// throws (tests/runtime checks the allocation rule by counting operator new calls).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "tactus/core/clock.hpp"
#include "tactus/core/device.hpp"
#include "tactus/core/snapshot.hpp"
#include "tactus/core/spsc_ring.hpp"
#include "tactus/core/stats.hpp"
#include "tactus/core/triple_buffer.hpp"
#include "tactus/haptics/limiter.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/runtime/finger_forces.hpp"
#include "tactus/runtime/session.hpp"

namespace tactus::runtime {

struct HapticPipeline {
  HapticPipeline(haptics::HapticWorld w, ForceDevice* dev, DeviceMapping map, Clock& c, double dt, std::int64_t watchdog,
             TripleBuffer<Snapshot>& render_buffer, TripleBuffer<Snapshot>& supervisor_buffer,
             std::vector<TickRecord>* recs)
      : world(std::move(w)),
        limiter(dev->info()),
        device(dev),
        mapping(map),
        clock(c),
        dt_s(dt),
        watchdog_ns(watchdog),
        to_render(render_buffer),
        to_supervisor(supervisor_buffer),
        records(recs) {}

  haptics::HapticWorld world;
  haptics::SafetyLimiter limiter;
  ForceDevice* device;
  DeviceMapping mapping;
  Clock& clock;
  double dt_s;
  std::int64_t watchdog_ns;
  TripleBuffer<Snapshot>& to_render;
  TripleBuffer<Snapshot>& to_supervisor;
  std::vector<TickRecord>* records;  // preallocated; never grows inside a tick
  /// Where a streamed trace takes every tick (drained by the supervisor thread); a full ring
  /// refuses the record and it is counted.
  SpscRing<TickRecord>* stream = nullptr;
  std::uint64_t stream_refused = 0;
  /// Fault injection: the first tick woken `overrun_after_ns` or more after the first tick runs
  /// `overrun_ns` longer, between computing its force and the watchdog's check (a stuck
  /// computation or transfer). Once.
  std::int64_t overrun_after_ns = 0;
  std::int64_t overrun_ns = 0;
  std::int64_t first_wake_ns = -1;
  bool overran = false;
  std::function<Vec3()> truth;       // simulated devices only
  /// The glove, when attached: its single consumer is this thread (the pose goes to the render
  /// loop in the snapshot). With finger servos, the fingertip proxies drive them every tick.
  HandPoseSource* glove = nullptr;
  FingerForceActuator* finger_servos = nullptr;
  std::optional<FingerForces> fingers;
  HandPose hand;
  std::array<float, HandPose::kFingers> max_finger_force{};
  Histogram input_to_force_ns;
  DeviceSample sample;
  std::uint64_t last_sample_seq = ~std::uint64_t{0};
  std::uint64_t watchdog_trips = 0;
  std::uint64_t lost_ticks = 0;
  double max_force_n = 0.0;
  bool was_ok = false;

  /// One tick: woken at `wake_ns` for the period ending at `deadline_ns` (0 when not known).
  void tick(std::int64_t wake_ns, std::uint64_t index, std::int64_t deadline_ns = 0) noexcept {
    const bool fresh = device->read(sample);
    const DeviceState state = device->state();
    const Vec3 device_world = mapping.offset_m + sample.position_m;
    const bool usable = sample.valid && state == DeviceState::ok;
    haptics::TickOutput out{};
    if (usable) {
      if (!was_ok) world.reset(device_world);
      out = world.tick(device_world, sample.velocity_m_per_s, dt_s);
    } else {
      out.proxy_m = device_world;
      ++lost_ticks;
    }
    was_ok = usable;
    Vec3 force;
    if (usable) {
      force = limiter.apply(out.force_n, wake_ns, sample);
    } else {
      // A lost or stale device gets no force; when it is back the force ramps in from zero.
      limiter.reset(wake_ns);
    }
    if (overrun_ns > 0 && !overran) {  // fault injection only
      if (first_wake_ns < 0) first_wake_ns = wake_ns;
      if (wake_ns - first_wake_ns >= overrun_after_ns) {
        overran = true;
        clock.sleep_until_ns(clock.now_ns() + overrun_ns);
      }
    }
    // Watchdog: a tick that has already run past its budget sends zero force rather than a force
    // computed for a position that is no longer where the hand is.
    if (clock.now_ns() - wake_ns > watchdog_ns) {
      force = Vec3{};
      ++watchdog_trips;
      limiter.reset(wake_ns);  // the force comes back through the limiter's ramp-in, never as a step
    }
    // A stale device may still be listening (a Falcon whose replies are late keeps applying its
    // last command): it is sent zero. A lost one is sent nothing.
    if (state == DeviceState::ok || state == DeviceState::stale) device->write_force(force);
    const std::int64_t t_force = clock.now_ns();
    bool glove_ok = false;
    std::array<float, HandPose::kFingers> finger_force{};
    if (glove) {
      glove->read(hand);  // keeps the previous pose when nothing new arrived
      glove_ok = hand.valid && glove->state() == DeviceState::ok;
      if (fingers && finger_servos) {
        finger_force = fingers->tick(hand, glove_ok && usable, device_world, dt_s);
        finger_servos->write_finger_forces(finger_force);
        for (std::size_t i = 0; i < finger_force.size(); ++i) max_finger_force[i] = std::max(max_finger_force[i], finger_force[i]);
      }
    }
    if (fresh && sample.seq != last_sample_seq) {
      input_to_force_ns.record(t_force - sample.t_ns);
      last_sample_seq = sample.seq;
    }
    max_force_n = std::max(max_force_n, norm(force));

    Snapshot& snap = to_render.back();
    snap.seq = index + 1;
    snap.t_sample_ns = sample.t_ns;
    snap.t_force_ns = t_force;
    snap.device_position_m = device_world;
    snap.proxy_position_m = out.proxy_m;
    snap.force_n = force;
    snap.contacts = out.contacts;
    snap.device_state = state;
    snap.limiter_flags = limiter.last_flags();
    snap.hand = hand;
    snap.glove_ok = glove_ok;
    snap.finger_force01 = finger_force;
    snap.t_publish_ns = clock.now_ns();
    to_supervisor.back() = snap;
    to_render.publish();
    to_supervisor.publish();
    // The force is out: refill the world's query caches ahead of the proxy for the next tick.
    if (usable) world.prepare_next_tick();
    const bool keep = records && records->size() < records->capacity();
    if (keep || stream) {
      // The truth comes from the simulated transport's state: only while this thread owns the
      // transport (a lost or failed device is being reconnected by the supervisor). The state is
      // read again, and only for a simulated device: this tick's own write may have lost it.
      Vec3 truth_world{};
      if (truth) {
        const DeviceState now_state = device->state();
        if (now_state != DeviceState::lost && now_state != DeviceState::error) truth_world = mapping.offset_m + truth();
      }
      const TickRecord rec{wake_ns,   sample.t_ns,  t_force, device_world, out.proxy_m,
                           force,     out.contacts, state,   truth_world,  deadline_ns};
      if (keep) records->push_back(rec);
      if (stream && !stream->push(rec)) ++stream_refused;
    }
  }
};

}  // namespace tactus::runtime
