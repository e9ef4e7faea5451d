#include "assemble/geometry/penetration.h"

#include <algorithm>

namespace assemble::geometry {
namespace {

// Deepest point of `mover`'s surface inside `fixed`. Points whose SDF value is clamped at the
// interior band get their exact depth from an FCL point-to-surface distance instead.
double OneWay(const PartGeometry& mover, const Eigen::Isometry3d& X_WM, const PartGeometry& fixed,
              const Eigen::Isometry3d& X_WF, std::size_t samples) {
  const TriangleMesh& mesh = mover.part().mesh;
  const Eigen::Isometry3d X_FM = X_WF.inverse() * X_WM;
  const Eigen::AlignedBox3d region = fixed.part().mesh.Bounds();
  const SignedDistanceField& sdf = fixed.sdf();
  const SignedDistanceField::Query query(sdf);
  double deepest = 0;
  std::vector<Eigen::Vector3d> beyond_band;
  auto visit = [&](const Eigen::Vector3d& p_M) {
    const Eigen::Vector3d p_F = X_FM * p_M;
    if (!region.contains(p_F)) return;
    const double depth = -query.Distance(p_F);
    if (depth >= 0.98 * sdf.interior_band()) beyond_band.push_back(p_F);
    deepest = std::max(deepest, depth);
  };
  for (const Eigen::Vector3d& v : mesh.vertices) visit(v);
  for (const Eigen::Vector3d& p : mover.uniform_samples(samples, /*seed=*/11)) visit(p);
  // At most 256 exact distances, spread over the saturated points.
  constexpr std::size_t kMaxExact = 256;
  const std::size_t stride = std::max<std::size_t>(1, beyond_band.size() / kMaxExact);
  for (std::size_t i = 0; i < beyond_band.size(); i += stride) {
    deepest = std::max(deepest, PointToSurfaceDistance(fixed.collision_mesh(), beyond_band[i]));
  }
  return deepest;
}

}  // namespace

double PenetrationDepth(const PartGeometry& a, const Eigen::Isometry3d& X_WA, const PartGeometry& b,
                        const Eigen::Isometry3d& X_WB, std::size_t samples_per_part) {
  return std::max(OneWay(a, X_WA, b, X_WB, samples_per_part),
                  OneWay(b, X_WB, a, X_WA, samples_per_part));
}

bool OverlapsMoreThan(const PartGeometry& a, const Eigen::Isometry3d& X_WA, const PartGeometry& b,
                      const Eigen::Isometry3d& X_WB, double epsilon) {
  CollisionRequest request;
  request.compute_contacts = false;
  const bool crossing = Collide(a.collision_mesh(), X_WA, b.collision_mesh(), X_WB, request).collides;
  if (!crossing && !OneContainsTheOther(a.collision_mesh(), X_WA, b.collision_mesh(), X_WB)) {
    return false;
  }
  return PenetrationDepth(a, X_WA, b, X_WB) > epsilon;
}

}  // namespace assemble::geometry
