#pragma once

#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

/// JSON helpers shared by the io readers and writers (internal to io and cli: keeps nlohmann out
/// of the other modules' headers).
namespace assemble::io::internal {

/// 4x4 row-major nested array `[[r00,r01,r02,tx],…,[0,0,0,1]]`.
nlohmann::json PoseToJson(const Eigen::Isometry3d& X);
/// Parses a 4x4 rigid pose. Throws InputError "`context`: …" when it is not a 4x4 array of finite
/// numbers, its last row is not 0 0 0 1, or its rotation is not orthonormal with determinant +1
/// (tolerance 1e-6).
Eigen::Isometry3d PoseFromJson(const nlohmann::json& value, const std::string& context);
/// [x, y, z] of finite numbers; throws InputError otherwise.
Eigen::Vector3d Vector3FromJson(const nlohmann::json& value, const std::string& context);
nlohmann::json ToJson(const Eigen::Vector3d& v);

}  // namespace assemble::io::internal
