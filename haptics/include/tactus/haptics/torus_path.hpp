// The scripted benchmark path of `tactus bench haptics`: a device circling over and into a torus
// (ring radius 0.5 m, tube radius 0.15 m, x-y plane, axis +z).
#pragma once

#include "tactus/core/scene.hpp"
#include "tactus/core/vec.hpp"

namespace tactus::haptics {

struct TorusPath {
  double ring_radius_m = 0.5;
  double tube_radius_m = 0.15;
  /// Device position at time t (s): c + (r − d(t))·(cos s·u + sin s·z) with u = (−sin θ, cos θ, 0),
  /// c = R·u, θ = 0.5·t, s = 1.3·t, d(t) = 0.005 − 0.02·cos(2π·0.3·(t − 0.5)) for t >= 0.5 and a
  /// linear approach from d = −0.1 at t = 0 before.
  [[nodiscard]] Vec3 position(double t_s) const noexcept;
  /// Analytic time derivative of position().
  [[nodiscard]] Vec3 velocity(double t_s) const noexcept;
  /// Penetration depth d(t) of the device below the tube surface (m; negative: outside).
  [[nodiscard]] static double depth(double t_s) noexcept;
};

/// A scene with the one haptic torus of the benchmark: ring × tube segments, proxy radius 0.01 m,
/// stiffness 100 N/m, friction 0.2 static / 0.1 dynamic.
[[nodiscard]] Scene torus_bench_scene(int ring_segments, int tube_segments);

}  // namespace tactus::haptics
