#include "assemble/motion/resting.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/common/rng.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/convex_hull.h"
#include "assemble/motion/scene.h"

namespace assemble::motion {
namespace {

using Polygon = std::vector<Eigen::Vector2d>;  // convex, counter-clockwise

// Andrew's monotone chain. Hand-written: our Qhull wrapper is 3-D only, and footprints and support
// faces are small 2-D point sets where this is exact and a few lines.
Polygon ConvexHull2d(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  Polygon hull(2 * points.size());
  std::size_t k = 0;
  for (const Eigen::Vector2d& p : points) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

double PolygonArea(const Polygon& polygon) {
  double twice = 0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % polygon.size()];
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * twice;
}

// Distance from p to the nearest edge line of a convex CCW polygon: positive inside, negative
// outside (then a lower bound of the true distance in magnitude).
double InsideDistance(const Polygon& polygon, const Eigen::Vector2d& p) {
  if (polygon.size() < 3) return -std::numeric_limits<double>::infinity();
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d e = polygon[(i + 1) % polygon.size()] - a;
    const double length = e.norm();
    if (length == 0) continue;
    const Eigen::Vector2d inward(-e.y() / length, e.x() / length);
    d = std::min(d, inward.dot(p - a));
  }
  return d;
}

// Separating-axis test over both polygons' edge normals: true when some axis keeps them at least
// `gap` apart. Conservative (a vertex–vertex gap may be reported as too small).
bool Separated(const Polygon& a, const Polygon& b, double gap) {
  const auto separated_by_edges_of = [gap](const Polygon& p, const Polygon& q) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector2d e = p[(i + 1) % p.size()] - p[i];
      if (e.squaredNorm() == 0) continue;
      const Eigen::Vector2d n = Eigen::Vector2d(e.y(), -e.x()).normalized();  // outward (CCW)
      double p_max = -std::numeric_limits<double>::infinity();
      for (const Eigen::Vector2d& v : p) p_max = std::max(p_max, n.dot(v));
      double q_min = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector2d& v : q) q_min = std::min(q_min, n.dot(v));
      if (q_min - p_max >= gap) return true;
    }
    return false;
  };
  return separated_by_edges_of(a, b) || separated_by_edges_of(b, a);
}

Polygon Moved(const Polygon& polygon, double angle, const Eigen::Vector2d& offset) {
  const Eigen::Rotation2Dd R(angle);
  Polygon moved;
  moved.reserve(polygon.size());
  for (const Eigen::Vector2d& p : polygon) moved.push_back(R * p + offset);
  return moved;
}

// An orthonormal right-handed frame (e1, e2, up) of the table plane.
struct TableFrame {
  Eigen::Vector3d e1, e2, up;
  explicit TableFrame(const Eigen::Vector3d& up_W) : up(up_W.normalized()) {
    Eigen::Index axis;
    up.cwiseAbs().minCoeff(&axis);
    e1 = up.cross(Eigen::Vector3d::Unit(axis)).normalized();
    e2 = up.cross(e1);
  }
  Eigen::Vector2d To2d(const Eigen::Vector3d& p_W) const { return {e1.dot(p_W), e2.dot(p_W)}; }
};

Polygon Footprint(const std::vector<Eigen::Vector3d>& points_P, const Eigen::Isometry3d& X_WP,
                  const TableFrame& frame) {
  std::vector<Eigen::Vector2d> points;
  points.reserve(points_P.size());
  for (const Eigen::Vector3d& p : points_P) points.push_back(frame.To2d(X_WP * p));
  return ConvexHull2d(std::move(points));
}

}  // namespace

double Table::LowestHeight(const std::vector<Eigen::Vector3d>& points_P,
                           const Eigen::Isometry3d& X_WP) const {
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : points_P) lowest = std::min(lowest, HeightOf(X_WP * p));
  return lowest;
}

Table TableOf(const geometry::Assembly& assembly) {
  Table table;
  table.up_W = assembly.up();
  table.height = std::numeric_limits<double>::infinity();
  for (const geometry::Part& part : assembly.parts()) {
    for (const Eigen::Vector3d& v : part.mesh.vertices) {
      table.height = std::min(table.height, table.up_W.dot(part.X_WP * v));
    }
  }
  if (!std::isfinite(table.height)) table.height = 0;
  return table;
}

const char* ToString(RestingStatus status) {
  switch (status) {
    case RestingStatus::kGiven:
      return "given";
    case RestingStatus::kComputed:
      return "computed";
    case RestingStatus::kGivenRejected:
      return "given pose rejected";
    case RestingStatus::kMarginal:
      return "marginally stable";
    case RestingStatus::kHeld:
      return "in a holder";
    case RestingStatus::kNoStableFace:
      return "no stable face";
    case RestingStatus::kOutsideWorkspace:
      return "outside workspace";
  }
  return "?";
}

std::vector<Eigen::Isometry3d> RestingLayout::X_WP_rest() const {
  std::vector<Eigen::Isometry3d> poses_W;
  poses_W.reserve(poses.size());
  for (const RestingPose& pose : poses) poses_W.push_back(pose.X_WP);
  return poses_W;
}

std::vector<StablePlacement> StablePlacements(const geometry::TriangleMesh& mesh,
                                              const Eigen::Vector3d& com_P,
                                              const Eigen::Vector3d& up_W, double coplanar_angle,
                                              double coplanar_distance) {
  return StablePlacementsOfHull(geometry::ConvexHull(mesh.vertices), com_P, up_W, coplanar_angle,
                                coplanar_distance);
}

std::vector<StablePlacement> StablePlacementsOfHull(const geometry::TriangleMesh& hull,
                                                    const Eigen::Vector3d& com_P,
                                                    const Eigen::Vector3d& up_W,
                                                    double coplanar_angle,
                                                    double coplanar_distance) {
  std::vector<StablePlacement> placements;
  if (hull.empty()) return placements;
  const double distance_tolerance = std::max(coplanar_distance, 1e-7 * hull.Diagonal());
  const double cos_tolerance = std::cos(coplanar_angle);

  // Merge coplanar hull triangles (Qhull triangulates each facet) into faces.
  struct Face {
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();  // area-weighted
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    double offset = 0;
    std::vector<int> vertices;
  };
  std::vector<Face> faces;
  for (std::size_t f = 0; f < hull.num_faces(); ++f) {
    const Eigen::Vector3d n = hull.FaceNormal(f);
    if (n.squaredNorm() == 0) continue;
    const Eigen::Vector3i& tri = hull.faces[f];
    const double offset = n.dot(hull.vertices[tri[0]]);
    Face* face = nullptr;
    for (Face& candidate : faces) {
      if (candidate.normal.dot(n) >= cos_tolerance &&
          std::abs(candidate.offset - offset) <= distance_tolerance) {
        face = &candidate;
        break;
      }
    }
    if (face == nullptr) {
      faces.emplace_back();
      face = &faces.back();
    }
    face->normal_sum += hull.FaceArea(f) * n;
    face->normal = face->normal_sum.normalized();
    face->offset = offset;
    face->vertices.insert(face->vertices.end(), {tri[0], tri[1], tri[2]});
  }

  const Eigen::Vector3d down_W = -up_W.normalized();
  for (const Face& face : faces) {
    const Eigen::Vector3d& n = face.normal;
    // The support plane: the face's highest vertex along n (all are within the tolerance).
    double plane = -std::numeric_limits<double>::infinity();
    for (int v : face.vertices) plane = std::max(plane, n.dot(hull.vertices[v]));
    StablePlacement placement;
    placement.normal_P = n;
    placement.R_WP = Eigen::Quaterniond::FromTwoVectors(n, down_W).toRotationMatrix();
    placement.com_height = plane - n.dot(com_P);
    if (!(placement.com_height > 0)) continue;  // COM outside the hull: not a support
    // 2-D support polygon in a frame (u, w) of the face plane.
    Eigen::Index axis;
    n.cwiseAbs().minCoeff(&axis);
    const Eigen::Vector3d u = n.cross(Eigen::Vector3d::Unit(axis)).normalized();
    const Eigen::Vector3d w = n.cross(u);
    std::vector<Eigen::Vector2d> points;
    for (int v : face.vertices)
      points.emplace_back(u.dot(hull.vertices[v]), w.dot(hull.vertices[v]));
    const Polygon polygon = ConvexHull2d(std::move(points));
    placement.area = std::abs(PolygonArea(polygon));
    placement.com_to_edge = InsideDistance(polygon, {u.dot(com_P), w.dot(com_P)});
    placements.push_back(placement);
  }
  std::stable_sort(placements.begin(), placements.end(),
                   [](const StablePlacement& a, const StablePlacement& b) {
                     const double sa = a.stability(), sb = b.stability();
                     const double tie = 1e-9 * std::max(std::abs(sa), std::abs(sb));
                     if (std::abs(sa - sb) > tie) return sa > sb;
                     if (a.com_height != b.com_height) return a.com_height < b.com_height;
                     return a.area > b.area;
                   });
  return placements;
}

RestingLayout ComputeRestingPoses(const geometry::Assembly& assembly,
                                  const RestingOptions& options) {
  const std::size_t n = assembly.num_parts();
  const double diagonal = assembly.Diagonal();
  const double gap = options.gap_relative * diagonal;
  RestingLayout layout;
  layout.table = TableOf(assembly);
  layout.workspace_radius = options.workspace_radius_relative * diagonal;
  layout.poses.resize(n);
  const Table& table = layout.table;
  const TableFrame frame(table.up_W);

  const auto hull_vertices = [&assembly](std::size_t i) -> const std::vector<Eigen::Vector3d>& {
    return assembly.geometry(i).hull_vertices();
  };

  // The assembly site: the footprint of the assembled blueprint, its centre on the table.
  std::vector<Eigen::Vector2d> site_points;
  for (std::size_t i = 0; i < n; ++i) {
    const Polygon footprint = Footprint(hull_vertices(i), assembly.part(i).X_WP, frame);
    site_points.insert(site_points.end(), footprint.begin(), footprint.end());
  }
  const Polygon site = ConvexHull2d(site_points);
  Eigen::AlignedBox2d site_box;
  for (const Eigen::Vector2d& p : site) site_box.extend(p);
  const Eigen::Vector2d center_2d =
      site.empty() ? Eigen::Vector2d::Zero().eval() : site_box.center().eval();
  for (const Eigen::Vector2d& p : site)
    layout.site_radius = std::max(layout.site_radius, (p - center_2d).norm());
  layout.site_center_W =
      frame.e1 * center_2d.x() + frame.e2 * center_2d.y() + frame.up * table.height;

  // Occupied table area: the site (kept `site_clearance` free) and every placed part (`gap`).
  struct Occupied {
    Polygon polygon;
    double clearance;
  };
  std::vector<Occupied> occupied = {{site, options.site_clearance_relative * diagonal}};
  const auto fits = [&](const Polygon& polygon) {
    return std::all_of(occupied.begin(), occupied.end(), [&](const Occupied& o) {
      return Separated(polygon, o.polygon, std::max(o.clearance, gap));
    });
  };

  // 1. Given resting poses: on the table and clear of the assembly and of each other.
  std::vector<std::size_t> to_place;
  const double table_tolerance = options.table_tolerance_relative * diagonal;
  for (std::size_t i = 0; i < n; ++i) {
    const geometry::Part& part = assembly.part(i);
    if (!part.X_WP_rest) {
      to_place.push_back(i);
      continue;
    }
    const Eigen::Isometry3d& X_WP = *part.X_WP_rest;
    std::string problem;
    const double lowest = table.LowestHeight(hull_vertices(i), X_WP);
    if (std::abs(lowest) > table_tolerance) {
      problem = fmt::format("its lowest point is {:.4g} from the table plane (tolerance {:.4g})",
                            lowest, table_tolerance);
    }
    const geometry::CollisionMesh& mesh = assembly.geometry(i).collision_mesh();
    const geometry::CollisionRequest any{1, false};
    for (std::size_t j = 0; j < n && problem.empty(); ++j) {
      if (geometry::Collide(mesh, X_WP, assembly.geometry(j).collision_mesh(),
                            assembly.part(j).X_WP, any)
              .collides) {
        problem =
            fmt::format("it collides with part {} at its assembled pose", assembly.part(j).id);
      }
    }
    for (std::size_t j = 0; j < i && problem.empty(); ++j) {
      if (layout.poses[j].status != RestingStatus::kGiven) continue;
      if (geometry::Collide(mesh, X_WP, assembly.geometry(j).collision_mesh(), layout.poses[j].X_WP,
                            any)
              .collides) {
        problem = fmt::format("it collides with part {} at its resting pose", assembly.part(j).id);
      }
    }
    if (problem.empty()) {
      layout.poses[i] = {X_WP, RestingStatus::kGiven, 0, ""};
      occupied.push_back({Footprint(hull_vertices(i), X_WP, frame), gap});
    } else {
      layout.poses[i].status = RestingStatus::kGivenRejected;
      layout.poses[i].message = "given resting pose rejected: " + problem;
      layout.warnings.push_back(fmt::format("part {}: {}", part.id, layout.poses[i].message));
      to_place.push_back(i);
    }
  }

  // 2. Orientation of each part to place: its most stable hull face.
  struct Candidate {
    std::size_t part;
    Eigen::Matrix3d R_WP;
    Polygon footprint;  // about the COM's projection, before the layout's turn
    double long_axis_angle;
    double area;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i : to_place) {
    const geometry::Part& part = assembly.part(i);
    const Eigen::Vector3d& com_P = assembly.geometry(i).mass_properties().center_of_mass;
    const double margin = options.com_margin_relative * part.mesh.Diagonal();
    const std::vector<StablePlacement> placements =
        StablePlacementsOfHull(assembly.geometry(i).convex_hull(), com_P, table.up_W);
    RestingPose& pose = layout.poses[i];
    const bool rejected = pose.status == RestingStatus::kGivenRejected;
    Eigen::Matrix3d R_WP = part.X_WP.linear();
    // With a graspability test: the most stable placement within the margin that leaves a grasp.
    const StablePlacement* chosen = placements.empty() ? nullptr : &placements.front();
    // When no placement within the margin leaves one, the most stable narrower placement that
    // leaves a grasp and still has to be tipped by narrow_min_tip_angle before it falls (a thin
    // panel standing on its edge), flagged marginal.
    const StablePlacement* narrow = nullptr;
    // Failing that, one that leaves a grasp but stands only in a holder (kHeld).
    const StablePlacement* held = nullptr;
    bool none_graspable = false;  // a graspability test that no placement passes
    if (options.graspable) {
      // The most stable placement that `eligible` admits and that leaves a grasp.
      const auto first_graspable = [&](const auto& eligible) -> const StablePlacement* {
        for (const StablePlacement& p : placements) {
          if (eligible(p) && options.graspable(i, p.R_WP)) return &p;
        }
        return nullptr;
      };
      if (const StablePlacement* p = first_graspable(
              [&](const StablePlacement& q) { return q.com_to_edge >= margin; })) {
        chosen = p;
      } else {
        narrow = first_graspable([&](const StablePlacement& q) {
          return q.com_to_edge < margin && q.com_to_edge > 0 &&
                 std::atan(q.stability()) >= options.narrow_min_tip_angle;
        });
        if (narrow == nullptr && options.holder_fallback) {
          held = first_graspable([&](const StablePlacement& q) {
            return q.com_to_edge < margin && q.com_to_edge > 0 &&
                   std::atan(q.stability()) < options.narrow_min_tip_angle;
          });
        }
        none_graspable = narrow == nullptr && held == nullptr;
      }
    }
    if (held != nullptr) {
      R_WP = held->R_WP;
      pose.stability = held->stability();
      pose.status = RestingStatus::kHeld;
      pose.message = fmt::format(
          "no placement that stands by itself leaves a grasp; it waits in a holder (a rack or "
          "slot, not modelled) on a face that keeps the centre of mass {:.3g} inside (alone, it "
          "would tip over at {:.2f}°)",
          held->com_to_edge, std::atan(held->stability()) * 180 / std::numbers::pi);
    } else if (narrow != nullptr) {
      R_WP = narrow->R_WP;
      pose.stability = narrow->stability();
      pose.status = RestingStatus::kMarginal;
      pose.message = fmt::format(
          "no hull face that keeps the centre of mass {:.3g} inside leaves a grasp; it rests on "
          "one that keeps it {:.3g} inside (it tips over at {:.1f}°)",
          margin, narrow->com_to_edge, std::atan(narrow->stability()) * 180 / std::numbers::pi);
    } else if (chosen != nullptr && chosen->com_to_edge >= margin) {
      R_WP = chosen->R_WP;
      pose.stability = chosen->stability();
      if (!rejected) pose.status = RestingStatus::kComputed;
      if (none_graspable) {
        pose.message =
            "no stable hull face leaves a grasp (the graspability test); it rests on its most "
            "stable one";
      }
    } else if (!placements.empty() && placements.front().com_to_edge > 0) {
      R_WP = placements.front().R_WP;
      pose.stability = placements.front().stability();
      pose.status = RestingStatus::kMarginal;
      pose.message = fmt::format(
          "no hull face keeps the centre of mass {:.3g} inside; the best keeps it {:.3g}", margin,
          placements.front().com_to_edge);
    } else {
      pose.status = RestingStatus::kNoStableFace;
      pose.message =
          "no hull face holds the centre of mass; assembled orientation, lowered onto the table";
    }
    if (!pose.message.empty() && !rejected)
      layout.warnings.push_back(fmt::format("part {}: {}", part.id, pose.message));
    Candidate candidate{i, R_WP, {}, 0, 0};
    const Eigen::Isometry3d X_rotated(R_WP);
    const Eigen::Vector2d com_2d = frame.To2d(R_WP * com_P);
    candidate.footprint = Moved(Footprint(hull_vertices(i), X_rotated, frame), 0, -com_2d);
    candidate.area = std::abs(PolygonArea(candidate.footprint));
    // Long axis of the footprint: principal direction of its vertices' scatter.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : candidate.footprint) mean += p;
    mean /= std::max<double>(1, static_cast<double>(candidate.footprint.size()));
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (const Eigen::Vector2d& p : candidate.footprint)
      scatter += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(scatter);
    const Eigen::Vector2d long_axis = eigen.eigenvectors().col(1);
    candidate.long_axis_angle = std::atan2(long_axis.y(), long_axis.x());
    candidates.push_back(std::move(candidate));
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.area > b.area; });

  // 3. Layout on rings around the site: the first free spot, scanning each ring from a seeded
  // angle, rings from the site's clearance outwards. Each part's long side lies along its ring.
  Rng rng(options.seed);
  for (const Candidate& c : candidates) {
    double reach = 0;  // footprint radius about the COM projection
    for (const Eigen::Vector2d& p : c.footprint) reach = std::max(reach, p.norm());
    const double step = std::max(gap, 0.05 * std::max(reach, 1e-12));
    const double start_angle = 2 * std::numbers::pi * rng.Uniform();
    std::optional<std::pair<double, Eigen::Vector2d>> spot;  // turn, COM position
    for (double radius = layout.site_radius + options.site_clearance_relative * diagonal; !spot;
         radius += step) {
      const int count =
          std::max(8, static_cast<int>(std::ceil(2 * std::numbers::pi * radius / step)));
      for (int k = 0; k < count && !spot; ++k) {
        const double angle = start_angle + 2 * std::numbers::pi * k / count;
        const Eigen::Vector2d radial(std::cos(angle), std::sin(angle));
        const double turn = angle + std::numbers::pi / 2 - c.long_axis_angle;
        const Polygon at_zero = Moved(c.footprint, turn, Eigen::Vector2d::Zero());
        // Push the footprint out so that its inner side sits at `radius`.
        double inner = 0;
        for (const Eigen::Vector2d& p : at_zero) inner = std::min(inner, radial.dot(p));
        const Eigen::Vector2d position = center_2d + (radius - inner) * radial;
        const Polygon placed = Moved(c.footprint, turn, position);
        if (fits(placed)) spot = {{turn, position}};
      }
    }
    const auto& [turn, position] = *spot;
    const Eigen::Vector3d& com_P = assembly.geometry(c.part).mass_properties().center_of_mass;
    Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
    X_WP.linear() = Eigen::AngleAxisd(turn, frame.up).toRotationMatrix() * c.R_WP;
    const Eigen::Vector3d com_W = X_WP.linear() * com_P;
    double lowest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& v : hull_vertices(c.part))
      lowest = std::min(lowest, frame.up.dot(X_WP.linear() * v));
    X_WP.translation() = frame.e1 * (position.x() - frame.e1.dot(com_W)) +
                         frame.e2 * (position.y() - frame.e2.dot(com_W)) +
                         frame.up * (table.height - lowest);
    const Polygon placed = Moved(c.footprint, turn, position);
    occupied.push_back({placed, gap});
    RestingPose& pose = layout.poses[c.part];
    pose.X_WP = X_WP;
    double farthest = 0;
    for (const Eigen::Vector2d& p : placed) farthest = std::max(farthest, (p - center_2d).norm());
    if (farthest > layout.workspace_radius && pose.status == RestingStatus::kComputed) {
      pose.status = RestingStatus::kOutsideWorkspace;
      pose.message = fmt::format("no room within the workspace radius {:.4g}; laid out at {:.4g}",
                                 layout.workspace_radius, farthest);
      layout.warnings.push_back(fmt::format("part {}: {}", assembly.part(c.part).id, pose.message));
    }
  }
  for (const std::string& warning : layout.warnings) log::Debug("resting poses: {}", warning);
  return layout;
}

}  // namespace assemble::motion
