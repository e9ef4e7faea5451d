#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "assemble/geometry/assembly.h"
#include "assemble/motion/path_check.h"
#include "assemble/motion/planner.h"
#include "assemble/motion/resting.h"

/// What the motion planner and the independent path check share: the moving part's shape data
/// and the obstacles of one step. Internal to the motion module (no OMPL here either).
namespace assemble::motion::internal {

/// Size data of a moving part, in its own frame and units.
struct PartShape {
  std::vector<Eigen::Vector3d> hull_vertices_P;
  Eigen::Vector3d center_P = Eigen::Vector3d::Zero();  ///< bounding-box centre (planning frame C)
  double radius = 0;                                   ///< farthest hull vertex from center_P
  double width = 0;  ///< minimum width of the convex hull (over its face normals)
};
PartShape ShapeOf(const geometry::TriangleMesh& mesh);
/// The same from the mesh's convex hull, already computed (empty: flat).
PartShape ShapeOf(const geometry::TriangleMesh& mesh, const geometry::TriangleMesh& hull);

/// The largest rigid-motion step (translation of the centre + radius × rotation angle, which
/// bounds every point's displacement) at which no obstacle can be jumped: `fraction` of the
/// thinner of the moving part and the thinnest obstacle (convex-hull widths).
double ValidityStep(const PartShape& moving, const std::vector<double>& obstacle_widths,
                    double fraction);

/// What a pose hit (for messages): the table or a part.
struct Hit {
  bool table = false;
  std::size_t part = 0;
  bool assembled = false;  ///< the part is at its assembled pose (else resting)
  double depth = 0;        ///< table hits: how far the lowest hull vertex is below the plane
  bool tool = false;       ///< the attached tool hit it, not the part
  std::string Describe(const geometry::Assembly& assembly) const;
};

/// The obstacles of one motion: the table (the half space below the plane, `table_clearance`
/// lowered so that parts resting on it are free), the parts already assembled, and the parts
/// still resting. Thread-safe for concurrent queries.
class Scene {
 public:
  /// `shapes`: ShapeOf every part of the assembly, in part order (kept by reference).
  Scene(const geometry::Assembly& assembly, const std::vector<PartShape>& shapes, std::size_t part,
        const Table& table, double table_clearance, const std::vector<std::size_t>& assembled,
        const std::vector<std::size_t>& resting, const std::vector<Eigen::Isometry3d>& X_WP_rest);

  /// The first obstacle that the moving part at X_WP collides with (FCL, surfaces crossing; the
  /// table: any hull vertex below it), or nullopt. `include_assembled` false skips the assembled
  /// parts (the insertion, checked with a tolerance instead); `table_allowance` lets the part reach
  /// that much further below the table (the insertion, which may slide along it).
  std::optional<Hit> FirstHit(const Eigen::Isometry3d& X_WP, bool include_assembled = true,
                              double table_allowance = 0) const;

  /// A tool moving with the part (part frame, closed mesh; kept by copy): FirstHit then also
  /// reports a tool vertex below the table plane (no clearance, as the contact level's test) and
  /// the tool's mesh crossing an obstacle's.
  void AttachTool(const geometry::TriangleMesh& tool_P);

  /// Convex-hull widths of every obstacle part.
  std::vector<double> ObstacleWidths() const;
  /// World box around every obstacle at its pose (empty when there is none).
  Eigen::AlignedBox3d Bounds() const;
  const std::vector<std::size_t>& assembled() const { return assembled_; }

 private:
  struct Obstacle {
    std::size_t part;
    bool assembled;
    const geometry::CollisionMesh* mesh;
    Eigen::Isometry3d X_WO;
    Eigen::AlignedBox3d box_W;
  };
  const geometry::Assembly& assembly_;
  std::size_t part_;
  const PartShape& shape_;
  Table table_;
  double table_clearance_;
  std::vector<std::size_t> assembled_;
  const std::vector<PartShape>& shapes_;
  std::vector<Obstacle> obstacles_;
  struct Tool;
  std::shared_ptr<const Tool> tool_;  // null: no tool
};

/// Lerp of the translation, slerp of the rotation (the motion format's interpolation), t ∈ [0, 1].
Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t);
/// The planning metric: translation of the part's bounding-box centre + radius × rotation angle
/// (an upper bound of any point's displacement when the motion turns about the centre).
double PlanningDistance(const PartShape& shape, const Eigen::Isometry3d& X_a,
                        const Eigen::Isometry3d& X_b);
/// ShapeOf every part, in parallel.
std::vector<PartShape> ShapesOf(const geometry::Assembly& assembly);
/// Upper bound of any point's displacement between two poses of a part of `shape`: the
/// centre's translation plus radius × rotation angle.
double MotionBound(const PartShape& shape, const Eigen::Isometry3d& X_a,
                   const Eigen::Isometry3d& X_b);

/// CheckMotion with the shapes already computed.
PathCheck CheckMotionWithShapes(const geometry::Assembly& assembly,
                                const std::vector<PartShape>& shapes, const Motion& motion,
                                const std::vector<Eigen::Isometry3d>& X_WP_rest,
                                const MotionOptions& options);

}  // namespace assemble::motion::internal
