#!/usr/bin/env python3
"""The scene contract: scenes/scene.schema.json against the sample scenes, the test scenes, the
examples of docs/scene-format.md and the parser (through `tactus scene check`).

1. Every sample scene (scenes/), every JSON scene under tests/ and every example in
   docs/scene-format.md validates against the schema, and the parser accepts it.
2. Deliberately bad scenes fail the schema and the parser both.
3. The schema and the parser agree on the key set: a scene holding every key the schema has is
   accepted by the parser; at each object of it an unknown key is refused by both, and the keys the
   parser lists as allowed there (its message: "unknown key (allowed here: a, b, ...)") are exactly
   the schema's properties there.
"""
import argparse
import copy
import json
import pathlib
import re
import subprocess
import sys
import tempfile

import jsonschema

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL: " + what)


def run_check(tactus, scene_path):
    """Runs `tactus scene check FILE --json -`: (exit status, JSON report or None)."""
    p = subprocess.run([tactus, "scene", "check", str(scene_path), "--json", "-"], capture_output=True, text=True,
                       timeout=120)
    try:
        report = json.loads(p.stdout) if p.stdout.strip() else None
    except json.JSONDecodeError:
        report = None
    return p.returncode, report


def is_scene(doc):
    return isinstance(doc, dict) and bool({"objects", "camera", "lights"} & set(doc))


def doc_examples(md_path):
    """The ```json blocks of docs/scene-format.md that are whole scenes (a fragment starts with a key)."""
    text = md_path.read_text()
    out = []
    for i, block in enumerate(re.findall(r"```json\n(.*?)```", text, re.S)):
        doc = json.loads(block)
        if is_scene(doc):
            out.append((f"{md_path.name} example {i + 1}", doc))
    return out


def resolve(schema, node):
    while "$ref" in node:
        ref = node["$ref"]
        assert ref.startswith("#/"), ref
        target = schema
        for part in ref[2:].split("/"):
            target = target[part]
        node = target
    return node


def object_locations(schema, node, instance, path, out):
    """For every object of `instance`: (its path, the schema node that applies, its properties)."""
    node = resolve(schema, node)
    for key in ("oneOf", "anyOf"):
        if key in node:
            matches = [b for b in node[key] if jsonschema.Draft7Validator(dict(schema, **resolve(schema, b))).is_valid(
                instance)]
            assert len(matches) >= 1, f"{path}: no branch of {key} matches"
            for b in matches[:1]:
                object_locations(schema, b, instance, path, out)
            return
    if isinstance(instance, dict) and "properties" in node:
        out.append((path, id(node), set(node["properties"])))
        for k, v in instance.items():
            if k in node["properties"]:
                object_locations(schema, node["properties"][k], v, f"{path}.{k}" if path else k, out)
    elif isinstance(instance, list) and isinstance(node.get("items"), dict):
        for i, v in enumerate(instance):
            object_locations(schema, node["items"], v, f"{path}[{i}]", out)


def get_at(doc, path):
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", path):
        doc = doc[int(part[1:-1])] if part.startswith("[") else doc[part]
    return doc


# Every key of the schema, at least once (light types and built-in kinds are exclusive: one of each).
EVERY_KEY = {
    "camera": {"position": [0, 0.3, 1], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 60, "near": 0.01,
               "far": 10},
    "ambient": [0.1, 0.1, 0.1],
    "fog": {"color": [0.5, 0.5, 0.5], "start": 1.0, "end": 5.0},
    "lights": [{"type": "point", "position": [1, 1, 1], "intensity": [1, 1, 1], "attenuation": [1, 0, 0]},
               {"type": "directional", "direction": [0, -1, 0], "intensity": [0.5, 0.5, 0.5], "shadows": False},
               {"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "intensity": [1, 1, 1],
                "attenuation": [1, 0, 0], "inner_cone_deg": 15, "outer_cone_deg": 25, "shadows": True}],
    "gravity": [0, -9.81, 0],
    "effects": [{"type": "spring", "point": [0, 0, 0], "axis": [0, 1, 0], "stiffness": 50, "max_force": 2},
                {"type": "viscous", "damping": 1, "max_force": 1},
                {"type": "constant", "force": [0, 0.1, 0]},
                {"type": "vibration", "frequency": 100, "amplitude": 0.2, "direction": [0, 1, 0]}],
    "shading": "phong",
    "haptics": {"proxy_radius": 0.002},
    "devices": {"force": "sim", "glove": "sim",
                "sim_hand": {"loop": True, "keys": [{"t": 0, "position": [0, 0.05, 0]}, {"t": 1, "position": [0, 0.05, 0]}]},
                "sim_glove": {"loop": False, "keys": [{"t": 0, "curl": [0, 0.5, 0.5, 0.5, 0.5]}]}},
    "objects": [
        {"name": "ring", "mesh": {"builtin": "torus", "ring_radius": 0.05, "tube_radius": 0.01, "ring_segments": 30,
                                  "tube_segments": 10},
         "transform": {"translate": [0, 0, 0], "rotate_deg": [0, 0, 0], "scale": 1},
         "material": {"ka": [1, 1, 1], "kd": [0.8, 0.2, 0.2], "ks": [1, 1, 1], "shininess": 32},
         "haptic": {"stiffness": 800, "damping": 0, "static_friction": 0.2, "dynamic_friction": 0.1,
                    "force_shading": True},
         "motion": {"type": "spin", "axis": [0, 1, 0], "deg_per_s": 30},
         "effects": [{"type": "magnet", "max_force": 1, "distance": 0.01, "stiffness": 800},
                     {"type": "stick_slip", "stiffness": 400, "max_force": 0.5}]},
        {"mesh": {"builtin": "box", "size": [0.02, 0.02, 0.02]}, "haptic": {},
         "motion": {"type": "oscillate", "axis": [1, 0, 0], "amplitude_m": 0.01, "hz": 1}},
        {"mesh": {"builtin": "box", "size": [0.02, 0.02, 0.02]},
         "motion": {"type": "keyframes", "loop": True, "keys": [{"t": 0, "translate": [0, 0, 0], "rotate_deg": [0, 0, 0]},
                                                                {"t": 1, "translate": [0, 0, 0], "rotate_deg": [0, 0, 0]}]}},
        {"mesh": {"builtin": "plane", "size": [0.4, 0.4]}, "graspable": False,
         "dynamics": {"shape": "mesh", "mass_kg": 0, "restitution": 0.2, "friction": 0.5}},
        {"mesh": {"builtin": "sphere", "radius": 0.04, "segments": 16, "rings": 8}, "transform": {"scale": [1, 2, 1]}},
        {"mesh": {"builtin": "box", "size": [0.1, 0.1, 0.1]}},
        {"mesh": {"builtin": "plane", "size": [0.4, 0.4]}},
        {"mesh": {"builtin": "plate", "size": [0.1, 0.1], "thickness": 0.002}},
        {"mesh": {"file": "tri.obj", "units": "mm"}},
    ],
}

# Scenes both the schema and the parser must refuse.
BAD = {
    "unknown top-level key": {"lightz": []},
    "unknown object key": {"objects": [{"mesh": {"builtin": "box"}, "colour": 1}]},
    "ambient not an array": {"ambient": "grey"},
    "colour component negative": {"ambient": [0.1, -0.1, 0.1]},
    "rgb of two": {"ambient": [0.1, 0.1]},
    "shading not a model": {"shading": "toon"},
    "fov of 180 degrees": {"camera": {"fov_y_deg": 180}},
    "near of zero": {"camera": {"near": 0}},
    "light without a type": {"lights": [{"position": [1, 1, 1]}]},
    "light type unknown": {"lights": [{"type": "area"}]},
    "point light with a direction": {"lights": [{"type": "point", "direction": [0, -1, 0]}]},
    "directional light with a position": {"lights": [{"type": "directional", "position": [0, 1, 0]}]},
    "directional light with attenuation": {"lights": [{"type": "directional", "attenuation": [1, 0, 0]}]},
    "directional light of zero direction": {"lights": [{"type": "directional", "direction": [0, 0, 0]}]},
    "attenuation all zero": {"lights": [{"type": "point", "attenuation": [0, 0, 0]}]},
    "33 lights": {"lights": [{"type": "point"}] * 33},
    "object without a mesh": {"objects": [{"name": "x"}]},
    "mesh both file and builtin": {"objects": [{"mesh": {"file": "tri.obj", "builtin": "box"}}]},
    "builtin unknown": {"objects": [{"mesh": {"builtin": "cone"}}]},
    "torus key on a sphere": {"objects": [{"mesh": {"builtin": "sphere", "ring_radius": 1}}]},
    "sphere of two segments": {"objects": [{"mesh": {"builtin": "sphere", "segments": 2}}]},
    "segments not an integer": {"objects": [{"mesh": {"builtin": "torus", "ring_segments": 30.5}}]},
    "box of zero size": {"objects": [{"mesh": {"builtin": "box", "size": [1, 0, 1]}}]},
    "plane size of three": {"objects": [{"mesh": {"builtin": "plane", "size": [1, 1, 1]}}]},
    "scale zero": {"objects": [{"mesh": {"builtin": "box"}, "transform": {"scale": 0}}]},
    "scale component zero": {"objects": [{"mesh": {"builtin": "box"}, "transform": {"scale": [1, 0, 1]}}]},
    "negative stiffness": {"objects": [{"mesh": {"builtin": "box"}, "haptic": {"stiffness": -1}}]},
    "force_shading not a bool": {"objects": [{"mesh": {"builtin": "box"}, "haptic": {"force_shading": 1}}]},
    "negative shininess": {"objects": [{"mesh": {"builtin": "box"}, "material": {"shininess": -1}}]},
    "negative proxy radius": {"haptics": {"proxy_radius": -0.001}},
    "unknown force device": {"devices": {"force": "phantom"}},
    "unknown glove": {"devices": {"glove": "cyberglove"}},
    "sim hand without keys": {"devices": {"sim_hand": {"loop": False}}},
    "sim hand key without a position": {"devices": {"sim_hand": {"keys": [{"t": 0}]}}},
    "sim glove curl of four fingers": {"devices": {"sim_glove": {"keys": [{"t": 0, "curl": [0, 0, 0, 0]}]}}},
    "sim glove curl above 1": {"devices": {"sim_glove": {"keys": [{"t": 0, "curl": [0, 2, 0, 0, 0]}]}}},
    "objects not an array": {"objects": {}},
    "units not a length unit": {"objects": [{"mesh": {"file": "tri.obj", "units": "inch"}}]},
    "units on a built-in": {"objects": [{"mesh": {"builtin": "box", "units": "mm"}}]},
    "spot cone of 90 degrees": {"lights": [{"type": "spot", "outer_cone_deg": 90}]},
    "cone angles on a point light": {"lights": [{"type": "point", "inner_cone_deg": 10}]},
    "shadows not a bool": {"lights": [{"type": "point", "shadows": 1}]},
    "motion type unknown": {"objects": [{"mesh": {"builtin": "box"}, "motion": {"type": "wobble"}}]},
    "spin with an amplitude": {"objects": [{"mesh": {"builtin": "box"},
                                            "motion": {"type": "spin", "deg_per_s": 1, "amplitude_m": 1}}]},
    "oscillation of 0 Hz": {"objects": [{"mesh": {"builtin": "box"},
                                         "motion": {"type": "oscillate", "amplitude_m": 0.1, "hz": 0}}]},
    "keyframes without keys": {"objects": [{"mesh": {"builtin": "box"}, "motion": {"type": "keyframes", "keys": []}}]},
    "dynamics shape unknown": {"objects": [{"mesh": {"builtin": "box"}, "dynamics": {"shape": "cone", "mass_kg": 1}}]},
    "a body of no mass": {"objects": [{"mesh": {"builtin": "box"}, "dynamics": {"shape": "box"}}]},
    "a mesh body with a mass": {"objects": [{"mesh": {"builtin": "box"}, "dynamics": {"shape": "mesh", "mass_kg": 1}}]},
    "motion and dynamics": {"objects": [{"mesh": {"builtin": "box"}, "motion": {"type": "spin", "deg_per_s": 1},
                                         "dynamics": {"shape": "box", "mass_kg": 1}}]},
    "graspable without dynamics": {"objects": [{"mesh": {"builtin": "box"}, "graspable": True}]},
    "effect type unknown": {"effects": [{"type": "gravity_well"}]},
    "spring without a point": {"effects": [{"type": "spring", "stiffness": 10}]},
    "vibration above 500 Hz": {"effects": [{"type": "vibration", "frequency": 600, "amplitude": 1}]},
    "scene-level magnet": {"effects": [{"type": "magnet", "max_force": 1, "distance": 0.01}]},
    "object effects without haptic": {"objects": [{"mesh": {"builtin": "box"},
                                                   "effects": [{"type": "constant", "force": [0, 1, 0]}]}]},
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tactus", required=True)
    ap.add_argument("--source", required=True)
    a = ap.parse_args()
    src = pathlib.Path(a.source)
    schema = json.loads((src / "scenes/scene.schema.json").read_text())
    jsonschema.Draft7Validator.check_schema(schema)
    validator = jsonschema.Draft7Validator(schema)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="tactus_schema_"))
    (tmp / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")

    # 1. Every scene in the repository.
    scenes = [p for p in sorted((src / "scenes").glob("*.json")) if p.name != "scene.schema.json"]
    scenes += [p for p in sorted((src / "tests").rglob("*.json")) if is_scene(json.loads(p.read_text()))]
    check(len(scenes) >= 4, f"found only {len(scenes)} scene files")
    for p in scenes:
        errors = [e.message for e in validator.iter_errors(json.loads(p.read_text()))]
        check(not errors, f"{p.relative_to(src)} fails the schema: {errors[:3]}")
        rc, report = run_check(a.tactus, p)
        check(rc == 0 and report and report["valid"], f"{p.relative_to(src)}: the parser refuses it: {report}")
    examples = doc_examples(src / "docs/scene-format.md")
    check(len(examples) >= 3, f"docs/scene-format.md has only {len(examples)} whole-scene examples")
    for name, doc in examples:
        errors = [e.message for e in validator.iter_errors(doc)]
        check(not errors, f"{name} fails the schema: {errors[:3]}")
        f = tmp / "example.json"
        f.write_text(json.dumps(doc))
        (tmp / "meshes").mkdir(exist_ok=True)
        rc, report = run_check(a.tactus, f)
        check(rc == 0, f"{name}: the parser refuses it: {report}")

    # 2. Bad scenes: both refuse.
    for name, doc in BAD.items():
        check(not validator.is_valid(doc), f"bad scene '{name}' passes the schema")
        f = tmp / "bad.json"
        f.write_text(json.dumps(doc))
        rc, report = run_check(a.tactus, f)
        check(rc == 1 and report is not None and report["valid"] is False and report["error"]["code"] ==
              "invalid_argument", f"bad scene '{name}': the parser gives {rc} {report}")

    # 3. The key sets.
    every = tmp / "every.json"
    every.write_text(json.dumps(EVERY_KEY))
    errors = [e.message for e in validator.iter_errors(EVERY_KEY)]
    check(not errors, f"the every-key scene fails the schema: {errors[:3]}")
    rc, report = run_check(a.tactus, every)
    check(rc == 0, f"the parser refuses the every-key scene: {report}")
    locations = []
    object_locations(schema, schema, EVERY_KEY, "", locations)
    seen = {}
    for path, node_id, props in locations:
        keys = set(get_at(EVERY_KEY, path).keys()) if path else set(EVERY_KEY)
        seen.setdefault(node_id, (path, props, set()))[2].update(keys)
    for path, props, keys in seen.values():
        check(keys == props, f"{path or '(top level)'}: the every-key scene lacks {sorted(props - keys)}, "
              f"has {sorted(keys - props)} the schema lacks")
    check(len(locations) >= 20, f"only {len(locations)} objects in the every-key scene")
    for path, _, props in locations:
        doc = copy.deepcopy(EVERY_KEY)
        target = get_at(doc, path) if path else doc
        target["zz_not_a_key"] = 1
        where = path or "(top level)"
        check(not validator.is_valid(doc), f"{where}: the schema accepts an unknown key")
        every.write_text(json.dumps(doc))
        rc, report = run_check(a.tactus, every)
        if not (rc == 1 and report and report["error"]["code"] == "invalid_argument"):
            check(False, f"{where}: the parser accepts an unknown key ({rc}, {report})")
            continue
        m = re.search(r"allowed here: ([^)]*)\)", report["error"]["message"])
        check(m is not None, f"{where}: the parser's message lists no allowed keys: {report['error']['message']}")
        if m:
            allowed = {k.strip() for k in m.group(1).split(",")}
            check(allowed == props, f"{where}: the parser allows {sorted(allowed)}, the schema {sorted(props)}")

    print(f"{len(scenes)} scene files, {len(examples)} doc examples, {len(BAD)} bad scenes, "
          f"{len(locations)} objects of the every-key scene checked")
    if FAILURES:
        print(f"{len(FAILURES)} failure(s)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
