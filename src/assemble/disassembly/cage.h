#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "assemble/disassembly/part_set.h"
#include "assemble/geometry/assembly.h"

namespace assemble::disassembly {

/// A proof that a part cannot leave: a ball inside the part whose centre cannot get out of the
/// assembly while the ball keeps clear of every other present part and of the table. A ball of
/// radius r inside the part moves with it, so under any rigid motion, physical or not, its centre
/// stays at least r from the others (less what may be penetrated); if the set of such points
/// around the centre is bounded, the part is caged and every push fails (a bearing shut in its
/// housing by a cap, an item in a closed box, a shoulder behind a hole narrower than itself).
///
/// Computed (per part, on first use) on one voxel grid over the assembly (cell h, about 1/128
/// of its diagonal): each part is the set of cells that certainly hold a point of it (cells
/// holding one of its surface samples, and, for a watertight part, cells whose centre its field
/// puts inside), and per part the exact Euclidean distance transform of those cells. A cell may
/// hold a centre only if it could be at least r − slack from the union of the others; a cell is
/// ruled out only when all of it is nearer (the distance from a point of the cell to the nearest
/// occupied cell's point is at most the centre distance plus h√3), so the grid's free set holds
/// the true one and a bounded component of it is a proof. The search is a flood fill over
/// 26-connected free cells from the ball's centre; reaching the grid's border (every part's box
/// plus a margin) means no proof.
///
/// Hand-written: no packaged library proves cages (OMPL and FCL plan or check single poses). The
/// distance transform is hand-written too (40 lines): ITK has one but is a large new dependency,
/// and OpenVDB's meshToVolume would need a band a ball wide (about ten cells each side) around
/// every part at about 0.8 µs per band voxel, while this builds every part of a blueprint's grid
/// in 24–63 ms (three corpus blueprints, both threads).
class CageGrid {
 public:
  /// `has_table`, `up`, `table_height`: the plane a part may not go below (RemovalOptions::table).
  CageGrid(const geometry::Assembly& assembly, bool has_table, const Eigen::Vector3d& up,
           double table_height);

  /// When `part` is caged by the parts in `others` (and the table) with every penetration at most
  /// `slack`: the parts that close the cage (in every state that holds them all it stays closed).
  /// nullopt when no ball of the part gives a proof.
  std::optional<PartSet> Caged(std::size_t part, PartSet others, double slack) const;

  /// The balls tried for a part (world frame), largest first; empty for a part too thin for the
  /// grid or one whose mesh is not watertight.
  struct Ball {
    Eigen::Vector3d center_W;
    double radius = 0;
    std::int64_t cell = 0;
  };
  const std::vector<Ball>& balls(std::size_t part) const;
  double cell_size() const { return h_; }

 private:
  struct PartCells {
    Eigen::Vector3i lo = Eigen::Vector3i::Zero();  // local box of the distance transform
    Eigen::Vector3i size = Eigen::Vector3i::Zero();
    std::vector<std::uint16_t> squared;  // squared centre distance (cells) to the part, clamped
    std::vector<Ball> balls;
    // Index of grid cell c in the local box, or -1 outside it.
    std::int64_t Local(const Eigen::Vector3i& c) const {
      const Eigen::Vector3i l = c - lo;
      if ((l.array() < 0).any() || (l.array() >= size.array()).any()) return -1;
      return (static_cast<std::int64_t>(l.z()) * size.y() + l.y()) * size.x() + l.x();
    }
  };
  // Builds a part's cells, distance transform and balls on first use (thread-safe): a part with
  // no ball never needs its neighbours' transforms, and most questions never reach the pushes.
  const PartCells& Cells(std::size_t part) const;
  void Build(std::size_t part) const;
  std::int64_t Index(int x, int y, int z) const {
    return (static_cast<std::int64_t>(z) * dims_.y() + y) * dims_.x() + x;
  }
  Eigen::Vector3i Cell(std::int64_t index) const {  // the inverse of Index
    return {static_cast<int>(index % dims_.x()), static_cast<int>((index / dims_.x()) % dims_.y()),
            static_cast<int>(index / (static_cast<std::int64_t>(dims_.x()) * dims_.y()))};
  }
  Eigen::Vector3d Center(int x, int y, int z) const {
    return origin_ + h_ * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
  }

  const geometry::Assembly* assembly_ = nullptr;
  double h_ = 0;
  double max_ball_ = 0;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  int pad_ = 0;  // cells of margin around every part's box, and of its distance transform
  bool has_table_ = false;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  double table_height_ = 0;
  mutable std::vector<PartCells> parts_;
  std::unique_ptr<std::once_flag[]> built_;
};

}  // namespace assemble::disassembly
