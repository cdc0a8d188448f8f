// The LOD chain without GL: simplification on welded positions reaches its targets on meshes with
// split vertices (a sphere's seam and poles, a torus's two seams, per-corner normals) and keeps a
// closed mesh closed: no crack (boundary edge) and no flipped triangle at any level.
#include "tactus/render/lod.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <utility>

#include "tactus/core/mesh.hpp"

namespace tactus::render {
namespace {

/// Every triangle its own three vertices with the face normal: a faceted ("flat-shaded") mesh, as an
/// OBJ with per-corner normals loads.
Mesh faceted(const Mesh& m) {
  Mesh f;
  for (std::size_t t = 0; t < m.indices.size(); t += 3) {
    const Vec3 a = m.positions[m.indices[t]], b = m.positions[m.indices[t + 1]], c = m.positions[m.indices[t + 2]];
    const Vec3 n = normalized(cross(b - a, c - a));
    for (const Vec3& p : {a, b, c}) {
      f.indices.push_back(static_cast<std::uint32_t>(f.positions.size()));
      f.positions.push_back(p);
      f.normals.push_back(n);
    }
  }
  return f;
}

/// Over welded positions: directed edges that have no opposite (a crack or a flipped triangle) and
/// directed edges used more than once (non-manifold or flipped).
struct Topology {
  std::size_t open_edges = 0, repeated_edges = 0, degenerate = 0;
};
Topology topology(const Mesh& m, const std::vector<std::uint32_t>& indices) {
  const auto weld = weld_positions(m.positions);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  Topology t;
  for (std::size_t i = 0; i < indices.size(); i += 3) {
    const std::uint32_t v[3] = {weld[indices[i]], weld[indices[i + 1]], weld[indices[i + 2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) {
      ++t.degenerate;
      continue;
    }
    for (int k = 0; k < 3; ++k) ++directed[{v[k], v[(k + 1) % 3]}];
  }
  for (const auto& [e, n] : directed) {
    if (n > 1) ++t.repeated_edges;
    if (directed.find({e.second, e.first}) == directed.end()) ++t.open_edges;
  }
  return t;
}

void expect_closed_chain_reaching_targets(const std::string& what, const Mesh& m, std::size_t min_levels) {
  SCOPED_TRACE(what);
  const Topology full = topology(m, m.indices);
  ASSERT_EQ(full.open_edges, 0u) << "the test mesh itself must be closed";
  ASSERT_EQ(full.repeated_edges, 0u);
  const auto chain = build_lod_chain(m.positions, m.normals, m.indices);
  ASSERT_GE(chain.size(), min_levels);
  EXPECT_EQ(chain[0].indices, m.indices);
  EXPECT_EQ(chain[0].error_m, 0.0);
  for (std::size_t l = 1; l < chain.size(); ++l) {
    const auto& lv = chain[l];
    const std::size_t tris = lv.indices.size() / 3, prev = chain[l - 1].indices.size() / 3;
    EXPECT_LE(tris, prev * 55 / 100) << "level " << l << " (" << tris << " of " << prev << ")";
    EXPECT_GE(tris, 64u);
    EXPECT_GT(lv.error_m, 0.0) << "level " << l;
    EXPECT_GE(lv.error_m, chain[l - 1].error_m) << "level " << l;
    const Topology t = topology(m, lv.indices);
    EXPECT_EQ(t.open_edges, 0u) << "level " << l << " has cracks";
    EXPECT_EQ(t.repeated_edges, 0u) << "level " << l << " is not manifold";
    EXPECT_EQ(t.degenerate, 0u) << "level " << l;
    for (const auto i : lv.indices) ASSERT_LT(i, m.positions.size());
    // Each corner's normal faces the way its simplified triangle does, but for the odd sliver that
    // simplification folds over its neighbours (meshoptimizer allows a few).
    std::size_t facing_away = 0;
    for (std::size_t i = 0; i < lv.indices.size(); i += 3) {
      const Vec3 a = m.positions[lv.indices[i]], b = m.positions[lv.indices[i + 1]], c = m.positions[lv.indices[i + 2]];
      const Vec3 face = normalized(cross(b - a, c - a));
      for (int k = 0; k < 3; ++k)
        if (dot(m.normals[lv.indices[i + static_cast<std::size_t>(k)]], face) <= 0.0) ++facing_away;
    }
    EXPECT_LE(facing_away, lv.indices.size() / 50) << "level " << l;
  }
}

TEST(LodChain, SphereWithSeamAndPolesSimplifiesClosedToItsTargets) {
  const Mesh s = make_sphere(1.0, 64, 32);  // a meridian seam and 65 copies of each pole vertex
  expect_closed_chain_reaching_targets("uv sphere", s, 6);
}

TEST(LodChain, PerCornerNormalsDoNotStopSimplification) {
  // Without welding every vertex of this mesh is on a border and nothing could be removed.
  expect_closed_chain_reaching_targets("faceted sphere", faceted(make_sphere(1.0, 48, 24)), 5);
}

TEST(LodChain, TorusWithTwoSeamsSimplifiesClosed) {
  expect_closed_chain_reaching_targets("torus", make_torus(0.6, 0.25, 120, 40), 6);
}

TEST(LodChain, FacetedCornersTakeTheCopyClosestToTheirFace) {
  // A faceted mesh has one copy of each position per face around it; a simplified triangle takes, at
  // each corner, the copy whose normal is closest to its own face normal, so it is lit almost as a
  // flat facet of its own.
  const Mesh f = faceted(make_sphere(1.0, 48, 24));
  const auto weld = weld_positions(f.positions);
  const auto chain = build_lod_chain(f.positions, f.normals, f.indices);
  ASSERT_GE(chain.size(), 3u);
  const auto& lv = chain[2];
  std::vector<double> dots;
  std::size_t not_best = 0;
  for (std::size_t i = 0; i < lv.indices.size(); i += 3) {
    const Vec3 a = f.positions[lv.indices[i]], b = f.positions[lv.indices[i + 1]], c = f.positions[lv.indices[i + 2]];
    const Vec3 face = normalized(cross(b - a, c - a));
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t v = lv.indices[i + k];
      const double d = dot(f.normals[v], face);
      dots.push_back(d);
      for (std::uint32_t u = 0; u < f.positions.size(); ++u)
        if (weld[u] == weld[v] && dot(f.normals[u], face) > d + 1e-12) {
          ++not_best;
          break;
        }
    }
  }
  EXPECT_EQ(not_best, 0u);
  std::sort(dots.begin(), dots.end());
  EXPECT_GT(dots[dots.size() / 2], 0.97) << "median corner normal against its face";
}

TEST(LodChain, SmallOrSingleLevelMeshesKeepFullDetailOnly) {
  const Mesh box = make_box(1.0, 1.0, 1.0);  // 12 triangles
  EXPECT_EQ(build_lod_chain(box.positions, box.normals, box.indices).size(), 1u);
  const Mesh s = make_sphere(1.0, 32, 16);
  LodBuildOptions one;
  one.max_levels = 1;
  EXPECT_EQ(build_lod_chain(s.positions, s.normals, s.indices, one).size(), 1u);
  EXPECT_EQ(build_lod_chain({}, {}, {}).size(), 1u);
}

TEST(WeldPositions, JoinsCopiesWithinTheToleranceOnly) {
  // The seam of a sphere: sin(2π) is −2.4e-16, not 0.
  const std::vector<Vec3> p = {
      {1.0, 0.0, 0.0}, {1.0, -2.4e-16, 0.0}, {1.0, 0.001, 0.0}, {0.0, 1.0, 0.0}, {1.0, 0.0, 0.0}};
  const auto w = weld_positions(p);
  ASSERT_EQ(w.size(), p.size());
  EXPECT_EQ(w[0], 0u);
  EXPECT_EQ(w[1], 0u);
  EXPECT_EQ(w[2], 2u) << "1 mm apart on a mesh 1.4 m across is a different vertex";
  EXPECT_EQ(w[3], 3u);
  EXPECT_EQ(w[4], 0u);
  EXPECT_TRUE(weld_positions({}).empty());
}

}  // namespace
}  // namespace tactus::render
