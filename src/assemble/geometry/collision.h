#pragma once

#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// A bounding-volume hierarchy (FCL `BVHModel<OBBRSS>`) over one mesh in its own frame. Immutable
/// and safe to query from many threads at once. FCL stays out of this header.
class CollisionMesh {
 public:
  explicit CollisionMesh(const TriangleMesh& mesh);
  ~CollisionMesh();
  CollisionMesh(CollisionMesh&&) noexcept;
  CollisionMesh& operator=(CollisionMesh&&) noexcept;

  std::size_t num_faces() const;
  /// The mesh the hierarchy was built from (kept for containment tests).
  const TriangleMesh& mesh() const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// One contact between two meshes, in world coordinates: point, unit normal from A towards B, and
/// FCL's per-triangle-pair penetration estimate. That estimate is only local: it is fine for
/// shallow overlaps of small triangles but wrong (too large) for touching large or coplanar
/// triangles, so use geometry::PenetrationDepth (signed distance fields) for a measured depth.
struct Contact {
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();
  double depth = 0;
};

struct CollisionRequest {
  std::size_t max_contacts = 64;  ///< contacts reported at most (the first found, not the deepest)
  bool compute_contacts = true;   ///< false: only answer "do they touch at all"
};

struct CollisionResult {
  bool collides = false;
  std::vector<Contact> contacts;
  double max_depth = 0;  ///< the deepest reported contact (FCL's estimate, see Contact)
};

/// Triangle-level collision between A at X_WA and B at X_WB.
CollisionResult Collide(const CollisionMesh& a, const Eigen::Isometry3d& X_WA,
                        const CollisionMesh& b, const Eigen::Isometry3d& X_WB,
                        const CollisionRequest& request = {});

struct DistanceResult {
  /// Separation distance (0 when the meshes touch or intersect).
  double distance = 0;
  bool colliding = false;
  Eigen::Vector3d point_on_a_W = Eigen::Vector3d::Zero();  ///< nearest points (when separated)
  Eigen::Vector3d point_on_b_W = Eigen::Vector3d::Zero();
};

DistanceResult Distance(const CollisionMesh& a, const Eigen::Isometry3d& X_WA,
                        const CollisionMesh& b, const Eigen::Isometry3d& X_WB);

/// Unsigned distance from a point (in the mesh's frame) to the mesh's surface.
double PointToSurfaceDistance(const CollisionMesh& mesh, const Eigen::Vector3d& p_M);
/// Whether the mesh's surface comes within `radius` (> 0) of a point (mesh frame): a sphere's
/// collision test, which stops at the first triangle it meets (cheaper than the distance).
bool SurfaceWithin(const CollisionMesh& mesh, const Eigen::Vector3d& p_M, double radius);

/// True when a point of A (at X_WA) lies inside closed B (at X_WB) or vice versa, checked at one
/// vertex each with the generalised winding number: the case where the surfaces do not cross.
bool OneContainsTheOther(const CollisionMesh& a, const Eigen::Isometry3d& X_WA,
                         const CollisionMesh& b, const Eigen::Isometry3d& X_WB);

}  // namespace assemble::geometry
