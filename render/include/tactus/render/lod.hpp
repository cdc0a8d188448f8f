// The LOD chain of a mesh: levels of half the triangles each, simplified with meshoptimizer on a
// position-welded index buffer (so split vertices — texture or normal seams, poles, per-corner
// normals — neither block simplification nor open cracks), each level mapped back to the mesh's own
// vertices. No GL: the renderer uploads the index ranges.
#pragma once

#include <cstdint>
#include <vector>

#include "tactus/core/vec.hpp"

namespace tactus::render {

struct LodBuildOptions {
  int max_levels = 6;              // full detail included
  std::size_t min_triangles = 64;  // no level below this
  double stall_fraction = 0.85;    // stop when a level keeps more than this of the previous one
  double weld_tolerance = 1e-6;    // vertices closer than this × the bounding-box diagonal are welded
};

struct LodChainLevel {
  std::vector<std::uint32_t> indices;  // into the mesh's vertices
  double error_m = 0.0;                // deviation from full detail, object metres (0 for level 0)
};

/// Level 0 is `indices` as given; each further level targets half the previous level's triangles
/// and is simplified from the full mesh. Corners of a simplified triangle are the mesh vertex at the
/// welded position whose normal is closest to the triangle's face normal (so hard edges keep their
/// per-face normals and smooth seams keep theirs).
[[nodiscard]] std::vector<LodChainLevel> build_lod_chain(const std::vector<Vec3>& positions,
                                                         const std::vector<Vec3>& normals,
                                                         const std::vector<std::uint32_t>& indices,
                                                         const LodBuildOptions& opts = {});

/// For each vertex, the first vertex within `tolerance` × the bounding-box diagonal of it (itself
/// when none comes before): the position-only remap the chain simplifies with.
[[nodiscard]] std::vector<std::uint32_t> weld_positions(const std::vector<Vec3>& positions, double tolerance = 1e-6);

}  // namespace tactus::render
