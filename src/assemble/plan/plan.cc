#include "assemble/plan/plan.h"

#include <fmt/format.h>

#include <cctype>
#include <nlohmann/json.hpp>
#include <sstream>

#include "assemble/common/error.h"
#include "assemble/io/atomic_file.h"
#include "assemble/io/json_util.h"

namespace assemble::plan {

using nlohmann::json;
namespace internal = io::internal;

const char* ToString(PlanContact::Kind kind) {
  switch (kind) {
    case PlanContact::Kind::kNone: return "none";
    case PlanContact::Kind::kGrasp: return "grasp";
    case PlanContact::Kind::kSuction:
      return "suction";
    case PlanContact::Kind::kPush: return "push";
  }
  return "none";
}

double PathLength(const geometry::Part& part, const std::vector<Eigen::Isometry3d>& path) {
  const Eigen::Vector3d c = part.mesh.Bounds().center();
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i) length += (path[i] * c - path[i - 1] * c).norm();
  return length;
}

namespace {

const char* UnitsName(geometry::Units units) {
  switch (units) {
    case geometry::Units::kMeter: return "m";
    case geometry::Units::kCentimeter: return "cm";
    case geometry::Units::kMillimeter: return "mm";
    case geometry::Units::kUnknown: return "unknown";
  }
  return "unknown";
}

// meshes/<index>_<id with unsafe characters replaced>.obj
std::string MeshName(std::size_t index, const std::string& id) {
  std::string safe;
  for (char c : id) {
    safe += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  }
  return fmt::format("meshes/{}_{}.obj", index, safe.substr(0, 64));
}

std::string ObjText(const geometry::TriangleMesh& mesh) {
  std::string out = "# part mesh in its part frame, written by assemble plan\n";
  out.reserve(64 * (mesh.num_vertices() + mesh.num_faces()));
  for (const Eigen::Vector3d& v : mesh.vertices) {
    out += fmt::format("v {:.17g} {:.17g} {:.17g}\n", v.x(), v.y(), v.z());
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    out += fmt::format("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
  }
  return out;
}

json ContactJson(const PlanContact& c) {
  json j = {{"kind", ToString(c.kind)}, {"mu", c.mu}};
  if (!c.status.empty()) j["status"] = c.status;
  if (c.kind == PlanContact::Kind::kGrasp && c.points_P.size() == 2 && c.normals_P.size() == 2) {
    j["points"] = {internal::ToJson(c.points_P[0]), internal::ToJson(c.points_P[1])};
    j["normals"] = {internal::ToJson(c.normals_P[0]), internal::ToJson(c.normals_P[1])};
    j["quality"] = c.quality;
    j["gripper_pose"] = internal::PoseToJson(c.X_PG);
    if (c.press) {
      j["press"] = {{"from", c.press->from},
                    {"length", c.press->length},
                    {"point", internal::ToJson(c.press->point_P)},
                    {"normal", internal::ToJson(c.press->normal_P)},
                    {"force", internal::ToJson(c.press->force_P)}};
    }
  } else if (c.kind == PlanContact::Kind::kSuction && !c.points_P.empty() && !c.normals_P.empty()) {
    j["point"] = internal::ToJson(c.points_P[0]);
    j["normal"] = internal::ToJson(c.normals_P[0]);
    j["quality"] = c.quality;
    j["utilisation"] = c.utilisation;
    j["cup"] = c.cup;
    j["cup_pose"] = internal::PoseToJson(c.X_PC);
  } else if (c.kind == PlanContact::Kind::kPush && !c.points_P.empty() && !c.normals_P.empty()) {
    j["point"] = internal::ToJson(c.points_P[0]);
    j["normal"] = internal::ToJson(c.normals_P[0]);
    j["force"] = internal::ToJson(c.force_P);
    j["residual"] = c.residual;
  }
  return j;
}

json GripperJson(const contact::Gripper& g) {
  return {{"max_opening", g.max_opening},
          {"min_opening", g.min_opening},
          {"pad_width", g.pad_width},
          {"pad_height", g.pad_height},
          {"finger_thickness", g.finger_thickness},
          {"finger_length", g.finger_length},
          {"palm_thickness", g.palm_thickness},
          {"standoff", g.standoff},
          {"contact_patch_radius", g.contact_patch_radius},
          {"pusher_radius", g.pusher_radius},
          {"pusher_length", g.pusher_length},
          {"approach_directions", g.approach_directions},
          {"prefer_from_above", g.prefer_from_above},
          {"mu", g.mu},
          {"cone_edges", g.cone_edges}};
}

json SuctionJson(const contact::SuctionCup& c) {
  return {{"cup_radius", c.cup_radius},
          {"cup_height", c.cup_height},
          {"compliance", c.compliance},
          {"stem_radius", c.stem_radius},
          {"stem_length", c.stem_length},
          {"flange_radius", c.flange_radius},
          {"flange_thickness", c.flange_thickness},
          {"standoff", c.standoff},
          {"rated_force", c.vacuum_force},
          {"mu", c.mu},
          {"safety_factor", c.safety_factor}};
}

}  // namespace

std::string PlanToJson(const Plan& plan) {
  ASSEMBLE_DEMAND(plan.assembly != nullptr);
  const geometry::Assembly& assembly = *plan.assembly;
  json parts = json::array();
  for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
    const geometry::Part& part = assembly.part(i);
    json p = {{"id", part.id},
              {"mesh", MeshName(i, part.id)},
              {"assembled_pose", internal::PoseToJson(part.X_WP)}};
    if (i < plan.X_WP_rest.size()) p["resting_pose"] = internal::PoseToJson(plan.X_WP_rest[i]);
    if (i < plan.resting_status.size()) p["resting_status"] = plan.resting_status[i];
    if (i < plan.resting_note.size() && !plan.resting_note[i].empty()) {
      p["resting_note"] = plan.resting_note[i];
    }
    parts.push_back(std::move(p));
  }
  json j;
  j["format"] = "assemble-plan/1";
  j["units"] = UnitsName(assembly.units());
  j["assembly"] = {{"name", assembly.name()},
                   {"up", internal::ToJson(assembly.up())},
                   {"table_height", plan.table_height},
                   {"parts", parts}};
  j["sequence"] = json::array();
  for (std::size_t p : plan.sequence) j["sequence"].push_back(assembly.part(p).id);
  j["steps"] = json::array();
  for (const PlanStep& step : plan.steps) {
    json s;
    s["part"] = assembly.part(step.part).id;
    s["static"] = json::array();
    for (std::size_t q : step.statics) s["static"].push_back(assembly.part(q).id);
    s["path"] = json::array();
    for (const Eigen::Isometry3d& X : step.path) s["path"].push_back(internal::PoseToJson(X));
    s["insertion_start"] = step.insertion_start;
    s["path_length"] = step.path_length;
    s["motion_status"] = step.motion_status;
    s["contact"] = ContactJson(step.contact);
    if (step.regrasp) {
      json path = json::array();
      for (const Eigen::Isometry3d& X : step.regrasp->path) path.push_back(internal::PoseToJson(X));
      s["regrasp"] = {{"placement", internal::PoseToJson(step.regrasp->X_WP_place)},
                      {"path", path},
                      {"contact", ContactJson(step.regrasp->contact)}};
    }
    j["steps"].push_back(std::move(s));
  }
  if (plan.gripper) j["gripper"] = GripperJson(*plan.gripper);
  if (!plan.suction.empty()) {
    j["suction_cups"] = json::array();
    for (const contact::SuctionCup& cup : plan.suction)
      j["suction_cups"].push_back(SuctionJson(cup));
    j["loads"] = {{"density", plan.density},
                  {"acceleration", plan.acceleration},
                  {"metres_per_unit", plan.metres_per_unit}};
  }
  j["tools"] = json::array();
  if (plan.has_gripper) j["tools"].push_back("gripper");
  if (!plan.suction.empty()) j["tools"].push_back("suction");
  j["stats"] = {{"seed", plan.seed},
                {"time_ms",
                 {{"sequence", plan.times.sequence_ms},
                  {"motion", plan.times.motion_ms},
                  {"contact", plan.times.contact_ms},
                  {"total", plan.times.total_ms}}}};
  if (!plan.sequencer.empty()) j["stats"]["sequencer"] = plan.sequencer;
  return j.dump(1) + "\n";
}

std::filesystem::path WritePlan(const Plan& plan, const std::filesystem::path& outdir) {
  ASSEMBLE_DEMAND(plan.assembly != nullptr);
  for (std::size_t i = 0; i < plan.assembly->num_parts(); ++i) {
    const geometry::Part& part = plan.assembly->part(i);
    io::WriteFileAtomically(outdir / MeshName(i, part.id), ObjText(part.mesh));
  }
  const std::filesystem::path path = outdir / "plan.json";
  io::WriteFileAtomically(path, PlanToJson(plan));
  return path;
}

}  // namespace assemble::plan
