#include "assemble/geometry/penetration.h"

#include <algorithm>

namespace assemble::geometry {
namespace {

// Deepest point of `mover`'s surface inside `fixed`.
double OneWay(const PartGeometry& mover, const Eigen::Isometry3d& X_WM, const PartGeometry& fixed,
              const Eigen::Isometry3d& X_WF, std::size_t samples, bool* saturated) {
  const TriangleMesh& mesh = mover.part().mesh;
  const Eigen::Isometry3d X_FM = X_WF.inverse() * X_WM;
  Eigen::AlignedBox3d region = fixed.part().mesh.Bounds();
  const SignedDistanceField::Query query(fixed.sdf());
  double deepest = 0;
  auto visit = [&](const Eigen::Vector3d& p_M) {
    const Eigen::Vector3d p_F = X_FM * p_M;
    if (!region.contains(p_F)) return;
    deepest = std::max(deepest, -query.Distance(p_F));
  };
  for (const Eigen::Vector3d& v : mesh.vertices) visit(v);
  const SurfaceSamples uniform = SampleSurfaceUniform(mesh, samples, /*seed=*/11);
  for (const Eigen::Vector3d& p : uniform.points) visit(p);
  if (deepest >= 0.98 * fixed.sdf().interior_band()) *saturated = true;
  return deepest;
}

}  // namespace

double PenetrationDepth(const PartGeometry& a, const Eigen::Isometry3d& X_WA, const PartGeometry& b,
                        const Eigen::Isometry3d& X_WB, std::size_t samples_per_part,
                        bool* saturated) {
  bool local = false;
  const double depth = std::max(OneWay(a, X_WA, b, X_WB, samples_per_part, &local),
                                OneWay(b, X_WB, a, X_WA, samples_per_part, &local));
  if (saturated) *saturated = local;
  return depth;
}

}  // namespace assemble::geometry
