#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// How a part's mass properties were obtained.
enum class MassMethod {
  kClosedMesh,      ///< divergence theorem on a closed mesh (exact for the mesh)
  kCrackedMesh,     ///< open edges, but the surface's vector area is ~0 (T-junction cracks with no
                    ///< gap), so the divergence theorem is still exact to rounding
  kHoleFilled,      ///< open mesh whose boundary loops, closed by FillHoles, make it watertight
  kVoxelised,       ///< open mesh: integrated over the interior voxels of its level set
  kConvexHull,      ///< last resort: the convex hull's properties
};
const char* ToString(MassMethod method);

/// Zeroth, first and second volume moments about the frame's origin: volume, ∫p dV, ∫p pᵀ dV.
struct VolumeMoments {
  double volume = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
};

/// Mass properties at unit density, in the mesh's frame and units (mass = volume; inertia in
/// length⁵). Principal moments ascending; principal axes are the matching columns, right-handed,
/// each with its largest-magnitude component positive (a canonical sign).
struct MassProperties {
  double volume = 0;
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about the centre of mass
  Eigen::Vector3d principal_moments = Eigen::Vector3d::Zero();
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();
  MassMethod method = MassMethod::kClosedMesh;
};

/// Moments by the divergence theorem (tetrahedra from the origin); exact for closed meshes.
VolumeMoments MeshVolumeMoments(const TriangleMesh& mesh);
/// Mass properties from moments; throws PreconditionError for a non-positive volume.
MassProperties MassPropertiesFromMoments(const VolumeMoments& moments, MassMethod method);

/// Mass properties for any cleaned mesh: exact for closed (or only cracked) meshes; for open ones,
/// exact after filling holes if that closes the mesh, else a voxelisation of its level set (when
/// the sign test passes), else its convex hull. Appends a warning for each fallback.
/// Throws PreconditionError when the mesh encloses no volume at all (flat or empty).
MassProperties ComputeMassProperties(const TriangleMesh& mesh, const MeshTopology& topology,
                                     std::vector<std::string>* warnings = nullptr);

}  // namespace assemble::geometry
