#pragma once

#include <Eigen/Core>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// Generalised winding number of `mesh` at `p` (Jacobson et al., "Robust Inside-Outside
/// Segmentation using Generalized Winding Numbers", SIGGRAPH 2013): the sum of the solid angles
/// of the faces seen from p over 4π. About 1 inside and 0 outside a closed outward mesh, and still
/// a usable inside test for meshes with cracks or small holes. O(faces) per query. Frame: mesh's.
double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& p);

}  // namespace assemble::geometry
