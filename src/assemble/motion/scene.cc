#include "assemble/motion/scene.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "assemble/geometry/collision.h"
#include "assemble/geometry/convex_hull.h"

namespace assemble::motion::internal {

PartShape ShapeOf(const geometry::TriangleMesh& mesh) {
  return ShapeOf(mesh, geometry::ConvexHull(mesh.vertices));
}

PartShape ShapeOf(const geometry::TriangleMesh& mesh, const geometry::TriangleMesh& hull) {
  PartShape shape;
  shape.hull_vertices_P = hull.empty() ? mesh.vertices : hull.vertices;
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : shape.hull_vertices_P) box.extend(v);
  shape.center_P = box.isEmpty() ? Eigen::Vector3d::Zero().eval() : box.center().eval();
  for (const Eigen::Vector3d& v : shape.hull_vertices_P) {
    shape.radius = std::max(shape.radius, (v - shape.center_P).norm());
  }
  // Minimum width over the hull's face normals (the true minimum width of a polytope is attained
  // for a face or for an edge pair; faces give an upper bound that is exact for boxes, plates and
  // prisms, and ValidityStep takes a fraction of it).
  shape.width = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < hull.num_faces(); ++f) {
    const Eigen::Vector3d n = hull.FaceNormal(f);
    if (n.squaredNorm() == 0) continue;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Eigen::Vector3d& v : hull.vertices) {
      const double d = n.dot(v);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    shape.width = std::min(shape.width, hi - lo);
  }
  if (!std::isfinite(shape.width)) shape.width = box.isEmpty() ? 0 : box.sizes().minCoeff();
  return shape;
}

double ValidityStep(const PartShape& moving, const std::vector<double>& obstacle_widths,
                    double fraction) {
  double thinnest = moving.width;
  for (double w : obstacle_widths) thinnest = std::min(thinnest, w);
  return fraction * thinnest;
}

std::string Hit::Describe(const geometry::Assembly& assembly) const {
  if (tool) {
    if (table) return fmt::format("the table (the tool, {:.3g} below its plane)", depth);
    return fmt::format("part {} at its {} pose (the tool)", assembly.part(part).id,
                       assembled ? "assembled" : "resting");
  }
  if (table) return fmt::format("the table ({:.3g} below its plane)", depth);
  return fmt::format("part {} at its {} pose", assembly.part(part).id,
                     assembled ? "assembled" : "resting");
}

struct Scene::Tool {
  explicit Tool(const geometry::TriangleMesh& mesh_P) : mesh(mesh_P) {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& v : mesh_P.vertices) box.extend(v);
    center_P = box.center();
    for (const Eigen::Vector3d& v : mesh_P.vertices)
      radius = std::max(radius, (v - center_P).norm());
  }
  geometry::CollisionMesh mesh;
  Eigen::Vector3d center_P = Eigen::Vector3d::Zero();
  double radius = 0;
};

void Scene::AttachTool(const geometry::TriangleMesh& tool_P) {
  tool_ = tool_P.empty() ? nullptr : std::make_shared<const Tool>(tool_P);
}

Scene::Scene(const geometry::Assembly& assembly, const std::vector<PartShape>& shapes,
             std::size_t part, const Table& table, double table_clearance,
             const std::vector<std::size_t>& assembled, const std::vector<std::size_t>& resting,
             const std::vector<Eigen::Isometry3d>& X_WP_rest)
    : assembly_(assembly),
      part_(part),
      shape_(shapes.at(part)),
      table_(table),
      table_clearance_(table_clearance),
      assembled_(assembled),
      shapes_(shapes) {
  const auto add = [&](std::size_t index, bool is_assembled, const Eigen::Isometry3d& X_WO) {
    Obstacle o{index, is_assembled, &assembly.geometry(index).collision_mesh(), X_WO, {}};
    for (const Eigen::Vector3d& v : shapes.at(index).hull_vertices_P) o.box_W.extend(X_WO * v);
    obstacles_.push_back(std::move(o));
  };
  for (std::size_t index : assembled) add(index, true, assembly.part(index).X_WP);
  for (std::size_t index : resting) add(index, false, X_WP_rest.at(index));
}

std::optional<Hit> Scene::FirstHit(const Eigen::Isometry3d& X_WP, bool include_assembled,
                                   double table_allowance) const {
  const double below = table_clearance_ + table_allowance;
  const Eigen::Vector3d center_W = X_WP * shape_.center_P;
  // The tool first: strictly above the plane (its vertices; the tool's solids are boxes). The
  // moving shape's hull is that of part and tool, so a hull vertex below it after this test is
  // the part's.
  const Eigen::Vector3d tool_center_W = tool_ ? (X_WP * tool_->center_P).eval() : center_W;
  if (tool_ && table_.HeightOf(tool_center_W) - tool_->radius < 0) {
    const double lowest = table_.LowestHeight(tool_->mesh.mesh().vertices, X_WP);
    if (lowest < 0) return Hit{true, 0, false, -lowest, true};
  }
  // The table is a half space: the part is below it when any hull vertex is (exact for the hull,
  // and cheaper and tighter than a box mesh in FCL).
  if (table_.HeightOf(center_W) - shape_.radius < -below) {
    for (const Eigen::Vector3d& v : shape_.hull_vertices_P) {
      if (table_.HeightOf(X_WP * v) < -below) {
        const double lowest = table_.LowestHeight(shape_.hull_vertices_P, X_WP);
        return Hit{true, 0, false, -std::min(0.0, lowest), false};
      }
    }
  }
  const geometry::CollisionMesh& moving = assembly_.geometry(part_).collision_mesh();
  const geometry::CollisionRequest any{1, false};
  for (const Obstacle& o : obstacles_) {
    if (!include_assembled && o.assembled) continue;
    // Broad phase: the part's (the tool's) bounding sphere against the obstacle's world box.
    if (o.box_W.exteriorDistance(center_W) <= shape_.radius &&
        geometry::Collide(moving, X_WP, *o.mesh, o.X_WO, any).collides)
      return Hit{false, o.part, o.assembled, 0, false};
    if (tool_ && o.box_W.exteriorDistance(tool_center_W) <= tool_->radius &&
        geometry::Collide(tool_->mesh, X_WP, *o.mesh, o.X_WO, any).collides)
      return Hit{false, o.part, o.assembled, 0, true};
  }
  return std::nullopt;
}

std::vector<double> Scene::ObstacleWidths() const {
  std::vector<double> widths;
  for (const Obstacle& o : obstacles_) widths.push_back(shapes_[o.part].width);
  return widths;
}

Eigen::AlignedBox3d Scene::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const Obstacle& o : obstacles_) box.extend(o.box_W);
  return box;
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = qa.slerp(t, qb).toRotationMatrix();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  return X;
}

double PlanningDistance(const PartShape& shape, const Eigen::Isometry3d& X_a,
                        const Eigen::Isometry3d& X_b) {
  const Eigen::Quaterniond qa(X_a.linear()), qb(X_b.linear());
  return (X_a * shape.center_P - X_b * shape.center_P).norm() +
         shape.radius * qa.angularDistance(qb);
}

std::vector<PartShape> ShapesOf(const geometry::Assembly& assembly) {
  std::vector<PartShape> shapes(assembly.num_parts());
  tbb::parallel_for(std::size_t{0}, shapes.size(), [&](std::size_t i) {
    shapes[i] = ShapeOf(assembly.part(i).mesh, assembly.geometry(i).convex_hull());
  });
  return shapes;
}

double MotionBound(const PartShape& shape, const Eigen::Isometry3d& X_a,
                   const Eigen::Isometry3d& X_b) {
  const Eigen::Quaterniond qa(X_a.linear()), qb(X_b.linear());
  const double angle = qa.angularDistance(qb);
  // Lerp of the frame origin, slerp of the rotation: a point p of the part moves by at most
  // |Δorigin| + |p| × angle, and |p| ≤ |center_P| + radius for every point of the hull.
  return (X_a.translation() - X_b.translation()).norm() +
         (shape.radius + shape.center_P.norm()) * angle;
}

}  // namespace assemble::motion::internal
