#include "assemble/geometry/mesh_penetration.h"

#include <algorithm>

#include "assemble/geometry/sampling.h"
#include "assemble/geometry/winding_number.h"

namespace assemble::geometry {

std::vector<Eigen::Vector3d> PenetrationProbes(const TriangleMesh& mesh, std::size_t samples,
                                               std::uint64_t seed) {
  std::vector<Eigen::Vector3d> probes = mesh.vertices;
  const SurfaceSamples uniform = SampleSurfaceUniform(mesh, samples, seed);
  probes.insert(probes.end(), uniform.points.begin(), uniform.points.end());
  return probes;
}

namespace {

// Deepest probe of M (posed X_WM) inside F (posed X_WF), beyond `tolerance`.
double OneWay(const std::vector<Eigen::Vector3d>& probes_m, const Eigen::Isometry3d& X_WM,
              const CollisionMesh& f, const Eigen::Isometry3d& X_WF, double tolerance) {
  const Eigen::Isometry3d X_FM = X_WF.inverse() * X_WM;
  const Eigen::AlignedBox3d box = f.mesh().Bounds();
  double deepest = 0;
  for (const Eigen::Vector3d& v : probes_m) {
    const Eigen::Vector3d p = X_FM * v;
    if (box.exteriorDistance(p) > 0) continue;
    const double distance = PointToSurfaceDistance(f, p);
    if (distance <= std::max(tolerance, deepest)) continue;
    if (WindingNumber(f.mesh(), p) >= 0.5) deepest = distance;
  }
  return deepest;
}

}  // namespace

double MeshPenetrationDepth(const CollisionMesh& a, const std::vector<Eigen::Vector3d>& probes_a,
                            const Eigen::Isometry3d& X_WA, const CollisionMesh& b,
                            const std::vector<Eigen::Vector3d>& probes_b,
                            const Eigen::Isometry3d& X_WB, double tolerance) {
  CollisionRequest request;
  request.compute_contacts = false;
  if (!Collide(a, X_WA, b, X_WB, request).collides && !OneContainsTheOther(a, X_WA, b, X_WB)) {
    return 0;
  }
  return std::max(OneWay(probes_a, X_WA, b, X_WB, tolerance),
                  OneWay(probes_b, X_WB, a, X_WA, tolerance));
}

}  // namespace assemble::geometry
