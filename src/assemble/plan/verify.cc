#include "assemble/plan/verify.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "assemble/common/error.h"
#include "assemble/common/progress.h"
#include "assemble/contact/grasp.h"
#include "assemble/contact/gripper.h"
#include "assemble/contact/suction.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/mass_properties.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/mesh_penetration.h"
#include "assemble/io/json_util.h"
#include "assemble/io/mesh_reader.h"

namespace assemble::plan {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using nlohmann::json;

namespace {

struct VerifyPart {
  std::string id;
  geometry::TriangleMesh mesh;
  std::unique_ptr<geometry::CollisionMesh> collision;
  geometry::PenetrationBody body;
  Isometry3d X_WP = Isometry3d::Identity();
  std::optional<Isometry3d> X_WP_rest;
  Vector3d center = Vector3d::Zero();  // bounding-box centre, part frame
  double radius = 0;                   // of the vertices about it
};

const json& Field(const json& object, const char* name, const std::string& context) {
  ASSEMBLE_INPUT_UNLESS(object.is_object() && object.contains(name), "{}: missing \"{}\"", context,
                        name);
  return object.at(name);
}

std::string String(const json& value, const std::string& context) {
  ASSEMBLE_INPUT_UNLESS(value.is_string(), "{}: expected a string", context);
  return value.get<std::string>();
}

Isometry3d Lerp(const Isometry3d& a, const Isometry3d& b, double t) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Isometry3d X = Isometry3d::Identity();
  X.linear() = qa.slerp(t, qb).toRotationMatrix();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  return X;
}

double Angle(const Isometry3d& a, const Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

double LowestAlong(const geometry::TriangleMesh& mesh, const Isometry3d& X, const Vector3d& up) {
  double lowest = std::numeric_limits<double>::infinity();
  for (const Vector3d& v : mesh.vertices) lowest = std::min(lowest, up.dot(X * v));
  return lowest;
}

// Angle between the unit vector d and the inward normal -n is within the cone of half-angle
// atan μ.
bool InCone(const Vector3d& d, const Vector3d& n, double mu) {
  return d.normalized().dot(-n.normalized()) >= std::cos(std::atan(mu)) - 1e-9;
}

// Whether a closed mesh at X_WP rests stably on the table: the centre of mass (of the solid,
// divergence theorem) projects strictly inside the 2-D convex hull of the vertices within
// `tolerance` of the table, in the table's plane.
bool StandsOnTable(const geometry::TriangleMesh& mesh, const Isometry3d& X_WP, const Vector3d& up,
                   double table, double tolerance) {
  Vector3d a = up.unitOrthogonal(), b = up.cross(a);
  std::vector<Eigen::Vector2d> support;
  for (const Vector3d& v : mesh.vertices) {
    const Vector3d w = X_WP * v;
    if (up.dot(w) <= table + tolerance) support.emplace_back(a.dot(w), b.dot(w));
  }
  const geometry::VolumeMoments moments = geometry::MeshVolumeMoments(mesh);
  if (!(moments.volume > 0)) return false;
  const Vector3d com = X_WP * Vector3d(moments.first / moments.volume);
  const Eigen::Vector2d c(a.dot(com), b.dot(com));
  // Andrew's monotone chain, then c strictly left of every counter-clockwise edge.
  std::sort(support.begin(), support.end(), [](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    return p.x() < q.x() || (p.x() == q.x() && p.y() < q.y());
  });
  if (support.size() < 3) return false;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& p,
                        const Eigen::Vector2d& q) {
    return (p - o).x() * (q - o).y() - (p - o).y() * (q - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * support.size());
  std::size_t h = 0;
  for (std::size_t i = 0; i < support.size(); ++i) {
    while (h >= 2 && cross(hull[h - 2], hull[h - 1], support[i]) <= 0) --h;
    hull[h++] = support[i];
  }
  for (std::size_t i = support.size() - 1, lower = h + 1; i-- > 0;) {
    while (h >= lower && cross(hull[h - 2], hull[h - 1], support[i]) <= 0) --h;
    hull[h++] = support[i];
  }
  hull.resize(h - 1);
  if (hull.size() < 3) return false;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    if (cross(hull[i], hull[(i + 1) % hull.size()], c) <= 0) return false;
  }
  return true;
}

// What holds the part, for messages.
const char* ToolName(const std::string& kind) {
  return kind == "grasp" ? "gripper" : kind == "suction" ? "suction cup" : "pusher";
}

// A number field of an object, required.
double NumberField(const json& object, const char* name, const std::string& context) {
  const json& value = Field(object, name, context);
  ASSEMBLE_INPUT_UNLESS(value.is_number() && std::isfinite(value.get<double>()),
                        "{}.{}: expected a number", context, name);
  return value.get<double>();
}

// The plan's resolved suction cup ("suction"), every field required.
contact::SuctionCup CupFromJson(const json& j, const std::string& context) {
  contact::SuctionCup c;
  c.cup_radius = NumberField(j, "cup_radius", context);
  c.cup_height = NumberField(j, "cup_height", context);
  c.compliance = NumberField(j, "compliance", context);
  c.stem_radius = NumberField(j, "stem_radius", context);
  c.stem_length = NumberField(j, "stem_length", context);
  c.flange_radius = NumberField(j, "flange_radius", context);
  c.flange_thickness = NumberField(j, "flange_thickness", context);
  c.standoff = NumberField(j, "standoff", context);
  c.vacuum_force = NumberField(j, "rated_force", context);
  c.mu = NumberField(j, "mu", context);
  c.safety_factor = NumberField(j, "safety_factor", context);
  ASSEMBLE_INPUT_UNLESS(c.cup_radius > 0 && c.cup_height > 0 && c.compliance > 0 &&
                            c.stem_radius > 0 && c.stem_length > 0 && c.flange_radius > 0 &&
                            c.flange_thickness > 0 && c.standoff > 0 && c.vacuum_force > 0 &&
                            c.mu >= 0 && c.safety_factor >= 1,
                        "{}: sizes and the rated force must be positive, mu >= 0 and the safety "
                        "factor >= 1",
                        context);
  return c;
}

// The load on a suction cup holding a part of `mass_kg` with its centre of mass at `com_P`, by
// the ring model (docs/formats.md, written here apart from the planner's): the larger of
// (S·N + 2 S·M_t / r) and (S·N + S·(T + M_n / r) / μ), over the rated force, with gravity times
// the load factor along `gravity_P`.
double CupLoad(const contact::SuctionCup& cup, const Isometry3d& X_PC, const Vector3d& com_P,
               double mass_kg, double metres_per_unit, double load_factor,
               const Vector3d& gravity_P) {
  const Vector3d n = -X_PC.linear().col(2);  // outward normal
  const Vector3d weight = mass_kg * 9.81 * load_factor * gravity_P;
  const Vector3d lever = (com_P - X_PC.translation()) * metres_per_unit;
  const Vector3d force = -weight, moment = -lever.cross(weight);
  const double normal = force.dot(n);
  const double pull = normal > 0 ? cup.safety_factor * normal : normal;
  const double shear = cup.safety_factor * (force - normal * n).norm();
  const double twist = cup.safety_factor * std::abs(moment.dot(n));
  const double tilt = cup.safety_factor * (moment - moment.dot(n) * n).norm();
  const double r = cup.cup_radius * metres_per_unit;
  const double lift = pull + 2 * tilt / r;
  const double slide =
      cup.mu > 0 ? pull + (shear + twist / r) / cup.mu : (shear + twist > 0 ? 1e300 : pull);
  return std::max(lift, slide) / cup.vacuum_force;
}

// What a suction hold was chosen for: the parts' density (kg/m³), the allowed acceleration
// (m/s²) and metres per length unit ("loads").
struct CupLoads {
  double density = 0, acceleration = 0, metres_per_unit = 1;
};

// The checks of a suction contact (`contact`, JSON at `context`) of `part` along `path`: its
// centre on the surface, the cup pose at it facing the surface, the seal (every seal test point
// within the compliance of the mesh, exact distances), the weight within the rated force at
// every pose, the cup clear of the part itself. Violations go to `report(pose, what)`. Returns
// the cup's solids in the part frame, for the checks along the path; empty when the cup is not
// in the plan.
geometry::TriangleMesh CheckSuctionHold(const json& contact, const std::string& context,
                                        const VerifyPart& part,
                                        const std::vector<contact::SuctionCup>& cups,
                                        const CupLoads& loads, const std::vector<Isometry3d>& path,
                                        const Vector3d& up, double surface_tolerance,
                                        const std::function<void(int, std::string)>& report) {
  const Vector3d point =
      io::internal::Vector3FromJson(Field(contact, "point", context), context + ".point");
  const Vector3d normal =
      io::internal::Vector3FromJson(Field(contact, "normal", context), context + ".normal");
  const double off = geometry::PointToSurfaceDistance(*part.collision, point);
  if (off > surface_tolerance) {
    report(-1, fmt::format("the suction cup's centre is {:.4g} from the part's surface "
                           "(tolerance {:.3g})",
                           off, surface_tolerance));
  }
  const std::size_t cup_index = contact.value("cup", std::size_t{0});
  if (cup_index >= cups.size() || !contact.contains("cup_pose")) {
    report(-1,
           "a suction hold without its cup among the plan's \"suction_cups\" and a "
           "\"cup_pose\": the cup cannot be checked");
    return {};
  }
  const contact::SuctionCup& cup = cups[cup_index];
  const Isometry3d X_PC = io::internal::PoseFromJson(contact["cup_pose"], context + ".cup_pose");
  if ((X_PC.translation() - point).norm() > surface_tolerance ||
      X_PC.linear().col(2).dot(-normal.normalized()) < 1 - 1e-9) {
    report(-1, "the cup pose is not at the point facing along the inward normal");
  }
  double worst = 0;
  for (const Eigen::Vector2d& q : contact::SealTestPoints(cup)) {
    worst = std::max(
        worst, geometry::PointToSurfaceDistance(*part.collision, X_PC * Vector3d(q.x(), q.y(), 0)));
  }
  if (worst > cup.compliance + surface_tolerance) {
    report(-1, fmt::format("the suction cup does not seal: the surface lies {:.4g} from the "
                           "lip's plane (compliance {:.4g})",
                           worst, cup.compliance));
  }
  const geometry::MassProperties mass =
      geometry::ComputeMassProperties(part.mesh, geometry::AnalyzeTopology(part.mesh));
  const double mass_kg = mass.volume * std::pow(loads.metres_per_unit, 3) * loads.density;
  double load = 0;
  int worst_pose = 0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const double l = CupLoad(cup, X_PC, mass.center_of_mass, mass_kg, loads.metres_per_unit,
                             1 + loads.acceleration / 9.81, path[i].linear().transpose() * -up);
    if (l > load) {
      load = l;
      worst_pose = static_cast<int>(i);
    }
  }
  if (load > 1 + 1e-6) {
    report(worst_pose, fmt::format("the suction cup cannot hold the part here: {:.3g} of its "
                                   "rated force ({:.4g} N, safety factor {:.3g}) for {:.4g} kg",
                                   load, cup.vacuum_force, cup.safety_factor, mass_kg));
  }
  geometry::TriangleMesh mesh = contact::SuctionMesh(X_PC, cup);
  geometry::CollisionRequest request;
  request.compute_contacts = false;
  if (geometry::Collide(geometry::CollisionMesh(mesh), Isometry3d::Identity(), *part.collision,
                        Isometry3d::Identity(), request)
          .collides) {
    report(-1, "the suction cup overlaps the part it holds");
  }
  return mesh;
}

// A step's regrasp (`regrasp`, JSON at `where`): reads its turn and the turn's contact into
// `turn` and `turn_contact`, and checks that the turn runs from the resting pose to the
// placement and that the placement stands on the table (its lowest point on the plane, the
// centre of mass over the support). Returns the placement: where the step's own path must begin.
Isometry3d CheckRegrasp(const json& regrasp, const std::string& where, const VerifyPart& part,
                        const Vector3d& up, double table, double tolerance,
                        const std::function<bool(const Isometry3d&, const Isometry3d&)>& same,
                        const std::function<void(int, std::string)>& report,
                        std::vector<Isometry3d>* turn, json* turn_contact) {
  const Isometry3d X_place =
      io::internal::PoseFromJson(Field(regrasp, "placement", where), where + ".placement");
  const json& turn_json = Field(regrasp, "path", where);
  ASSEMBLE_INPUT_UNLESS(turn_json.is_array() && !turn_json.empty(),
                        "{}.path must be a non-empty array", where);
  for (std::size_t i = 0; i < turn_json.size(); ++i) {
    turn->push_back(io::internal::PoseFromJson(turn_json[i], fmt::format("{}.path[{}]", where, i)));
  }
  *turn_contact = regrasp.value("contact", json::object());
  if (part.X_WP_rest && !same(turn->front(), *part.X_WP_rest)) {
    report(0, "the regrasp does not start at the part's resting pose");
  }
  if (!same(turn->back(), X_place)) report(-1, "the regrasp does not end at its placement");
  const double lowest = LowestAlong(part.mesh, X_place, up);
  if (std::abs(lowest - table) > tolerance) {
    report(-1, fmt::format("the regrasp placement is {:.4g} off the table", lowest - table));
  }
  if (!StandsOnTable(part.mesh, X_place, up, table, tolerance)) {
    report(-1,
           "the regrasp placement does not stand: its centre of mass is not over the face it "
           "rests on");
  }
  return X_place;
}

// A grasp's press (contact.press): the path from press.from on is one straight translation, the
// force points along it and into the part's friction cone (the push checks, run on that piece
// by the caller), and the part is captured where the gripper lets go: moved 0.3 of its
// radius across the press direction, in any of eight directions 45° apart, it penetrates the
// static parts by at least a tenth of that more than where it is (this checker's depths come
// from MeshPenetrationDepth, not the planner's signed distance fields, and a looser threshold
// than the planner's quarter). Returns the release index and, in *press_contact, the piece's
// contact as a push; nullopt when the press cannot be checked (reported).
std::optional<std::size_t> CheckPress(const json& press, const std::string& where,
                                      const std::vector<Isometry3d>& path, const VerifyPart& part,
                                      const std::vector<VerifyPart>& parts,
                                      const std::set<std::size_t>& statics, double mu,
                                      double pose_tolerance, double surface_tolerance,
                                      const std::function<void(int, std::string)>& report,
                                      json* press_contact) {
  const json& from_json = Field(press, "from", where);
  ASSEMBLE_INPUT_UNLESS(from_json.is_number_unsigned(), "{}.from: expected a path index", where);
  const std::size_t from = from_json.get<std::size_t>();
  if (from + 1 >= path.size()) {
    report(-1, fmt::format("the press starts at pose {}, not before the path's last pose ({})",
                           from, path.size() - 1));
    return std::nullopt;
  }
  const Vector3d force =
      io::internal::Vector3FromJson(Field(press, "force", where), where + ".force");
  *press_contact = {{"kind", "push"},
                    {"mu", mu},
                    {"point", Field(press, "point", where)},
                    {"normal", Field(press, "normal", where)},
                    {"force", press["force"]}};
  // One straight translation, no turn.
  const Isometry3d& X_R = path[from];
  const Vector3d travel = path.back().translation() - X_R.translation();
  if (!(travel.norm() > pose_tolerance)) {
    report(static_cast<int>(from), "the press does not move the part");
    return std::nullopt;
  }
  const Vector3d d_W = travel.normalized();
  for (std::size_t i = from + 1; i < path.size(); ++i) {
    const Vector3d t = path[i].translation() - X_R.translation();
    if (Angle(path[i], X_R) > 1e-6 || (t - t.dot(d_W) * d_W).norm() > pose_tolerance) {
      report(static_cast<int>(i), "the press is not one straight translation");
      return std::nullopt;
    }
  }
  const Vector3d d_P = X_R.linear().transpose() * d_W;
  if (!(force.norm() > 0) || force.normalized().dot(d_P) < std::cos(1e-3)) {
    report(static_cast<int>(from), "the press force does not point along the press");
  }
  // Captured at the release pose.
  const double probe = 0.3 * part.radius;
  const auto depth = [&](const Isometry3d& X) {
    double deepest = 0;
    for (std::size_t q : statics) {
      deepest = std::max(deepest, geometry::MeshPenetrationDepth(part.body, X, parts[q].body,
                                                                 parts[q].X_WP, surface_tolerance));
    }
    return deepest;
  };
  const double base = depth(X_R);
  const Vector3d e1 = d_W.unitOrthogonal(), e2 = d_W.cross(e1);
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4;
    Isometry3d Y = X_R;
    Y.translation() += probe * (std::cos(a) * e1 + std::sin(a) * e2);
    const double moved = depth(Y);
    if (moved < base + 0.1 * probe) {
      report(static_cast<int>(from),
             fmt::format("the part is not captured where the gripper lets go: moved {:.3g} "
                         "sideways it penetrates the static parts by {:.3g} (at the release pose "
                         "{:.3g})",
                         probe, moved, base));
      break;
    }
  }
  return from;
}

// A step's contact (or a regrasp's) checked on its own: its points on the part's surface, its
// forces in their friction cones, a cup's seal and load along `motion_path` (CheckSuctionHold).
// Returns the tool's mesh in the part frame (the gripper, the cup or the pusher), empty when
// there is none to check along the path.
geometry::TriangleMesh CheckContact(
    const json& contact, const std::string& where, const VerifyPart& part,
    const std::optional<contact::Gripper>& gripper, const std::vector<contact::SuctionCup>& cups,
    const CupLoads& loads, const std::vector<Isometry3d>& motion_path, const Vector3d& up,
    double surface_tolerance, const std::function<void(int, std::string)>& report) {
  const std::string kind = contact.value("kind", "none");
  const double mu = contact.value("mu", 0.2);
  geometry::TriangleMesh tool_mesh;
  auto on_surface = [&](const Vector3d& point, const char* what) {
    const double d = geometry::PointToSurfaceDistance(*part.collision, point);
    if (d > surface_tolerance) {
      report(-1, fmt::format("{} is {:.4g} from the part's surface (tolerance {:.3g})", what, d,
                             surface_tolerance));
    }
  };
  if (kind == "grasp") {
    const json& points = Field(contact, "points", where);
    const json& normals = Field(contact, "normals", where);
    ASSEMBLE_INPUT_UNLESS(
        points.is_array() && points.size() == 2 && normals.is_array() && normals.size() == 2,
        "{}: a grasp needs two points and two normals", where);
    contact::GraspPair pair;
    for (int c = 0; c < 2; ++c) {
      pair.points[c] = io::internal::Vector3FromJson(points[c], where + ".points");
      pair.normals[c] = io::internal::Vector3FromJson(normals[c], where + ".normals").normalized();
      on_surface(pair.points[c], c == 0 ? "grasp point 0" : "grasp point 1");
    }
    pair.width = (pair.points[1] - pair.points[0]).norm();
    if (!InCone(pair.points[1] - pair.points[0], pair.normals[0], mu) ||
        !InCone(pair.points[0] - pair.points[1], pair.normals[1], mu)) {
      report(-1, fmt::format("the grasp's closing line leaves a friction cone (μ = {:g})", mu));
    }
    if (gripper && contact.contains("gripper_pose")) {
      const Isometry3d X_PG =
          io::internal::PoseFromJson(contact["gripper_pose"], where + ".gripper_pose");
      tool_mesh = contact::GripperMesh(pair, X_PG, *gripper);
    } else {
      report(-1,
             "a grasp without the plan's \"gripper\" and a \"gripper_pose\": the "
             "fingers cannot be checked");
    }
  } else if (kind == "push") {
    const Vector3d point =
        io::internal::Vector3FromJson(Field(contact, "point", where), where + ".point");
    const Vector3d normal =
        io::internal::Vector3FromJson(Field(contact, "normal", where), where + ".normal");
    const Vector3d force =
        io::internal::Vector3FromJson(Field(contact, "force", where), where + ".force");
    on_surface(point, "the push point");
    if (!(force.norm() > 0) || !InCone(force, normal, mu)) {
      report(-1, fmt::format("the push force is not inside the friction cone (μ = {:g}) "
                             "pushing inward",
                             mu));
    }
    if (gripper) {
      tool_mesh = contact::PusherShape(*gripper).Transformed(
          contact::PusherPose(point, normal.normalized(), *gripper));
    }
  } else if (kind == "suction") {
    tool_mesh = CheckSuctionHold(contact, where, part, cups, loads, motion_path, up,
                                 surface_tolerance, report);
  } else if (kind != "none") {
    report(-1, fmt::format("unknown contact kind \"{}\"", kind));
  }
  return tool_mesh;
}

}  // namespace

VerifyReport VerifyPlan(const std::filesystem::path& plan_json, const VerifyOptions& options) {
  ASSEMBLE_THROW_UNLESS(
      options.interpolation_step_relative > 0 && options.penetration_tolerance_relative >= 0,
      "VerifyPlan: the interpolation step must be positive and the tolerance "
      "non-negative");
  const std::string file = plan_json.string();
  std::ifstream in(plan_json);
  ASSEMBLE_INPUT_UNLESS(in.good(), "{}: cannot read the plan", file);
  std::stringstream text;
  text << in.rdbuf();
  json plan;
  try {
    plan = json::parse(text.str());
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not valid JSON ({})", file, e.what()));
  }
  ASSEMBLE_INPUT_UNLESS(plan.is_object() && plan.value("format", "") == "assemble-plan/1",
                        "{}: not an assemble-plan/1 file (\"format\" is missing or different)",
                        file);
  VerifyReport report;
  report.units = plan.value("units", "unknown");
  auto violation = [&report](int step, int pose, std::string what) {
    report.violations.push_back({step, pose, std::move(what)});
  };

  // ---- the assembly ----
  const json& assembly = Field(plan, "assembly", file);
  const Vector3d up =
      assembly.contains("up")
          ? io::internal::Vector3FromJson(assembly["up"], file + ": assembly.up").normalized()
          : Vector3d::UnitZ();
  const json& parts_json = Field(assembly, "parts", file + ": assembly");
  ASSEMBLE_INPUT_UNLESS(parts_json.is_array() && !parts_json.empty(),
                        "{}: assembly.parts must be a non-empty array", file);
  std::vector<VerifyPart> parts(parts_json.size());
  std::map<std::string, std::size_t> index;
  Eigen::AlignedBox3d bounds;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string context = fmt::format("{}: assembly.parts[{}]", file, i);
    VerifyPart& p = parts[i];
    p.id = String(Field(parts_json[i], "id", context), context + ".id");
    ASSEMBLE_INPUT_UNLESS(index.emplace(p.id, i).second, "{}: duplicate part id \"{}\"", context,
                          p.id);
    const std::filesystem::path mesh_path =
        plan_json.parent_path() / String(Field(parts_json[i], "mesh", context), context + ".mesh");
    p.mesh = io::ReadMesh(mesh_path);
    p.collision = std::make_unique<geometry::CollisionMesh>(p.mesh);
    p.body = geometry::MakePenetrationBody(*p.collision, options.probes_per_part, i + 1);
    p.X_WP = io::internal::PoseFromJson(Field(parts_json[i], "assembled_pose", context),
                                        context + ".assembled_pose");
    if (parts_json[i].contains("resting_pose")) {
      p.X_WP_rest =
          io::internal::PoseFromJson(parts_json[i]["resting_pose"], context + ".resting_pose");
    }
    p.center = p.mesh.Bounds().center();
    for (const Vector3d& v : p.mesh.vertices) p.radius = std::max(p.radius, (v - p.center).norm());
    for (const Vector3d& v : p.mesh.vertices) bounds.extend(p.X_WP * v);
  }
  const double diagonal = bounds.diagonal().norm();
  report.tolerance = options.penetration_tolerance_relative * diagonal;
  const double tolerance = report.tolerance;
  double table = std::numeric_limits<double>::infinity();
  for (const VerifyPart& p : parts) table = std::min(table, LowestAlong(p.mesh, p.X_WP, up));

  // Overlap the blueprint itself has between two parts (allowed on top of the tolerance).
  std::map<std::pair<std::size_t, std::size_t>, double> blueprint_overlap;
  auto overlap = [&](std::size_t a, std::size_t b) {
    const auto key = std::minmax(a, b);
    auto it = blueprint_overlap.find(key);
    if (it == blueprint_overlap.end()) {
      // Overlaps within the tolerance do not matter (the tolerance covers them), and skipping
      // them saves a winding number per touching probe.
      const double depth = geometry::MeshPenetrationDepth(parts[a].body, parts[a].X_WP,
                                                          parts[b].body, parts[b].X_WP, tolerance);
      it = blueprint_overlap.emplace(key, depth).first;
    }
    return it->second;
  };

  // ---- the gripper (for finger checks) ----
  std::optional<contact::Gripper> gripper;
  if (plan.contains("gripper")) {
    gripper = contact::ResolveGripper(
        contact::ParseGripperJson(plan["gripper"].dump(), file + ": gripper"), diagonal);
  }

  // ---- the suction cup and the loads it was chosen for ----
  std::vector<contact::SuctionCup> cups;
  CupLoads loads;
  if (plan.contains("suction_cups")) {
    const json& list = plan["suction_cups"];
    ASSEMBLE_INPUT_UNLESS(list.is_array(), "{}: suction_cups must be an array", file);
    for (std::size_t c = 0; c < list.size(); ++c) {
      cups.push_back(CupFromJson(list[c], fmt::format("{}: suction_cups[{}]", file, c)));
    }
    const json& loads_json = Field(plan, "loads", file);
    loads.density = NumberField(loads_json, "density", file + ": loads");
    loads.acceleration = NumberField(loads_json, "acceleration", file + ": loads");
    loads.metres_per_unit = NumberField(loads_json, "metres_per_unit", file + ": loads");
    ASSEMBLE_INPUT_UNLESS(loads.density > 0 && loads.acceleration >= 0 && loads.metres_per_unit > 0,
                          "{}: loads: density and metres_per_unit must be > 0, acceleration >= 0",
                          file);
  }

  // ---- sequence ----
  const json& sequence_json = Field(plan, "sequence", file);
  ASSEMBLE_INPUT_UNLESS(sequence_json.is_array(), "{}: \"sequence\" must be an array", file);
  std::vector<std::size_t> sequence;
  std::set<std::size_t> seen;
  for (std::size_t k = 0; k < sequence_json.size(); ++k) {
    const std::string id = String(sequence_json[k], fmt::format("{}: sequence[{}]", file, k));
    const auto it = index.find(id);
    if (it == index.end()) {
      violation(-1, -1, fmt::format("sequence[{}] names \"{}\", which is not a part", k, id));
      continue;
    }
    if (!seen.insert(it->second).second) {
      violation(-1, -1, fmt::format("sequence[{}]: part \"{}\" appears twice", k, id));
    }
    sequence.push_back(it->second);
  }
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!seen.count(i))
      violation(-1, -1, fmt::format("part \"{}\" is not in the sequence", parts[i].id));
  }

  // ---- steps ----
  const json& steps = Field(plan, "steps", file);
  ASSEMBLE_INPUT_UNLESS(steps.is_array(), "{}: \"steps\" must be an array", file);
  report.steps = steps.size();
  if (steps.size() != sequence.size()) {
    violation(-1, -1,
              fmt::format("{} steps for a sequence of {} parts", steps.size(), sequence.size()));
  }
  const double pose_tolerance = options.pose_tolerance_relative * diagonal;
  const double interpolation_step = options.interpolation_step_relative * diagonal;
  const double surface_tolerance = options.surface_tolerance_relative * diagonal;
  // Progress on a terminal, by path segment (a threaded part's plan takes tens of seconds).
  std::size_t segments = 0, segments_done = 0;
  for (const json& step : steps) {
    if (step.is_object() && step.contains("path") && step["path"].is_array()) {
      segments += step["path"].size();
    }
  }
  ProgressBar progress("verify", segments);
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const int s = static_cast<int>(k);
    const std::string context = fmt::format("{}: steps[{}]", file, k);
    const auto report_step = [&](int pose, std::string what) {
      violation(s, pose, std::move(what));
    };
    const json& step = steps[k];
    const std::string id = String(Field(step, "part", context), context + ".part");
    const auto found = index.find(id);
    if (found == index.end()) {
      violation(s, -1, fmt::format("names \"{}\", which is not a part", id));
      continue;
    }
    const std::size_t p = found->second;
    const VerifyPart& part = parts[p];
    if (k < sequence.size() && sequence[k] != p) {
      violation(
          s, -1,
          fmt::format("moves \"{}\" but the sequence says \"{}\"", id, parts[sequence[k]].id));
    }
    // Statics: exactly the parts assembled before this step.
    std::set<std::size_t> statics;
    for (const json& q : Field(step, "static", context)) {
      const std::string qid = String(q, context + ".static");
      const auto it = index.find(qid);
      if (it == index.end()) {
        violation(s, -1, fmt::format("static part \"{}\" is not a part", qid));
      } else {
        statics.insert(it->second);
      }
    }
    std::set<std::size_t> before(
        sequence.begin(), sequence.begin() + static_cast<long>(std::min(k, sequence.size())));
    if (statics != before) {
      violation(s, -1, "its static parts are not exactly the parts assembled before it");
    }
    // Path endpoints.
    std::vector<Isometry3d> path;
    const json& path_json = Field(step, "path", context);
    ASSEMBLE_INPUT_UNLESS(path_json.is_array(), "{}.path must be an array", context);
    for (std::size_t i = 0; i < path_json.size(); ++i) {
      path.push_back(
          io::internal::PoseFromJson(path_json[i], fmt::format("{}.path[{}]", context, i)));
    }
    if (path.empty()) {
      violation(s, -1, "the path is empty");
      continue;
    }
    auto same = [&](const Isometry3d& a, const Isometry3d& b) {
      return (a.translation() - b.translation()).norm() <= pose_tolerance &&
             Angle(a, b) <= options.pose_tolerance_angle;
    };
    // A regrasp: the turn from the resting pose to a placement on the table, where the step's
    // own path must begin (the part does not move between its release and the new pick).
    std::optional<Isometry3d> start = part.X_WP_rest;
    std::vector<Isometry3d> turn;
    json turn_contact;
    if (step.contains("regrasp")) {
      start = CheckRegrasp(step["regrasp"], context + ".regrasp", part, up, table, tolerance, same,
                           report_step, &turn, &turn_contact);
    }
    if (!start) {
      violation(s, 0, fmt::format("part \"{}\" has no resting pose", id));
    } else if (!same(path.front(), *start)) {
      violation(s, 0,
                step.contains("regrasp")
                    ? "the path does not start where the regrasp put the part down"
                    : "the path does not start at the part's resting pose");
    }
    if (!same(path.back(), part.X_WP)) {
      violation(s, static_cast<int>(path.size()) - 1,
                "the path does not end at the part's assembled pose");
    }

    // The contact and the path, interpolated: the part and its tool against the statics and
    // the table (the step's own motion, and a regrasp's turn before it).
    // `offset`: the index in the step's path of motion_path's first pose (for messages).
    const auto check_path = [&](const std::vector<Isometry3d>& motion_path, const json& contact,
                                std::size_t offset) {
      // Contact.
      const std::string kind = contact.value("kind", "none");
      const geometry::TriangleMesh tool_mesh =
          CheckContact(contact, context + ".contact", part, gripper, cups, loads, motion_path, up,
                       surface_tolerance, report_step);
      std::unique_ptr<geometry::CollisionMesh> tool;  // the gripper, cup or pusher, part frame
      if (!tool_mesh.empty()) tool = std::make_unique<geometry::CollisionMesh>(tool_mesh);

      // The path, interpolated: the part (and the tool) against the statics and the table.
      bool reported_penetration = false, reported_table = false, reported_tool = false;
      // One tracker per static part: the same depths as MeshPenetrationDepth pose by pose, with
      // each probe measured again only once it has moved far enough to matter.
      std::map<std::size_t, geometry::PenetrationTracker> trackers;
      for (std::size_t q : statics) {
        trackers.emplace(
            std::piecewise_construct, std::forward_as_tuple(q),
            std::forward_as_tuple(part.body, parts[q].body, tolerance + overlap(p, q)));
      }
      for (std::size_t i = 0; i + 1 < motion_path.size() || i == 0; ++i) {
        const Isometry3d& a = motion_path[i];
        const Isometry3d& b = motion_path[std::min(i + 1, motion_path.size() - 1)];
        const double travel =
            (b * part.center - a * part.center).norm() + Angle(a, b) * part.radius;
        const int pieces = std::max(1, static_cast<int>(std::ceil(travel / interpolation_step)));
        for (int j = (i == 0 ? 0 : 1); j <= pieces; ++j) {
          const Isometry3d X = Lerp(a, b, static_cast<double>(j) / pieces);
          ++report.poses_checked;
          const int pose =
              static_cast<int>(offset + (j == pieces && i + 1 < motion_path.size() ? i + 1 : i));
          if (!reported_table && LowestAlong(part.mesh, X, up) < table - tolerance) {
            violation(s, pose,
                      fmt::format("the part goes {:.4g} below the table",
                                  table - LowestAlong(part.mesh, X, up)));
            reported_table = true;
          }
          for (std::size_t q : statics) {
            if (!reported_penetration) {
              const double allowed = tolerance + overlap(p, q);
              const double depth = trackers.at(q).Depth(X, parts[q].X_WP, allowed);
              if (depth > allowed) {
                violation(s, pose,
                          fmt::format("the part penetrates \"{}\" by {:.4g} or more "
                                      "(allowed {:.3g})",
                                      parts[q].id, depth, allowed));
                reported_penetration = true;
              }
            }
            if (tool && !reported_tool) {
              geometry::CollisionRequest request;
              request.compute_contacts = false;
              if (geometry::Collide(*tool, X, *parts[q].collision, parts[q].X_WP, request)
                      .collides) {
                violation(s, pose, fmt::format("the {} hits \"{}\"", ToolName(kind), parts[q].id));
                reported_tool = true;
              }
            }
          }
          if (tool && !reported_tool && LowestAlong(tool_mesh, X, up) < table - tolerance) {
            violation(s, pose, fmt::format("the {} goes below the table", ToolName(kind)));
            reported_tool = true;
          }
        }
        ++segments_done;
        if (segments_done % 64 == 0) {
          progress.Update(segments_done, fmt::format("step {} of {}", k + 1, steps.size()));
        }
        if (motion_path.size() == 1) break;
      }
    };
    if (!turn.empty()) {
      const std::size_t before_turn = report.violations.size();
      check_path(turn, turn_contact, 0);
      for (std::size_t v = before_turn; v < report.violations.size(); ++v) {
        report.violations[v].what = "during the regrasp: " + report.violations[v].what;
        report.violations[v].pose = -1;
      }
    }
    // A grasp that hands over to a press: the grasp up to the release pose, the pusher from there.
    const json contact = step.value("contact", json::object());
    if (contact.value("kind", "") == "grasp" && contact.contains("press")) {
      json press_contact;
      const std::optional<std::size_t> from = CheckPress(
          contact["press"], context + ".contact.press", path, part, parts, statics,
          contact.value("mu", 0.2), pose_tolerance, surface_tolerance, report_step, &press_contact);
      json grasp = contact;
      grasp.erase("press");
      if (from) {
        check_path(
            std::vector<Isometry3d>(path.begin(), path.begin() + static_cast<long>(*from) + 1),
            grasp, 0);
        check_path(std::vector<Isometry3d>(path.begin() + static_cast<long>(*from), path.end()),
                   press_contact, *from);
      } else {
        check_path(path, grasp, 0);  // a press that cannot be checked hides no other violation
      }
    } else {
      check_path(path, contact, 0);
    }
  }
  return report;
}

}  // namespace assemble::plan
