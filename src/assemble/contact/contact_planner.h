#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "assemble/contact/grasp.h"
#include "assemble/contact/gripper.h"
#include "assemble/contact/suction.h"
#include "assemble/geometry/assembly.h"

/// The contact level (level 3 of Zhu et al., ICRA 2024): where a robot can hold a part, or push
/// it, so that it follows a given motion. The cell's tools are a two-finger gripper (with its
/// pusher) and a vacuum suction cup, each optional. Grasps are antipodal pairs ranked by
/// Ferrari–Canny, suction holds are surface points where the cup seals, ranked by how much of the
/// cup's holding capacity the part's weight uses; both are filtered by collision along the whole
/// motion. When no hold survives the whole motion, a grasp that lets go where the part is already
/// captured by its bore, pocket or shaft, and the pusher presses it home (a press); else one push
/// point from the friction-cone problem (1) of the paper.
namespace assemble::contact {

namespace internal {
struct MotionContext;  // a query's motion, densified, with its obstacles (contact_planner.cc)
}  // namespace internal

struct ContactOptions {
  /// The cell's tools: the two-finger gripper (and the pusher, which is one of its fingers) when
  /// use_gripper, and the suction cups of `suction` (a cup changer's: each step uses one).
  /// Default: the gripper and two cups, of kDefaultSmallCupRadius and kDefaultCupRadius.
  bool use_gripper = true;
  GripperParams gripper;
  std::vector<SuctionParams> suction = DefaultSuctionCups();
  /// Density of the parts (kg/m³) for their weight on a suction cup: 1000 (plastics, hardwood)
  /// unless the user gives theirs (steel is 7850, aluminium 2700, softwood 500).
  double density = 1000;
  /// The largest acceleration of a carried part (m/s²), added to gravity's 9.81 in the suction
  /// load (a design allowance: motions are not time-parametrised).
  double acceleration = 4.9;
  /// Metres per assembly length unit, for weights and suction forces; 0: MetresPerUnit of
  /// unknown units and the reference length (set it from the assembly: ForAssembly).
  double metres_per_unit = 0;
  /// What a change of tool between two consecutive steps costs, against a hold's quality in
  /// [0, 1] (HoldScore); see plan::RunPipeline.
  double tool_change_cost = 0.5;
  std::size_t samples = 512;  ///< surface samples per part (the paper's 512), SampleSurfaceEven
  std::uint64_t seed = 1;     ///< seed of those samples
  bool allow_push = true;     ///< fall back to a push when no grasp survives
  /// A push is accepted when ‖G F − W‖ / ‖W‖ (scaled wrenches, see SolvePushForce) is at most
  /// this: the single contact reproduces the needed wrench to within 10 %.
  double max_push_residual = 0.1;
  /// λ of the push relaxation, relative to ‖W‖² (picks the least force among near-equal fits).
  double push_regularization = 1e-4;
  /// Let a grasp hand the part over to a press at the end of an insertion (ContactQuery::
  /// press_end) when no hold survives the whole motion.
  bool allow_press = true;
  /// The capture test's sideways probe, as a fraction of the part's characteristic length (the
  /// largest distance from its centre of mass to a vertex): a part is captured where moving it
  /// this far across the press direction, in any of eight directions 45° apart, makes it
  /// penetrate the static parts by at least a quarter of the probe more than where it is (a bore,
  /// pocket or shaft confines it to less than three quarters of the probe).
  double press_probe = 0.3;
  /// Spacing of the release poses tried along the press stretch, as a fraction of the same length.
  double press_step = 0.05;
  /// Poses along a motion are checked so that no point of the gripper moves more than this
  /// fraction of the finger thickness between two checks.
  double motion_step_fraction = 0.5;
  /// Upper bound on the poses checked along one motion; a longer motion gets a coarser step
  /// (reported in ContactResult::motion_step).
  std::size_t max_motion_poses = 20000;
  bool operator==(const ContactOptions&) const = default;
};

/// A fixed obstacle during a motion: a collision mesh at its pose.
struct Obstacle {
  const geometry::CollisionMesh* mesh = nullptr;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  /// The obstacle's part, for the press's capture test (penetration depths on its signed distance
  /// field); an obstacle without it never captures a part.
  const geometry::PartGeometry* part = nullptr;
};

/// Which end of a query's motion is the assembled pose, where a grasp may hand the part over to a
/// press: none (no press), the first pose (a removal path, as the sequence level asks) or the last
/// (a plan's path from the table).
enum class PressEnd { kNone, kFirst, kLast };

/// One question: how can `part` be held or pushed along `motion_W`?
struct ContactQuery {
  const geometry::PartGeometry* part = nullptr;
  /// The part's poses X_WP along the motion; the contact is made at the first. Consecutive poses
  /// are joined by lerp of translation and slerp of rotation (the motion format's convention).
  std::vector<Eigen::Isometry3d> motion_W;
  std::vector<Obstacle> obstacles;  ///< the static parts, at their poses
  /// The table: everything with up·x below this height is solid. nullopt: no table.
  std::optional<double> table_height;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  /// Sorted indices k ≥ 1 of motion_W where the motion is in pieces: the way from motion_W[k − 1]
  /// to motion_W[k] is not known (a pick and an insertion checked before the free-space motion
  /// between them is planned), so it is not checked and no push is sought.
  std::vector<std::size_t> jumps;
  /// Only holds (grasps and suction, also a grasp that hands over to a press) are sought, no push.
  bool holds_only = false;
  PressEnd press_end = PressEnd::kNone;
};

/// The options with metres_per_unit set from the assembly's units (when it is 0).
ContactOptions ForAssembly(ContactOptions options, const geometry::Assembly& assembly);

enum class ContactStatus { kGrasp, kSuction, kPush, kNone };
const char* ToString(ContactStatus status);  ///< "grasp", "suction", "push", "none"

/// The end of an insertion pressed home (ContactPlanner: a grasp's second half). The grasp holds
/// the part from the motion's far end to the release pose and lets go there, where the part is
/// captured (ContactOptions::press_probe); the gripper's pusher then presses it along a straight
/// translation to the assembled pose.
struct Press {
  /// The release pose lies on the motion's segment motion_W[segment] → motion_W[segment + 1]
  /// (it may be either end).
  std::size_t segment = 0;
  Eigen::Isometry3d X_WP_release = Eigen::Isometry3d::Identity();
  double length = 0;  ///< the distance pressed (length units)
  /// The push point and its outward normal (part frame); the force on the part: along the
  /// assembly direction, the part's mass in magnitude (the push's scale), inside the point's
  /// friction cone.
  Eigen::Vector3d point_P = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_P = Eigen::Vector3d::Zero();
  Eigen::Vector3d force_P = Eigen::Vector3d::Zero();
};

/// The best feasible contact for a query, or why there is none.
struct ContactResult {
  ContactStatus status = ContactStatus::kNone;
  std::string reason;  ///< for kNone: why not (both the grasp and the push stage)
  /// Grasp: the two contacts; suction: the cup's centre; push: the one push point. Outward unit
  /// normals. World frame at the motion's first pose, and part frame.
  std::vector<Eigen::Vector3d> points_W, normals_W, points_P, normals_P;
  /// Grasp: the approach (palm → fingertips) and the gripper frame (GraspFrame).
  Eigen::Vector3d approach_W = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_PG = Eigen::Isometry3d::Identity();
  double width = 0;
  /// Suction: which of the planner's cups (index into suction()), the cup frame C in the part
  /// frame (SuctionFrame: origin at the contact, z into the part) and the largest utilisation of
  /// the cup along the motion (SuctionUtilisation, ≤ 1).
  std::size_t cup = 0;
  Eigen::Isometry3d X_PC = Eigen::Isometry3d::Identity();
  double utilisation = 0;
  /// Push: the force on the part (RequiredWrench's scale: about the part's mass for a
  /// translation), world and part frame.
  Eigen::Vector3d force_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d force_P = Eigen::Vector3d::Zero();
  double quality = 0;  ///< grasp: ε; suction: 1 − utilisation; push: the residual ‖G F − W‖ / ‖W‖
  /// Grasp only: set when the grasp lets go before the assembled pose and a press finishes the
  /// insertion (the grasp is then collision-free only on the motion up to the release pose).
  std::optional<Press> press;
  // What was tried, in ranking order up to the winner (so the counts do not depend on threads).
  /// The part's antipodal pairs before the ε > 0 test (PartContactModel::pair_candidates).
  std::size_t grasp_pairs = 0;
  std::size_t grasps_tried = 0;        ///< (pair, approach) candidates checked
  std::size_t grasps_hit_part = 0;     ///< rejected: the gripper overlaps the part itself
  std::size_t grasps_hit_table = 0;    ///< rejected: below the table somewhere on the motion
  std::size_t grasps_hit_start = 0;    ///< rejected: hits a static part at the first pose
  std::size_t grasps_hit_motion = 0;   ///< rejected: hits a static part later on the motion
  std::size_t suction_candidates = 0;  ///< surface samples whose cup holds the weight
  std::size_t suction_tried = 0;       ///< of those, checked in ranking order
  std::size_t suction_no_seal = 0;     ///< rejected: the surface under the cup does not seal
  std::size_t suction_rejected = 0;    ///< rejected: the cup collides along the motion
  std::size_t push_candidates = 0;     ///< surface samples solved for a push
  std::size_t pushes_in_residual = 0;  ///< of those, within max_push_residual
  std::size_t pushes_tried = 0;        ///< collision-checked
  std::size_t pushes_rejected = 0;     ///< of those, the pusher collides
  std::size_t press_releases = 0;      ///< release poses where the part is captured
  std::size_t presses_tried = 0;       ///< press points collision-checked
  std::size_t motion_poses = 0;        ///< poses checked along the motion
  double motion_step = 0;              ///< the largest gripper-point travel between two of them
};

/// The antipodal pair of a grasp result (its contacts, normals and width, part frame; ε
/// is its quality), e.g. to rebuild its gripper with GripperMesh(GraspPairOf(r), r.X_PG, gripper).
GraspPair GraspPairOf(const ContactResult& grasp);

/// Everything a report on one motion lists (`assemble contacts`): the best feasible grasps,
/// distinct pairs in ranking order; the push fallback computed whether or not a grasp exists
/// (status kNone with its reason when there is none); and the contact Plan() would return. The
/// grasp counters cover every candidate tried up to the last grasp listed.
struct ContactReport {
  std::vector<ContactResult> grasps;
  ContactResult suction;  ///< the best suction hold (status kNone with its reason when none)
  ContactResult push;
  ContactResult best;
};

/// A hold's quality on one scale for choosing between tools, in [0, 1]: a grasp's ε over the best
/// ε of any of the part's antipodal pairs (`best_epsilon`, 1 for the part's best grasp), a
/// suction hold's 1 − utilisation; 0 for a push or none.
double HoldScore(const ContactResult& contact, double best_epsilon);

/// Lerp + slerp between consecutive poses, subdivided so that a point within `radius` of the
/// part's origin moves at most `step` between consecutive output poses (rotation angle × radius
/// + translation bound the travel). The input poses are all kept. `jumps` (sorted indices k ≥ 1)
/// are not subdivided: nothing is added between motion_W[k − 1] and motion_W[k].
std::vector<Eigen::Isometry3d> DensifyMotion(const std::vector<Eigen::Isometry3d>& motion_W,
                                             double step, double radius,
                                             const std::vector<std::size_t>& jumps = {});

/// Everything about one part that does not depend on the motion, built once: surface samples,
/// antipodal pairs ranked by ε, mass data, and memos of "the gripper (or pusher) overlaps the
/// part itself" per candidate (filled lazily, thread-safe: each entry is a pure function of the
/// part, so any thread may fill it).
class PartContactModel {
 public:
  PartContactModel(const geometry::PartGeometry& part, const Gripper& gripper,
                   const std::vector<SuctionCup>& cups, const ContactOptions& options);

  const geometry::PartGeometry& part() const { return part_; }
  const geometry::SurfaceSamples& samples() const { return samples_; }
  /// The k-th pair of the ranking (RanksBefore: best ε first) among those with ε > 0, or null past
  /// the last. ε is computed lazily: the candidates are taken in order of an upper bound
  /// (PairEpsilonUpperBound), their exact ε computed a batch at a time, and a pair is ranked once
  /// no candidate left can beat it, so the ranking is exactly that of every ε computed and sorted,
  /// while a query that stops at its first grasps computes a few ε of hundreds (the exact ε was
  /// 85 % of a model's build before). Thread-safe; the pointer stays valid.
  const GraspPair* RankedPair(std::size_t k) const;
  /// Antipodal pairs before the force-closure test (every other filter passed): the most pairs
  /// RankedPair can give.
  std::size_t pair_candidates() const { return candidates_.size(); }
  /// Exact ε computed so far.
  std::size_t epsilons_computed() const;
  /// Every pair with ε > 0, best first (computes every ε on first call).
  const std::vector<GraspPair>& pairs() const;
  /// FindAntipodalPairs' counts (computes every ε on first call).
  const AntipodalStats& antipodal_stats() const;
  const PartFrameData& frame() const { return frame_; }
  double mass() const { return mass_; }
  const Eigen::Matrix3d& inertia() const { return inertia_; }
  /// Largest distance from the part frame's origin to a vertex.
  double origin_radius() const { return origin_radius_; }
  /// The vertices of the part's convex hull (part frame): the extreme points in any direction.
  const std::vector<Eigen::Vector3d>& hull_vertices() const { return hull_vertices_; }
  double build_ms() const { return build_ms_; }

  /// Whether the gripper of (pair, approach, pad offset index into kPadOffsetFractions) overlaps the
  /// part itself: `compute()` on the first call, the remembered answer after.
  bool GripperHitsPart(std::size_t pair, int approach, std::size_t shift,
                       const std::function<bool()>& compute) const;
  /// The same for the pusher at `sample`.
  bool PusherHitsPart(std::size_t sample, const std::function<bool()>& compute) const;
  /// The same for suction cup `cup` at `sample`.
  bool CupHitsPart(std::size_t cup, std::size_t sample, const std::function<bool()>& compute) const;
  /// Whether suction cup `cup` seals at `sample` (Seals on the part's signed distance field,
  /// then SealsOnMesh): computed on the first call, remembered.
  bool SealsAt(std::size_t cup, std::size_t sample) const;
  /// The cup frame at `sample` (SuctionFrame of its point and normal).
  Eigen::Isometry3d CupFrame(std::size_t sample) const;

 private:
  const geometry::PartGeometry& part_;
  int approaches_;
  geometry::SurfaceSamples samples_;
  PartFrameData frame_;
  FrictionModel friction_;
  std::vector<GraspPair> candidates_;  // sample order, ε not computed
  std::vector<double> upper_;          // per candidate: PairEpsilonUpperBound
  std::vector<std::size_t> by_upper_;  // candidate indices, highest bound first (ties: index)
  // The lazy ranking, under rank_mutex_: by_upper_[next_...] have no ε yet; computed_ holds the
  // candidates with ε but not ranked (a heap, best on top); ranked_ the ranking so far.
  mutable std::mutex rank_mutex_;
  mutable std::size_t next_ = 0;
  mutable std::vector<double> epsilon_;  // per candidate, once computed
  mutable std::vector<std::size_t> computed_;
  mutable std::deque<GraspPair> ranked_;
  mutable std::optional<std::vector<GraspPair>> all_;
  AntipodalStats candidate_stats_;
  mutable AntipodalStats stats_;
  double mass_ = 0;
  Eigen::Matrix3d inertia_ = Eigen::Matrix3d::Zero();
  double origin_radius_ = 0;
  std::vector<Eigen::Vector3d> hull_vertices_;
  double build_ms_ = 0;
  // 0 unknown, 1 clear, 2 overlaps.
  mutable std::vector<std::atomic<std::uint8_t>> gripper_memo_;
  mutable std::vector<std::atomic<std::uint8_t>> pusher_memo_;
  std::vector<SuctionCup> cups_;
  std::vector<std::vector<Eigen::Vector2d>> seal_points_;  // per cup
  // Per cup, per sample: 0 unknown, 1 seals (clear), 2 leaks (overlaps).
  mutable std::vector<std::vector<std::atomic<std::uint8_t>>> seal_memo_;
  mutable std::vector<std::vector<std::atomic<std::uint8_t>>> cup_memo_;
};

/// Finds the best feasible contact for a part's motion (none, at once, when the motion takes the
/// part itself more than 5 standoffs below the table): the antipodal grasp of highest ε whose
/// gripper (GripperBoxes) overlaps neither the part itself, nor the table, nor any static part at
/// any pose along the densified motion; else the suction hold of least utilisation (then sample
/// index; over every cup of the cell, the least utilisation, then the first cup) whose cup seals
/// and holds the part's weight at every pose and whose solids
/// (SuctionSolids) clear the part, the table and the static parts along the motion; else, for a
/// query with a press end, a grasp that holds up to a release pose where the part is captured and
/// a press point whose pusher is collision-free from there to the assembled pose; else the push
/// point of least residual (then least force, then sample index) within max_push_residual whose
/// pusher (PusherShape at PusherPose) is collision-free along the motion. Without the gripper
/// there are no grasps and no pushes; without a suction cup no suction holds. Per-part models are
/// built on first use and kept (keyed by the PartGeometry's address, which must stay alive).
/// Thread-safe and deterministic: candidates are checked in parallel blocks, and the winner is the
/// first feasible one in ranking order.
class ContactPlanner {
 public:
  /// `reference_length` (> 0) resolves the tools' default lengths (use the assembly diagonal).
  /// Throws InputError for an invalid gripper or suction cup, or a cell with no tool.
  ContactPlanner(const ContactOptions& options, double reference_length);
  ~ContactPlanner();

  const Gripper& gripper() const { return gripper_; }
  /// The cell's suction cups (none: no suction).
  const std::vector<SuctionCup>& suction() const { return suction_; }
  const ContactOptions& options() const { return options_; }
  /// Metres per length unit used for weights (options.metres_per_unit, or its guess).
  double metres_per_unit() const { return metres_per_unit_; }
  const PartContactModel& Model(const geometry::PartGeometry& part) const;
  /// Parts whose model has been asked for so far (each is built once, on first use).
  std::size_t models() const;
  /// The first feasible contact in the order grasp, suction, grasp with a press, push (the first a
  /// tool of the cell finds: the sequence level's isExec).
  ContactResult Plan(const ContactQuery& query) const;
  /// The best hold of each tool of the cell (`grasps`: at most one; `suction`), and the push
  /// only when neither holds; `best` as Plan. For choosing a tool per step by HoldScore.
  ContactReport PlanEachTool(const ContactQuery& query) const;
  /// Up to `max_grasps` (>= 1) feasible grasps, the best suction hold and the push fallback for
  /// the same query.
  ContactReport Report(const ContactQuery& query, std::size_t max_grasps) const;

 private:
  enum class Stages { kFirst, kEachHold, kEverything };
  ContactReport Solve(const ContactQuery& query, std::size_t max_grasps, Stages stages) const;
  // Solve's stages (contact_planner.cc says what each does).
  internal::MotionContext PrepareMotion(const ContactQuery& query, const PartContactModel& model,
                                        ContactResult* result) const;
  std::vector<ContactResult> SolveGrasps(const ContactQuery& query, const PartContactModel& model,
                                         const internal::MotionContext& motion,
                                         std::size_t max_grasps, ContactResult* counters,
                                         std::string* reason) const;
  ContactResult SolveSuctionCups(const ContactQuery& query, const PartContactModel& model,
                                 const internal::MotionContext& motion, ContactResult* counters,
                                 std::string* reason) const;
  ContactResult SolvePush(const ContactQuery& query, const PartContactModel& model,
                          const internal::MotionContext& motion, const ContactResult& counters,
                          std::string* reason) const;
  ContactResult SolvePress(const ContactQuery& query, const PartContactModel& model,
                           const ContactResult& counters, std::string* reason) const;
  struct Slot;
  struct Shapes;
  ContactOptions options_;
  Gripper gripper_;
  std::vector<SuctionCup> suction_;
  double metres_per_unit_ = 1;
  std::unique_ptr<Shapes> shapes_;  // collision meshes of the finger, palm and pusher solids
  mutable std::mutex mutex_;
  mutable std::map<const geometry::PartGeometry*, std::unique_ptr<Slot>> models_;
};

}  // namespace assemble::contact
