#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include <memory>

#include "assemble/geometry/collision.h"
#include "assemble/geometry/ray_cast.h"

namespace assemble::geometry {

/// Points of a mesh (its frame) that MeshPenetrationDepth tests against the other mesh: its
/// vertices (every one up to `max_vertices`, else that many evenly by index: corners of coarse
/// meshes, without letting a 50k-vertex thread cost 50k distance queries per pose) plus `samples`
/// area-uniform surface points (seeded), so that an edge crossing a face with no vertex inside is
/// still seen.
std::vector<Eigen::Vector3d> PenetrationProbes(const TriangleMesh& mesh, std::size_t samples,
                                               std::uint64_t seed = 1,
                                               std::size_t max_vertices = 2048);

/// A mesh prepared for MeshPenetrationDepth: its BVH, probe points and bounds (its frame), and a
/// ray caster for inside tests.
struct PenetrationBody {
  const CollisionMesh* mesh = nullptr;
  std::vector<Eigen::Vector3d> probes;  ///< PenetrationProbes of the mesh
  Eigen::AlignedBox3d bounds;
  std::shared_ptr<const MeshRayCaster> rays;  ///< over mesh->mesh()
};

/// Whether `p` (mesh frame) is inside the closed, outward-oriented `mesh`: three rays in fixed,
/// mutually skew directions each vote "inside" when the first face they hit faces away from them
/// (its outward normal along the ray). All three agreeing is the answer, O(log faces) each; a
/// split vote (a ray through an edge, a crack, a badly oriented face) falls back to the
/// generalised winding number (O(faces)).
bool IsInside(const TriangleMesh& mesh, const MeshRayCaster& rays, const Eigen::Vector3d& p);
PenetrationBody MakePenetrationBody(const CollisionMesh& mesh, std::size_t samples,
                                    std::uint64_t seed = 1);

/// Deepest penetration of two posed meshes found at their probe points, from FCL, ray casts and
/// the generalised winding number only (independent of the signed distance fields the planner
/// uses): a probe of one mesh farther than `tolerance` from the other's surface (FCL
/// point-to-surface distance) and inside it (IsInside) penetrates by that distance. Probes within
/// `tolerance` of the surface count as touching and are not tested for insideness, which keeps
/// the check cheap along sliding contacts. 0 when the meshes are apart, touch, or overlap by at
/// most `tolerance`. The search stops at the first probe deeper than `stop_above` (a caller that
/// only asks "deeper than X?" gets a lower bound past X sooner). Cost: one FCL collision query;
/// when the surfaces cross (or one may contain the other), one distance query per probe inside
/// the other's bounds and an inside test (three ray casts, rarely a winding number) per probe
/// deeper than `tolerance`.
double MeshPenetrationDepth(const PenetrationBody& a, const Eigen::Isometry3d& X_WA,
                            const PenetrationBody& b, const Eigen::Isometry3d& X_WB,
                            double tolerance,
                            double stop_above = std::numeric_limits<double>::infinity());

/// MeshPenetrationDepth of the same two bodies at a sequence of poses (a path checked pose by
/// pose), with the same answer at every pose, cheaper. The signed distance to a surface is
/// 1-Lipschitz, so once a probe has been measured, at a point p in the other body's frame, it
/// cannot be deeper than the tolerance until it is more than a budget from p: its distance plus
/// the tolerance when it was outside (outside the other's box, or outside the surface), the
/// tolerance minus its distance when it was nearer the surface than that (inside or not, which
/// is not tested there). A probe still within its budget is skipped; every other one is measured
/// as MeshPenetrationDepth measures it. Hand-written: FCL has no incremental distance query.
class PenetrationTracker {
 public:
  /// The bodies must outlive the tracker.
  PenetrationTracker(const PenetrationBody& a, const PenetrationBody& b, double tolerance);
  /// MeshPenetrationDepth(a, X_WA, b, X_WB, tolerance, stop_above).
  double Depth(const Eigen::Isometry3d& X_WA, const Eigen::Isometry3d& X_WB,
               double stop_above = std::numeric_limits<double>::infinity());
  /// Probe measurements made and skipped so far (both directions).
  std::size_t measured() const { return measured_; }
  std::size_t skipped() const { return skipped_; }

 private:
  struct Memory {
    std::vector<Eigen::Vector3d> at;  // where each probe was last measured (the other's frame)
    std::vector<double> budget;       // how far it may move from there (−1: never measured)
  };
  double OneWay(const PenetrationBody& m, const Eigen::Isometry3d& X_WM, const PenetrationBody& f,
                const Eigen::Isometry3d& X_WF, double stop_above, Memory& memory);
  const PenetrationBody& a_;
  const PenetrationBody& b_;
  double tolerance_;
  Memory a_in_b_, b_in_a_;
  std::size_t measured_ = 0, skipped_ = 0;
};

}  // namespace assemble::geometry
