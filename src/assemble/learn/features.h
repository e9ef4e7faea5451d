#pragma once

// From a dataset record and a partial assembly to one network input, in plain Eigen: the
// normalization and augmentation of the paper (target re-centred and scaled into the unit ball,
// random rotation, jitter), applied consistently to the pose-regression targets.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "assemble/common/rng.h"
#include "assemble/dataset/sample.h"
#include "assemble/learn/config.h"

namespace assemble::learn {

struct AugmentOptions {
  /// Random rotation about the blueprint's up axis (+z in dataset records; gravity and the
  /// table stay where they are, which feasibility depends on).
  bool rotate = true;
  double jitter_sigma = 0.005;  ///< Gaussian jitter of every point, in unit-ball units
  double jitter_clip = 0.02;
};

/// One network input. Frame: the *model frame* p_M = R (p_B - center) / scale, where p_B is a
/// point in the blueprint frame; the target lies inside the unit ball. Part clouds stay in their
/// canonical frames, scaled by 1 / scale.
struct PastExample {
  dataset::PointCloud target;              ///< N_t x 6, model frame
  std::vector<dataset::PointCloud> parts;  ///< per remaining part, N_r x 6, canonical / scale
  std::vector<float> labels;               ///< y_i per part (empty: unknown)
  /// Per part: its pose (canonical/scale -> model frame) as translation + axis-angle (empty:
  /// unknown).
  std::vector<dataset::PoseVector> poses;
  /// Per target point: the index in `parts` of the part it lies on, or -1 when it lies on an
  /// assembled part (empty: unknown). The Seg-PAST target.
  std::vector<int> segment;
  bool pose_only = false;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  float scale = 1;
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
};

/// Per target point of `record`, the part whose posed cloud holds its nearest point (brute force;
/// once per record). The Seg-PAST labels.
std::vector<int> TargetOwners(const dataset::BlueprintRecord& record);

/// The input for the partial assembly whose remaining parts are `remaining` (ascending or not:
/// the order is kept). `labels` (same length or empty) and `owners` (TargetOwners or empty) are
/// carried along. With `rng` the clouds are subsampled at random and augmented; without it they
/// are subsampled evenly and not augmented (evaluation and inference: deterministic).
PastExample MakeExample(const dataset::BlueprintRecord& record,
                        const std::vector<std::uint32_t>& remaining,
                        const std::vector<float>& labels, const std::vector<int>& owners,
                        const PastConfig& config, Rng* rng, const AugmentOptions& augment = {});

/// A pose predicted in the model frame of `example`, back in the blueprint frame.
dataset::PoseVector ToBlueprintPose(const PastExample& example, const dataset::PoseVector& pose);

/// The angle in radians between two axis-angle rotations.
double RotationAngleBetween(const Eigen::Vector3f& a, const Eigen::Vector3f& b);

}  // namespace assemble::learn
