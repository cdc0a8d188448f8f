// tactus scene check FILE [--json FILE]: validates a scene with the parser every command uses, then
// says what it needs (shader variants, drawn and touchable objects, lights, physics) and what it
// costs (load time, haptic world build time measured by building it, memory).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <sys/resource.h>

#include "commands.hpp"
#include "tactus/core/output_file.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/physics/physics_world.hpp"
#include "tactus/render/renderer.hpp"
#include "tactus/render/shader_gen.hpp"
#include "tactus/render/shadow.hpp"

namespace tactus::cli {
namespace {

struct SceneCheckFlags {
  std::string file;
  std::string json;
};

const char* pass_name(render::ShaderPass p) {
  switch (p) {
    case render::ShaderPass::flat:
      return "flat";
    case render::ShaderPass::gouraud:
      return "gouraud";
    case render::ShaderPass::phong:
      return "phong";
    case render::ShaderPass::wire_depth:
      return "wire_depth";
    case render::ShaderPass::wire_lines:
      return "wire_lines";
  }
  return "phong";
}

// The programs the renderer compiles for this scene at its own shading model: the key of each drawn
// object (render::shader_key, as the renderer builds it), one entry per distinct key.
/// Lights of each type, and of each type those drawn with shadows (render::shadowed_lights).
struct LightCounts {
  int points = 0, directionals = 0, spots = 0;
  int shadowed_points = 0, shadowed_directionals = 0, shadowed_spots = 0;
};

LightCounts count_lights(const Scene& s) {
  LightCounts c;
  const std::vector<bool> shadowed = render::shadowed_lights(s);
  for (std::size_t i = 0; i < s.lights.size(); ++i) {
    const bool sh = i < shadowed.size() && shadowed[i];
    switch (s.lights[i].type) {
      case LightType::point:
        ++c.points;
        c.shadowed_points += sh ? 1 : 0;
        break;
      case LightType::directional:
        ++c.directionals;
        c.shadowed_directionals += sh ? 1 : 0;
        break;
      case LightType::spot:
        ++c.spots;
        c.shadowed_spots += sh ? 1 : 0;
        break;
    }
  }
  return c;
}

std::vector<render::ShaderKey> shader_variants(const Scene& s) {
  const LightCounts lc = count_lights(s);
  const render::ShaderPass pass = s.shading == Shading::flat      ? render::ShaderPass::flat
                                  : s.shading == Shading::gouraud ? render::ShaderPass::gouraud
                                  : s.shading == Shading::phong   ? render::ShaderPass::phong
                                                                  : render::ShaderPass::wire_lines;
  std::vector<render::ShaderKey> keys;
  auto add = [&keys](const render::ShaderKey& k) {
    for (const auto& have : keys)
      if (have == k) return;
    keys.push_back(k);
  };
  // As the renderer draws the scene with its default options (shadows on, their default filter).
  render::ShaderInputs in;
  in.point_lights = lc.points;
  in.directional_lights = lc.directionals;
  in.spot_lights = lc.spots;
  in.shadowed_points = lc.shadowed_points;
  in.shadowed_directionals = lc.shadowed_directionals;
  in.shadowed_spots = lc.shadowed_spots;
  in.shadow_filter = render::RendererOptions{}.shadow_filter;
  in.blinn = render::RendererOptions{}.blinn;
  in.fog = s.fog.has_value();
  in.fog_step = s.fog.has_value() && s.fog->end_m <= s.fog->start_m;
  bool drawn = false;
  for (const auto& o : s.objects) {
    if (!o.material) continue;
    drawn = true;
    const Rgb ks = o.material->ks;
    const render::ShaderKey k = render::shader_key(pass, in, ks.r > 0.0 || ks.g > 0.0 || ks.b > 0.0);
    add(k);
  }
  if (drawn && s.shading == Shading::wireframe)
    keys.insert(keys.begin(), render::shader_key(render::ShaderPass::wire_depth, in, false));
  return keys;
}

std::size_t mesh_bytes(const Mesh& m) {
  return m.positions.size() * sizeof(Vec3) + m.normals.size() * sizeof(Vec3) + m.indices.size() * sizeof(std::uint32_t);
}

std::size_t peak_rss_bytes() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  return static_cast<std::size_t>(u.ru_maxrss) * 1024;  // Linux reports kibibytes
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int fail_json(const SceneCheckFlags& f, const Error& e) {
  std::cerr << "tactus scene check: " << e.message << "\n";
  if (!f.json.empty()) {
    const nlohmann::json j{{"file", f.file},
                           {"valid", false},
                           {"error", {{"code", std::string(to_string(e.code))}, {"message", e.message}}}};
    if (auto st = write_output_file(f.json, j.dump(2) + "\n", "JSON"); !st)
      std::cerr << "tactus scene check: " << st.error().message << "\n";
  }
  return 1;
}

/// What the scene needs: shader variants, lights, drawn and touchable objects, moving ones. Returns
/// the bytes its meshes take.
std::size_t add_needs(nlohmann::json& j, const Scene& s, const std::vector<render::ShaderKey>& keys) {
  j["shader_variants"] = nlohmann::json::array();
  for (const auto& k : keys) {
    j["shader_variants"].push_back({{"pass", pass_name(k.pass)},
                                    {"point_lights", k.point_lights},
                                    {"directional_lights", k.directional_lights},
                                    {"spot_lights", k.spot_lights},
                                    {"shadowed_lights", k.shadowed_points + k.shadowed_directionals + k.shadowed_spots},
                                    {"specular", k.specular},
                                    {"fog", k.fog},
                                    {"fog_step", k.fog_step}});
  }
  const LightCounts lc = count_lights(s);
  const int shadowed = lc.shadowed_points + lc.shadowed_directionals + lc.shadowed_spots;
  j["lights"] = {{"point", lc.points},
                 {"directional", lc.directionals},
                 {"spot", lc.spots},
                 {"shadowed", shadowed},
                 {"total", s.lights.size()}};

  std::size_t total_mesh_bytes = 0, touchable = 0, touchable_tris = 0, drawn = 0, drawn_tris = 0;
  j["objects"] = nlohmann::json::array();
  for (const auto& o : s.objects) {
    const std::size_t tris = o.mesh.triangle_count();
    total_mesh_bytes += mesh_bytes(o.mesh);
    if (o.haptic) {
      ++touchable;
      touchable_tris += tris;
    }
    if (o.material) {
      ++drawn;
      drawn_tris += tris;
    }
    j["objects"].push_back(
        {{"name", o.name},
         {"mesh", o.mesh_source.builtin ? "builtin:" + o.mesh_source.builtin->kind : o.mesh_source.file.string()},
         {"triangles", tris},
         {"drawn", o.material.has_value()},
         {"touchable", o.haptic.has_value()}});
  }
  j["drawn_objects"] = drawn;
  j["drawn_triangles"] = drawn_tris;
  j["touchable_objects"] = touchable;
  j["touchable_triangles"] = touchable_tris;
  std::size_t moving = 0, dynamic = 0;
  for (const auto& o : s.objects) {
    moving += o.motion ? 1 : 0;
    dynamic += o.dynamics ? 1 : 0;
  }
  // Kinematic motions need the moving haptic world; rigid bodies need the physics world.
  j["physics"] = {{"needed", dynamic > 0}, {"dynamic_objects", dynamic}, {"moving_objects", moving}};
  return total_mesh_bytes;
}

/// The text report on stdout, from the JSON that holds every figure.
void print_report(const nlohmann::json& j, const Scene& s, const std::vector<render::ShaderKey>& keys) {
  const auto& lights = j["lights"];
  const auto& cost = j["cost"];
  const auto size = [](const nlohmann::json& v) { return v.get<std::size_t>(); };
  const auto mb = [](const nlohmann::json& v) { return static_cast<double>(v.get<std::size_t>()) / 1e6; };
  for (const auto& w : j["warnings"]) std::cerr << "tactus scene check: warning: " << w.get<std::string>() << "\n";
  std::printf("%s: valid\n", j["file"].get<std::string>().c_str());
  std::printf("needs:\n  shading %s, %zu shader variant(s):", to_string(s.shading), keys.size());
  for (const auto& k : keys)
    std::printf(" [%s %dP+%dD+%dS%s%s]", pass_name(k.pass), k.point_lights, k.directional_lights, k.spot_lights,
                k.specular ? " spec" : "", k.fog ? (k.fog_step ? " fog-step" : " fog") : "");
  std::printf("\n  lights: %zu point, %zu directional, %zu spot; %zu with shadows\n", size(lights["point"]),
              size(lights["directional"]), size(lights["spot"]), size(lights["shadowed"]));
  std::printf("  objects: %zu drawn (%zu triangles), %zu touchable (%zu triangles)\n", size(j["drawn_objects"]),
              size(j["drawn_triangles"]), size(j["touchable_objects"]), size(j["touchable_triangles"]));
  for (const auto& o : j["objects"]) {
    std::printf("    %-20s %10zu triangles  %s%s  %s\n", o["name"].get<std::string>().c_str(), size(o["triangles"]),
                o["drawn"].get<bool>() ? "drawn" : "-", o["touchable"].get<bool>() ? " touchable" : "",
                o["mesh"].get<std::string>().c_str());
  }
  const std::size_t moving = size(j["physics"]["moving_objects"]);
  const std::size_t dynamic = size(j["physics"]["dynamic_objects"]);
  if (moving + dynamic == 0)
    std::printf("  physics: none (no object moves or has dynamics)\n");
  else
    std::printf("  moving: %zu object(s) with a motion, %zu rigid bod%s\n", moving, dynamic,
                dynamic == 1 ? "y" : "ies");
  std::printf("cost:\n  scene load %.1f ms; haptic world build %.1f ms (BVH %.1f ms over %zu triangles",
              cost["scene_load_ms"].get<double>(), cost["haptic_world_build_ms"].get<double>(),
              cost["bvh_build_ms"].get<double>(), size(cost["bvh_triangles"]));
  if (size(cost["dropped_degenerate"]) > 0) std::printf(", %zu degenerate dropped", size(cost["dropped_degenerate"]));
  std::printf(")\n  memory: meshes %.2f MB, BVH %.2f MB; peak resident %.1f MB\n", mb(cost["mesh_bytes"]),
              mb(cost["bvh_bytes"]), mb(cost["peak_rss_bytes"]));
}

int run_check(const SceneCheckFlags& f) {
  if (!f.json.empty()) {
    if (auto st = check_output_path(f.json, "JSON"); !st) {
      std::cerr << "tactus scene check: " << st.error().message << "\n";
      return 1;
    }
  }
  const auto t_load = std::chrono::steady_clock::now();
  auto scene = load_scene(f.file);
  const double load_ms = ms_since(t_load);
  if (!scene) return fail_json(f, scene.error());
  const Scene& s = *scene;

  const auto t_build = std::chrono::steady_clock::now();
  // A scene with rigid bodies builds its physics world too: its errors are the scene's.
  std::optional<physics::PhysicsWorld> bodies;
  if (physics::PhysicsWorld::needed(s)) {
    auto pw = physics::PhysicsWorld::build(s);
    if (!pw) return fail_json(f, Error{"physics world: " + pw.error().message, pw.error().code});
    bodies.emplace(std::move(pw).value());
  }
  haptics::WorldOptions wo;
  wo.rigid_bodies = bodies.has_value();
  auto world = haptics::HapticWorld::build(s, wo);
  const double build_ms = ms_since(t_build);
  if (!world) return fail_json(f, world.error());

  nlohmann::json j;
  j["file"] = f.file;
  j["valid"] = true;
  j["warnings"] = s.warnings;
  for (const auto& w : world->warnings()) j["warnings"].push_back(w);
  j["shading"] = to_string(s.shading);

  const auto keys = shader_variants(s);
  const std::size_t total_mesh_bytes = add_needs(j, s, keys);

  double bvh_ms = 0.0;
  std::size_t bvh_bytes = 0, bvh_tris = 0, dropped = 0;
  j["haptic_objects"] = nlohmann::json::array();
  for (const auto& info : world->objects()) {
    const auto& b = info.bvh;
    const std::size_t bytes = b.node_bytes + b.index_bytes + b.triangle_bytes;
    bvh_ms += b.build_ms;
    bvh_bytes += bytes;
    bvh_tris += b.triangles;
    dropped += b.dropped_degenerate;
    j["haptic_objects"].push_back({{"name", info.name},
                                   {"triangles", b.triangles},
                                   {"dropped_degenerate", b.dropped_degenerate},
                                   {"bvh_nodes", b.nodes},
                                   {"bvh_depth", b.depth},
                                   {"bvh_build_ms", b.build_ms},
                                   {"bvh_bytes", bytes},
                                   {"stiffness_n_per_m", info.material.stiffness_n_per_m}});
  }
  j["cost"] = {{"scene_load_ms", load_ms},      {"haptic_world_build_ms", build_ms}, {"bvh_build_ms", bvh_ms},
               {"bvh_bytes", bvh_bytes},        {"mesh_bytes", total_mesh_bytes},    {"bvh_triangles", bvh_tris},
               {"dropped_degenerate", dropped}, {"peak_rss_bytes", peak_rss_bytes()}};

  // `--json -` puts the JSON on standard output alone.
  if (f.json != "-") print_report(j, s, keys);
  if (!f.json.empty()) {
    if (auto st = write_output_file(f.json, j.dump(2) + "\n", "JSON"); !st) {
      std::cerr << "tactus scene check: " << st.error().message << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace

void add_scene_command(CLI::App& app, int& exit_code) {
  auto* scene = app.add_subcommand("scene", "Scene file tools: validate a scene and say what it needs and costs");
  scene->require_subcommand(1);
  auto flags = std::make_shared<SceneCheckFlags>();
  auto* check = scene->add_subcommand(
      "check", "Validate a scene; print the shader variants, objects, lights and physics it needs and its cost");
  check->add_option("FILE", flags->file, "Scene file (JSON)")->required();
  check->add_option("--json", flags->json,
                    "Write the report (or the error) as JSON to FILE (- for standard output, alone)");
  check->callback([flags, &exit_code] {
    try {
      exit_code = run_check(*flags);
    } catch (const std::exception& e) {
      std::cerr << "tactus scene check: " << e.what() << "\n";
      exit_code = 1;
    }
  });
}

}  // namespace tactus::cli
