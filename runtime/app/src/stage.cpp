// The application stage: edits applied at the start of each haptic tick (at most
// max_edits_per_tick of them) and of each frame, events detected at the end of each tick, the
// state the application reads published with them. The haptic side keeps the tick's rules: no
// allocation, lock, logging, exception or unbounded loop.
#include "tactus/app/stage.hpp"

#include <algorithm>
#include <utility>

#include "channels.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/render/renderer.hpp"

namespace tactus::app {
namespace {

/// A motion that keeps an object at its transform: a spin of 0 °/s (the stage's set_pose takes
/// it over).
Motion hold_motion() {
  Motion m;
  m.type = MotionType::spin;
  m.axis = {0.0, 1.0, 0.0};
  m.deg_per_s = 0.0;
  return m;
}

bool contains(const std::array<std::int32_t, 3>& set, std::size_t n, std::int32_t v) {
  return std::find(set.begin(), set.begin() + static_cast<std::ptrdiff_t>(n), v) !=
         set.begin() + static_cast<std::ptrdiff_t>(n);
}

}  // namespace

Stage::Stage(Scene scene, const StageOptions& options) : scene_(std::move(scene)), options_(options) {}
Stage::~Stage() = default;

Result<std::unique_ptr<Stage>> Stage::create(const Scene& scene, const StageOptions& options) {
  if (options.edit_queue_log2 < 1 || options.edit_queue_log2 > 16 || options.event_queue_log2 < 1 ||
      options.event_queue_log2 > 16) {
    return Error{"application stage: queue sizes are 2^1 to 2^16 (edit_queue_log2, event_queue_log2)",
                 ErrorCode::out_of_range};
  }
  if (options.max_edits_per_tick < 1)
    return Error{"application stage: max_edits_per_tick must be at least 1", ErrorCode::out_of_range};
  if (options.recorder_capacity_ticks < 1)
    return Error{"application stage: recorder_capacity_ticks must be at least 1", ErrorCode::out_of_range};
  Scene s = scene;
  std::vector<std::uint8_t> movable(s.objects.size(), 0);
  for (std::size_t i = 0; i < s.objects.size(); ++i) movable[i] = s.objects[i].motion ? 1 : 0;
  for (const std::string& name : options.movable) {
    auto it = std::find_if(s.objects.begin(), s.objects.end(), [&](const SceneObject& o) { return o.name == name; });
    if (it == s.objects.end())
      return Error{"application stage: movable object '" + name + "' is not in the scene", ErrorCode::not_found};
    if (it->dynamics && it->dynamics->mass_kg > 0.0) {
      return Error{"application stage: object '" + name + "' is a rigid body; only kinematic objects are movable",
                   ErrorCode::invalid_argument};
    }
    if (!it->motion) it->motion = hold_motion();
    movable[static_cast<std::size_t>(it - s.objects.begin())] = 1;
  }
  const auto moving = static_cast<std::size_t>(std::count(movable.begin(), movable.end(), std::uint8_t{1}));
  if (moving > kMaxMovingObjects) {
    return Error{"application stage: " + std::to_string(moving) + " moving objects, more than " +
                     std::to_string(kMaxMovingObjects),
                 ErrorCode::out_of_range};
  }
  std::unique_ptr<Stage> stage(new Stage(std::move(s), options));
  stage->ch_ = std::make_unique<detail::Channels>(options.edit_queue_log2, options.event_queue_log2,
                                                  options.recorder_capacity_ticks);
  stage->ch_->max_edits_per_tick = options.max_edits_per_tick;
  for (std::size_t i = 0; i < stage->scene_.objects.size(); ++i) {
    if (stage->scene_.objects[i].haptic) stage->ch_->touchable_to_scene.push_back(static_cast<std::uint32_t>(i));
  }
  stage->world_.reset(new World(*stage->ch_, stage->scene_, std::move(movable), options.device));
  return stage;
}

bool Stage::stop_requested() const noexcept { return ch_->stop.load(std::memory_order_acquire); }
const std::atomic<bool>& Stage::stop_flag() const noexcept { return ch_->stop; }
std::uint64_t Stage::events_lost() const noexcept { return ch_->events_lost.load(std::memory_order_relaxed); }

void Stage::start(Application& app) { app.on_start(*world_); }

void Stage::frame(Application& app, double dt_s) {
  detail::Event e;
  while (ch_->events.pop(e)) {
    switch (e.kind) {
      case detail::EventKind::contact_began:
        app.on_contact_began(*world_, e.contact);
        break;
      case detail::EventKind::contact_ended:
        app.on_contact_ended(*world_, e.contact);
        break;
      case detail::EventKind::button_changed:
        app.on_button_changed(*world_, e.button);
        break;
      case detail::EventKind::device_lost:
        app.on_device_lost(*world_, e.device);
        break;
      case detail::EventKind::device_found:
        app.on_device_found(*world_, e.device);
        break;
      case detail::EventKind::grasped:
        app.on_grasped(*world_, e.grasp);
        break;
      case detail::EventKind::released:
        app.on_released(*world_, e.grasp);
        break;
    }
  }
  app.on_frame(*world_, dt_s);
}

void Stage::before_tick(haptics::HapticWorld& world, std::array<haptics::HapticWorld, HandPose::kFingers>* fingers,
                        haptics::HapticEffects& effects) noexcept {
  detail::Channels& ch = *ch_;
  detail::HapticEdit e;
  for (std::size_t n = 0; n < ch.max_edits_per_tick && ch.haptic_edits.pop(e); ++n) {
    // Poses and materials change the device's world and every fingertip's; effects act on the
    // device's proxy alone (the pipeline's).
    const auto each_world = [&](auto&& apply) {
      apply(world);
      if (fingers != nullptr) {
        for (haptics::HapticWorld& f : *fingers) apply(f);
      }
    };
    switch (e.kind) {
      case detail::HapticEditKind::pose:
        each_world([&e](haptics::HapticWorld& w) { (void)w.set_object_pose(e.scene_index, e.pose); });
        break;
      case detail::HapticEditKind::material:
        each_world([&e](haptics::HapticWorld& w) { (void)w.set_material(e.haptic_index, e.material); });
        break;
      case detail::HapticEditKind::effect_add:
        (void)effects.add(e.effect, e.effect_object);
        break;
      case detail::HapticEditKind::effect_set:
        (void)effects.set(e.slot, e.effect);
        break;
      case detail::HapticEditKind::effect_enable:
        (void)effects.set_enabled(e.slot, e.enabled);
        break;
    }
    ++ch.edits_applied;
  }
}

void Stage::contacts_changed(const std::array<std::int32_t, 3>& now, std::size_t count, int toucher,
                             const runtime::TickOutcome& tick) noexcept {
  detail::Channels& ch = *ch_;
  const auto k = static_cast<std::size_t>(toucher);
  auto push = [&](detail::EventKind kind, std::int32_t object) {
    detail::Event ev;
    ev.kind = kind;
    ev.contact = {static_cast<std::uint32_t>(object), static_cast<Toucher>(toucher), tick.index, tick.wake_ns};
    if (!ch.events.push(ev)) ch.events_lost.fetch_add(1, std::memory_order_relaxed);
  };
  const std::array<std::int32_t, 3>& before = ch.touching[k];
  const std::size_t before_n = ch.touching_count[k];
  for (std::size_t i = 0; i < before_n; ++i) {
    if (!contains(now, count, before[i])) push(detail::EventKind::contact_ended, before[i]);
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (!contains(before, before_n, now[i])) push(detail::EventKind::contact_began, now[i]);
  }
  ch.touching[k] = now;
  ch.touching_count[k] = count;
}

void Stage::detect_events(const runtime::TickOutcome& tick) noexcept {
  detail::Channels& ch = *ch_;
  auto to_scene = [&ch](std::array<std::int32_t, 3>& set, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto h = static_cast<std::size_t>(set[i]);
      set[i] = h < ch.touchable_to_scene.size() ? static_cast<std::int32_t>(ch.touchable_to_scene[h]) : -1;
    }
  };
  std::array<std::int32_t, 3> now{};
  std::size_t n = tick.usable && tick.contacts > 0 && tick.world != nullptr ? tick.world->touched_objects(now) : 0;
  to_scene(now, n);
  contacts_changed(now, n, 0, tick);
  if (tick.fingers != nullptr) {
    for (std::size_t f = 0; f < tick.fingers->size(); ++f) {
      now = {};
      n = tick.usable && tick.glove_ok ? (*tick.fingers)[f].touched_objects(now) : 0;
      to_scene(now, n);
      contacts_changed(now, n, static_cast<int>(f + 1), tick);
    }
  }
  auto push = [&ch](const detail::Event& ev) {
    if (!ch.events.push(ev)) ch.events_lost.fetch_add(1, std::memory_order_relaxed);
  };
  auto buttons = [&](ButtonSource source, std::uint32_t current, bool& have, std::uint32_t& previous) {
    if (have && current != previous) {
      detail::Event ev;
      ev.kind = detail::EventKind::button_changed;
      ev.button = {source, previous, current, tick.index, tick.wake_ns};
      push(ev);
    }
    have = true;
    previous = current;
  };
  if (tick.usable) buttons(ButtonSource::force_device, tick.device_buttons, ch.have_device_buttons, ch.device_buttons);
  if (tick.hand != nullptr && tick.glove_ok)
    buttons(ButtonSource::glove, tick.hand->buttons, ch.have_glove_buttons, ch.glove_buttons);
  if (tick.held_object != ch.held) {
    detail::Event ev;
    if (ch.held >= 0) {
      ev.kind = detail::EventKind::released;
      ev.grasp = {static_cast<std::uint32_t>(ch.held), tick.index, tick.wake_ns};
      push(ev);
    }
    if (tick.held_object >= 0) {
      ev.kind = detail::EventKind::grasped;
      ev.grasp = {static_cast<std::uint32_t>(tick.held_object), tick.index, tick.wake_ns};
      push(ev);
    }
    ch.held = tick.held_object;
  }
  const bool lost = tick.state == DeviceState::lost || tick.state == DeviceState::error;
  if (lost != ch.lost && (lost || tick.state == DeviceState::ok)) {
    detail::Event ev;
    ev.kind = lost ? detail::EventKind::device_lost : detail::EventKind::device_found;
    ev.device = {tick.index, tick.wake_ns};
    push(ev);
    ch.lost = lost;
  }
}

void Stage::publish_state(const runtime::TickOutcome& tick) noexcept {
  detail::Channels& ch = *ch_;
  HapticState& s = ch.state.back();
  s.seq = tick.index + 1;
  s.t_tick_ns = tick.wake_ns;
  s.t_sample_ns = tick.t_sample_ns;
  s.device_m = tick.device_m;
  s.proxy_m = tick.proxy_m;
  s.force_n = tick.force_n;
  s.contacts = tick.contacts;
  s.touching_count = static_cast<std::uint32_t>(ch.touching_count[0]);
  for (std::size_t i = 0; i < s.touching.size(); ++i)
    s.touching[i] = i < ch.touching_count[0] ? static_cast<std::uint32_t>(ch.touching[0][i]) : 0;
  s.device_state = tick.state;
  s.buttons = tick.device_buttons;
  s.glove_ok = tick.glove_ok;
  if (tick.hand != nullptr) s.hand = *tick.hand;
  s.edits_applied = ch.edits_applied;
  ch.state.publish();
}

void Stage::after_tick(const runtime::TickOutcome& tick) noexcept {
  detail::Channels& ch = *ch_;
  if (ch.first_wake_ns < 0) ch.first_wake_ns = tick.wake_ns;
  detect_events(tick);
  RecordRow row;
  row.tick = tick.index;
  row.t_s = static_cast<double>(tick.wake_ns - ch.first_wake_ns) * 1e-9;
  row.device_m = tick.device_m;
  row.proxy_m = tick.proxy_m;
  row.force_n = tick.force_n;
  row.contacts = tick.contacts;
  row.contact = tick.contacts > 0;
  row.wake_ns = tick.wake_ns;
  row.edits_applied = ch.edits_applied;
  ch.recorder.on_tick(row);
  publish_state(tick);
}

void Stage::before_frame(render::SceneRenderer& renderer, Camera& camera) noexcept {
  detail::RenderEdit e;
  for (std::size_t n = 0; n < ch_->max_edits_per_tick && ch_->render_edits.pop(e); ++n) {
    switch (e.kind) {
      case detail::RenderEditKind::visible:
        renderer.set_object_visible(e.scene_index, e.visible);
        break;
      case detail::RenderEditKind::material:
        renderer.set_object_material(e.scene_index, e.material);
        break;
      case detail::RenderEditKind::light:
        renderer.set_light(e.scene_index, e.light);
        break;
      case detail::RenderEditKind::camera:
        camera = e.camera;
        break;
    }
  }
}

}  // namespace tactus::app
