#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "assemble/geometry/assembly.h"

/// Quasi-static pushing of one rigid part among fixed parts, with contacts from signed distance
/// fields. The disassembly planner uses it to test whether (and along which path) a part comes
/// out under a given force and torque.
namespace assemble::physics {

/// A part that stays fixed while another is pushed.
struct StaticBody {
  const geometry::PartGeometry* geometry = nullptr;
  /// Pose of the static part's frame S in the world.
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  /// Penetration (length) into or by this part that is never resisted, e.g. a known modelling
  /// overlap. Contacts resist only penetration beyond it.
  double allowed_penetration = 0;
};

/// Contact samples (see PushOptions::surface_samples) kept across calls, so that many pushes of
/// the same parts build each part's samples once. Thread-safe; it holds pointers to the
/// PartGeometry objects it has seen, so it must not outlive them.
class ContactSampleCache {
 public:
  ContactSampleCache();
  ~ContactSampleCache();
  ContactSampleCache(const ContactSampleCache&) = delete;
  ContactSampleCache& operator=(const ContactSampleCache&) = delete;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// Options of SimulatePush. Lengths are in the parts' units; a length left at 0 is derived from
/// the moving part's bounding-box diagonal L as stated.
struct PushOptions {
  /// Applied force (world frame) at the moving part's centre of mass.
  Eigen::Vector3d force_W = Eigen::Vector3d::Zero();
  /// Applied torque (world frame) about the moving part's centre of mass.
  Eigen::Vector3d torque_W = Eigen::Vector3d::Zero();
  /// Tolerated penetration (length) beyond what is allowed (StaticBody::allowed_penetration and
  /// forgiven initial overlap): a step that ends deeper is halved and retried. Penalty contacts
  /// resist any penetration beyond what is allowed, stiff enough that one contact at a quarter of
  /// this depth balances the applied wrench. 0: 1e-3 L.
  double penetration_tolerance = 0;
  /// Largest displacement of any point of the moving part in one step (length).
  /// 0: twice the penetration tolerance.
  double step_length = 0;
  /// Removal margin (length). The part counts as removed when it is this far from every static
  /// part's world bounding box and its free motion from there (along the force, turning about the
  /// torque) can never bring it this close again. 0: twice the penetration tolerance.
  double clearance = 0;
  /// kStepLimit once the centre of mass is farther than this from where it started (length).
  /// 0: twice the diagonal of the box around the moving part and every static part.
  double max_travel = 0;
  /// kStepLimit after this many accepted steps.
  int max_steps = 20000;
  /// kStuck when no point of the part moved more than half a step_length over this many steps
  /// (or sooner, when the steps shrink to nothing: the contacts balance the push).
  int stall_steps = 200;
  /// kStuck when the part turns a full turn (its rotations summed) and its centre of mass ends
  /// less than this (length) from where the turn began: a screw torque that spins a part on an
  /// axle, or drives it along far slower than any thread it could be on. Whatever this is, every
  /// full turn's worth of steps (a point at the part's radius moving 2π radius, at least
  /// stall_steps) the centre of mass must move twice the step length, turning or not. With a
  /// force, also kStuck when after n full turns the centre of mass has advanced less than
  /// n × half of this along the force: a thread drives a part steadily, a part tumbling in a
  /// cage wanders back and forth.
  double min_advance_per_turn = 0;
  /// Coulomb coefficient of the penalty contacts (0: frictionless). Friction opposes each
  /// contact's sliding; when it would reverse the motion the part sticks (kStuck).
  double friction = 0.0;
  /// A pose is recorded before any point of the part would be more than this (length) from the
  /// last recorded pose; consecutive poses differ by at most max(path_resolution, step_length).
  /// 0: twice the step length.
  double path_resolution = 0;
  /// Overlap already present at the start pose (meshes that overlap as modelled) is not resisted:
  /// per static body, each sample found deeper than the penetration tolerance may go as deep as
  /// the deepest of them, and shallower ones (touching) as deep as they were, until the sample is
  /// found outside; samples that start outside get no allowance. false: initial overlap is
  /// pushed out like any other.
  bool forgive_initial_overlap = true;
  /// Contact samples on the moving part: its 1024 even samples, then points on its sharp edges
  /// and corners, then area-uniform points, up to this total (at least the 1024). Static parts
  /// are sampled at the same density (at least 1024 and at most 16 times this many points each).
  int surface_samples = 2048;
  /// Called with every accepted pose X_WM; true ends the push as kForbidden there (for the
  /// disassembly planner: the part reached below the table, which no removal may do, so there is
  /// no point in pushing it on). Empty: every pose is allowed.
  std::function<bool(const Eigen::Isometry3d& X_WM)> forbidden;
  /// Polled every few steps; when it returns true the push ends with kCancelled (a time limit or
  /// Ctrl-C of the caller). Empty: never cancelled.
  std::function<bool()> cancelled;
  /// Where to keep contact samples between calls (null: built for this call only). The samples
  /// are the same either way.
  ContactSampleCache* sample_cache = nullptr;
};

enum class PushStatus {
  kRemoved,           ///< clear of every static part (see PushOptions::clearance)
  kStuck,             ///< no progress, at rest, friction holds, or every halved step too deep
  kStepLimit,         ///< max_steps or max_travel reached while still moving
  kNumericalFailure,  ///< a non-finite input, wrench or pose; the path ends at the last good pose
  kCancelled,         ///< PushOptions::cancelled said stop; says nothing about the part
  kForbidden,         ///< reached a pose PushOptions::forbidden refuses; the path ends there
};
const char* ToString(PushStatus status);  ///< "removed", "stuck", "step limit", "numerical
                                          ///< failure", "cancelled", "forbidden"

struct PushResult {
  PushStatus status = PushStatus::kNumericalFailure;
  /// X_WM (moving part frame M in the world) from the start pose to the final pose, both
  /// included. Interpolating consecutive poses (translation lerp, rotation slerp) stays within
  /// about PushOptions::path_resolution of the simulated motion. Never holds a non-finite value;
  /// empty only when the start pose is not finite.
  std::vector<Eigen::Isometry3d> path_W;
  int steps = 0;           ///< accepted steps
  int rejected_steps = 0;  ///< trial steps halved because they ended too deep
  /// Deepest penetration beyond what was allowed, over the accepted poses (length).
  double max_penetration = 0;
  /// Deepest overlap at the start pose, before any allowance (length; SDF lookups, so capped at
  /// the fields' interior band).
  double initial_penetration = 0;
  int numerical_warnings = 0;    ///< non-finite values met (inputs, lookups, wrenches, poses)
  std::int64_t sdf_lookups = 0;  ///< signed distance lookups made (for cost reports)
  /// Indices (into `statics`) of the bodies that resisted the part at some pose tried (a sample
  /// deeper than allowed, rejected trial steps included). No other body had any effect on the
  /// motion: without them it is the same up to the end, so a push that failed fails again against
  /// any set of bodies that holds these (the disassembly planner's AttemptMemory relies on it).
  std::vector<std::size_t> statics_touched;
  std::string message;           ///< why it ended, in words
};

/// Pushes `moving`, starting at X_WM_start (pose of its frame M in the world, usually its
/// assembled pose), with the force and torque of `options`, while every body of `statics` stays
/// fixed. Overdamped quasi-static dynamics without gravity: each step is a linearly implicit step
/// of the mobility (mass, and inertia about the centre of mass) times the total wrench (applied
/// plus penalty contacts), scaled so that no point moves more than step_length. Deterministic.
/// Thread-safe: any number of calls may run at once on the same geometry (each call makes its own
/// SDF queries). Throws PreconditionError for a null static geometry, a negative length or a
/// non-positive count; non-finite inputs give kNumericalFailure.
PushResult SimulatePush(const geometry::PartGeometry& moving, const Eigen::Isometry3d& X_WM_start,
                        const std::vector<StaticBody>& statics, const PushOptions& options);

}  // namespace assemble::physics
