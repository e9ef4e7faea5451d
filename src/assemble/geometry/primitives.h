#pragma once

#include <Eigen/Core>

#include "assemble/geometry/triangle_mesh.h"

/// Closed, outward-oriented meshes of simple solids, centred at the origin unless stated. Used by
/// the tests, the benchmarks and (later) the procedural assembly generator.
namespace assemble::geometry {

/// Box with the given full edge lengths, centred at the origin (12 triangles).
TriangleMesh MakeBox(const Eigen::Vector3d& size);
/// Cylinder of `radius` along z from z = -height/2 to +height/2 with `segments` sides.
TriangleMesh MakeCylinder(double radius, double height, int segments);
/// Hollow tube (inner radius < outer radius) along z, centred, `segments` sides.
TriangleMesh MakeTube(double inner_radius, double outer_radius, double height, int segments);
/// Box plate of `size` with a through-hole of `hole_radius` along z at its centre, `segments`
/// sides on the hole. The plate spans z in [-size.z/2, size.z/2].
TriangleMesh MakePlateWithHole(const Eigen::Vector3d& size, double hole_radius, int segments);

}  // namespace assemble::geometry
