#pragma once

#include <filesystem>
#include <string>
#include <vector>

/// `assemble verify`: an independent check of an assemble-plan/1 file, ours or anyone's. It reads
/// only the JSON and the meshes it names, and checks with FCL and winding numbers on the meshes
/// (not the planner's signed distance fields).
namespace assemble::plan {

struct VerifyOptions {
  /// Penetration allowed into a static part or the table, as a fraction of the assembly's
  /// diagonal, on top of any overlap the two parts already have in the blueprint itself (measured
  /// here at the assembled poses: thread flanks, faceting).
  /// 4e-3: the planner's own tolerance is half an SDF voxel (a 256th of the part's diagonal) or
  /// 2e-4 of the assembly's, checked at steps of half that, so a long flat board (IKEA: 2.6 mm
  /// voxels) may legitimately reach about 0.3 % of the assembly diagonal between checks.
  double penetration_tolerance_relative = 4e-3;
  /// Consecutive poses are interpolated (lerp + slerp) so that no point of the part moves more
  /// than this fraction of the assembly diagonal between two checks.
  double interpolation_step_relative = 2e-3;
  /// Pose equality (endpoints): translation as a fraction of the diagonal, rotation in radians.
  double pose_tolerance_relative = 1e-6;
  double pose_tolerance_angle = 1e-6;
  /// A contact point counts as on the surface within this fraction of the diagonal.
  double surface_tolerance_relative = 1e-4;
  /// Area-uniform probe points per part for the penetration test (plus its vertices).
  std::size_t probes_per_part = 1024;
};

struct Violation {
  int step = -1;   ///< index into "steps" (-1: the plan as a whole)
  int pose = -1;   ///< index into the step's path (-1: not tied to one pose); fractional
                   ///< interpolation positions are reported as the pose before
  std::string what;
};

struct VerifyReport {
  std::vector<Violation> violations;
  std::size_t steps = 0;
  std::size_t poses_checked = 0;  ///< interpolated poses tested for penetration
  double tolerance = 0;           ///< the penetration allowed (length)
  std::string units;
  bool ok() const { return violations.empty(); }
};

/// Checks the plan at `plan_json`: format; the sequence names every part exactly once and the
/// steps follow it; each step's statics are the parts assembled before it; each path starts at
/// the part's resting pose and ends at its assembled pose; interpolated finely, no path penetrates
/// a static part or the table (the plane through the blueprint's lowest point, normal to up)
/// beyond the tolerance; grasp points lie on the part's surface, the line between them lies in
/// both friction cones, and the gripper's solids (from the plan's "gripper" and the contact's
/// "gripper_pose") clear the static parts and the table along the whole path; a suction cup's
/// centre lies on the surface, its pose faces the surface, the surface under it lies within its
/// compliance of the lip's plane (exact distances), the part's weight stays within its rated
/// force at every pose and the cup clears the part, the static parts and the table; a push point
/// lies on the surface with the force inside its friction cone, pushing inward; a regrasp's turn
/// starts at the resting pose and ends at its placement, where the step's path starts, the
/// placement stands on the table (the centre of mass over its support), and the turn is checked
/// like a path with its own contact. Throws InputError
/// (naming the file) when the file cannot be read or is not a plan at all; everything else is a
/// violation in the report.
VerifyReport VerifyPlan(const std::filesystem::path& plan_json, const VerifyOptions& options = {});

}  // namespace assemble::plan
