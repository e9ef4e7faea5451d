#include "assemble/dataset/blueprint.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <Eigen/Geometry>

#include <fmt/format.h>

#include "assemble/common/error.h"
#include "assemble/geometry/sampling.h"

namespace assemble::dataset {
namespace {

using disassembly::PartSet;

// Largest-remainder split of `total` points over parts in proportion to `weights` (deterministic).
std::vector<std::size_t> Apportion(const std::vector<double>& weights, std::size_t total) {
  const double sum = std::accumulate(weights.begin(), weights.end(), 0.0);
  std::vector<std::size_t> counts(weights.size(), 0);
  if (weights.empty() || !(sum > 0)) return counts;
  std::vector<std::pair<double, std::size_t>> remainders;
  std::size_t given = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double exact = total * weights[i] / sum;
    counts[i] = static_cast<std::size_t>(std::floor(exact));
    given += counts[i];
    remainders.push_back({exact - counts[i], i});
  }
  std::stable_sort(remainders.begin(), remainders.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t k = 0; given < total && k < remainders.size(); ++k, ++given) {
    ++counts[remainders[k].second];
  }
  return counts;
}

}  // namespace

Eigen::Isometry3d CanonicalFrame(const geometry::Assembly& assembly, std::size_t index) {
  const geometry::MassProperties& mass = assembly.geometry(index).mass_properties();
  Eigen::Isometry3d X_PC = Eigen::Isometry3d::Identity();
  X_PC.linear() = mass.principal_axes;
  X_PC.translation() = mass.center_of_mass;
  return X_PC;
}

PoseVector ToPoseVector(const Eigen::Isometry3d& pose) {
  const Eigen::AngleAxisd axis_angle(pose.rotation());
  PoseVector v;
  v.head<3>() = pose.translation().cast<float>();
  v.tail<3>() = (axis_angle.axis() * axis_angle.angle()).cast<float>();
  return v;
}

Eigen::Isometry3d FromPoseVector(const PoseVector& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = pose.head<3>().cast<double>();
  const Eigen::Vector3d r = pose.tail<3>().cast<double>();
  const double angle = r.norm();
  if (angle > 0) X.linear() = Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
  return X;
}

BlueprintRecord MakeBlueprintGeometry(const geometry::Assembly& assembly,
                                      const CloudOptions& options) {
  const std::size_t n = assembly.num_parts();
  ASSEMBLE_THROW_UNLESS(n <= disassembly::kMaxParts, "at most 64 parts");
  BlueprintRecord record;
  record.id = assembly.name();
  record.units = geometry::ToString(assembly.units());
  record.num_parts = static_cast<std::uint32_t>(n);
  std::vector<double> areas(n);
  for (std::size_t i = 0; i < n; ++i) areas[i] = assembly.part(i).mesh.SurfaceArea();
  const std::vector<std::size_t> target_counts = Apportion(areas, options.target_points);
  record.target.resize(0, 6);
  std::vector<PointCloud> target_pieces;
  for (std::size_t i = 0; i < n; ++i) {
    const geometry::Part& part = assembly.part(i);
    const Eigen::Isometry3d X_PC = CanonicalFrame(assembly, i);
    const Eigen::Isometry3d X_CP = X_PC.inverse();
    // Part cloud, canonical frame.
    const geometry::SurfaceSamples even =
        geometry::SampleSurfaceEven(part.mesh, options.part_points, options.seed + 7919 * i);
    PointCloud cloud(even.size(), 6);
    for (std::size_t k = 0; k < even.size(); ++k) {
      cloud.row(k).head<3>() = (X_CP * even.points[k]).cast<float>().transpose();
      cloud.row(k).tail<3>() = (X_CP.linear() * even.normals[k]).cast<float>().transpose();
    }
    record.part_clouds.push_back(std::move(cloud));
    record.poses.push_back(ToPoseVector(part.X_WP * X_PC));
    // This part's share of the target cloud, blueprint frame.
    const geometry::SurfaceSamples uniform = geometry::SampleSurfaceUniform(
        part.mesh, target_counts[i], options.seed + 104729 + 7919 * i);
    PointCloud piece(uniform.size(), 6);
    for (std::size_t k = 0; k < uniform.size(); ++k) {
      piece.row(k).head<3>() = (part.X_WP * uniform.points[k]).cast<float>().transpose();
      piece.row(k).tail<3>() = (part.X_WP.linear() * uniform.normals[k]).cast<float>().transpose();
    }
    target_pieces.push_back(std::move(piece));
  }
  Eigen::Index rows = 0;
  for (const PointCloud& piece : target_pieces) rows += piece.rows();
  record.target.resize(rows, 6);
  Eigen::Index row = 0;
  for (const PointCloud& piece : target_pieces) {
    record.target.middleRows(row, piece.rows()) = piece;
    row += piece.rows();
  }
  return record;
}

void SetLabels(const disassembly::DisassemblyResult& result, BlueprintRecord* record) {
  ASSEMBLE_THROW_UNLESS(record != nullptr, "record must not be null");
  ASSEMBLE_THROW_UNLESS(result.status == disassembly::PlanStatus::kSolved && !result.states.empty(),
                 "labels need a solved enumeration (enumerate_all)");
  const std::size_t n = record->num_parts;
  std::unordered_map<PartSet, const disassembly::StateInfo*> reached;
  for (const disassembly::StateInfo& info : result.states) reached[info.parts] = &info;
  // Partial assembly A (parts present after some removals) -> parts that may go next.
  std::unordered_map<PartSet, PartBits> next;
  for (const disassembly::StateInfo& info : result.states) {
    if (info.sequences <= 0) continue;  // reached but cannot be finished: not feasible
    if (disassembly::Count(info.parts) == 1) next.try_emplace(0, 0).first->second |= info.parts;
    for (std::size_t p : info.feasible_next) {
      next.try_emplace(info.parts & ~disassembly::Bit(p), 0).first->second |= disassembly::Bit(p);
    }
  }
  record->feasible_states.clear();
  record->next_parts.clear();
  std::vector<PartBits> states;
  for (const auto& [state, parts] : next) states.push_back(state);
  std::sort(states.begin(), states.end());
  for (PartBits state : states) {
    if (disassembly::Count(state) >= static_cast<int>(n)) continue;
    record->feasible_states.push_back(state);
    record->next_parts.push_back(next[state]);
  }
  record->num_sequences = result.num_sequences;
}

std::vector<Sample> MakeSamples(const BlueprintRecord& record, std::uint32_t blueprint_index) {
  ASSEMBLE_THROW_UNLESS(record.feasible_states.size() == record.next_parts.size(),
                 "feasible_states and next_parts differ in length");
  std::vector<Sample> samples;
  for (std::size_t k = 0; k < record.feasible_states.size(); ++k) {
    Sample sample;
    sample.blueprint = blueprint_index;
    sample.assembled = record.feasible_states[k];
    for (std::uint32_t i = 0; i < record.num_parts; ++i) {
      if ((sample.assembled >> i) & 1u) continue;
      sample.remaining.push_back(i);
      sample.labels.push_back(((record.next_parts[k] >> i) & 1u) ? 1.0f : 0.0f);
    }
    if (sample.remaining.empty()) continue;
    sample.pose_only = record.num_parts == 2;
    samples.push_back(std::move(sample));
  }
  return samples;
}

}  // namespace assemble::dataset
