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

/// A thin-walled frustum shell open at both ends (a lamp shade; a tube when the radii are equal):
/// the solid between an outer frustum surface of radius `bottom_radius` at z = `z0` and
/// `top_radius` at z = z0 + `height`, and the inner surface `wall` inside it (measured along the
/// wall's normal), closed by two flat annuli. `segments` around, `layers` along the height.
/// Closed and outward-oriented.
inline geometry::TriangleMesh FrustumShell(double bottom_radius, double top_radius, double height,
                                           double wall, double z0 = 0, int segments = 64,
                                           int layers = 8) {
  const double slope = (bottom_radius - top_radius) / height;  // radius lost per unit height
  const double inset = wall * std::sqrt(1 + slope * slope);    // horizontal wall thickness
  geometry::TriangleMesh mesh;
  // Rings: outer layers 0..layers, then inner layers 0..layers.
  const auto ring = [&](int layer, bool inner) {
    return ((inner ? layers + 1 : 0) + layer) * segments;
  };
  for (int side = 0; side < 2; ++side) {
    for (int l = 0; l <= layers; ++l) {
      const double z = z0 + height * l / layers;
      const double r = bottom_radius - slope * (z - z0) - (side == 1 ? inset : 0);
      for (int i = 0; i < segments; ++i) {
        const double a = 2 * std::numbers::pi * i / segments;
        mesh.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
      }
    }
  }
  const auto quad = [&](int a, int b, int c, int d) {  // counter-clockwise seen from outside
    mesh.faces.emplace_back(a, b, c);
    mesh.faces.emplace_back(a, c, d);
  };
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    for (int l = 0; l < layers; ++l) {
      quad(ring(l, false) + i, ring(l, false) + j, ring(l + 1, false) + j, ring(l + 1, false) + i);
      quad(ring(l, true) + i, ring(l + 1, true) + i, ring(l + 1, true) + j, ring(l, true) + j);
    }
    quad(ring(layers, true) + i, ring(layers, false) + i, ring(layers, false) + j,
         ring(layers, true) + j);  // top rim, facing up
    quad(ring(0, true) + i, ring(0, true) + j, ring(0, false) + j, ring(0, false) + i);  // bottom
  }
  return mesh;
}

/// A cup: a cylinder of `outer_radius` and `height` standing on z = 0 with a cylindrical cavity
/// of `inner_radius` open at the top, `floor` thick at the bottom. `segments` around. Closed and
/// outward-oriented.
inline geometry::TriangleMesh Cup(double inner_radius, double outer_radius, double height,
                                  double floor, int segments = 64) {
  geometry::TriangleMesh mesh;
  const auto ring = [&](double r, double z) {
    const int first = static_cast<int>(mesh.vertices.size());
    for (int i = 0; i < segments; ++i) {
      const double a = 2 * std::numbers::pi * i / segments;
      mesh.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
    return first;
  };
  const int ob = ring(outer_radius, 0), ot = ring(outer_radius, height);
  const int it = ring(inner_radius, height), ib = ring(inner_radius, floor);
  const int bottom = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0, 0, 0);
  const int middle = bottom + 1;
  mesh.vertices.emplace_back(0, 0, floor);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    mesh.faces.emplace_back(ob + i, ob + j, ot + j);  // outer wall
    mesh.faces.emplace_back(ob + i, ot + j, ot + i);
    mesh.faces.emplace_back(ib + i, it + j, ib + j);  // inner wall, facing the axis
    mesh.faces.emplace_back(ib + i, it + i, it + j);
    mesh.faces.emplace_back(it + i, ot + i, ot + j);  // rim
    mesh.faces.emplace_back(it + i, ot + j, it + j);
    mesh.faces.emplace_back(bottom, ob + j, ob + i);  // underside
    mesh.faces.emplace_back(middle, ib + i, ib + j);  // the cavity's floor, facing up
  }
  return mesh;
}

/// A table lamp in millimetres, up +z, the parts "base", "bulb" and "shade" in world coordinates:
/// a cylindrical base (radius 50, z in [0, 140]), a bulb screwed into its top (the convex hull of
/// a neck of radius 14 and a sphere of radius 32 centred at z = 182), and a conical shade over the
/// bulb, open at both ends: 150 tall from z = 90, outer radius 130 at the bottom and 60 at the top,
/// a 4 mm wall (3 % of its larger radius). `shade_z` moves the shade's bottom.
inline std::vector<std::pair<std::string, geometry::TriangleMesh>> Lamp(double shade_z = 90) {
  std::vector<Eigen::Vector3d> bulb_points = Sphere(32, 400).vertices;
  for (Eigen::Vector3d& p : bulb_points) p.z() += 182;
  for (int i = 0; i < 24; ++i) {
    const double a = 2 * std::numbers::pi * i / 24;
    bulb_points.emplace_back(14 * std::cos(a), 14 * std::sin(a), 140.5);
  }
  return {{"base", geometry::MakeCylinder(50, 140, 48).Transformed(Translation(0, 0, 70))},
          {"bulb", geometry::ConvexHull(bulb_points)},
          {"shade", FrustumShell(130, 60, 150, 4, shade_z)}};
}

/// A straight motion from the identity to `offset` in `steps` equal steps.
inline std::vector<Eigen::Isometry3d> StraightMotion(const Eigen::Vector3d& offset, int steps = 4) {
  std::vector<Eigen::Isometry3d> motion;
  for (int k = 0; k <= steps; ++k)
    motion.push_back(Eigen::Isometry3d(Eigen::Translation3d(offset * k / steps)));
  return motion;
}

}  // namespace assemble::contact::testing
