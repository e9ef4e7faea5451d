#pragma once

#include <vector>

#include <Eigen/Core>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// Convex hull of 3-D points (Qhull), as a closed outward-oriented triangle mesh. Returns an empty
/// mesh when the points are fewer than 4 or (numerically) coplanar.
TriangleMesh ConvexHull(const std::vector<Eigen::Vector3d>& points);

}  // namespace assemble::geometry
