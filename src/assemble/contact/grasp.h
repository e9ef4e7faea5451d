#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "assemble/contact/grasp_quality.h"
#include "assemble/contact/gripper.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::contact {

namespace internal {
struct ReliefSurface;  // the part's mesh and its ray caster, shared by its pairs' reliefs
}  // namespace internal

/// The part's surface around the two contacts of a grasp, as the fingers' flat pads meet it: what
/// GraspFrame needs to set a pad back from a concave surface that it bridges (the inside of a
/// ring, a cone or a cup, held across its wall). FindAntipodalCandidates gives every pair one,
/// for its gripper's pads; the maps are cast on first use (heights(), thread-safe), so a pair the
/// planner never reaches costs nothing. It keeps the part's surface (a copy of the mesh, shared
/// by the pairs of one call) alive.
///
/// Per contact, a map, or none where the surface rises nowhere above the contact's tangent plane
/// (8 probes at half a pad's side and 8 at the grid's reach): a flat or convex spot, the common
/// case. A map holds the height of the surface towards that contact's finger, along the closing
/// axis, above the plane through the contact across the axis, at the nodes of a polar grid in
/// that plane centred on the contact: ring j = 0 … rings − 1 at radius (j + 1) · radius / rings,
/// sector i at angle 2π i / sectors from `u` towards `w`, ring-major. A node is +∞ where the
/// surface there rises above the contact's tangent plane by more than μ times its distance from
/// the contact, plus the standoff (a step, a wall, a tight fillet: no surface for a pad to
/// bridge), −∞ where there is none under the pad (past a rim or an edge). One ray per node.
class PadRelief {
 public:
  /// The grid and the pads it is for.
  struct Layout {
    double radius = 0;  ///< the farthest a pad's corner lies from its contact, any pad offset
    int rings = 8;
    int sectors = 32;
    Eigen::Vector3d u = Eigen::Vector3d::UnitX();  ///< across the closing axis, part frame
    Eigen::Vector3d w = Eigen::Vector3d::UnitY();  ///< u × w along the closing axis
    double pad_width = 0;
    double pad_height = 0;
    double standoff = 0;
    double max_slope = 0;  ///< μ: the steepest rise above the tangent plane a pad bridges
  };
  PadRelief(std::shared_ptr<const internal::ReliefSurface> surface,
            const std::array<Eigen::Vector3d, 2>& points,
            const std::array<Eigen::Vector3d, 2>& normals, const Layout& layout);
  PadRelief(const PadRelief&) = delete;
  PadRelief& operator=(const PadRelief&) = delete;

  const Layout& layout() const { return layout_; }
  /// Per contact, its map (rings × sectors heights), empty where it has none.
  const std::array<std::vector<float>, 2>& heights() const;

 private:
  std::shared_ptr<const internal::ReliefSurface> surface_;
  std::array<Eigen::Vector3d, 2> points_;
  std::array<Eigen::Vector3d, 2> normals_;
  Layout layout_;
  mutable std::once_flag once_;
  mutable std::array<std::vector<float>, 2> heights_;
};

/// Two antipodal contacts on a part, in the part frame. Contact 0 is a surface sample, contact 1
/// where the ray from it along its inward normal leaves the part (FindAntipodalPairs); the closing
/// axis runs from contact 0 to contact 1.
struct GraspPair {
  std::array<Eigen::Vector3d, 2> points{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Vector3d, 2> normals{Eigen::Vector3d::Zero(),
                                         Eigen::Vector3d::Zero()};  ///< outward, unit
  double width = 0;    ///< distance between the contacts
  double epsilon = 0;  ///< Ferrari–Canny ε (soft fingers, torque / characteristic length)
  int sample = -1;     ///< the surface sample contact 0 is
  /// The surface around the contacts, for pads that bridge a concave surface (GraspFrame sets
  /// them back). Null in a pair rebuilt from a result (GraspPairOf), whose gripper frame already
  /// carries any set-back, and in a pair made by hand.
  std::shared_ptr<const PadRelief> relief;
  Eigen::Vector3d axis() const { return (points[1] - points[0]).normalized(); }
};

/// What happened to the surface samples on the way to antipodal pairs.
struct AntipodalStats {
  std::size_t samples = 0;
  std::size_t no_exit = 0;  ///< the inward ray left through no face facing along it (open mesh)
  std::size_t outside_cone = 0;     ///< the exit's normal is outside the friction cone
  std::size_t outside_opening = 0;  ///< width outside [min_opening, max_opening]
  std::size_t duplicates = 0;       ///< the same two contacts as an earlier pair, reversed
  std::size_t no_closure = 0;       ///< ε = 0 (not force closure)
  std::size_t far_pairs = 0;        ///< extra pairs at the farthest exit within the opening
  std::size_t pairs = 0;            ///< kept
};

/// The part's data the grasp metric needs: centre of mass and the characteristic length that
/// divides torques (the largest distance from the centre of mass to a mesh vertex, so that every
/// contact's torque-per-force is at most 1 and ε does not depend on the part's scale).
struct PartFrameData {
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();
  double characteristic_length = 1;
};
PartFrameData ComputePartFrameData(const geometry::TriangleMesh& mesh,
                                   const Eigen::Vector3d& center_of_mass);

/// FindAntipodalPairs without the force-closure test: every pair that passes the other filters,
/// in sample order, ε not computed (0), each with its PadRelief. `stats` gets every count but
/// `no_closure` and `pairs`.
std::vector<GraspPair> FindAntipodalCandidates(const geometry::TriangleMesh& mesh,
                                               const geometry::SurfaceSamples& samples,
                                               const Gripper& gripper, double duplicate_distance,
                                               AntipodalStats* stats = nullptr);
/// The friction model of a gripper's soft fingers.
FrictionModel FingerFriction(const Gripper& gripper);
/// A pair's Ferrari–Canny ε (GraspEpsilon of its two contacts).
double PairEpsilon(const GraspPair& pair, const FrictionModel& friction, const PartFrameData& frame);
/// An upper bound of PairEpsilon (FerrariCannyUpperBound of the same wrenches).
double PairEpsilonUpperBound(const GraspPair& pair, const FrictionModel& friction,
                             const PartFrameData& frame);
/// The ranking of pairs: higher ε first, then lower sample index.
inline bool RanksBefore(const GraspPair& a, const GraspPair& b) {
  if (a.epsilon != b.epsilon) return a.epsilon > b.epsilon;
  return a.sample < b.sample;
}

/// Antipodal pairs of a part. From every sample a ray runs into the part along the sample's
/// inward normal through every crossing up to the largest opening (the first face hit must be an
/// exit, facing along the ray). Candidates: the first exit (across the local thickness) and the
/// farthest exit within the opening (across the whole part: a gear's teeth, a tube); each is
/// kept when the connecting line lies inside both friction cones (angle to the inward normal ≤
/// atan μ: exact at the sample by construction, tested at the exit), its width lies in the
/// gripper's opening range, it is not the reverse of an earlier pair (both ends within
/// `duplicate_distance`), and its Ferrari–Canny ε (GraspEpsilon, soft fingers) is positive.
/// Holds across a thin wall (one contact on the inside of a ring, a cone or a cup, one outside)
/// are pairs like any other: the first exit across the wall. Each pair gets a PadRelief of the
/// surface around its contacts, so that GraspFrame can set a pad back to bridge a concave one.
/// Returned best ε first, ties by sample index. Parallel over samples (TBB), deterministic.
std::vector<GraspPair> FindAntipodalPairs(const geometry::TriangleMesh& mesh,
                                          const geometry::SurfaceSamples& samples,
                                          const Gripper& gripper, const PartFrameData& frame,
                                          double duplicate_distance,
                                          AntipodalStats* stats = nullptr);

/// The gripper's frame G for a grasp, in the part frame (X_PG): origin midway between the
/// contacts, x the closing axis (contact 0 → 1), z the approach (palm → fingertips), y = z × x.
/// Approach `index` of `count` evenly spaced about the closing axis, starting from a fixed
/// perpendicular of the axis (OrthonormalTangents). `pad_offset` (y, z, lengths) moves the whole
/// gripper by −y·offset.y − z·offset.z so the contacts sit that far from the pads' centres, within
/// the pads: towards the fingertips (z > 0), or towards one side (±y). Used when centred pads
/// would reach below the table: a fingertip grasp of a flat part by its edges, or a side grasp
/// with the pads' lower edges just above it. Index `count` is one more approach, `aligned_P` (a
/// unit vector across the closing axis, see ApproachAlong): the planner puts it straight down at
/// the motion's start, which none of the evenly spaced ones need be (a flat part on the table is
/// held by its edges only with the pads exactly vertical).
///
/// A pad on a concave surface (the pair's PadRelief has a map for its contact) meets the surface
/// before its contact: a flat pad inside a ring touches at its edges. When the surface under the
/// pad (its rectangle at this approach and offset) rises towards it, gently enough to bridge, by
/// more than GripperBoxes' set-back from the tangent plane allows, that pad stands further back,
/// just enough to clear it by the standoff, and G's origin moves half that distance along the
/// closing axis towards it: GripperBoxes reads the set-back back from the frame alone (a plan's
/// checker has no relief). At most one pad is set back so: when both would need it (a waisted
/// neck held across), neither is, and the collision check decides as for any other spot.
Eigen::Isometry3d GraspFrame(const GraspPair& pair, int index, int count,
                             const Eigen::Vector2d& pad_offset = Eigen::Vector2d::Zero(),
                             const std::optional<Eigen::Vector3d>& aligned_P = std::nullopt);

/// The pad offsets tried per (pair, approach), as fractions of (pad_width, pad_height): the
/// centred pad, then the contacts near the fingertips (the tip 5 % of a pad height past them),
/// then near either side edge. A variant is tried only when the previous ones reach below the
/// table.
inline constexpr std::array<std::array<double, 2>, 4> kPadOffsetFractions = {
    {{0.0, 0.0}, {0.0, 0.45}, {0.45, 0.0}, {-0.45, 0.0}}};
/// A pad offset variant in lengths for a gripper.
inline Eigen::Vector2d PadOffset(std::size_t variant, double pad_width, double pad_height) {
  return {kPadOffsetFractions[variant][0] * pad_width, kPadOffsetFractions[variant][1] * pad_height};
}

/// `direction_P` projected across the pair's closing axis and normalised; nullopt when it is
/// (nearly) along the axis.
std::optional<Eigen::Vector3d> ApproachAlong(const GraspPair& pair,
                                             const Eigen::Vector3d& direction_P);


/// One solid of a tool: a box of full edge lengths `size` centred at X_PB (part frame).
struct ToolBox {
  Eigen::Isometry3d X_PB = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

/// The gripper's solids for a grasp, in the part frame: finger 0, finger 1 and the palm. Each
/// finger box is finger_thickness along x, pad_width along y, and runs from the tip at
/// z = +pad_height/2 (the pads' centres are at G's origin in y and z, the contacts' unless the
/// frame has a pad offset: it is read back as the contacts' midpoint − origin) back to the palm at
/// z = pad_height/2 − finger_length; the palm box (palm_thickness along z, pad_width along y)
/// spans the full opening plus both fingers behind them. Each finger's inner face is
/// perpendicular to the closing axis and set back from its contact just far enough that the
/// pad's four corners clear the contact's tangent plane by `standoff`; when G's origin lies off
/// the contacts' midpoint along x by s (GraspFrame: that pad bridges a concave surface), the
/// finger on that side stands 2|s| further back. A pad touches the part only at the contact (or,
/// bridging, at the rim of the concave spot around it) by construction, so any overlap with the
/// part itself is a real collision (a step or a concave spot too tight to bridge, a finger
/// through another portion of the part, the palm against it).
std::array<ToolBox, 3> GripperBoxes(const GraspPair& pair, const Eigen::Isometry3d& X_PG,
                                    const Gripper& gripper);
/// GripperBoxes as one closed mesh (36 triangles), part frame.
geometry::TriangleMesh GripperMesh(const GraspPair& pair, const Eigen::Isometry3d& X_PG,
                                   const Gripper& gripper);

/// The pusher's frame for a push at `p_PC` with outward normal `n_P` (part frame): z along the
/// normal, the origin on it at standoff + pusher_length / 2 from the point, so PusherShape()
/// placed there runs from `standoff` to standoff + pusher_length behind the point.
Eigen::Isometry3d PusherPose(const Eigen::Vector3d& p_PC, const Eigen::Vector3d& n_P,
                             const Gripper& gripper);
/// The pusher in its own frame: a cylinder of pusher_radius and pusher_length along z, 16 sides.
geometry::TriangleMesh PusherShape(const Gripper& gripper);

}  // namespace assemble::contact
