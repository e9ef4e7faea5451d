#include "assemble/io/json_util.h"

#include <cmath>

#include "assemble/common/error.h"

namespace assemble::io::internal {

nlohmann::json PoseToJson(const Eigen::Isometry3d& X) {
  nlohmann::json rows = nlohmann::json::array();
  const Eigen::Matrix4d m = X.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

Eigen::Isometry3d PoseFromJson(const nlohmann::json& value, const std::string& context) {
  if (!value.is_array() || value.size() != 4) {
    throw InputError(context + ": a pose must be a 4x4 array of numbers");
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const nlohmann::json& row = value[static_cast<std::size_t>(r)];
    if (!row.is_array() || row.size() != 4) {
      throw InputError(context + ": a pose must be a 4x4 array of numbers");
    }
    for (int c = 0; c < 4; ++c) {
      const nlohmann::json& x = row[static_cast<std::size_t>(c)];
      if (!x.is_number()) throw InputError(context + ": a pose must be a 4x4 array of numbers");
      m(r, c) = x.get<double>();
      if (!std::isfinite(m(r, c))) {
        throw InputError(fmt::format("{}: pose entry [{}][{}] is not finite", context, r, c));
      }
    }
  }
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw InputError(context + ": the pose's last row must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0) {
    throw InputError(context + ": the pose's rotation is not a rotation matrix (scale, shear or "
                               "mirror are not allowed)");
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  // Re-orthonormalise so that tiny input rounding does not accumulate downstream.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  X.linear() = svd.matrixU() * svd.matrixV().transpose();
  X.translation() = m.topRightCorner<3, 1>();
  return X;
}

Eigen::Vector3d Vector3FromJson(const nlohmann::json& value, const std::string& context) {
  if (!value.is_array() || value.size() != 3 || !value[0].is_number() || !value[1].is_number() ||
      !value[2].is_number()) {
    throw InputError(context + ": expected [x, y, z] numbers");
  }
  const Eigen::Vector3d v(value[0].get<double>(), value[1].get<double>(), value[2].get<double>());
  if (!v.allFinite()) throw InputError(context + ": non-finite value");
  return v;
}

nlohmann::json ToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace assemble::io::internal
