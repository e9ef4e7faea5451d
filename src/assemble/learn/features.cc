#include "assemble/learn/features.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

#include "assemble/common/error.h"

namespace assemble::learn {
namespace {

using dataset::PointCloud;

// `count` row indices of a cloud with `rows` rows: evenly strided (deterministic) or a random
// draw without replacement (with replacement when the cloud is smaller than `count`).
std::vector<Eigen::Index> PickRows(Eigen::Index rows, int count, Rng* rng) {
  std::vector<Eigen::Index> picked(count);
  if (rng == nullptr) {
    for (int i = 0; i < count; ++i) picked[i] = static_cast<Eigen::Index>((i * rows) / count);
    return picked;
  }
  if (rows >= count) {
    // Partial Fisher-Yates over the row indices.
    std::vector<Eigen::Index> all(rows);
    for (Eigen::Index i = 0; i < rows; ++i) all[i] = i;
    for (int i = 0; i < count; ++i) {
      const auto j = static_cast<Eigen::Index>(i + rng->UniformIndex(rows - i));
      std::swap(all[i], all[j]);
      picked[i] = all[i];
    }
  } else {
    for (int i = 0; i < count; ++i) picked[i] = static_cast<Eigen::Index>(rng->UniformIndex(rows));
  }
  return picked;
}

float Gaussian(Rng& rng) {
  // Box-Muller from the project's own uniform draws (portable across standard libraries).
  const double u1 = std::max(rng.Uniform(), 1e-300);
  const double u2 = rng.Uniform();
  return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2));
}

float Jitter(Rng* rng, const AugmentOptions& augment) {
  if (rng == nullptr || augment.jitter_sigma <= 0) return 0;
  const float clip = static_cast<float>(augment.jitter_clip);
  return std::clamp(static_cast<float>(augment.jitter_sigma) * Gaussian(*rng), -clip, clip);
}

Eigen::Matrix3f AxisAngleMatrix(const Eigen::Vector3f& r) {
  const float angle = r.norm();
  if (!(angle > 0)) return Eigen::Matrix3f::Identity();
  return Eigen::AngleAxisf(angle, r / angle).toRotationMatrix();
}

Eigen::Vector3f MatrixAxisAngle(const Eigen::Matrix3f& R) {
  const Eigen::AngleAxisf aa(R);
  return aa.axis() * aa.angle();
}

}  // namespace

std::vector<int> TargetOwners(const dataset::BlueprintRecord& record) {
  const std::size_t n = record.part_clouds.size();
  ASSEMBLE_THROW_UNLESS(record.poses.size() == n, "record {}: {} poses for {} part clouds",
                        record.id, record.poses.size(), n);
  std::vector<Eigen::Matrix3Xf> posed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3f R = AxisAngleMatrix(record.poses[i].tail<3>());
    const Eigen::Vector3f t = record.poses[i].head<3>();
    posed[i] = (R * record.part_clouds[i].leftCols<3>().transpose()).colwise() + t;
  }
  std::vector<int> owners(record.target.rows(), -1);
  for (Eigen::Index j = 0; j < record.target.rows(); ++j) {
    const Eigen::Vector3f p = record.target.row(j).head<3>().transpose();
    float best = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      if (posed[i].cols() == 0) continue;
      const float d = (posed[i].colwise() - p).colwise().squaredNorm().minCoeff();
      if (d < best) {
        best = d;
        owners[j] = static_cast<int>(i);
      }
    }
  }
  return owners;
}

PastExample MakeExample(const dataset::BlueprintRecord& record,
                        const std::vector<std::uint32_t>& remaining,
                        const std::vector<float>& labels, const std::vector<int>& owners,
                        const PastConfig& config, Rng* rng, const AugmentOptions& augment) {
  ASSEMBLE_THROW_UNLESS(record.target.rows() > 0, "record {}: empty target cloud", record.id);
  ASSEMBLE_THROW_UNLESS(labels.empty() || labels.size() == remaining.size(),
                        "record {}: {} labels for {} remaining parts", record.id, labels.size(),
                        remaining.size());
  PastExample ex;
  // Normalization from the whole stored target cloud (so it does not depend on the subsample).
  const Eigen::MatrixXf xyz = record.target.leftCols<3>();
  ex.center = xyz.colwise().mean().transpose();
  const float radius = (xyz.rowwise() - ex.center.transpose()).rowwise().norm().maxCoeff();
  ex.scale = radius > 0 ? radius : 1.0f;
  if (rng != nullptr && augment.rotate) {
    ex.rotation = Eigen::AngleAxisf(static_cast<float>(rng->Uniform(0, 2 * std::numbers::pi)),
                                    Eigen::Vector3f::UnitZ())
                      .toRotationMatrix();
  }
  const Eigen::Matrix3f& R = ex.rotation;

  const std::vector<Eigen::Index> target_rows =
      PickRows(record.target.rows(), config.target_points, rng);
  ex.target.resize(config.target_points, 6);
  for (int k = 0; k < config.target_points; ++k) {
    const auto row = record.target.row(target_rows[k]);
    const Eigen::Vector3f p = R * ((row.head<3>().transpose() - ex.center) / ex.scale);
    ex.target.row(k).head<3>() = p.transpose();
    ex.target.row(k).tail<3>() = (R * row.tail<3>().transpose()).transpose();
    for (int c = 0; c < 3; ++c) ex.target(k, c) += Jitter(rng, augment);
  }

  std::vector<int> slot_of_part(record.num_parts, -1);
  for (std::size_t s = 0; s < remaining.size(); ++s) {
    const std::uint32_t part = remaining[s];
    ASSEMBLE_THROW_UNLESS(part < record.part_clouds.size() && part < record.poses.size(),
                          "record {}: part {} out of range", record.id, part);
    slot_of_part[part] = static_cast<int>(s);
    const PointCloud& source = record.part_clouds[part];
    ASSEMBLE_THROW_UNLESS(source.rows() > 0, "record {}: part {} has an empty cloud", record.id,
                          part);
    const std::vector<Eigen::Index> rows = PickRows(source.rows(), config.part_points, rng);
    PointCloud cloud(config.part_points, 6);
    for (int k = 0; k < config.part_points; ++k) {
      cloud.row(k) = source.row(rows[k]);
      cloud.row(k).head<3>() /= ex.scale;
      for (int c = 0; c < 3; ++c) cloud(k, c) += Jitter(rng, augment);
    }
    ex.parts.push_back(std::move(cloud));
    // The pose in the model frame: rotation R R_i, translation R (t_i - center) / scale.
    const dataset::PoseVector& pose = record.poses[part];
    dataset::PoseVector p;
    p.head<3>() = R * ((pose.head<3>() - ex.center) / ex.scale);
    p.tail<3>() = MatrixAxisAngle(R * AxisAngleMatrix(pose.tail<3>()));
    ex.poses.push_back(p);
  }
  ex.labels = labels;
  if (!owners.empty()) {
    ASSEMBLE_THROW_UNLESS(owners.size() == static_cast<std::size_t>(record.target.rows()),
                          "record {}: {} owners for {} target points", record.id, owners.size(),
                          record.target.rows());
    ex.segment.resize(config.target_points);
    for (int k = 0; k < config.target_points; ++k) {
      const int owner = owners[target_rows[k]];
      ex.segment[k] = owner >= 0 && owner < static_cast<int>(slot_of_part.size())
                          ? slot_of_part[owner]
                          : -1;
    }
  }
  return ex;
}

dataset::PoseVector ToBlueprintPose(const PastExample& example, const dataset::PoseVector& pose) {
  const Eigen::Matrix3f Rt = example.rotation.transpose();
  dataset::PoseVector out;
  out.head<3>() = Rt * pose.head<3>() * example.scale + example.center;
  out.tail<3>() = MatrixAxisAngle(Rt * AxisAngleMatrix(pose.tail<3>()));
  return out;
}

double RotationAngleBetween(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const Eigen::Matrix3d Ra = AxisAngleMatrix(a).cast<double>();
  const Eigen::Matrix3d Rb = AxisAngleMatrix(b).cast<double>();
  return Eigen::AngleAxisd(Ra.transpose() * Rb).angle();
}

}  // namespace assemble::learn
