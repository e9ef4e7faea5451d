#include "assemble/geometry/mesh_clean.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

#include <fmt/format.h>

#include "assemble/geometry/point_grid.h"

namespace assemble::geometry {
namespace {

std::uint64_t EdgeKey(int a, int b) {
  const auto lo = static_cast<std::uint32_t>(std::min(a, b));
  const auto hi = static_cast<std::uint32_t>(std::max(a, b));
  return (static_cast<std::uint64_t>(lo) << 32) | hi;
}

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

MeshTopology AnalyzeTopology(const TriangleMesh& mesh) {
  MeshTopology topology;
  // Per undirected edge: number of uses and the sum of directions (+1 for a < b, -1 otherwise).
  struct EdgeUse {
    int count = 0;
    int direction_sum = 0;
  };
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve(mesh.faces.size() * 2);
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      EdgeUse& use = edges[EdgeKey(a, b)];
      ++use.count;
      use.direction_sum += a < b ? 1 : -1;
      const int ra = Find(parent, a), rb = Find(parent, b);
      if (ra != rb) parent[ra] = rb;
      used[a] = 1;
    }
  }
  for (const auto& [key, use] : edges) {
    if (use.count == 1) {
      ++topology.open_edges;
    } else if (use.count > 2) {
      ++topology.nonmanifold_edges;
    } else if (use.direction_sum != 0) {
      ++topology.inconsistent_edges;
    }
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (used[v] && Find(parent, static_cast<int>(v)) == static_cast<int>(v)) ++topology.shells;
  }
  return topology;
}

double SignedVolume(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) return 0.0;
  // Relative to the bounds' centre, for less cancellation on meshes far from the origin.
  const Eigen::Vector3d o = mesh.Bounds().center();
  double six_volume = 0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    six_volume += (mesh.vertices[f[0]] - o)
                      .dot((mesh.vertices[f[1]] - o).cross(mesh.vertices[f[2]] - o));
  }
  return six_volume / 6.0;
}

TriangleMesh CleanMesh(const TriangleMesh& mesh, const CleanOptions& options, MeshReport* report) {
  MeshReport local;
  MeshReport& r = report ? *report : local;
  r = MeshReport{};
  r.input_vertices = mesh.vertices.size();
  r.input_faces = mesh.faces.size();

  // 1. Weld: hash vertices into cells of the tolerance's size and merge with any earlier vertex
  //    within the tolerance in the 27 neighbouring cells.
  const double tolerance = std::max(options.weld_tolerance_relative * mesh.Diagonal(), 0.0);
  std::vector<int> remap(mesh.vertices.size());
  TriangleMesh result;
  result.vertices.reserve(mesh.vertices.size());
  if (tolerance > 0) {
    PointGrid grid(tolerance, mesh.Bounds().min(), &result.vertices);
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Eigen::Vector3d& p = mesh.vertices[i];
      int match = grid.Find(p, [](int) { return true; });
      if (match < 0) {
        match = static_cast<int>(result.vertices.size());
        result.vertices.push_back(p);
        grid.Insert(match, p);
      } else {
        ++r.welded_vertices;
      }
      remap[i] = match;
    }
  } else {
    result.vertices = mesh.vertices;
    std::iota(remap.begin(), remap.end(), 0);
  }

  // 2. Faces: drop repeated-vertex, zero-area and duplicate faces.
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> seen;  // hash of sorted ids -> faces
  result.faces.reserve(mesh.faces.size());
  const double area_floor = 1e-14 * std::pow(std::max(mesh.Diagonal(), 1e-300), 2);
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3i g(remap[f[0]], remap[f[1]], remap[f[2]]);
    if (g[0] == g[1] || g[1] == g[2] || g[0] == g[2]) {
      ++r.degenerate_faces;
      continue;
    }
    const Eigen::Vector3d& a = result.vertices[g[0]];
    const double twice_area =
        (result.vertices[g[1]] - a).cross(result.vertices[g[2]] - a).norm();
    if (!(twice_area > area_floor)) {
      ++r.degenerate_faces;
      continue;
    }
    std::array<int, 3> sorted = {g[0], g[1], g[2]};
    std::sort(sorted.begin(), sorted.end());
    const std::uint64_t key = (static_cast<std::uint64_t>(sorted[0]) * 2654435761ULL) ^
                              (static_cast<std::uint64_t>(sorted[1]) << 21) ^
                              (static_cast<std::uint64_t>(sorted[2]) << 42);
    bool duplicate = false;
    for (std::size_t other : seen[key]) {
      std::array<int, 3> o = {result.faces[other][0], result.faces[other][1],
                              result.faces[other][2]};
      std::sort(o.begin(), o.end());
      if (o == sorted) {
        duplicate = true;
        break;
      }
    }
    if (duplicate) {
      ++r.duplicate_faces;
      continue;
    }
    seen[key].push_back(result.faces.size());
    result.faces.push_back(g);
  }

  // 3. Compact: drop vertices no face uses.
  std::vector<int> compact(result.vertices.size(), -1);
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(result.vertices.size());
  for (Eigen::Vector3i& f : result.faces) {
    for (int k = 0; k < 3; ++k) {
      if (compact[f[k]] < 0) {
        compact[f[k]] = static_cast<int>(kept.size());
        kept.push_back(result.vertices[f[k]]);
      }
      f[k] = compact[f[k]];
    }
  }
  r.unreferenced_vertices = result.vertices.size() - kept.size();
  result.vertices = std::move(kept);

  // 4. Orientation: a consistently oriented closed mesh with negative volume is inside out.
  r.topology = AnalyzeTopology(result);
  if (r.topology.open_edges == 0 && r.topology.inconsistent_edges == 0 &&
      SignedVolume(result) < 0) {
    for (Eigen::Vector3i& f : result.faces) std::swap(f[1], f[2]);
    r.flipped_inside_out = true;
  }
  return result;
}

std::vector<std::string> MeshReport::Warnings() const {
  std::vector<std::string> warnings;
  if (topology.open_edges > 0) {
    warnings.push_back(fmt::format("mesh is not closed: {} open edges", topology.open_edges));
  }
  if (topology.nonmanifold_edges > 0) {
    warnings.push_back(fmt::format("{} non-manifold edges (used by 3 or more faces)",
                                   topology.nonmanifold_edges));
  }
  if (topology.inconsistent_edges > 0) {
    warnings.push_back(fmt::format("inconsistent face orientation at {} edges",
                                   topology.inconsistent_edges));
  }
  if (topology.shells > 1) warnings.push_back(fmt::format("{} shells", topology.shells));
  if (degenerate_faces > 0) {
    warnings.push_back(fmt::format("dropped {} degenerate faces", degenerate_faces));
  }
  if (duplicate_faces > 0) {
    warnings.push_back(fmt::format("dropped {} duplicate faces", duplicate_faces));
  }
  if (flipped_inside_out) warnings.push_back("mesh was inside out; faces flipped");
  return warnings;
}

}  // namespace assemble::geometry

namespace assemble::geometry {

TriangleMesh FillHoles(const TriangleMesh& mesh, std::size_t* loops_filled) {
  // Directed boundary half-edges: a->b used by a face while b->a is used by none.
  std::unordered_map<std::uint64_t, int> directed;  // (a,b) -> count
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
           static_cast<std::uint32_t>(b);
  };
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) ++directed[key(f[k], f[(k + 1) % 3])];
  }
  std::unordered_multimap<int, int> boundary;  // from vertex -> to vertex
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      if (directed.find(key(b, a)) == directed.end()) boundary.emplace(a, b);
    }
  }
  TriangleMesh result = mesh;
  std::size_t filled = 0;
  while (!boundary.empty()) {
    auto it = boundary.begin();
    const int start = it->first;
    std::vector<int> loop = {start};
    int current = it->second;
    boundary.erase(it);
    while (current != start) {
      auto next = boundary.find(current);
      if (next == boundary.end()) break;  // open chain (non-manifold boundary): give up on it
      loop.push_back(current);
      current = next->second;
      boundary.erase(next);
    }
    if (current != start || loop.size() < 3) continue;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int v : loop) centroid += result.vertices[v];
    centroid /= static_cast<double>(loop.size());
    const int c = static_cast<int>(result.vertices.size());
    result.vertices.push_back(centroid);
    // The loop runs along the faces' edges a->b; the filling face must run b->a.
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const int a = loop[i], b = loop[(i + 1) % loop.size()];
      result.faces.emplace_back(c, b, a);
    }
    ++filled;
  }
  if (loops_filled) *loops_filled = filled;
  return result;
}

}  // namespace assemble::geometry
