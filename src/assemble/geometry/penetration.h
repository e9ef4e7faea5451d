#pragma once

#include <Eigen/Geometry>

#include "assemble/geometry/assembly.h"

namespace assemble::geometry {

/// Penetration depth of two posed parts, measured on their signed distance fields: the largest
/// depth of a point of either surface (its vertices plus `samples_per_part` area-uniform samples)
/// inside the other part. 0 when they only touch or are apart. Points deeper than a field's
/// interior band get their exact depth from an FCL point-to-surface distance (at most 256 of
/// them), so deep overlaps are measured too. Accuracy about a tenth of a voxel near the surface,
/// otherwise limited by the sample spacing. Builds both parts' SDFs and BVHs if needed.
double PenetrationDepth(const PartGeometry& a, const Eigen::Isometry3d& X_WA, const PartGeometry& b,
                        const Eigen::Isometry3d& X_WB, std::size_t samples_per_part = 4096);

/// Penetration-tolerant overlap test: true when A and B overlap by more than `epsilon` (length
/// units). Touching parts and overlaps up to epsilon give false. FCL answers first whether the
/// surfaces cross at all (cheap when they do not); only then are the SDF depths measured.
bool OverlapsMoreThan(const PartGeometry& a, const Eigen::Isometry3d& X_WA, const PartGeometry& b,
                      const Eigen::Isometry3d& X_WB, double epsilon);

}  // namespace assemble::geometry
