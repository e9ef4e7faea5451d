#include "assemble/geometry/mass_properties.h"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "assemble/common/error.h"
#include "assemble/geometry/convex_hull.h"
#include "assemble/geometry/sdf.h"

namespace assemble::geometry {

const char* ToString(MassMethod method) {
  switch (method) {
    case MassMethod::kClosedMesh: return "closed-mesh";
    case MassMethod::kCrackedMesh: return "cracked-mesh";
    case MassMethod::kHoleFilled: return "hole-filled";
    case MassMethod::kVoxelised: return "voxelised";
    case MassMethod::kConvexHull: return "convex-hull";
  }
  return "unknown";
}

VolumeMoments MeshVolumeMoments(const TriangleMesh& mesh) {
  // Each face and the origin span a tetrahedron with signed volume v = a·(b×c)/6. Its covariance
  // about the origin is (v/20)(aaᵀ + bbᵀ + ccᵀ + ssᵀ) with s = a + b + c (the canonical
  // tetrahedron's second moment mapped linearly). Summing over faces integrates over the solid.
  // Computed about the bounds' centre and shifted back, to limit cancellation.
  VolumeMoments local;
  if (mesh.vertices.empty()) return local;
  const Eigen::Vector3d o = mesh.Bounds().center();
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]] - o;
    const Eigen::Vector3d b = mesh.vertices[f[1]] - o;
    const Eigen::Vector3d c = mesh.vertices[f[2]] - o;
    const double v = a.dot(b.cross(c)) / 6.0;
    const Eigen::Vector3d s = a + b + c;
    local.volume += v;
    local.first += v * s / 4.0;
    local.second += (v / 20.0) * (a * a.transpose() + b * b.transpose() + c * c.transpose() +
                                  s * s.transpose());
  }
  VolumeMoments moments;
  moments.volume = local.volume;
  moments.first = local.first + local.volume * o;
  moments.second = local.second + local.first * o.transpose() + o * local.first.transpose() +
                   local.volume * o * o.transpose();
  return moments;
}

MassProperties MassPropertiesFromMoments(const VolumeMoments& m, MassMethod method) {
  ASSEMBLE_THROW_UNLESS(m.volume > 0 && std::isfinite(m.volume),
                        "mass properties need a positive volume, got {}", m.volume);
  MassProperties p;
  p.method = method;
  p.volume = m.volume;
  p.center_of_mass = m.first / m.volume;
  const Eigen::Matrix3d covariance =
      m.second - m.volume * p.center_of_mass * p.center_of_mass.transpose();
  p.inertia = covariance.trace() * Eigen::Matrix3d::Identity() - covariance;
  p.inertia = 0.5 * (p.inertia + p.inertia.transpose()).eval();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(p.inertia);
  p.principal_moments = solver.eigenvalues();
  p.principal_axes = solver.eigenvectors();
  for (int k = 0; k < 3; ++k) {
    Eigen::Index largest;
    p.principal_axes.col(k).cwiseAbs().maxCoeff(&largest);
    if (p.principal_axes(largest, k) < 0) p.principal_axes.col(k) *= -1;
  }
  if (p.principal_axes.determinant() < 0) p.principal_axes.col(2) *= -1;
  return p;
}

MassProperties ComputeMassProperties(const TriangleMesh& mesh, const MeshTopology& topology,
                                     std::vector<std::string>* warnings) {
  auto warn = [&](std::string message) {
    if (warnings) warnings->push_back(std::move(message));
  };
  const VolumeMoments exact = MeshVolumeMoments(mesh);
  const bool consistent = topology.inconsistent_edges == 0 && topology.nonmanifold_edges == 0;
  if (topology.watertight() && exact.volume > 0) {
    return MassPropertiesFromMoments(exact, MassMethod::kClosedMesh);
  }
  // An open surface's volume integral depends on the origin through its vector area ∑ n A (zero
  // for a closed surface). A vector area tiny against the total area means the openings enclose
  // no area (cracks), so the divergence theorem still holds.
  Eigen::Vector3d vector_area = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3i& f : mesh.faces) {
    vector_area += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                             .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
  }
  const double area = mesh.SurfaceArea();
  if (consistent && exact.volume > 0 && vector_area.norm() <= 1e-6 * area) {
    return MassPropertiesFromMoments(exact, MassMethod::kCrackedMesh);
  }
  // Flat meshes enclose nothing, whatever their topology.
  const TriangleMesh hull = ConvexHull(mesh.vertices);
  const VolumeMoments hull_moments = MeshVolumeMoments(hull);
  ASSEMBLE_THROW_UNLESS(hull_moments.volume > 1e-12 * std::pow(mesh.Diagonal(), 3),
                        "mesh encloses no volume (flat or empty)");
  // Real holes: close them and integrate exactly if that makes the mesh watertight.
  std::size_t loops = 0;
  const TriangleMesh filled = FillHoles(mesh, &loops);
  if (loops > 0 && AnalyzeTopology(filled).watertight()) {
    const VolumeMoments filled_moments = MeshVolumeMoments(filled);
    if (filled_moments.volume > 0) {
      warn(fmt::format("mass properties after filling {} holes in the open mesh", loops));
      return MassPropertiesFromMoments(filled_moments, MassMethod::kHoleFilled);
    }
  }
  // Otherwise voxelise, if the level set's sign agrees with the winding number.
  const double voxel = mesh.Diagonal() / 200.0;
  SdfOptions options;
  options.voxel_size = voxel;
  options.interior_band_relative = 0;
  const auto field = SignedDistanceField::Build(mesh, options, nullptr);
  if (field->sign_reliable()) {
    const VolumeMoments voxel_moments = VoxelVolumeMoments(*field);
    if (voxel_moments.volume > 0) {
      warn(fmt::format("mass properties from a voxelisation (voxel {:.3g}): the mesh is open",
                       voxel));
      return MassPropertiesFromMoments(voxel_moments, MassMethod::kVoxelised);
    }
  }
  warn("mass properties from the convex hull: the mesh is open and cannot be voxelised");
  return MassPropertiesFromMoments(hull_moments, MassMethod::kConvexHull);
}

}  // namespace assemble::geometry
