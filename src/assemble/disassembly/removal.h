#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "assemble/disassembly/part_set.h"
#include "assemble/geometry/assembly.h"

namespace assemble::disassembly {

/// How a removal was found.
enum class RemovalMethod { kTranslation, kPhysics };
const char* ToString(RemovalMethod method);

/// One removal attempt's answer. On success `path_W` holds the moving part's poses X_WP from its
/// assembled pose to a pose clear of every other present part; on failure `blockers` holds every
/// part the attempts touched (so the failure holds in every state that still contains them).
struct Removal {
  bool feasible = false;
  RemovalMethod method = RemovalMethod::kTranslation;
  std::vector<Eigen::Isometry3d> path_W;
  Eigen::Vector3d direction_W = Eigen::Vector3d::Zero();  ///< the push or sweep direction used
  /// A chained push: the direction of the second push, made from where the first one
  /// (direction_W) stopped. Zero for a single push or a sweep.
  Eigen::Vector3d then_direction_W = Eigen::Vector3d::Zero();
  PartSet blockers = 0;
  int translation_sweeps = 0;  ///< work done (for statistics)
  int simulations = 0;
  /// Attempts not run because RemovalRequest::memory knew they fail (for statistics).
  int sweeps_skipped = 0;
  int simulations_skipped = 0;
  /// The pushes were not run because CageGrid proved the part caged (for statistics).
  bool caged = false;
  int numerical_warnings = 0;
  /// The attempt was cut short by RemovalRequest::cancelled: the answer means nothing and must
  /// not be cached.
  bool cancelled = false;
};

/// How much a removal attempt may try. Straight sweeps cost milliseconds, pushes up to seconds,
/// so the planner asks for sweeps first and pushes only where it still needs an answer.
enum class RemovalEffort {
  kTranslation,  ///< straight translation sweeps only
  kPhysics,      ///< pushed simulations only (the caller already tried the sweeps)
  kFull,         ///< sweeps, then pushes
};

/// Failed attempts remembered across removal questions. An attempt is one sweep direction or one
/// push of a part, numbered in the oracle's fixed order. An attempt that failed with only the
/// parts B near it fails the same way in every state that still holds B, so it need not be run
/// again there: the rule "a part that failed while touching only B fails wherever B is present",
/// applied to each attempt instead of to the whole question. Per attempt it reaches much further:
/// the base part under five others fails its upward push against the top part alone and its
/// sideways pushes against the side parts alone, so removing any one part leaves most of its
/// pushes settled. Thread-safe; one memory serves one assembly and one oracle.
class AttemptMemory {
 public:
  explicit AttemptMemory(std::size_t num_parts) : failures_(num_parts) {}
  /// When attempt `attempt` of `part` is known to fail with `others` present: the recorded set
  /// of parts (within `others`) that makes it fail. A caller that skips the attempt must count
  /// these among the blockers of its own failure.
  std::optional<PartSet> KnownFailure(std::size_t part, std::size_t attempt, PartSet others) const;
  /// Records that the attempt failed with only the parts `near` (a subset of those present) able
  /// to affect it. Keeps only minimal sets.
  void RecordFailure(std::size_t part, std::size_t attempt, PartSet near);

 private:
  mutable std::mutex mutex_;
  std::vector<std::vector<std::vector<PartSet>>> failures_;  // [part][attempt] -> blocker sets
};

struct RemovalRequest {
  std::size_t part = 0;
  PartSet others = 0;  ///< parts present besides `part` (the bit of `part` is ignored)
  RemovalEffort effort = RemovalEffort::kFull;
  /// Polled during long work (pushes); true gives up with Removal::cancelled. Empty: never.
  std::function<bool()> cancelled;
  /// Where failed attempts are remembered and looked up (null: every attempt is run). Skipping a
  /// known failure never changes the answer: the first attempt in order that succeeds still wins.
  AttemptMemory* memory = nullptr;
};

/// Answers "can `part` leave when exactly the parts in `others` are still present at their
/// assembled poses?". Implementations must be thread-safe and deterministic.
class RemovalOracle {
 public:
  virtual ~RemovalOracle() = default;
  virtual Removal TryRemove(const RemovalRequest& request) const = 0;
  /// Shorthand for a full attempt that is never cancelled.
  Removal TryRemove(std::size_t part, PartSet others) const {
    return TryRemove(RemovalRequest{part, others, RemovalEffort::kFull, {}});
  }
};

/// Which push directions the physics oracle tries.
enum class DirectionSet {
  kInertiaAxes,  ///< the paper's: ± principal inertia axes (plus world axes, contact normals and
                 ///< diagonals for the translation sweep), forces f = m e_j and screw torques
  kWorldAxes,    ///< the Assemble-Them-All baseline: ± world axes only, forces and torques
};

struct RemovalOptions {
  /// Penetration allowed during a motion, as a fraction of the assembly diagonal. Pairs that
  /// already overlap at the assembled pose (thread flanks, faceting) get their measured initial
  /// overlap on top.
  double penetration_tolerance_relative = 2e-4;
  /// Removed when the part is at least this far (fraction of the diagonal) from every present
  /// part and the bounding boxes are apart.
  double clearance_relative = 0.01;
  DirectionSet directions = DirectionSet::kInertiaAxes;
  bool use_physics = true;
  /// When every single push fails, push again from where an axis force push stopped after
  /// moving the part a tenth of its size, along the other push axes (an L-shaped slot: along the
  /// run, then up the open leg). Only with DirectionSet::kInertiaAxes: the world-axes baseline
  /// never chains.
  bool chain_pushes = true;
  /// Screw pushes (a force with a torque about the same axis, for threads) only about axes the
  /// part is nearly round about: the spread of its volume across the axis, the two eigenvalues
  /// s0 <= s1 of its second moment in the plane normal to the axis, may differ by at most this
  /// share, (s1 - s0) / (s1 + s0). A part with a thread, or any n-fold symmetry about the axis
  /// (n >= 3: a hex nut, a square nut, a gear), has s0 = s1; a panel, a bracket or a bar about
  /// any of its axes does not, and a screw torque mostly only jams it in its seat. 1 or more
  /// (the default): screws about every axis. 0.1 labelled the 1,000-blueprint corpus with
  /// 12 % less CPU (its 40-blueprint sample's enumerations were 1.45x faster), but it loses
  /// the removals where a screw push twists a part out: 2 of the 1,000 (an L bracket turned
  /// out from under a side cover) lost 908 of their 2,268 sequences.
  double max_screw_anisotropy = 1;
  /// The value `--round-screws-only` sets.
  static constexpr double kRoundScrewsOnly = 0.1;
  /// Before any push, try to prove the part caged (CageGrid: a ball inside it that cannot get
  /// out while keeping clear of the others). A proof fails the question at once, against the
  /// parts that close the cage; it never changes an answer, since a caged part has no removal.
  bool cage_proofs = true;
  int samples_per_part = 4096;
  /// The assembly stands on a table: the plane through the blueprint's lowest point, normal to
  /// up. A removal may not take the part below it by more than the penetration tolerance (its
  /// reverse would have to come up through the table).
  bool table = true;
};

/// The paper's removal test: a straight translation sweep along candidate directions first
/// (most parts leave this way), then a pushed rigid-body simulation against the static parts'
/// signed distance fields (physics::SimulatePush) with forces along the ± inertia axes and screw
/// torques, then (RemovalOptions::chain_pushes) chains of two force pushes. Immutable after
/// construction; safe to call from many threads.
class PhysicsRemovalOracle : public RemovalOracle {
 public:
  PhysicsRemovalOracle(const geometry::Assembly& assembly, const RemovalOptions& options);
  ~PhysicsRemovalOracle() override;
  using RemovalOracle::TryRemove;
  Removal TryRemove(const RemovalRequest& request) const override;

  double penetration_tolerance() const;
  /// The overlap measured at the assembled pose between two parts (0 for most pairs).
  double initial_overlap(std::size_t a, std::size_t b) const;
  /// The candidate translation directions tried for a part (world frame, unit, deduplicated).
  const std::vector<Eigen::Vector3d>& sweep_directions(std::size_t part) const;

  struct Model;

 private:
  std::unique_ptr<Model> model_;
};

}  // namespace assemble::disassembly
