#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "assemble/geometry/assembly.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"
#include "assemble/motion/planner.h"

namespace assemble::motion::testing {

inline geometry::TriangleMesh Moved(const geometry::TriangleMesh& mesh,
                                    const Eigen::Vector3d& offset) {
  return mesh.Transformed(Eigen::Isometry3d(Eigen::Translation3d(offset)));
}

inline geometry::TriangleMesh Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  return Moved(geometry::MakeBox(max - min), 0.5 * (min + max));
}

struct PartSpec {
  std::string id;
  geometry::TriangleMesh mesh;  // in the part frame
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Isometry3d> X_WP_rest;
};

inline geometry::Assembly MakeAssembly(std::vector<PartSpec> specs) {
  std::vector<geometry::Part> parts;
  for (PartSpec& spec : specs) {
    geometry::Part part;
    part.id = spec.id;
    part.mesh = geometry::CleanMesh(spec.mesh, {}, &part.mesh_report);
    part.X_WP = spec.X_WP;
    part.X_WP_rest = spec.X_WP_rest;
    parts.push_back(std::move(part));
  }
  return geometry::Assembly("test", std::move(parts), geometry::Units::kMillimeter,
                            Eigen::Vector3d::UnitZ());
}

inline Eigen::Isometry3d Shifted(const Eigen::Isometry3d& X, const Eigen::Vector3d& offset) {
  return Eigen::Translation3d(offset) * X;
}

/// The test's own path check, written apart from the planner's: lerp + slerp between consecutive
/// poses in steps that move no vertex more than `step`, FCL against the assembled and the resting
/// parts (no tolerance: the test scenes have clearance everywhere), and every vertex above the
/// table plane z = table_z minus `table_slack`. The last pose (the assembled one, where parts of
/// the blueprint touch) is exempt from the assembled parts.
inline void ExpectCollisionFree(const geometry::Assembly& assembly, const Motion& motion,
                                const std::vector<Eigen::Isometry3d>& X_WP_rest, double table_z,
                                double step, double table_slack) {
  const geometry::Part& part = assembly.part(motion.part);
  double reach = 0;
  for (const Eigen::Vector3d& v : part.mesh.vertices) reach = std::max(reach, v.norm());
  const geometry::CollisionMesh& moving = assembly.geometry(motion.part).collision_mesh();
  const geometry::CollisionRequest any{1, false};
  int failures = 0;
  for (std::size_t i = 0; i + 1 < motion.path_W.size() && failures < 3; ++i) {
    const Eigen::Isometry3d& a = motion.path_W[i];
    const Eigen::Isometry3d& b = motion.path_W[i + 1];
    const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
    const double bound =
        (a.translation() - b.translation()).norm() + reach * qa.angularDistance(qb);
    const int count = std::max(1, static_cast<int>(std::ceil(bound / step)));
    for (int j = 0; j <= count && failures < 3; ++j) {
      const double t = static_cast<double>(j) / count;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = qa.slerp(t, qb).toRotationMatrix();
      X.translation() = (1 - t) * a.translation() + t * b.translation();
      double lowest = INFINITY;
      for (const Eigen::Vector3d& v : part.mesh.vertices) lowest = std::min(lowest, (X * v).z());
      if (lowest < table_z - table_slack) {
        ADD_FAILURE() << part.id << " below the table at segment " << i << " t " << t << ": "
                      << lowest;
        ++failures;
      }
      const auto check = [&](std::size_t other, const Eigen::Isometry3d& X_WO, const char* what) {
        if (geometry::Collide(moving, X, assembly.geometry(other).collision_mesh(), X_WO, any)
                .collides) {
          ADD_FAILURE() << part.id << " hits " << what << " part " << assembly.part(other).id
                        << " at segment " << i << " t " << t;
          ++failures;
        }
      };
      const bool assembled_pose = i + 2 == motion.path_W.size() && j == count;
      if (!assembled_pose) {
        for (std::size_t s : motion.static_parts) check(s, assembly.part(s).X_WP, "assembled");
      }
      for (std::size_t r : motion.resting_parts) check(r, X_WP_rest[r], "resting");
    }
  }
}

inline bool SamePath(const std::vector<Eigen::Isometry3d>& a,
                     const std::vector<Eigen::Isometry3d>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].matrix() != b[i].matrix()) return false;
  }
  return true;
}

}  // namespace assemble::motion::testing
