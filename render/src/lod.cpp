#include "tactus/render/lod.hpp"

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace tactus::render {

namespace {

struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey&) const noexcept = default;
};
struct CellHash {
  std::size_t operator()(const CellKey& k) const noexcept {
    const auto h = static_cast<std::uint64_t>(k.x) * 73856093ULL ^ static_cast<std::uint64_t>(k.y) * 19349663ULL ^
                   static_cast<std::uint64_t>(k.z) * 83492791ULL;
    return static_cast<std::size_t>(h);
  }
};

}  // namespace

std::vector<std::uint32_t> weld_positions(const std::vector<Vec3>& positions, double tolerance) {
  std::vector<std::uint32_t> remap(positions.size());
  if (positions.empty()) return remap;
  Vec3 lo = positions.front(), hi = lo;
  for (const auto& p : positions) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const double eps = std::max(tolerance * norm(hi - lo), 1e-12);
  // A grid of cells of size eps: a vertex's partner within eps lies in one of the 27 cells around it.
  std::unordered_map<CellKey, std::vector<std::uint32_t>, CellHash> grid;
  grid.reserve(positions.size());
  auto cell = [&](const Vec3& p) {
    return CellKey{static_cast<std::int64_t>(std::floor((p.x - lo.x) / eps)),
                   static_cast<std::int64_t>(std::floor((p.y - lo.y) / eps)),
                   static_cast<std::int64_t>(std::floor((p.z - lo.z) / eps))};
  };
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3& p = positions[i];
    const CellKey c = cell(p);
    std::uint32_t found = static_cast<std::uint32_t>(i);
    for (std::int64_t dx = -1; dx <= 1 && found == i; ++dx)
      for (std::int64_t dy = -1; dy <= 1 && found == i; ++dy)
        for (std::int64_t dz = -1; dz <= 1 && found == i; ++dz) {
          const auto it = grid.find(CellKey{c.x + dx, c.y + dy, c.z + dz});
          if (it == grid.end()) continue;
          for (const std::uint32_t j : it->second) {
            if (norm(positions[j] - p) <= eps) {
              found = j;  // j is a representative (only those are in the grid)
              break;
            }
          }
        }
    remap[i] = found;
    if (found == i) grid[c].push_back(found);
  }
  return remap;
}

std::vector<LodChainLevel> build_lod_chain(const std::vector<Vec3>& positions, const std::vector<Vec3>& normals,
                                           const std::vector<std::uint32_t>& indices, const LodBuildOptions& opts) {
  std::vector<LodChainLevel> chain;
  chain.push_back(LodChainLevel{indices, 0.0});
  const std::size_t full = indices.size();
  if (opts.max_levels <= 1 || full / 3 < 2 * opts.min_triangles || positions.empty()) return chain;

  // Simplify on welded positions: meshoptimizer sees one vertex per distinct position (a compact
  // buffer, so it finds no copies to treat as seams), and every split copy of a position is one
  // vertex to it.
  const std::vector<std::uint32_t> remap = weld_positions(positions, opts.weld_tolerance);
  std::vector<std::uint32_t> compact_of(positions.size(), UINT32_MAX);
  std::vector<std::uint32_t> rep_of_compact;
  std::vector<float> pos;
  std::vector<std::uint32_t> welded(full);
  for (std::size_t i = 0; i < full; ++i) {
    const std::uint32_t rep = remap[indices[i]];
    if (compact_of[rep] == UINT32_MAX) {
      compact_of[rep] = static_cast<std::uint32_t>(rep_of_compact.size());
      rep_of_compact.push_back(rep);
      pos.push_back(static_cast<float>(positions[rep].x));
      pos.push_back(static_cast<float>(positions[rep].y));
      pos.push_back(static_cast<float>(positions[rep].z));
    }
    welded[i] = compact_of[rep];
  }
  const std::size_t compact_count = rep_of_compact.size();
  const float scale = meshopt_simplifyScale(pos.data(), compact_count, sizeof(float) * 3);
  // The mesh vertices each welded vertex stands for.
  std::vector<std::vector<std::uint32_t>> copies(compact_count);
  for (const std::uint32_t v : indices) {
    auto& list = copies[compact_of[remap[v]]];
    if (std::find(list.begin(), list.end(), v) == list.end()) list.push_back(v);
  }
  const bool have_normals = normals.size() == positions.size();

  std::vector<std::uint32_t> dst(full);
  std::size_t prev = full;
  for (int l = 1; l < opts.max_levels; ++l) {
    const std::size_t target = (prev / 2) / 3 * 3;
    if (target / 3 < opts.min_triangles) break;
    float err = 0.0f;
    const std::size_t n = meshopt_simplify(dst.data(), welded.data(), full, pos.data(), compact_count,
                                           sizeof(float) * 3, target, 0.2f, 0, &err);
    if (n < 3 || static_cast<double>(n) > static_cast<double>(prev) * opts.stall_fraction) break;  // stalled
    LodChainLevel lv;
    lv.indices.resize(n);
    for (std::size_t t = 0; t < n; t += 3) {
      const Vec3& a = positions[rep_of_compact[dst[t]]];
      const Vec3& b = positions[rep_of_compact[dst[t + 1]]];
      const Vec3& c = positions[rep_of_compact[dst[t + 2]]];
      const Vec3 face = normalized(cross(b - a, c - a));
      for (std::size_t k = 0; k < 3; ++k) {
        const auto& list = copies[dst[t + k]];
        std::uint32_t best = rep_of_compact[dst[t + k]];
        if (have_normals && list.size() > 1) {
          double best_dot = -2.0;
          for (const std::uint32_t v : list) {
            const double d = dot(normalized(normals[v]), face);
            if (d > best_dot) {
              best_dot = d;
              best = v;
            }
          }
        } else if (!list.empty()) {
          best = list.front();
        }
        lv.indices[t + k] = best;
      }
    }
    meshopt_optimizeVertexCache(lv.indices.data(), lv.indices.data(), n, positions.size());
    lv.error_m = static_cast<double>(err) * static_cast<double>(scale);
    chain.push_back(std::move(lv));
    prev = n;
  }
  return chain;
}

}  // namespace tactus::render
