#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "assemble/geometry/assembly.h"

namespace assemble::motion {

/// The outcome of one part's motion. Everything but kSolved names what blocked it in
/// Motion::message.
enum class MotionStatus {
  kSolved,
  kStartInCollision,  ///< the resting pose collides (with the table, a resting or assembled part)
  kGoalInCollision,   ///< the start of the insertion, or the insertion itself, hits the table, a
                      ///< resting part, or (its start) an assembled part
  kTimeout,           ///< RRT-Connect found no path within the part's time budget
  kNoPath,            ///< the planner gave up without a path before the budget ran out
  kCheckFailed,       ///< a path was found, but the independent fine check rejected it
};
const char* ToString(MotionStatus status);  ///< "solved", "start in collision", …

/// A tool rigidly attached to the moving part: the gripper holding it (contact::GripperMesh).
struct AttachedTool {
  geometry::TriangleMesh mesh_P;  ///< closed, in the part frame; empty: no tool
  double thinnest = 0;            ///< width of its thinnest solid (bounds the validity step)
  bool empty() const { return mesh_P.empty(); }
};

struct MotionOptions {
  /// Same seed, same motions (for solutions found within the time budget).
  std::uint64_t seed = 1;
  /// RRT-Connect's time for one part (the free-space part of its motion, all attempts), seconds.
  double time_budget_s = 5;
  /// Validity step: every point of the moving part moves at most this fraction of the thinner of
  /// the part and the thinnest obstacle (convex-hull widths) between two checked poses, so that no
  /// obstacle can be jumped over. Also the spacing of the output poses.
  double resolution_fraction = 0.5;
  /// The independent check subdivides each output segment to this fraction of the validity step.
  double check_fraction = 0.25;
  /// The table's top lies this far (fraction of the assembly diagonal) below the table plane, so
  /// that parts resting on it, or assembled on it, are free.
  double table_clearance_relative = 1e-4;
  /// Along the insertion (the reversed removal path, validated by the disassembly level with SDF
  /// tolerances) the part may overlap the assembled parts by this much (fraction of the assembly
  /// diagonal; at least the two parts' SDF voxels) beyond their overlap at the assembled pose.
  double insertion_tolerance_relative = 1e-3;
  /// Room around the obstacles and resting poses for the planner's position bounds, above the
  /// table (fraction of the assembly diagonal); the sides get the moving part's radius on top.
  double workspace_margin_relative = 0.5;
  /// Shortcutting and vertex reduction rounds of OMPL's PathSimplifier (0: no simplification).
  int simplify_rounds = 5;
  /// How far below the moving part's lowest point whatever holds it can reach (the pipeline sets
  /// it from the gripper; 0: nothing). The free-space motion then starts with a straight lift of
  /// at least this much (where that is free) and keeps the part's lowest point that high above
  /// the table (no higher than its lifted start and goal), so that turning the part never brings
  /// a grasp taken at the resting pose down into the table.
  double tool_reach = 0;
  /// With a tool reach: how the free-space motion ends. True: a straight descent onto the
  /// insertion start from the tool's reach above the table (where that is free), so that every
  /// free-space state keeps that height. False: the states near the insertion start may be lower,
  /// the height asked for falling to the start's at half the planning distance (so the part may
  /// come in from the side: straight down can take the fingers through an assembled part).
  bool descend_onto_insertion = true;
  /// Steps (indices into the order) to plan; empty: all. The others are left unsolved with the
  /// message "not planned in this call".
  std::vector<std::size_t> only_steps;
  /// Per step (an index into the order; steps past the end, or an empty tool: none), the tool
  /// holding the part. With one, every check of the planner (the resting pose, the insertion
  /// against the table and the resting parts, the lifts, RRT-Connect, the descent) also keeps the
  /// tool clear: none of its vertices below the table, its mesh crossing no resting or assembled
  /// part. Its thinnest solid bounds the validity step, the planning metric is that of part and
  /// tool together, and tool_reach is not used (the tool itself is checked). The independent check
  /// (CheckMotion) covers the part only; the contact level checks the gripper along the whole
  /// motion afterwards.
  std::vector<AttachedTool> tools;
  /// Plan the parts' motions in parallel (TBB). The answer is the same either way.
  bool parallel = true;
};

/// One part's motion from its resting pose to its assembled pose, the shape of a motion in
/// `../shared/ARCHITECTURE.md`: consecutive poses of `path_W` (X_WP, part frame → world) are close
/// enough that lerp of translation and slerp of rotation between them is the motion (every point
/// moves at most the validity step between two poses). `path_W.front()` is exactly the resting
/// pose and `path_W.back()` exactly the assembled pose; empty unless solved.
struct Motion {
  std::size_t part = 0;
  MotionStatus status = MotionStatus::kNoPath;
  std::string message;
  std::vector<std::size_t> static_parts;   ///< assembled before this one (obstacles at X_WP)
  std::vector<std::size_t> resting_parts;  ///< still on the table (obstacles at their rest poses)
  std::vector<Eigen::Isometry3d> path_W;
  /// path_W[insertion_begin] is the start of the reversed removal path (the end of the free-space
  /// part planned by RRT-Connect); for the base part, the assembled pose.
  std::size_t insertion_begin = 0;
  double validity_step = 0;  ///< see MotionOptions::resolution_fraction (length)
  double rrt_ms = 0;         ///< RRT-Connect's solve time (all attempts)
  /// Planning attempts: when the independent check rejects a path, the part is planned again at
  /// the check's resolution (at most 3 attempts within the time budget).
  int attempts = 0;
  double simplify_ms = 0;
  double check_ms = 0;  ///< the independent check
  /// Length of the free-space part before and after simplification, in the planning metric:
  /// translation of the part's bounding-box centre + radius × rotation angle (length units).
  double length_raw = 0;
  double length_simplified = 0;
  double insertion_length = 0;    ///< the reversed removal path, same metric
  std::size_t rrt_states = 0;     ///< states in both RRT-Connect trees
  std::size_t checked_poses = 0;  ///< poses the independent check tested
};

struct MotionPlan {
  std::vector<Motion> motions;  ///< one per step, in assembly order
  std::size_t solved = 0;
  double time_ms = 0;
  bool all_solved() const { return solved == motions.size(); }
};

/// Level 2 of Zhu et al. (ICRA 2024): for each part of the assembly order (`order[0]` the base),
/// a motion from its resting pose (`X_WP_rest`, one per part, in part order) to its assembled
/// pose. `removal_paths[k]` is the removal path of `order[k]` found by the disassembly level:
/// its world poses from the assembled pose out to a pose clear of the parts present (empty for
/// the base). The motion is RRT-Connect (OMPL, SE(3), Kuffner and LaValle 2000) from the resting
/// pose to the removal path's last pose, among the parts already assembled, the table and the
/// parts still resting, simplified by shortcutting, followed by the removal path reversed (the
/// narrow insertion). Each motion is then checked independently (CheckMotion). Expected failures
/// are statuses; throws PreconditionError for inconsistent inputs (sizes, a removal path that
/// does not start at the assembled pose).
MotionPlan PlanMotions(const geometry::Assembly& assembly, const std::vector<std::size_t>& order,
                       const std::vector<std::vector<Eigen::Isometry3d>>& removal_paths,
                       const std::vector<Eigen::Isometry3d>& X_WP_rest,
                       const MotionOptions& options = {});

}  // namespace assemble::motion
