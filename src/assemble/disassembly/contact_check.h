#pragma once

#include <atomic>
#include <cstddef>
#include <memory>

#include "assemble/contact/contact_planner.h"
#include "assemble/disassembly/planner.h"
#include "assemble/geometry/assembly.h"

namespace assemble::disassembly {

/// The paper's real `isExec`: a removal counts only when the contact level finds a hold (a grasp
/// or, when the cell has a suction cup, a suction hold) or a push that can carry the part along the
/// whole removal path, with the parts still present as obstacles and the table (the plane through
/// the assembled blueprint's lowest point, normal to up) below. Per-part grasp candidates are built
/// once (contact::ContactPlanner's models) and reused for every removal of that part. Thread-safe
/// and deterministic.
class ContactExecutabilityCheck : public ExecutabilityCheck {
 public:
  /// The gripper's default lengths are relative to the assembly diagonal.
  ContactExecutabilityCheck(const geometry::Assembly& assembly,
                            const contact::ContactOptions& options = {});
  /// With a planner (and its per-part models) shared with the caller, e.g. the plan's contact
  /// level, so that each part's grasp candidates are built once. Its gripper must be resolved
  /// against this assembly's diagonal.
  ContactExecutabilityCheck(const geometry::Assembly& assembly,
                            std::shared_ptr<const contact::ContactPlanner> planner);

  bool IsExecutable(std::size_t part, PartSet others, const Removal& removal) const override;
  /// The contact itself (or why there is none) for a removal of `part` with `others` present.
  contact::ContactResult FindContact(std::size_t part, PartSet others,
                                     const Removal& removal) const;
  /// The best `max_grasps` grasps and the push fallback for the same removal (`assemble contacts`).
  contact::ContactReport Report(std::size_t part, PartSet others, const Removal& removal,
                                std::size_t max_grasps) const;
  /// The contact question for a removal: the part along its path (its assembled pose alone when
  /// the path is empty), the parts of `others` as obstacles, the table.
  contact::ContactQuery Query(std::size_t part, PartSet others, const Removal& removal) const;

  const contact::ContactPlanner& planner() const { return *planner_; }
  double table_height() const { return table_height_; }

  /// Calls answered so far, by outcome.
  std::size_t grasps() const { return grasps_.load(); }
  std::size_t suctions() const { return suctions_.load(); }
  std::size_t pushes() const { return pushes_.load(); }
  std::size_t rejections() const { return rejections_.load(); }

 private:
  const geometry::Assembly& assembly_;
  std::shared_ptr<const contact::ContactPlanner> planner_;
  double table_height_ = 0;
  mutable std::atomic<std::size_t> grasps_{0}, suctions_{0}, pushes_{0}, rejections_{0};
};

}  // namespace assemble::disassembly
