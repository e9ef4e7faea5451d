#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "assemble/geometry/assembly.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::motion {

/// The table: the plane {p_W : up_W · p_W = height} through the assembled blueprint's lowest
/// point, normal to the assembly's up. Everything rests on or moves above it.
struct Table {
  Eigen::Vector3d up_W = Eigen::Vector3d::UnitZ();
  double height = 0;
  /// Signed height of a world point above the plane.
  double HeightOf(const Eigen::Vector3d& p_W) const { return up_W.dot(p_W) - height; }
  /// Height of the lowest of `points_P` (a part frame) with the part at X_WP; +inf when empty.
  double LowestHeight(const std::vector<Eigen::Vector3d>& points_P,
                      const Eigen::Isometry3d& X_WP) const;
};
Table TableOf(const geometry::Assembly& assembly);

/// One way for a rigid part to lie on a plane: on a face of its convex hull (coplanar hull
/// triangles merged into one polygon). Distances in the mesh's units.
struct StablePlacement {
  Eigen::Vector3d normal_P = Eigen::Vector3d::Zero();  ///< outward normal of the face, part frame
  /// Rotation of the part (part frame → world) that turns `normal_P` into −up, with an arbitrary
  /// but fixed turn about up; the layout adds its own turn about up.
  Eigen::Matrix3d R_WP = Eigen::Matrix3d::Identity();
  double area = 0;         ///< area of the support polygon
  double com_to_edge = 0;  ///< distance of the COM's projection to the polygon's nearest edge;
                           ///< negative when it projects outside (the part would tip over)
  double com_height = 0;   ///< height of the COM above the face's plane
  /// tan of the angle the part must be tipped by before it falls: com_to_edge / com_height.
  double stability() const { return com_to_edge / com_height; }
};

/// Every face of the convex hull of `mesh` (coplanar triangles merged: normals within
/// `coplanar_angle` radians and offsets within `coplanar_distance`), most stable first (ties: lower
/// COM, then larger face, then Qhull's face order). `com_P` is the centre of mass in the part
/// frame, `up_W` the table normal. Empty when the mesh has no 3-D hull.
std::vector<StablePlacement> StablePlacements(const geometry::TriangleMesh& mesh,
                                              const Eigen::Vector3d& com_P,
                                              const Eigen::Vector3d& up_W,
                                              double coplanar_angle = 1e-4,
                                              double coplanar_distance = 0);
/// The same from the hull itself (PartGeometry::convex_hull(), built once per part).
std::vector<StablePlacement> StablePlacementsOfHull(const geometry::TriangleMesh& hull,
                                                    const Eigen::Vector3d& com_P,
                                                    const Eigen::Vector3d& up_W,
                                                    double coplanar_angle = 1e-4,
                                                    double coplanar_distance = 0);

/// How a part's resting pose was obtained.
enum class RestingStatus {
  kGiven,             ///< the input's resting pose, checked: on the table and collision-free
  kComputed,          ///< a stable hull face with the COM inside it by the margin, laid out
  kGivenRejected,     ///< the input's pose was off the table or in collision; computed instead
  kMarginal,          ///< no face keeps the COM inside by the margin: the most stable one is
                      ///< used; or, with a graspability test, a narrower face that leaves a grasp
  kHeld,              ///< with a graspability test, when no placement that stands by itself
                      ///< leaves a grasp: one that does, on a hull face that holds the COM but
                      ///< tips over at less than narrow_min_tip_angle (a thin panel on its
                      ///< edge), so it must wait in a holder that keeps it upright (a panel rack
                      ///< or slot, not modelled)
  kNoStableFace,      ///< no hull face holds the COM at all: assembled orientation, lowered
  kOutsideWorkspace,  ///< stable, but laid out beyond the workspace radius (no room inside)
};
const char* ToString(RestingStatus status);  ///< "given", "computed", …

struct RestingOptions {
  std::uint64_t seed = 1;  ///< picks where on each ring the layout starts
  /// The COM must project at least this far inside the support polygon (fraction of the part's
  /// bounding-box diagonal).
  double com_margin_relative = 0.02;
  /// A given resting pose is on the table when its lowest point is within this distance of the
  /// table plane (fraction of the assembly diagonal).
  double table_tolerance_relative = 1e-3;
  /// Free space kept between footprints on the table (fraction of the assembly diagonal).
  double gap_relative = 0.05;
  /// Free ring around the assembly site's footprint, so that parts can be brought in and the
  /// insertion paths (which end 1 % of the diagonal clear of the assembly) stay clear of resting
  /// parts (fraction of the assembly diagonal).
  double site_clearance_relative = 0.25;
  /// Parts are laid out within this distance of the site centre (fraction of the assembly
  /// diagonal); a part that does not fit gets kOutsideWorkspace and lies beyond it.
  double workspace_radius_relative = 3.0;
  /// The tie-break: when set, a part rests on the most stable placement (among those
  /// that keep the centre of mass inside by the margin) for which this returns true, i.e. one
  /// that leaves a feasible grasp; the most stable one when none does (with a message saying
  /// so, also in the layout's warnings). Called with the part and
  /// the placement's rotation R_WP (the part then sits on the table with its lowest point on the
  /// plane). Must be thread-safe.
  std::function<bool(std::size_t part, const Eigen::Matrix3d& R_WP)> graspable = nullptr;
  /// With `graspable`, when no placement within the margin leaves a grasp: a narrower placement
  /// that does (a thin panel standing on its edge, as it stands in the assembly) is taken, the
  /// most stable first, if the part must be tipped by at least this angle (radians) before it
  /// falls; status kMarginal. Parts balanced more finely than this keep the most stable placement.
  double narrow_min_tip_angle = 2.0 * std::numbers::pi / 180;
  /// With `graspable`, when no placement that stands by itself (within the margin, or narrow as
  /// above) leaves a grasp: the most stable placement that does among the faces that hold the
  /// centre of mass but more finely than narrow_min_tip_angle, in a holder (status kHeld). Real
  /// cells present thin panels that way, in a rack; a parallel-jaw hand cannot pick up a panel
  /// lying flat that is wider than it opens. false (the default: a holder is a fixture the plan
  /// does not model; a suction cup picks such a panel up where the cell has one): the most
  /// stable placement, without a grasp.
  bool holder_fallback = false;
};

struct RestingPose {
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  RestingStatus status = RestingStatus::kComputed;
  double stability = 0;  ///< StablePlacement::stability of the face it rests on (0: unknown)
  /// Why a fallback was taken: empty for kGiven and kComputed, except a kComputed pose for which
  /// no placement passed `graspable` (the most stable one is taken, and this says so).
  std::string message;
};

/// Where every part waits on the table before it is assembled.
struct RestingLayout {
  Table table;
  Eigen::Vector3d site_center_W = Eigen::Vector3d::Zero();  ///< on the table plane
  double site_radius = 0;          ///< farthest point of the site's footprint from its centre
  double workspace_radius = 0;     ///< RestingOptions::workspace_radius_relative × diagonal
  std::vector<RestingPose> poses;  ///< one per part, in part order
  std::vector<std::string> warnings;

  std::vector<Eigen::Isometry3d> X_WP_rest() const;
};

/// Resting poses for every part. Parts whose input gives a resting pose keep it if its lowest
/// point is on the table and it collides with no other resting part and no assembled part (the
/// assembly site); the others get the most stable placement from StablePlacements and are laid out,
/// largest footprint first, on rings around the site's footprint (footprints are the placed convex
/// hulls projected onto the table, kept `gap` apart and `site_clearance` from the site; each
/// part's long side along its ring). Deterministic: the seed only turns each ring's start.
RestingLayout ComputeRestingPoses(const geometry::Assembly& assembly,
                                  const RestingOptions& options = {});

}  // namespace assemble::motion
