#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "assemble/contact/contact_planner.h"
#include "assemble/disassembly/planner.h"
#include "assemble/disassembly/removal.h"
#include "assemble/geometry/assembly.h"
#include "assemble/motion/planner.h"
#include "assemble/motion/resting.h"
#include "assemble/plan/plan.h"

namespace assemble::disassembly {
class ContactExecutabilityCheck;
}  // namespace assemble::disassembly

namespace assemble::plan {

/// Level 1's answer in the form the later levels need: an assembly order and, per step, the
/// part's removal path (world poses from its assembled pose out to a pose clear of the parts
/// assembled before it; empty for the base).
struct SequenceResult {
  bool solved = false;
  std::string message;  ///< why not, when not solved
  std::vector<std::size_t> order;
  std::vector<std::vector<Eigen::Isometry3d>> removal_paths;
  std::string summary;  ///< one line of statistics for the report
};

/// The seam between the plan and whatever finds a sequence: the physics planner today
/// (PhysicsSequencer), the learned PAST model later.
class Sequencer {
 public:
  virtual ~Sequencer() = default;
  virtual SequenceResult Sequence(const geometry::Assembly& assembly) = 0;
  /// The contact level's planner for the assembly about to be sequenced (RunPipeline offers it
  /// before level 1 and withdraws it after): a sequencer whose contact check has the same options
  /// and gripper may use it, so that each part's grasp candidates (antipodal pairs ranked by
  /// Ferrari–Canny ε, the contact level's costliest setup) are built once per plan. nullptr: none.
  void ShareContactPlanner(std::shared_ptr<const contact::ContactPlanner> planner) {
    shared_contacts_ = std::move(planner);
  }
  const std::shared_ptr<const contact::ContactPlanner>& shared_contact_planner() const {
    return shared_contacts_;
  }

 protected:
  /// The contact check for `assembly` with `options`: on the shared planner when it has the same
  /// options and gripper, else on a planner of its own.
  std::unique_ptr<disassembly::ContactExecutabilityCheck> MakeContactCheck(
      const geometry::Assembly& assembly, const contact::ContactOptions& options) const;

  std::shared_ptr<const contact::ContactPlanner> shared_contacts_;
};

/// Assembly-by-disassembly (disassembly::PlanDisassembly) with the physics removal oracle and
/// the contact level as its isExec.
class PhysicsSequencer : public Sequencer {
 public:
  PhysicsSequencer(disassembly::RemovalOptions removal, disassembly::PlannerOptions planner,
                   contact::ContactOptions contact, bool contact_check = true)
      : removal_(removal), planner_(planner), contact_(std::move(contact)),
        contact_check_(contact_check) {}
  SequenceResult Sequence(const geometry::Assembly& assembly) override;
  const disassembly::DisassemblyResult& result() const { return result_; }

 private:
  disassembly::RemovalOptions removal_;
  disassembly::PlannerOptions planner_;
  contact::ContactOptions contact_;
  bool contact_check_;
  disassembly::DisassemblyResult result_;
};

struct PipelineOptions {
  std::uint64_t seed = 1;
  contact::ContactOptions contact;
  motion::MotionOptions motion;
  motion::RestingOptions resting;
};

/// What `assemble plan` reports per step beyond the plan itself.
struct StepReport {
  motion::MotionStatus motion_status = motion::MotionStatus::kNoPath;
  std::string motion_message;
  contact::ContactStatus contact_status = contact::ContactStatus::kNone;
  std::string contact_reason;
  /// The best hold of each tool along the step's final motion (ContactPlanner::PlanEachTool),
  /// among which the plan's contact was chosen.
  contact::ContactReport choices;
  double rrt_ms = 0;
};

struct PipelineResult {
  enum class Status { kComplete, kNoSequence, kIncomplete };
  Status status = Status::kNoSequence;
  std::string message;
  Plan plan;
  std::vector<StepReport> steps;
  std::string sequence_summary;
  /// Notes on the resting poses (motion::RestingLayout::warnings): a given pose rejected, a part
  /// resting on a marginally stable face, one laid out beyond the workspace.
  std::vector<std::string> resting_warnings;
};

/// The three levels in order: the sequence from `sequencer`, resting poses and motions
/// (motion::ComputeRestingPoses, motion::PlanMotions), then for each step the best contact along
/// its whole motion (contact::ContactPlanner, with the parts assembled before it and the parts
/// still resting as obstacles, and the table). Resting placements are chosen to leave a grasp
/// for the pick and the insertion; motions keep clear of the table by the gripper's reach
/// (options.motion.tool_reach, when 0), and a step left without a contact is planned once more
/// with the other ending (MotionOptions::descend_onto_insertion). When the cell has several tools,
/// each step's contact is chosen among the best hold of each tool so that the sum over the steps
/// of (1 − HoldScore) plus tool_change_cost per change of tool between consecutive steps is least
/// (a shortest path over the steps; a push counts as the gripper). kIncomplete when some step has
/// no motion or no contact (the plan still holds every step, with statuses saying which and why).
PipelineResult RunPipeline(const geometry::Assembly& assembly, Sequencer& sequencer,
                           const PipelineOptions& options);

}  // namespace assemble::plan
