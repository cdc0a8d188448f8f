"""Tactus from Python: scenes, sessions with an application written in Python, the world's edits
while it runs, the recorder and replays as numpy arrays, and offscreen renders as numpy images.

    import tactus

    class Touch(tactus.Application):
        def on_contact_began(self, world, event):
            print("touched", world.object_names[event.object], "with the", event.by)

    report = tactus.run(Touch(), duration=2.0)      # the demo scene, simulated device, headless
    print(report["haptic_hz"], report["recorded"]["force"].shape)

docs/python.md is the reference. Errors are tactus.Error, whose ``code`` names the kind
("invalid_argument", "not_found", "out_of_range", ...) and whose message names the place.
"""

import json as _json
import os as _os

import numpy as _np

from ._tactus import (  # noqa: F401  (the public names)
    ButtonEvent,
    ContactEvent,
    DeviceEvent,
    Error,
    HapticState,
    Recorder,
    Scene,
    World,
    __version__,
    demo_scene,
    load_scene,
    render,
)
from . import _tactus

__all__ = [
    "Application", "ButtonEvent", "ContactEvent", "DeviceEvent", "Error", "HapticState", "Recorder",
    "Scene", "World", "demo_scene", "load_scene", "parse_scene", "render", "replay", "run",
]


class Application:
    """The application stage: subclass it and override the methods you need.

    Every method runs on the application thread, one at a time, never on the haptic or render
    thread: per frame, the events queued since the last frame (oldest first), then on_frame. A
    method may take its time; the loops never wait for it. An exception raised in one ends the
    session and is raised again by tactus.run.
    """

    def on_start(self, world):
        """Once, before the first frame, with both loops running."""

    def on_frame(self, world, dt):
        """Every frame; dt is the time since the previous frame's call in seconds."""

    def on_contact_began(self, world, event):
        """A proxy began touching an object (event.object, event.by: "device" or a finger)."""

    def on_contact_ended(self, world, event):
        """A proxy stopped touching an object."""

    def on_button_changed(self, world, event):
        """A device's buttons changed (event.previous and event.current are bit masks)."""

    def on_grasped(self, world, event):
        """The glove's hand took hold of a graspable rigid body (event.object)."""

    def on_released(self, world, event):
        """The hand let the body go."""

    def on_device_lost(self, world, event):
        """The force device was lost (unplugged or failed): no force reaches it."""

    def on_device_found(self, world, event):
        """The force device came back."""


def parse_scene(scene, base_dir=".", origin="scene"):
    """A Scene from a dict (the scene file's JSON as Python values) or from JSON text.

    Mesh files resolve relative to base_dir. A bad key raises tactus.Error with code
    "invalid_argument" and the key's path in the message ("objects[1].haptic.stiffness: ...").
    """
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (dict, list)):
        try:
            text = _json.dumps(scene, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{origin}: not a JSON value: {e}") from None
    elif isinstance(scene, str):
        text = scene
    else:
        raise TypeError(f"{origin}: expected a dict, JSON text or a tactus.Scene, got {type(scene).__name__}")
    return _tactus._parse_scene_text(text, _os.fspath(base_dir), origin)


def _scene(scene):
    if scene is None:
        return demo_scene()
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, _os.PathLike)) and not (isinstance(scene, str) and scene.lstrip().startswith("{")):
        return load_scene(_os.fspath(scene))
    return parse_scene(scene)


def run(app=None, scene=None, *, device="sim", glove="none", headless=True, duration=0.0, haptic_hz=1000.0,
        render_hz=60.0, width=640, height=480, out_dir=None, movable=(), recorder_ticks=60_000, realtime=True):
    """Runs a session (the 1 kHz haptic loop and the render loop) with `app` as its application
    stage, and returns its report as a dict once it ends.

    scene: None (the demo scene), a scene file's path, a dict, JSON text or a tactus.Scene.
    device: as `tactus run --device` ("sim", "falcon", "evdev:/dev/input/eventN"); glove: "none",
    "sim", "sim-opengloves", "5dt" or "opengloves[:TTY]". duration: seconds, 0 until
    World.request_stop(). movable: names of the objects World.set_pose may move. recorder_ticks:
    the recorder's room in ticks. realtime: ask for SCHED_FIFO and locked memory for the haptic
    thread. Ctrl-C ends the session cleanly (the force is zeroed), then raises KeyboardInterrupt.

    The report holds the loops' rates ("haptic_hz", "render_hz"), tick counts and timing
    ("tick_compute_us": median, p99, max), the application's counts ("app_frames",
    "haptic_edits_sent", "edits_refused", "events_lost") and "recorded": the recorder's last
    window as numpy arrays (tick, t, device, proxy, force as N×3, contacts, contact).
    """
    if app is None:
        app = Application()
    if isinstance(movable, str):
        movable = [movable]
    return _tactus._run(app, _scene(scene), device, glove, bool(headless), float(duration), float(haptic_hz),
                        float(render_hz), int(width), int(height),
                        None if out_dir is None else _os.fspath(out_dir), list(movable), int(recorder_ticks),
                        bool(realtime))


def replay(scene, path, *, rate_hz=1000.0, max_force=0.0, max_speed=10.0):
    """Replays the haptic loop offline, deterministically, along a device path, as `tactus replay`
    does, and returns one row per tick as numpy arrays: t, device, proxy, force (N×3), contacts,
    tick_ns, with the summary (ticks, contact_ticks, max_force, over_limit_ticks, jump_ticks, ...).

    path: a path CSV file (t,x,y,z) or an array of rows (t, x, y, z) with t strictly increasing.
    """
    s = _scene(scene)
    if isinstance(path, (str, _os.PathLike)):
        return _tactus._replay_file(s, _os.fspath(path), float(rate_hz), float(max_force), float(max_speed))
    return _tactus._replay_rows(s, _np.asarray(path, dtype=float), float(rate_hz), float(max_force), float(max_speed))
