#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace assemble::geometry {

/// A hash grid over indexed points for "which stored point lies within `radius` of p" queries:
/// cells of the radius's size, a query looks at the 27 around p. Used to weld vertices and to
/// match the vertices of congruent meshes. Hand-written: a k-d tree (nanoflann) answers the same
/// query, but these callers insert while they query and need the first match in insertion order.
class PointGrid {
 public:
  /// `points` holds the coordinates of every index inserted; it must outlive the grid and may
  /// grow between calls.
  PointGrid(double radius, const Eigen::Vector3d& origin,
            const std::vector<Eigen::Vector3d>* points)
      : radius_(radius), origin_(origin), points_(points) {}

  void Insert(int index, const Eigen::Vector3d& p) { cells_[CellOf(p)].push_back(index); }

  /// The first inserted index within the radius of `p` for which `accept(index)` holds, or -1.
  template <typename Accept>
  int Find(const Eigen::Vector3d& p, Accept accept) const {
    const std::array<std::int64_t, 3> cell = CellOf(p);
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
          if (it == cells_.end()) continue;
          for (const int candidate : it->second) {
            if (((*points_)[candidate] - p).norm() <= radius_ && accept(candidate)) {
              return candidate;
            }
          }
        }
      }
    }
    return -1;
  }

 private:
  struct CellHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
      return static_cast<std::size_t>(c[0] * 73856093LL ^ c[1] * 19349663LL ^ c[2] * 83492791LL);
    }
  };
  std::array<std::int64_t, 3> CellOf(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = (p - origin_) / radius_;
    return {static_cast<std::int64_t>(std::floor(q.x())),
            static_cast<std::int64_t>(std::floor(q.y())),
            static_cast<std::int64_t>(std::floor(q.z()))};
  }

  double radius_;
  Eigen::Vector3d origin_;
  const std::vector<Eigen::Vector3d>* points_;
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<int>, CellHash> cells_;
};

}  // namespace assemble::geometry
