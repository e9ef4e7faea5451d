#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// Nearest ray hits on one triangle mesh. FCL 0.7 has no ray query, so this uses Eigen's
/// bounding-volume hierarchy (`unsupported/Eigen/BVH`, a kd-tree of axis-aligned boxes with a
/// best-first minimisation) over the faces; only the slab and Möller–Trumbore tests are our own.
/// Immutable after construction and safe to query from many threads. Keeps a reference to
/// `mesh`, which must outlive it.
class MeshRayCaster {
 public:
  explicit MeshRayCaster(const TriangleMesh& mesh);
  ~MeshRayCaster();
  MeshRayCaster(MeshRayCaster&&) noexcept;
  MeshRayCaster& operator=(MeshRayCaster&&) noexcept;

  struct Hit {
    double distance = 0;  ///< along the (unit) direction
    int face = -1;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
  };
  /// The first face hit by origin + t · direction for t in (t_min, t_max]; `direction` must be a
  /// unit vector (mesh frame). nullopt when nothing is hit.
  std::optional<Hit> Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                          double t_min, double t_max) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace assemble::geometry
