// Frame cost of the renderer against a bare draw of the same mesh and shader, per shading model and
// model size; and the CPU-side pieces (reference lighting, mesh preparation, LOD chain build).
//   bench_render --benchmark_filter=Draw --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <epoxy/gl.h>

#include <optional>

#include "tactus/render/bench.hpp"
#include "tactus/render/bench_scenes.hpp"
#include "tactus/render/context.hpp"
#include "tactus/render/mesh_prep.hpp"
#include "tactus/render/reference.hpp"
#include "tactus/render/renderer.hpp"

namespace {

using namespace tactus;

constexpr int kW = 640, kH = 360;

render::HeadlessContext* context() {
  static std::optional<render::HeadlessContext> ctx = [] {
    auto c = render::HeadlessContext::create(kW, kH);
    return c ? std::optional<render::HeadlessContext>(std::move(c).value()) : std::nullopt;
  }();
  return ctx ? &*ctx : nullptr;
}

const char* model_name(std::int64_t i) { return i == 0 ? "torus600" : "torus134754"; }

void BM_DrawRenderer(benchmark::State& state) {
  if (context() == nullptr) {
    state.SkipWithError("no headless EGL context");
    return;
  }
  context()->bind();
  const Scene scene = *render::bench_scene(model_name(state.range(0)));
  render::RendererOptions opts;
  opts.shading = static_cast<Shading>(state.range(1));
  opts.lod = false;
  auto r = render::SceneRenderer::create(scene, opts);
  if (!r) {
    state.SkipWithError(r.error().message.c_str());
    return;
  }
  r->draw(scene.camera, kW, kH);  // builds the flat and edge buffers the first draw of a mode needs
  glFinish();
  for (auto _ : state) {
    r->draw(scene.camera, kW, kH);
    glFinish();
  }
  state.SetLabel(std::string(model_name(state.range(0))) + " " + to_string(opts.shading));
}
BENCHMARK(BM_DrawRenderer)
    ->ArgsProduct({{0, 1}, {static_cast<int>(Shading::wireframe), static_cast<int>(Shading::flat),
                            static_cast<int>(Shading::gouraud), static_cast<int>(Shading::phong)}})
    ->Unit(benchmark::kMillisecond);

void BM_DrawBare(benchmark::State& state) {
  if (context() == nullptr) {
    state.SkipWithError("no headless EGL context");
    return;
  }
  context()->bind();
  const Scene scene = *render::bench_scene(model_name(state.range(0)));
  const auto shading = static_cast<Shading>(state.range(1));
  auto b = render::BareDraw::create(scene, 0, shading, scene.camera, kW, kH);
  if (!b) {
    state.SkipWithError(b.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    b->draw();
    glFinish();
  }
  state.SetLabel(std::string(model_name(state.range(0))) + " " + to_string(shading) + " bare");
}
BENCHMARK(BM_DrawBare)
    ->ArgsProduct({{0, 1}, {static_cast<int>(Shading::gouraud), static_cast<int>(Shading::phong)}})
    ->Unit(benchmark::kMillisecond);

void BM_ReferenceShade(benchmark::State& state) {
  const Scene scene = *render::bench_scene("torus600", static_cast<int>(state.range(0)));
  const Material m = *scene.objects[0].material;
  Vec3 p{0.1, 0.2, 0.3};
  for (auto _ : state) {
    benchmark::DoNotOptimize(render::reference::shade(scene, m, p, {0.0, 1.0, 0.0}, scene.camera.position));
    p.x += 1e-9;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReferenceShade)->Arg(1)->Arg(8);

void BM_PrepareMesh(benchmark::State& state) {
  const Mesh m = make_torus(0.5, 0.15, 607, 111);
  for (auto _ : state) benchmark::DoNotOptimize(render::prepare_mesh(m));
}
BENCHMARK(BM_PrepareMesh)->Unit(benchmark::kMillisecond);

void BM_CreateWithLodChain(benchmark::State& state) {
  if (context() == nullptr) {
    state.SkipWithError("no headless EGL context");
    return;
  }
  const Scene scene = *render::bench_scene("torus134754");
  for (auto _ : state) benchmark::DoNotOptimize(render::SceneRenderer::create(scene, {}));
}
BENCHMARK(BM_CreateWithLodChain)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
