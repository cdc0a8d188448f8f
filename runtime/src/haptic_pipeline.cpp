#include "tactus/runtime/haptic_pipeline.hpp"

#include <algorithm>
#include <utility>

namespace tactus::runtime {

HapticPipeline::HapticPipeline(haptics::HapticWorld world, LimitedForceOutput force, Clock& clock,
                               const HapticPipelineConfig& config, TripleBuffer<Snapshot>& to_render,
                               TripleBuffer<Snapshot>& to_supervisor) noexcept
    : world_(std::move(world)),
      force_(force),
      clock_(clock),
      config_(config),
      to_render_(to_render),
      to_supervisor_(to_supervisor),
      moving_(world_.moving_object_count() > 0) {}

void HapticPipeline::attach_finger_servos(FingerForces fingers, LimitedFingerOutput servos) {
  fingers_.emplace(std::move(fingers));
  finger_servos_.emplace(servos);
}

void HapticPipeline::tick(std::int64_t wake_ns, std::uint64_t index, std::int64_t deadline_ns) noexcept {
  if (hook_ != nullptr) hook_->before_tick(world_, fingers_ ? &fingers_->worlds() : nullptr, effects_);
  if (moving_) {
    const double t = motion_time(index, deadline_ns);
    world_.set_time(t);
    if (fingers_) fingers_->set_time(t);
  }
  if (bodies_ != nullptr && bodies_->acquire()) {
    bodies_->place(world_);
    if (fingers_) {
      for (haptics::HapticWorld& f : fingers_->worlds()) bodies_->place(f);
    }
  }
  const Sensed sensed = sense(wake_ns);
  guard_deadline(wake_ns);
  force_.send(sensed.state);
  const std::int64_t t_force = clock_.now_ns();
  const GloveRead glove = read_glove(sensed);
  if (sensed.fresh && sample_.seq != last_sample_seq_) {
    stats_.input_to_force_ns.record(t_force - sample_.t_ns);
    last_sample_seq_ = sample_.seq;
  }
  stats_.max_force_n = std::max(stats_.max_force_n, norm(force_.command()));
  if (bodies_ != nullptr) push_bodies(sensed, glove);
  publish(index, t_force, sensed, glove);
  // The force is out: refill the world's query caches ahead of the proxy for the next tick.
  if (sensed.usable) world_.prepare_next_tick();
  record(wake_ns, t_force, deadline_ns, sensed);
  if (hook_ != nullptr) tell_hook(index, wake_ns, sensed, glove);
}

void HapticPipeline::push_bodies(const Sensed& sensed, const GloveRead& glove) noexcept {
  auto stiffness = [this](std::int32_t object) {
    const auto o = static_cast<std::size_t>(object);
    return object >= 0 && o < world_.object_count() ? world_.objects()[o].material.stiffness_n_per_m : 0.0;
  };
  if (sensed.usable && sensed.out.object >= 0) {
    bodies_->push(sensed.out, force_.command(), sample_.velocity_m_per_s, stiffness(sensed.out.object),
                  world_.proxy_radius_m(), config_.dt_s);
  }
  if (fingers_) {
    // Without a usable glove and device no finger touches anything: a held body is let go.
    std::array<FingerContact, HandPose::kFingers> contacts{};
    for (std::size_t f = 0; f < contacts.size() && glove.ok && sensed.usable; ++f) {
      const haptics::TickOutput& out = fingers_->outputs()[f];
      if (out.contacts == 0) continue;
      contacts[f] = {out.object, out.force_n};
      // A fingertip pushes with its whole contact force: the servos resist the finger, no limiter
      // scales what the finger does.
      bodies_->push(out, out.force_n, fingers_->velocities()[f], stiffness(out.object), fingers_->fingertip_radius_m(),
                    config_.dt_s);
    }
    grasp_.tick(contacts, fingers_->palm_m(), config_.dt_s, *bodies_);
  }
  bodies_->publish();
}

void HapticPipeline::tell_hook(std::uint64_t index, std::int64_t wake_ns, const Sensed& sensed,
                               const GloveRead& glove) noexcept {
  TickOutcome t;
  t.index = index;
  t.wake_ns = wake_ns;
  t.t_sample_ns = sample_.t_ns;
  t.device_m = sensed.device_world_m;
  t.proxy_m = sensed.out.proxy_m;
  t.force_n = force_.command();
  t.contacts = sensed.out.contacts;
  t.state = sensed.state;
  t.usable = sensed.usable;
  t.device_buttons = sample_.buttons;
  t.hand = glove_ != nullptr ? &hand_ : nullptr;
  t.glove_ok = glove.ok;
  t.world = &world_;
  t.fingers = fingers_ ? &fingers_->worlds() : nullptr;
  t.held_object = bodies_ != nullptr ? bodies_->body_object(grasp_.held()) : -1;
  hook_->after_tick(t);
}

/// Reads the device, moves the proxy and limits the world's force into the command. A lost or
/// stale device gets no force; when it is back the force ramps in from zero.
HapticPipeline::Sensed HapticPipeline::sense(std::int64_t wake_ns) noexcept {
  Sensed s;
  s.fresh = force_.sensor().read(sample_);
  s.state = force_.state();
  s.device_world_m = config_.mapping.offset_m + sample_.position_m;
  s.usable = sample_.valid && s.state == DeviceState::ok;
  if (first_wake_ns_ < 0) first_wake_ns_ = wake_ns;
  if (s.usable) {
    if (!was_ok_) {
      world_.reset(s.device_world_m);
      effects_.reset();
    }
    s.out = world_.tick(s.device_world_m, sample_.velocity_m_per_s, config_.dt_s);
    // The scene's effects join the world's force before the limiter, never after it.
    Vec3 force = s.out.force_n;
    if (!effects_.empty()) {
      force +=
          effects_.eval({s.device_world_m, sample_.velocity_m_per_s,
                         static_cast<double>(wake_ns - first_wake_ns_) * 1e-9, s.out.contacts > 0 ? s.out.object : -1});
    }
    force_.limit(force, wake_ns, sample_);
  } else {
    s.out.proxy_m = s.device_world_m;
    ++stats_.lost_ticks;
    force_.withhold(wake_ns);
  }
  was_ok_ = s.usable;
  return s;
}

/// Watchdog: a tick that has already run past its budget sends zero force rather than a force
/// computed for a position that is no longer where the hand is; the force comes back through the
/// limiter's ramp-in, never as a step.
void HapticPipeline::guard_deadline(std::int64_t wake_ns) noexcept {
  if (clock_.now_ns() - wake_ns <= config_.watchdog_ns) return;
  force_.withhold(wake_ns);
  ++stats_.watchdog_trips;
}

/// The glove's newest pose (the previous one when nothing new arrived) and, with servos, the
/// fingertips' forces sent to them.
HapticPipeline::GloveRead HapticPipeline::read_glove(const Sensed& sensed) noexcept {
  GloveRead g;
  if (glove_ == nullptr) return g;
  glove_->read(hand_);
  g.ok = hand_.valid && glove_->state() == DeviceState::ok;
  if (fingers_ && finger_servos_) {
    g.finger_force01 =
        finger_servos_->write(fingers_->tick(hand_, g.ok && sensed.usable, sensed.device_world_m, config_.dt_s));
    for (std::size_t i = 0; i < g.finger_force01.size(); ++i)
      stats_.max_finger_force01[i] = std::max(stats_.max_finger_force01[i], g.finger_force01[i]);
  }
  return g;
}

void HapticPipeline::publish(std::uint64_t index, std::int64_t t_force_ns, const Sensed& sensed,
                             const GloveRead& glove) noexcept {
  Snapshot& snap = to_render_.back();
  snap.seq = index + 1;
  snap.t_sample_ns = sample_.t_ns;
  snap.t_force_ns = t_force_ns;
  snap.device_position_m = sensed.device_world_m;
  snap.proxy_position_m = sensed.out.proxy_m;
  snap.force_n = force_.command();
  snap.contacts = sensed.out.contacts;
  snap.device_state = sensed.state;
  snap.limiter_flags = force_.limiter().last_flags();
  snap.hand = hand_;
  snap.glove_ok = glove.ok;
  snap.finger_force01 = glove.finger_force01;
  snap.t_publish_ns = clock_.now_ns();
  to_supervisor_.back() = snap;
  to_render_.publish();
  to_supervisor_.publish();
  if (moving_ && poses_ != nullptr) {
    ObjectPoses& poses = poses_->back();
    world_.object_poses(poses);
    poses.seq = index + 1;
    poses_->publish();
  }
}

double HapticPipeline::motion_time(std::uint64_t index, std::int64_t deadline_ns) noexcept {
  if (deadline_ns <= 0) return static_cast<double>(index) * config_.dt_s;
  if (first_deadline_ns_ < 0) first_deadline_ns_ = deadline_ns;
  return static_cast<double>(deadline_ns - first_deadline_ns_) * 1e-9;
}

void HapticPipeline::record(std::int64_t wake_ns, std::int64_t t_force_ns, std::int64_t deadline_ns,
                            const Sensed& sensed) noexcept {
  const bool keep = records_ != nullptr && records_->size() < records_->capacity();
  if (!keep && stream_ == nullptr) return;
  TickRecord rec{wake_ns,
                 sample_.t_ns,
                 t_force_ns,
                 sensed.device_world_m,
                 sensed.out.proxy_m,
                 force_.command(),
                 sensed.out.contacts,
                 sensed.state,
                 Vec3{},
                 deadline_ns};
  if (record_observer_ != nullptr) record_observer_->on_record(rec);
  if (keep) records_->push_back(rec);
  if (stream_ != nullptr && !stream_->push(rec)) ++stats_.stream_refused;
}

}  // namespace tactus::runtime
