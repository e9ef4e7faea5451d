#include "assemble/generate/cad.h"

#include <fmt/format.h>

#include <BRepAlgoAPI_Cut.hxx>
#include <BRepAlgoAPI_Fuse.hxx>
#include <BRepBuilderAPI_MakeEdge.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepBuilderAPI_MakePolygon.hxx>
#include <BRepBuilderAPI_MakeWire.hxx>
#include <BRepGProp.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepPrimAPI_MakePrism.hxx>
#include <BRepPrimAPI_MakeRevol.hxx>
#include <BRep_Tool.hxx>
#include <Eigen/Geometry>
#include <GProp_GProps.hxx>
#include <Poly_Triangulation.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Wire.hxx>
#include <algorithm>
#include <cmath>
#include <gp_Ax1.hxx>
#include <gp_Ax2.hxx>
#include <gp_Circ.hxx>
#include <gp_Pln.hxx>
#include <gp_Trsf.hxx>
#include <stdexcept>

#include "assemble/geometry/mesh_clean.h"

namespace assemble::generate::cad {
namespace {

gp_Pnt ToPnt(const Vec3& p) { return gp_Pnt(p.x(), p.y(), p.z()); }

double SignedArea(const std::vector<Vec2>& polygon) {
  double area = 0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % polygon.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * area;
}

// A closed polygonal wire in the plane z = z0 (u, v) -> (x, y), or in the xz plane (r, h) ->
// (x, z) when `xz` is set; counter-clockwise in its plane when `ccw`, clockwise otherwise.
TopoDS_Wire PolygonWire(std::vector<Vec2> points, double z0, bool xz, bool ccw) {
  if (points.size() < 3) throw std::runtime_error("cad: a polygon needs three corners");
  if ((SignedArea(points) > 0) != ccw) std::reverse(points.begin(), points.end());
  BRepBuilderAPI_MakePolygon polygon;
  for (const Vec2& p : points) {
    polygon.Add(xz ? gp_Pnt(p.x(), 0, p.y()) : gp_Pnt(p.x(), p.y(), z0));
  }
  polygon.Close();
  if (!polygon.IsDone()) throw std::runtime_error("cad: degenerate polygon");
  return polygon.Wire();
}

// Solids from sweeps can come out inside out (OCCT follows the face's orientation); booleans
// need them outward.
Solid Outward(Solid solid) {
  if (Volume(solid) < 0) solid.Reverse();
  return solid;
}

TopTools_ListOfShape ListOf(const std::vector<Solid>& solids) {
  TopTools_ListOfShape list;
  for (const Solid& s : solids) list.Append(s);
  return list;
}

}  // namespace

Solid Box(const Vec3& min, const Vec3& max) {
  if (!((max - min).minCoeff() > 0)) throw std::runtime_error("cad: empty box");
  return BRepPrimAPI_MakeBox(ToPnt(min), ToPnt(max)).Shape();
}

Solid BoxAt(const Vec3& centre, const Vec3& size) {
  return Box(centre - 0.5 * size, centre + 0.5 * size);
}

Solid Cylinder(const Vec3& base, const Vec3& axis, double radius, double length) {
  if (!(radius > 0 && length > 0)) throw std::runtime_error("cad: empty cylinder");
  const Vec3 a = axis.normalized();
  return BRepPrimAPI_MakeCylinder(gp_Ax2(ToPnt(base), gp_Dir(a.x(), a.y(), a.z())), radius, length)
      .Shape();
}

Solid PrismZ(const Profile& profile, double z0, double height) {
  const gp_Pln plane(gp_Pnt(0, 0, z0), gp_Dir(0, 0, 1));
  BRepBuilderAPI_MakeFace face(plane, PolygonWire(profile.outer, z0, false, true), true);
  for (const auto& [centre, radius] : profile.circle_holes) {
    const gp_Circ circle(gp_Ax2(gp_Pnt(centre.x(), centre.y(), z0), gp_Dir(0, 0, 1)), radius);
    const TopoDS_Wire wire = BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(circle).Edge()).Wire();
    face.Add(TopoDS::Wire(wire.Reversed()));  // holes run clockwise
  }
  for (const std::vector<Vec2>& hole : profile.polygon_holes) {
    face.Add(PolygonWire(hole, z0, false, false));
  }
  if (!face.IsDone()) throw std::runtime_error("cad: cannot make a face from the profile");
  return Outward(BRepPrimAPI_MakePrism(face.Face(), gp_Vec(0, 0, height)).Shape());
}

Solid Revolve(const std::vector<Vec2>& profile_rh) {
  BRepBuilderAPI_MakeFace face(PolygonWire(profile_rh, 0, true, true), true);
  if (!face.IsDone()) throw std::runtime_error("cad: cannot make a face from the profile");
  BRepPrimAPI_MakeRevol revol(face.Face(), gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2 * M_PI);
  if (!revol.IsDone()) throw std::runtime_error("cad: revolution failed");
  return Outward(revol.Shape());
}

Solid Placed(const Solid& solid, const Vec3& origin, const Vec3& axis, const Vec3& x_dir) {
  const Vec3 z = axis.normalized();
  Vec3 x = x_dir - x_dir.dot(z) * z;
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Vec3 y = z.cross(x);
  gp_Trsf trsf;
  trsf.SetValues(x.x(), y.x(), z.x(), origin.x(),  //
                 x.y(), y.y(), z.y(), origin.y(),  //
                 x.z(), y.z(), z.z(), origin.z());
  return solid.Moved(TopLoc_Location(trsf));
}

Solid Translated(const Solid& solid, const Vec3& offset) {
  gp_Trsf trsf;
  trsf.SetTranslation(gp_Vec(offset.x(), offset.y(), offset.z()));
  return solid.Moved(TopLoc_Location(trsf));
}

Solid Cut(const Solid& solid, const std::vector<Solid>& tools) {
  if (tools.empty()) return solid;
  BRepAlgoAPI_Cut op;
  op.SetRunParallel(false);  // parallelism is across blueprints (TBB), not inside one
  op.SetArguments(ListOf({solid}));
  op.SetTools(ListOf(tools));
  op.Build();
  if (!op.IsDone() || op.HasErrors()) throw std::runtime_error("cad: boolean cut failed");
  return op.Shape();
}

Solid Fuse(const Solid& solid, const std::vector<Solid>& tools) {
  if (tools.empty()) return solid;
  BRepAlgoAPI_Fuse op;
  op.SetRunParallel(false);
  op.SetArguments(ListOf({solid}));
  op.SetTools(ListOf(tools));
  op.Build();
  if (!op.IsDone() || op.HasErrors()) throw std::runtime_error("cad: boolean fuse failed");
  return op.Shape();
}

double Volume(const Solid& solid) {
  GProp_GProps props;
  BRepGProp::VolumeProperties(solid, props);
  return props.Mass();
}

std::vector<Vec2> RegularPolygon(int sides, double circumradius, double phase) {
  std::vector<Vec2> points;
  for (int i = 0; i < sides; ++i) {
    const double a = phase + 2 * M_PI * i / sides;
    points.emplace_back(circumradius * std::cos(a), circumradius * std::sin(a));
  }
  return points;
}

std::vector<Vec2> Hexagon(double across_flats) {
  return RegularPolygon(6, across_flats / std::sqrt(3.0), M_PI / 6);
}

geometry::TriangleMesh Tessellate(const Solid& solid, double linear_deflection,
                                  double angular_deflection, const std::string& what) {
  int solids = 0;
  for (TopExp_Explorer it(solid, TopAbs_SOLID); it.More(); it.Next()) ++solids;
  if (solids != 1) {
    throw std::runtime_error(fmt::format("cad: {} is {} solids, expected one", what, solids));
  }
  const BRepMesh_IncrementalMesh mesher(solid, linear_deflection, false, angular_deflection, false);
  if (!mesher.IsDone()) throw std::runtime_error("cad: tessellation failed for " + what);
  geometry::TriangleMesh raw;
  for (TopExp_Explorer it(solid, TopAbs_FACE); it.More(); it.Next()) {
    const TopoDS_Face& face = TopoDS::Face(it.Current());
    TopLoc_Location location;
    const Handle(Poly_Triangulation) triangulation = BRep_Tool::Triangulation(face, location);
    if (triangulation.IsNull()) throw std::runtime_error("cad: a face of " + what + " has no mesh");
    const gp_Trsf trsf = location.Transformation();
    const int offset = static_cast<int>(raw.vertices.size());
    for (int i = 1; i <= triangulation->NbNodes(); ++i) {
      const gp_Pnt p = triangulation->Node(i).Transformed(trsf);
      raw.vertices.emplace_back(p.X(), p.Y(), p.Z());
    }
    const bool reversed = face.Orientation() == TopAbs_REVERSED;
    for (int i = 1; i <= triangulation->NbTriangles(); ++i) {
      int a, b, c;
      triangulation->Triangle(i).Get(a, b, c);
      if (reversed) std::swap(b, c);
      raw.faces.emplace_back(offset + a - 1, offset + b - 1, offset + c - 1);
    }
  }
  geometry::MeshReport report;
  geometry::TriangleMesh mesh = geometry::CleanMesh(raw, {}, &report);
  if (!report.topology.watertight() || report.topology.shells != 1 || report.flipped_inside_out) {
    throw std::runtime_error(fmt::format(
        "cad: the mesh of {} is not one closed outward shell ({} open, {} non-manifold, {} "
        "inconsistent edges, {} shells{})",
        what, report.topology.open_edges, report.topology.nonmanifold_edges,
        report.topology.inconsistent_edges, report.topology.shells,
        report.flipped_inside_out ? ", inside out" : ""));
  }
  return mesh;
}

}  // namespace assemble::generate::cad
