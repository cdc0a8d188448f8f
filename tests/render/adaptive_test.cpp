// The adaptive controller against a model of a renderer whose cost falls with LOD and resolution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tactus/render/adaptive.hpp"

namespace tactus::render {
namespace {

// Frame time of a scene: geometry cost falls as the error budget rises (halving triangles per
// doubling of error), fill cost with the pixel count.
double model_frame_s(const AdaptiveState& s, double geometry_ms, double fill_ms) {
  const double tri_fraction = 1.0 / std::max(1.0, s.lod_error_px / 0.5);
  return (geometry_ms * tri_fraction + fill_ms * s.resolution_scale * s.resolution_scale) * 1e-3;
}

TEST(AdaptiveController, HoldsSixtyHertzByLodWhenGeometryBound) {
  AdaptiveController c({.target_hz = 60.0});
  for (int i = 0; i < 200; ++i) c.update(model_frame_s(c.state(), 40.0, 4.0), c.state().lod_error_px);
  EXPECT_TRUE(c.state().holding) << c.state().frame_ms << " ms";
  EXPECT_LE(c.state().frame_ms, 1000.0 / 60.0);
  EXPECT_GT(c.state().lod_error_px, 0.5);
  EXPECT_DOUBLE_EQ(c.state().resolution_scale, 1.0) << "LOD alone was enough";
}

TEST(AdaptiveController, DropsResolutionWhenFillBound) {
  AdaptiveController c({.target_hz = 60.0});
  for (int i = 0; i < 300; ++i) c.update(model_frame_s(c.state(), 2.0, 30.0), 0.0);
  EXPECT_TRUE(c.state().holding) << c.state().frame_ms << " ms";
  EXPECT_LT(c.state().resolution_scale, 1.0);
  EXPECT_GE(c.state().resolution_scale, 0.5);
  EXPECT_DOUBLE_EQ(c.state().lod_error_px, 8.0) << "LOD is spent before resolution";
  EXPECT_GT(c.state().paying_error_px, 0.0);
}

TEST(AdaptiveController, ReturnsToFullQualityWhenLoadGoes) {
  AdaptiveController c({.target_hz = 90.0});
  for (int i = 0; i < 300; ++i) c.update(model_frame_s(c.state(), 10.0, 30.0), 1.0);
  ASSERT_LT(c.state().resolution_scale, 1.0);
  for (int i = 0; i < 600; ++i) c.update(0.002, 0.2);
  EXPECT_DOUBLE_EQ(c.state().resolution_scale, 1.0);
  EXPECT_DOUBLE_EQ(c.state().lod_error_px, 0.5);
  EXPECT_NEAR(c.state().paying_error_px, 0.2, 1e-12);
}

TEST(AdaptiveController, ReportsWhenTheTargetCannotBeHeld) {
  AdaptiveController c({.target_hz = 90.0});
  for (int i = 0; i < 300; ++i) c.update(0.050, 8.0);  // nothing helps
  EXPECT_FALSE(c.state().holding);
  EXPECT_DOUBLE_EQ(c.state().resolution_scale, 0.5);
  EXPECT_NEAR(c.state().paying_error_px, 8.0 / 0.5 + 1.0, 1e-9);
  EXPECT_EQ(c.scaled(1280), 640);
}

TEST(AdaptiveController, IgnoresNonsenseFrameTimes) {
  AdaptiveController c;
  c.update(0.010, 0.0);
  const double before = c.state().frame_ms;
  c.update(std::nan(""), 0.0);
  c.update(-1.0, 0.0);
  EXPECT_DOUBLE_EQ(c.state().frame_ms, before);
}

}  // namespace
}  // namespace tactus::render
