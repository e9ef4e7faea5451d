#pragma once

// Building a dataset record from an assembly and from the disassembly planner's state graph.
// Shared by the dataset writer and the learned sequencer (which needs the same clouds at plan time).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "assemble/dataset/sample.h"
#include "assemble/disassembly/planner.h"
#include "assemble/geometry/assembly.h"

namespace assemble::dataset {

struct CloudOptions {
  std::size_t target_points = 1024;  ///< N_t, over the whole blueprint
  std::size_t part_points = 512;     ///< N_r, per part
  std::uint64_t seed = 0;
};

/// The canonical frame of part `index` in its own part frame: origin at the centre of mass, axes
/// the principal inertia axes (ascending moments, canonical signs; see MassProperties).
Eigen::Isometry3d CanonicalFrame(const geometry::Assembly& assembly, std::size_t index);

/// A record's geometry: id (the assembly's name), units, num_parts, target (N_t points spread
/// over the parts in proportion to their surface areas, at the assembled poses), part clouds in
/// canonical frames (evenly spread samples) and assembled poses. Labels are left empty.
/// Deterministic for a seed.
BlueprintRecord MakeBlueprintGeometry(const geometry::Assembly& assembly,
                                      const CloudOptions& options = {});

/// Fills `feasible_states`, `next_parts` and `num_sequences` from an enumeration result (which
/// must be solved: `enumerate_all` and status kSolved; throws PreconditionError otherwise).
/// A partial assembly A is feasible when it is a state the planner reached from the full set and
/// it can itself be taken apart to a single part (or A is empty and some sequence exists); part i
/// may go next from A when A ∪ {i} was reached and i is one of its `feasible_next` parts.
void SetLabels(const disassembly::DisassemblyResult& result, BlueprintRecord* record);

/// One sample per feasible partial assembly with at least one remaining part, in the order of
/// `feasible_states`. A two-part blueprint's samples are marked pose_only.
std::vector<Sample> MakeSamples(const BlueprintRecord& record, std::uint32_t blueprint_index);

/// Pose vector (translation, axis-angle) of a rigid transform, and back.
PoseVector ToPoseVector(const Eigen::Isometry3d& pose);
Eigen::Isometry3d FromPoseVector(const PoseVector& pose);

}  // namespace assemble::dataset
