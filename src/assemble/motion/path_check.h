#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "assemble/geometry/assembly.h"
#include "assemble/motion/planner.h"
#include "assemble/motion/resting.h"

namespace assemble::motion {

struct PathCheck {
  bool valid = true;
  std::size_t segment = 0;  ///< first failing segment (path_W[segment] → path_W[segment + 1])
  std::string message;      ///< what was hit where (empty when valid)
  std::size_t checked_poses = 0;
};

/// Independent check of a motion, not through the planner's validity checker: every segment of
/// `motion.path_W` is interpolated the way the motion format says (lerp of X_WP's translation,
/// slerp of its rotation), subdivided so that no point of the part moves more than
/// `options.check_fraction` × the validity step between two checked poses, and each pose is
/// tested with FCL against the table (the half space below its plane, lowered by the table
/// clearance), the parts still resting at `X_WP_rest` and the parts in `motion.static_parts` at
/// their assembled poses. Along the insertion (from `motion.insertion_begin` on) the assembled
/// parts are checked with geometry::OverlapsMoreThan instead: the part may overlap each by its
/// overlap at the assembled pose (geometry::PenetrationDepth) plus the larger of
/// `options.insertion_tolerance_relative` × the assembly diagonal and the two parts' SDF voxels,
/// and may reach that tolerance below the table (sliding along it).
PathCheck CheckMotion(const geometry::Assembly& assembly, const Motion& motion,
                      const std::vector<Eigen::Isometry3d>& X_WP_rest,
                      const MotionOptions& options = {});

}  // namespace assemble::motion
