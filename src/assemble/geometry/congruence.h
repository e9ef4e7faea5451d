#pragma once

#include <optional>

#include <Eigen/Geometry>

#include "assemble/geometry/collision.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// The isometry X that carries a mesh `from` (given with its FCL hierarchy, `from_surface.mesh()`)
/// onto `to` when `to` is a moved copy of it: the same number of vertices and faces and the same
/// area, every vertex of `to` within `tolerance` of its own vertex of X·`from` (in any order), and
/// every face of `to` on the surface of X·`from` within `tolerance` (checked at its centroid and
/// edge midpoints). Faces may be numbered and cut differently: exporters re-split the quads of a
/// copy. X is found from the vertices in file order when most of them keep it (a least-squares
/// fit refined on its better half; Umeyama, no scaling), else from the principal axes of the two
/// vertex sets (which needs three distinct principal variances). X may be a reflection: a mirror
/// image has the same distances to its surface. nullopt when no X is found; a missed copy only
/// costs the sharing.
std::optional<Eigen::Isometry3d> CongruentPose(const CollisionMesh& from_surface,
                                               const TriangleMesh& to, double tolerance);

}  // namespace assemble::geometry
