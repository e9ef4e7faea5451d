#include "assemble/geometry/mesh_penetration.h"

#include <algorithm>
#include <array>
#include <limits>
#include <optional>

#include "assemble/geometry/sampling.h"
#include "assemble/geometry/winding_number.h"

namespace assemble::geometry {

std::vector<Eigen::Vector3d> PenetrationProbes(const TriangleMesh& mesh, std::size_t samples,
                                               std::uint64_t seed, std::size_t max_vertices) {
  std::vector<Eigen::Vector3d> probes;
  const std::size_t n = mesh.num_vertices();
  if (n <= max_vertices) {
    probes = mesh.vertices;
  } else {
    for (std::size_t k = 0; k < max_vertices; ++k) probes.push_back(mesh.vertices[k * n / max_vertices]);
  }
  const SurfaceSamples uniform = SampleSurfaceUniform(mesh, samples, seed);
  probes.insert(probes.end(), uniform.points.begin(), uniform.points.end());
  return probes;
}

PenetrationBody MakePenetrationBody(const CollisionMesh& mesh, std::size_t samples,
                                    std::uint64_t seed) {
  PenetrationBody body;
  body.mesh = &mesh;
  body.probes = PenetrationProbes(mesh.mesh(), samples, seed);
  body.bounds = mesh.mesh().Bounds();
  body.rays = std::make_shared<const MeshRayCaster>(mesh.mesh());
  return body;
}

bool IsInside(const TriangleMesh& mesh, const MeshRayCaster& rays, const Eigen::Vector3d& p) {
  // Directions far from the axes and from each other, so that axis-aligned meshes are not hit
  // exactly on an edge by all three.
  static const std::array<Eigen::Vector3d, 3> kDirections = {
      Eigen::Vector3d(0.5773, 0.6021, 0.5519).normalized(),
      Eigen::Vector3d(-0.7071, 0.1183, 0.6970).normalized(),
      Eigen::Vector3d(0.2113, -0.8660, 0.4532).normalized()};
  const double t_max = std::numeric_limits<double>::infinity();
  int inside = 0;
  for (const Eigen::Vector3d& d : kDirections) {
    const std::optional<MeshRayCaster::Hit> hit = rays.Cast(p, d, 0, t_max);
    if (!hit) continue;
    const Eigen::Vector3i& f = mesh.faces[static_cast<std::size_t>(hit->face)];
    const Eigen::Vector3d normal =
        (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    inside += normal.dot(d) > 0;
  }
  if (inside == 0) return false;
  if (inside == 3) return true;
  return WindingNumber(mesh, p) >= 0.5;
}

double MeshPenetrationDepth(const PenetrationBody& a, const Eigen::Isometry3d& X_WA,
                            const PenetrationBody& b, const Eigen::Isometry3d& X_WB,
                            double tolerance, double stop_above) {
  // A tracker with nothing remembered measures every probe.
  return PenetrationTracker(a, b, tolerance).Depth(X_WA, X_WB, stop_above);
}

PenetrationTracker::PenetrationTracker(const PenetrationBody& a, const PenetrationBody& b,
                                       double tolerance)
    : a_(a), b_(b), tolerance_(tolerance) {
  a_in_b_.at.resize(a.probes.size());
  a_in_b_.budget.assign(a.probes.size(), -1);
  b_in_a_.at.resize(b.probes.size());
  b_in_a_.budget.assign(b.probes.size(), -1);
}

// Deepest probe of M (posed X_WM) inside F (posed X_WF), beyond the tolerance; stops past
// `stop_above`. A probe still within its budget is skipped: it is no deeper than the tolerance,
// and only probes deeper than max(tolerance, deepest) count, so the deepest probe, and the
// first one beyond stop_above, are those a measurement of every probe finds.
double PenetrationTracker::OneWay(const PenetrationBody& m, const Eigen::Isometry3d& X_WM,
                                  const PenetrationBody& f, const Eigen::Isometry3d& X_WF,
                                  double stop_above, Memory& memory) {
  const Eigen::Isometry3d X_FM = X_WF.inverse() * X_WM;
  double deepest = 0;
  for (std::size_t k = 0; k < m.probes.size(); ++k) {
    const Eigen::Vector3d p = X_FM * m.probes[k];
    const double budget = memory.budget[k];
    if (budget >= 0 && (p - memory.at[k]).squaredNorm() < budget * budget) {
      ++skipped_;
      continue;
    }
    ++measured_;
    memory.at[k] = p;
    const double outside_box = f.bounds.exteriorDistance(p);
    if (outside_box > 0) {
      memory.budget[k] = outside_box + tolerance_;
      continue;
    }
    const double distance = PointToSurfaceDistance(*f.mesh, p);
    if (distance <= std::max(tolerance_, deepest)) {
      memory.budget[k] = std::max(0.0, tolerance_ - distance);
      continue;
    }
    const bool inside = f.rays ? IsInside(f.mesh->mesh(), *f.rays, p)
                               : WindingNumber(f.mesh->mesh(), p) >= 0.5;
    if (!inside) {
      memory.budget[k] = distance + tolerance_;
      continue;
    }
    memory.budget[k] = 0;  // deeper than the tolerance: measured again at the next pose
    deepest = distance;
    if (deepest > stop_above) break;
  }
  return deepest;
}

double PenetrationTracker::Depth(const Eigen::Isometry3d& X_WA, const Eigen::Isometry3d& X_WB,
                                 double stop_above) {
  CollisionRequest request;
  request.compute_contacts = false;
  if (!Collide(*a_.mesh, X_WA, *b_.mesh, X_WB, request).collides &&
      !OneContainsTheOther(*a_.mesh, X_WA, *b_.mesh, X_WB)) {
    return 0;
  }
  const double ab = OneWay(a_, X_WA, b_, X_WB, stop_above, a_in_b_);
  if (ab > stop_above) return ab;
  return std::max(ab, OneWay(b_, X_WB, a_, X_WA, stop_above, b_in_a_));
}

}  // namespace assemble::geometry
