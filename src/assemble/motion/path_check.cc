#include "assemble/motion/path_check.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "assemble/common/error.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/penetration.h"
#include "assemble/motion/scene.h"

namespace assemble::motion {
namespace internal {

PathCheck CheckMotionWithShapes(const geometry::Assembly& assembly,
                                const std::vector<PartShape>& shapes, const Motion& motion,
                                const std::vector<Eigen::Isometry3d>& X_WP_rest,
                                const MotionOptions& options) {
  PathCheck check;
  const std::size_t part = motion.part;
  const double diagonal = assembly.Diagonal();
  const Scene scene(assembly, shapes, part, TableOf(assembly),
                    options.table_clearance_relative * diagonal, motion.static_parts,
                    motion.resting_parts, X_WP_rest);
  const double step = options.check_fraction * ValidityStep(shapes[part], scene.ObstacleWidths(),
                                                            options.resolution_fraction);
  ASSEMBLE_THROW_UNLESS(step > 0, "CheckMotion: part {} has no thickness", assembly.part(part).id);
  const geometry::CollisionMesh& moving = assembly.geometry(part).collision_mesh();

  // Allowed overlap with each assembled part along the insertion, built on first need (SDFs).
  std::vector<std::optional<double>> allowed(assembly.num_parts());
  const auto allowed_overlap = [&](std::size_t other) {
    if (!allowed[other]) {
      const geometry::PartGeometry& a = assembly.geometry(part);
      const geometry::PartGeometry& b = assembly.geometry(other);
      const Eigen::Isometry3d& X_WA = assembly.part(part).X_WP;
      const Eigen::Isometry3d& X_WB = assembly.part(other).X_WP;
      const double initial =
          geometry::Collide(a.collision_mesh(), X_WA, b.collision_mesh(), X_WB, {1, false}).collides
              ? geometry::PenetrationDepth(a, X_WA, b, X_WB)
              : 0.0;
      allowed[other] = initial + std::max(options.insertion_tolerance_relative * diagonal,
                                          a.sdf().voxel_size() + b.sdf().voxel_size());
    }
    return *allowed[other];
  };

  const auto fail = [&](std::size_t segment, const std::string& what) {
    check.valid = false;
    check.segment = segment;
    check.message = what;
  };
  // One pose; returns false (and fills `check`) when it fails.
  const auto pose_ok = [&](std::size_t segment, double t, const Eigen::Isometry3d& X) {
    const bool insertion = segment >= motion.insertion_begin;
    ++check.checked_poses;
    if (const std::optional<Hit> hit = scene.FirstHit(
            X, !insertion, insertion ? options.insertion_tolerance_relative * diagonal : 0.0)) {
      fail(segment,
           fmt::format("{} pose {} + {:.3f} hits {}", insertion ? "insertion" : "free-space",
                       segment, t, hit->Describe(assembly)));
      return false;
    }
    if (!insertion) return true;
    for (std::size_t other : motion.static_parts) {
      const geometry::PartGeometry& b = assembly.geometry(other);
      if (!geometry::Collide(moving, X, b.collision_mesh(), assembly.part(other).X_WP, {1, false})
               .collides) {
        continue;
      }
      if (geometry::OverlapsMoreThan(assembly.geometry(part), X, b, assembly.part(other).X_WP,
                                     allowed_overlap(other))) {
        fail(segment, fmt::format("insertion pose {} + {:.3f} overlaps part {} by more than {:.3g}",
                                  segment, t, assembly.part(other).id, allowed_overlap(other)));
        return false;
      }
    }
    return true;
  };
  const std::vector<Eigen::Isometry3d>& path = motion.path_W;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const int count = std::max(
        1, static_cast<int>(std::ceil(MotionBound(shapes[part], path[i], path[i + 1]) / step)));
    for (int j = 0; j < count; ++j) {
      const double t = static_cast<double>(j) / count;
      if (!pose_ok(i, t, Interpolate(path[i], path[i + 1], t))) return check;
    }
  }
  if (!path.empty() && !pose_ok(path.size() - 1, 0, path.back())) return check;
  return check;
}

}  // namespace internal

PathCheck CheckMotion(const geometry::Assembly& assembly, const Motion& motion,
                      const std::vector<Eigen::Isometry3d>& X_WP_rest,
                      const MotionOptions& options) {
  ASSEMBLE_THROW_UNLESS(motion.part < assembly.num_parts(), "CheckMotion: no part {}", motion.part);
  ASSEMBLE_THROW_UNLESS(X_WP_rest.size() == assembly.num_parts(),
                        "CheckMotion: {} resting poses for {} parts", X_WP_rest.size(),
                        assembly.num_parts());
  return internal::CheckMotionWithShapes(assembly, internal::ShapesOf(assembly), motion, X_WP_rest,
                                         options);
}

}  // namespace assemble::motion
