#pragma once

#include <Eigen/Geometry>

#include "assemble/geometry/assembly.h"

namespace assemble::geometry {

/// Penetration depth of two posed parts, measured on their signed distance fields: the largest
/// depth of a point of either surface (its vertices plus `samples_per_part` area-uniform samples)
/// inside the other part. 0 when they only touch or are apart. Saturates at the fields' interior
/// band (SdfOptions::interior_band_relative of a part's size). Accuracy about a tenth of a voxel.
/// Builds both parts' SDFs if needed. `saturated` (optional) is set when the deepest point reached
/// the band's edge, i.e. the true depth may be larger.
double PenetrationDepth(const PartGeometry& a, const Eigen::Isometry3d& X_WA, const PartGeometry& b,
                        const Eigen::Isometry3d& X_WB, std::size_t samples_per_part = 4096,
                        bool* saturated = nullptr);

}  // namespace assemble::geometry
