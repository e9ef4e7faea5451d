#pragma once

// The data contract between the dataset writer (`assemble dataset`), its reader and the learned
// sequencer (PAST). Plain Eigen and STL types only: no HDF5 or torch here.
//
// Terms (the paper's, in assembly order): a *partial assembly* A is the set of parts already
// assembled; the *remaining* parts are the others. A is *feasible* when it can be built part by
// part from nothing and the rest can still be added to reach the whole blueprint. For a feasible A
// and a remaining part i, the label y_i is 1 when adding i next keeps it feasible. All of this
// comes exactly from the disassembly planner's state graph (enumeration mode): a disassembly state
// S (parts present) with part i in `feasible_next` means "A = S \ {i} is feasible and i may go in
// next from A".

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace assemble::dataset {

/// Points with normals, one row per point: x y z nx ny nz (the blueprint's length units, unit
/// normals).
using PointCloud = Eigen::Matrix<float, Eigen::Dynamic, 6, Eigen::RowMajor>;

/// A part's assembled pose: translation (blueprint units) then axis-angle rotation (radians), the rigid
/// transform taking the part's canonical frame to the blueprint frame.
using PoseVector = Eigen::Matrix<float, 6, 1>;

/// A bit set of part indices (at most 64 parts), bit i = part i of the blueprint.
using PartBits = std::uint64_t;

/// Everything stored for one blueprint.
struct BlueprintRecord {
  std::string id;       ///< unique in a dataset (the blueprint folder's name)
  std::string family;   ///< generator family, or "real" / "" for other sources
  std::string units;    ///< length units as the input states them: "m", "cm", "mm", "unknown"
  std::uint32_t num_parts = 0;
  /// N_t points sampled over all parts at their assembled poses, in the blueprint frame.
  PointCloud target;
  /// Per part: N_r points in the part's own canonical frame (centre of mass at the origin, axes
  /// the principal inertia axes, signs fixed deterministically).
  std::vector<PointCloud> part_clouds;
  /// Per part: its assembled pose (canonical frame -> blueprint frame).
  std::vector<PoseVector> poses;
  /// The feasible partial assemblies, each with the parts that may go in next (both bit sets),
  /// sorted by `feasible_states`. The empty assembly (0) is included when at least one sequence
  /// exists: its next parts are the possible first (base) parts.
  std::vector<PartBits> feasible_states;
  std::vector<PartBits> next_parts;
  double num_sequences = 0;  ///< feasible assembly sequences in total
};

/// One training sample: a blueprint and one feasible partial assembly of it.
struct Sample {
  std::uint32_t blueprint = 0;  ///< index of the blueprint in its dataset
  PartBits assembled = 0;       ///< the feasible partial assembly A
  std::vector<std::uint32_t> remaining;  ///< parts not in A, ascending
  std::vector<float> labels;    ///< y_i for each remaining part, same order
  bool pose_only = false;       ///< two-part blueprint: used for pose regression only
};

}  // namespace assemble::dataset
