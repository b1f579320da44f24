// Boundary edges of triangle meshes; see mesh_topology.h.
#include "core/mesh_topology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace mfrt::core {

BoundaryEdges findBoundaryEdges(const TriangleMesh& mesh) {
  BoundaryEdges out;
  if (mesh.positions.empty()) return out;
  const Box3 box = meshBounds(mesh);
  const DVec3 extent = box.upper - box.lower;
  const double eps = 1e-6 * std::max({extent.x, extent.y, extent.z, 1e-30});
  // Weld: each vertex joins the first earlier vertex within eps (max norm), looked up in the
  // 27 grid cells of size eps around it, so a pair straddling a cell border still meets.
  struct CellHash {
    std::size_t operator()(const std::array<long long, 3>& c) const {
      return std::size_t(c[0] * 73856093ll ^ c[1] * 19349663ll ^ c[2] * 83492791ll);
    }
  };
  std::unordered_map<std::array<long long, 3>, std::vector<std::uint32_t>, CellHash> cells;
  std::vector<std::uint32_t> weld(mesh.positions.size());
  const auto cellOf = [&](const Vec3& p, int a) {
    return (long long)(std::floor((double(p[a]) - box.lower[a]) / eps));
  };
  for (std::uint32_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3& p = mesh.positions[i];
    const std::array<long long, 3> c = {cellOf(p, 0), cellOf(p, 1), cellOf(p, 2)};
    weld[i] = i;
    for (int dz = -1; dz <= 1 && weld[i] == i; ++dz)
      for (int dy = -1; dy <= 1 && weld[i] == i; ++dy)
        for (int dx = -1; dx <= 1 && weld[i] == i; ++dx) {
          const auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells.end()) continue;
          for (std::uint32_t j : it->second) {
            const DVec3 d = glm::abs(DVec3(mesh.positions[j]) - DVec3(p));
            if (std::max({d.x, d.y, d.z}) <= eps) {
              weld[i] = j;
              break;
            }
          }
        }
    if (weld[i] == i) cells[c].push_back(i);
  }
  // Count each undirected edge of the triangles that keep three distinct vertices.
  std::unordered_map<std::uint64_t, std::uint32_t> uses;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const std::uint32_t v[3] = {weld[mesh.indices[t]], weld[mesh.indices[t + 1]], weld[mesh.indices[t + 2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = std::min(v[e], v[(e + 1) % 3]), b = std::max(v[e], v[(e + 1) % 3]);
      ++uses[(std::uint64_t(a) << 32) | b];
    }
  }
  std::uint64_t first = ~std::uint64_t(0);
  for (const auto& [edge, n] : uses)
    if (n % 2 != 0) {
      ++out.count;
      first = std::min(first, edge);  // the same example whatever the hash order
    }
  if (out.count > 0) {
    out.exampleFrom = mesh.positions[first >> 32];
    out.exampleTo = mesh.positions[first & 0xffffffffu];
  }
  return out;
}

}  // namespace mfrt::core
