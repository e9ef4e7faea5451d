#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "assemble/contact/gripper.h"
#include "assemble/contact/suction.h"
#include "assemble/geometry/assembly.h"

/// The multi-level plan (`assemble-plan/1`, ../shared/ARCHITECTURE.md and docs/formats.md): the
/// assembly order, for each step the part's motion from its resting pose to its assembled pose
/// and where the robot touches it.
namespace assemble::plan {

/// Where the robot touches the moving part. Points, normals and the force are in the part frame.
/// The end of a grasped insertion pressed home: the gripper lets go at path[from] (the release
/// pose, where the part is already captured by its bore, pocket or shaft) and its pusher presses
/// the part along the straight rest of the path to the assembled pose.
struct PlanPress {
  std::size_t from = 0;  ///< index of the release pose in the step's path
  /// Before the release pose is put into the path (RunPipeline does): the path segment it lies
  /// on, path[segment] → path[segment + 1], and the pose.
  std::size_t segment = 0;
  Eigen::Isometry3d X_WP_release = Eigen::Isometry3d::Identity();
  double length = 0;                                   ///< the distance pressed
  Eigen::Vector3d point_P = Eigen::Vector3d::Zero();   ///< where the pusher presses (part frame)
  Eigen::Vector3d normal_P = Eigen::Vector3d::Zero();  ///< outward surface normal there
  Eigen::Vector3d force_P = Eigen::Vector3d::Zero();   ///< along the insertion, into the part
};

struct PlanContact {
  enum class Kind { kNone, kGrasp, kSuction, kPush };
  Kind kind = Kind::kNone;
  std::vector<Eigen::Vector3d> points_P;   ///< grasp: 2 points; suction, push: 1
  std::vector<Eigen::Vector3d> normals_P;  ///< outward surface normals at the points
  Eigen::Vector3d force_P = Eigen::Vector3d::Zero();  ///< push only: force applied at the point
  double quality = 0;      ///< grasp: Ferrari–Canny ε; suction: 1 − utilisation; push: 0
  double utilisation = 0;  ///< suction only: the cup's largest utilisation along the path (≤ 1)
  std::size_t cup = 0;     ///< suction only: which of the plan's suction cups
  /// Suction only: the cup frame C in the part frame (origin at the point, z into the part).
  Eigen::Isometry3d X_PC = Eigen::Isometry3d::Identity();
  double residual = 0;  ///< push only: relative wrench residual
  double mu = 0.2;      ///< friction coefficient the contact was chosen for
  /// Grasp only: the gripper frame G in the part frame (fingers close along G's y axis, approach
  /// along its z axis), for finger checks.
  Eigen::Isometry3d X_PG = Eigen::Isometry3d::Identity();
  /// Grasp only: the grasp hands over to a press before the assembled pose.
  std::optional<PlanPress> press;
  std::string status;   ///< why there is no contact, or how it was chosen
};
const char* ToString(PlanContact::Kind kind);  ///< "none", "grasp", "suction", "push"

/// A regrasp before a step's motion: the part is carried from its resting pose along `path` to
/// `X_WP_place`, a stable placement on the table at its resting spot, with `contact`, released,
/// and picked up again there with the step's own contact (the step's path starts at X_WP_place).
struct PlanRegrasp {
  Eigen::Isometry3d X_WP_place = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> path;  ///< X_WP from the resting pose to X_WP_place
  PlanContact contact;
};

struct PlanStep {
  std::size_t part = 0;                 ///< index into the assembly
  std::vector<std::size_t> statics;     ///< parts assembled before this step
  std::vector<Eigen::Isometry3d> path;  ///< X_WP from the resting pose to the assembled pose
  std::size_t insertion_start = 0;      ///< index in path where the reversed removal path starts
  PlanContact contact;
  std::string motion_status = "ok";     ///< "ok" or why the motion could not be planned
  double path_length = 0;               ///< centroid travel (length units)
  /// When set, the part is regrasped first and `path` starts at regrasp->X_WP_place.
  std::optional<PlanRegrasp> regrasp;
};

struct PlanTimes {
  double sequence_ms = 0, motion_ms = 0, contact_ms = 0, total_ms = 0;
};

/// A complete plan for `assembly` (which it does not own).
struct Plan {
  const geometry::Assembly* assembly = nullptr;
  std::vector<Eigen::Isometry3d> X_WP_rest;  ///< per part
  /// Per part (or empty): how its resting pose was chosen (motion::ToString(RestingStatus), e.g.
  /// "computed", "in a holder") and the resting level's note on it ("" when none); written as
  /// parts[].resting_status and parts[].resting_note.
  std::vector<std::string> resting_status, resting_note;
  std::vector<std::size_t> sequence;         ///< assembly order
  std::vector<PlanStep> steps;               ///< one per part, in sequence order
  std::uint64_t seed = 1;
  /// Which sequencer found the order ("physics", or "past MODEL" / "past-verified MODEL");
  /// written as stats.sequencer when set.
  std::string sequencer;
  PlanTimes times;
  double table_height = 0;  ///< along up
  /// The gripper the contacts were chosen for (written as "gripper", so that a checker can
  /// rebuild the fingers).
  std::optional<contact::Gripper> gripper;
  /// The cell's suction cups (written as "suction_cups"), and the loads their holds were checked
  /// for (written as "loads": density kg/m³, acceleration m/s², metres per unit).
  std::vector<contact::SuctionCup> suction;
  double density = 0, acceleration = 0, metres_per_unit = 1;
  /// Whether the cell's gripper was used for contacts (false: a suction-only cell; "gripper" is
  /// then still written, as the pusher's and the motion level's reach come from it).
  bool has_gripper = true;
};

/// Length of the path travelled by the part's bounding-box centre.
double PathLength(const geometry::Part& part, const std::vector<Eigen::Isometry3d>& path);

/// Writes OUTDIR/plan.json (assemble-plan/1) and OUTDIR/meshes/<n>.obj (each part's cleaned
/// mesh in its part frame, referenced from the JSON by a relative path), each atomically.
/// Returns the path of plan.json.
std::filesystem::path WritePlan(const Plan& plan, const std::filesystem::path& outdir);

/// The plan as assemble-plan/1 JSON text (mesh paths as WritePlan writes them).
std::string PlanToJson(const Plan& plan);

}  // namespace assemble::plan
