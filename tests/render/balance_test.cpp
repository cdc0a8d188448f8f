// The pipeline-balance verdict follows the measurements.
#include <gtest/gtest.h>

#include "tactus/render/balance.hpp"

namespace tactus::render {
namespace {

BalanceMeasurements base() {
  BalanceMeasurements m;
  m.base_ms = 20.0;
  m.app_ms = 1.0;
  m.app_load = {{0.0, 20.0}, {2.0, 22.0}, {5.0, 25.0}};
  m.no_lights_ms = 20.0;
  m.low_res_ms = 20.0;
  m.fewer_tris_ms = 20.0;
  m.fewer_tris_fraction = 0.25;
  return m;
}

TEST(Balance, FillBoundWhenResolutionIsWhatHelps) {
  auto m = base();
  m.low_res_ms = 8.0;
  m.fewer_tris_ms = 18.0;
  const auto v = judge_balance(m);
  EXPECT_EQ(v.verdict, Bottleneck::fill) << v.reason;
  EXPECT_NEAR(v.speedup_low_res, 2.5, 1e-12);
}

TEST(Balance, TransformBoundWhenTrianglesAreWhatHelpsEvenIfLightsChangeNothing) {
  // A software rasteriser: removing lights changes nothing, fewer triangles does.
  auto m = base();
  m.fewer_tris_ms = 9.0;
  m.low_res_ms = 17.0;
  const auto v = judge_balance(m);
  EXPECT_EQ(v.verdict, Bottleneck::transform) << v.reason;
  EXPECT_NEAR(v.speedup_no_lights, 1.0, 1e-12);
}

TEST(Balance, LightsCountWhereTheLightingRuns) {
  auto m = base();
  m.no_lights_ms = 10.0;  // only removing lights helps
  m.lighting_per_pixel = true;
  EXPECT_EQ(judge_balance(m).verdict, Bottleneck::fill);
  m.lighting_per_pixel = false;  // gouraud/flat: lighting is per vertex, in the geometry stage
  EXPECT_EQ(judge_balance(m).verdict, Bottleneck::transform);
}

TEST(Balance, CpuBoundWhenTheApplicationStageDominates) {
  auto m = base();
  m.app_ms = 14.0;
  m.low_res_ms = 16.0;
  EXPECT_EQ(judge_balance(m).verdict, Bottleneck::cpu);
  // Or when nothing GPU-side helps and application work shows up one for one.
  auto n = base();
  const auto v = judge_balance(n);
  EXPECT_EQ(v.verdict, Bottleneck::cpu) << v.reason;
  EXPECT_NEAR(v.app_slope, 1.0, 1e-9);
}

TEST(Balance, BalancedWhenNothingMoves) {
  auto m = base();
  m.app_load = {{0.0, 20.0}, {5.0, 20.5}};  // the application overlaps the GPU
  const auto v = judge_balance(m);
  EXPECT_EQ(v.verdict, Bottleneck::balanced) << v.reason;
  EXPECT_FALSE(v.reason.empty());
}

}  // namespace
}  // namespace tactus::render
