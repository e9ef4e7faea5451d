#include "assemble/disassembly/contact_check.h"

#include <algorithm>
#include <limits>

#include "assemble/common/error.h"

namespace assemble::disassembly {

namespace {

double LowestPoint(const geometry::Assembly& assembly) {
  double lowest = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d up = assembly.up().normalized();
  for (const geometry::Part& part : assembly.parts()) {
    for (const Eigen::Vector3d& v : part.mesh.vertices)
      lowest = std::min(lowest, up.dot(part.X_WP * v));
  }
  return lowest;
}

}  // namespace

ContactExecutabilityCheck::ContactExecutabilityCheck(const geometry::Assembly& assembly,
                                                     const contact::ContactOptions& options)
    : assembly_(assembly),
      planner_(std::make_shared<const contact::ContactPlanner>(
          contact::ForAssembly(options, assembly), assembly.Diagonal())),
      table_height_(LowestPoint(assembly)) {}

ContactExecutabilityCheck::ContactExecutabilityCheck(
    const geometry::Assembly& assembly, std::shared_ptr<const contact::ContactPlanner> planner)
    : assembly_(assembly), planner_(std::move(planner)), table_height_(LowestPoint(assembly)) {
  ASSEMBLE_THROW_UNLESS(planner_ != nullptr, "contact check: no planner");
}

contact::ContactQuery ContactExecutabilityCheck::Query(std::size_t part, PartSet others,
                                                       const Removal& removal) const {
  ASSEMBLE_THROW_UNLESS(part < assembly_.num_parts(),
                        "contact check: no part {} in an assembly of {}", part,
                        assembly_.num_parts());
  contact::ContactQuery query;
  query.part = &assembly_.geometry(part);
  query.motion_W = removal.path_W;
  if (query.motion_W.empty()) query.motion_W.push_back(assembly_.part(part).X_WP);
  for (std::size_t other : Members(others & ~Bit(part))) {
    if (other >= assembly_.num_parts()) continue;
    query.obstacles.push_back({&assembly_.geometry(other).collision_mesh(),
                               assembly_.part(other).X_WP, &assembly_.geometry(other)});
  }
  query.table_height = table_height_;
  query.up = assembly_.up();
  query.press_end = contact::PressEnd::kFirst;  // the removal starts at the assembled pose
  return query;
}

contact::ContactResult ContactExecutabilityCheck::FindContact(std::size_t part, PartSet others,
                                                              const Removal& removal) const {
  return planner_->Plan(Query(part, others, removal));
}

contact::ContactReport ContactExecutabilityCheck::Report(std::size_t part, PartSet others,
                                                         const Removal& removal,
                                                         std::size_t max_grasps) const {
  return planner_->Report(Query(part, others, removal), max_grasps);
}

bool ContactExecutabilityCheck::IsExecutable(std::size_t part, PartSet others,
                                             const Removal& removal) const {
  const contact::ContactResult result = FindContact(part, others, removal);
  switch (result.status) {
    case contact::ContactStatus::kGrasp:
      ++grasps_;
      return true;
    case contact::ContactStatus::kSuction:
      ++suctions_;
      return true;
    case contact::ContactStatus::kPush:
      ++pushes_;
      return true;
    case contact::ContactStatus::kNone:
      ++rejections_;
      return false;
  }
  return false;
}

}  // namespace assemble::disassembly
