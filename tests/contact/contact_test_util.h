#pragma once

#include "tests/test_util.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "assemble/geometry/assembly.h"
#include "assemble/geometry/convex_hull.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"

namespace assemble::contact::testing {

inline Eigen::Isometry3d Translation(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

inline geometry::TriangleMesh Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  return geometry::MakeBox(max - min).Transformed(
      Eigen::Isometry3d(Eigen::Translation3d(0.5 * (min + max))));
}

/// A sphere of `radius` at the origin: the convex hull (Qhull) of a Fibonacci lattice.
inline geometry::TriangleMesh Sphere(double radius, int points = 600) {
  std::vector<Eigen::Vector3d> lattice;
  const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
  for (int i = 0; i < points; ++i) {
    const double z = 1 - 2 * (i + 0.5) / points;
    const double r = std::sqrt(1 - z * z);
    lattice.emplace_back(radius * r * std::cos(golden * i), radius * r * std::sin(golden * i),
                         radius * z);
  }
  return geometry::ConvexHull(lattice);
}

/// An assembly whose parts are given in world coordinates (identity assembled poses), up +z.
inline geometry::Assembly MakeAssembly(
    std::vector<std::pair<std::string, geometry::TriangleMesh>> meshes) {
  return assemble::testing::MakeWorldAssembly(std::move(meshes));
}

/// A straight motion from the identity to `offset` in `steps` equal steps.
inline std::vector<Eigen::Isometry3d> StraightMotion(const Eigen::Vector3d& offset, int steps = 4) {
  std::vector<Eigen::Isometry3d> motion;
  for (int k = 0; k <= steps; ++k)
    motion.push_back(Eigen::Isometry3d(Eigen::Translation3d(offset * k / steps)));
  return motion;
}

}  // namespace assemble::contact::testing
