#pragma once

// Internal to the generate module: the few OpenCASCADE solids the families are built from, and
// their tessellation into closed triangle meshes. The only header of the project that includes
// OCCT; never include it from a public header (generate/generator.h keeps to plain types).

#include <Eigen/Core>
#include <TopoDS_Shape.hxx>
#include <string>
#include <vector>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::generate::cad {

using Solid = TopoDS_Shape;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

/// Axis-aligned box between two corners (mm).
Solid Box(const Vec3& min, const Vec3& max);
/// Box given by centre and full size.
Solid BoxAt(const Vec3& centre, const Vec3& size);
/// Solid cylinder of `radius` whose axis starts at `base` and runs `length` along unit `axis`.
Solid Cylinder(const Vec3& base, const Vec3& axis, double radius, double length);

/// A closed profile in a local (u, v) plane: outer polygon (counter-clockwise or not) and holes,
/// each a circle (centre, radius) or a polygon.
struct Profile {
  std::vector<Vec2> outer;
  std::vector<std::pair<Vec2, double>> circle_holes;
  std::vector<std::vector<Vec2>> polygon_holes;
};

/// The profile in the plane z = z0 (u = x, v = y) extruded to z = z0 + height (no boolean:
/// plates with through holes, hexagon nuts, gear blanks).
Solid PrismZ(const Profile& profile, double z0, double height);

/// A closed polygon in the half plane (r >= 0, h) revolved a full turn about the local z axis
/// (r is the distance from the axis, h the position along it). Washers, stepped shafts, bolts,
/// pulleys: one revolution, no boolean.
Solid Revolve(const std::vector<Vec2>& profile_rh);

/// `solid` moved so that its local z axis runs along `axis` through `origin` (its local x axis
/// goes along `x_dir` projected normal to `axis`, or any normal when that is parallel).
Solid Placed(const Solid& solid, const Vec3& origin, const Vec3& axis,
             const Vec3& x_dir = Vec3::UnitX());
/// `solid` translated by `offset`.
Solid Translated(const Solid& solid, const Vec3& offset);

/// Boolean difference `solid` minus every tool (one OCCT operation for all tools).
Solid Cut(const Solid& solid, const std::vector<Solid>& tools);
/// Boolean union of `solid` with every tool.
Solid Fuse(const Solid& solid, const std::vector<Solid>& tools);

/// Volume (mm^3) by OCCT's exact integration of the B-rep.
double Volume(const Solid& solid);

/// Regular polygon with `sides` corners at `circumradius`, the first at angle `phase`.
std::vector<Vec2> RegularPolygon(int sides, double circumradius, double phase = 0);
/// Hexagon with the given width across flats, flats parallel to the x axis when phase = 0.
std::vector<Vec2> Hexagon(double across_flats);

/// Tessellates the solid (BRepMesh_IncrementalMesh, linear deflection in mm, angular in
/// radians) into one triangle mesh: faces oriented outward, vertices shared between faces
/// welded by geometry::CleanMesh. Throws std::runtime_error when OCCT fails or the mesh is not
/// closed, naming `what`.
geometry::TriangleMesh Tessellate(const Solid& solid, double linear_deflection,
                                  double angular_deflection, const std::string& what);

}  // namespace assemble::generate::cad
