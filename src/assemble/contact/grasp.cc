#include "assemble/contact/grasp.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "assemble/common/error.h"
#include "assemble/contact/grasp_quality.h"
#include "assemble/geometry/ray_cast.h"
#include "assemble/geometry/primitives.h"

namespace assemble::contact {

namespace {

enum class PairOutcome { kKept, kNoExit, kOutsideCone, kOutsideOpening };

}  // namespace

PartFrameData ComputePartFrameData(const geometry::TriangleMesh& mesh,
                                   const Eigen::Vector3d& center_of_mass) {
  PartFrameData data;
  data.center_of_mass = center_of_mass;
  double farthest = 0;
  for (const Eigen::Vector3d& v : mesh.vertices)
    farthest = std::max(farthest, (v - center_of_mass).norm());
  ASSEMBLE_THROW_UNLESS(farthest > 0, "a part with no extent has no characteristic length");
  data.characteristic_length = farthest;
  return data;
}

FrictionModel FingerFriction(const Gripper& gripper) {
  FrictionModel friction;
  friction.mu = gripper.mu;
  friction.torsional_coefficient = gripper.torsional_coefficient();
  friction.cone_edges = gripper.cone_edges;
  return friction;
}

namespace {

std::vector<GraspContact> PairContacts(const GraspPair& pair) {
  return {GraspContact{pair.points[0], -pair.normals[0]},
          GraspContact{pair.points[1], -pair.normals[1]}};
}

}  // namespace

double PairEpsilon(const GraspPair& pair, const FrictionModel& friction,
                   const PartFrameData& frame) {
  return GraspEpsilon(PairContacts(pair), friction, frame.center_of_mass,
                      frame.characteristic_length);
}

double PairEpsilonUpperBound(const GraspPair& pair, const FrictionModel& friction,
                             const PartFrameData& frame) {
  return FerrariCannyUpperBound(GraspWrenches(PairContacts(pair), friction, frame.center_of_mass,
                                              frame.characteristic_length));
}

std::vector<GraspPair> FindAntipodalPairs(const geometry::TriangleMesh& mesh,
                                          const geometry::SurfaceSamples& samples,
                                          const Gripper& gripper, const PartFrameData& frame,
                                          double duplicate_distance, AntipodalStats* stats) {
  AntipodalStats local;
  std::vector<GraspPair> pairs =
      FindAntipodalCandidates(mesh, samples, gripper, duplicate_distance, &local);
  // ε per pair, in parallel.
  const FrictionModel friction = FingerFriction(gripper);
  tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t k) {
    pairs[k].epsilon = PairEpsilon(pairs[k], friction, frame);
  });
  const auto closed_end = std::partition(pairs.begin(), pairs.end(),
                                         [](const GraspPair& pair) { return pair.epsilon > 0; });
  local.no_closure = static_cast<std::size_t>(pairs.end() - closed_end);
  pairs.erase(closed_end, pairs.end());
  std::sort(pairs.begin(), pairs.end(), RanksBefore);
  local.pairs = pairs.size();
  if (stats) *stats = local;
  return pairs;
}

std::vector<GraspPair> FindAntipodalCandidates(const geometry::TriangleMesh& mesh,
                                               const geometry::SurfaceSamples& samples,
                                               const Gripper& gripper, double duplicate_distance,
                                               AntipodalStats* stats) {
  const std::size_t n = samples.size();
  const geometry::MeshRayCaster caster(mesh);
  const double diagonal = mesh.Diagonal();
  const double t_min = 1e-9 * diagonal;
  const double t_max = 2 * diagonal;
  // The line between the contacts lies inside the cone at the exit when its angle to the exit's
  // inward normal is at most atan μ, i.e. cos ≥ 1 / sqrt(1 + μ²).
  const double min_cos = 1.0 / std::sqrt(1.0 + gripper.mu * gripper.mu);

  // 1. Rays in parallel, into per-sample slots. From each sample the ray is followed through
  //    every crossing up to the largest opening: the first exit gives the pair across the part's
  //    local thickness; the farthest exit within the opening (when it is another one) gives the
  //    pair across the whole part, e.g. across a gear's teeth or a tube, where the line between the
  //    contacts leaves and re-enters the solid but the fingers still touch only its two ends.
  constexpr int kMaxCrossings = 64;
  std::vector<std::array<std::optional<GraspPair>, 2>> found(n);
  std::vector<PairOutcome> outcome(n, PairOutcome::kNoExit);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    const Eigen::Vector3d& p = samples.points[i];
    const Eigen::Vector3d& n_p = samples.normals[i];
    const Eigen::Vector3d direction = -n_p;
    std::vector<geometry::MeshRayCaster::Hit> exits;
    double t = t_min;
    for (int crossing = 0; crossing < kMaxCrossings; ++crossing) {
      const std::optional<geometry::MeshRayCaster::Hit> hit = caster.Cast(p, direction, t, t_max);
      if (!hit) break;
      const bool is_exit = mesh.FaceNormal(static_cast<std::size_t>(hit->face)).dot(direction) > 0;
      if (crossing == 0 && !is_exit) return;  // entered another shell, or an inverted face
      if (is_exit) exits.push_back(*hit);
      if (hit->distance > gripper.max_opening) break;
      t = hit->distance + t_min;
    }
    if (exits.empty()) return;
    // The first exit decides the sample's outcome; the farthest exit within the opening is an
    // extra pair when it passes too.
    auto make = [&](const geometry::MeshRayCaster::Hit& hit, PairOutcome* why) -> std::optional<GraspPair> {
      const Eigen::Vector3d n_q = mesh.FaceNormal(static_cast<std::size_t>(hit.face));
      if (n_q.dot(direction) < min_cos) {
        *why = PairOutcome::kOutsideCone;
        return std::nullopt;
      }
      if (hit.distance < gripper.min_opening || hit.distance > gripper.max_opening) {
        *why = PairOutcome::kOutsideOpening;
        return std::nullopt;
      }
      *why = PairOutcome::kKept;
      GraspPair pair;
      pair.points = {p, hit.point};
      pair.normals = {n_p, n_q};
      pair.width = hit.distance;
      pair.sample = static_cast<int>(i);
      return pair;
    };
    found[i][0] = make(exits.front(), &outcome[i]);
    std::size_t farthest = 0;
    for (std::size_t e = 1; e < exits.size(); ++e) {
      if (exits[e].distance <= gripper.max_opening) farthest = e;
    }
    if (farthest > 0) {
      PairOutcome ignored;
      found[i][1] = make(exits[farthest], &ignored);
    }
  });

  // 2. Drop reversed duplicates in sample order (an exit next to a later sample that casts back
  //    onto this sample gives the same grasp twice).
  AntipodalStats local;
  local.samples = n;
  std::vector<GraspPair> pairs;
  const double d2 = duplicate_distance * duplicate_distance;
  auto keep = [&](const GraspPair& candidate) {
    const bool duplicate = std::any_of(pairs.begin(), pairs.end(), [&](const GraspPair& kept) {
      return (kept.points[0] - candidate.points[1]).squaredNorm() <= d2 &&
             (kept.points[1] - candidate.points[0]).squaredNorm() <= d2;
    });
    if (duplicate) {
      ++local.duplicates;
    } else {
      pairs.push_back(candidate);
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    switch (outcome[i]) {
      case PairOutcome::kNoExit:
        ++local.no_exit;
        break;
      case PairOutcome::kOutsideCone:
        ++local.outside_cone;
        break;
      case PairOutcome::kOutsideOpening:
        ++local.outside_opening;
        break;
      case PairOutcome::kKept:
        break;
    }
    for (const std::optional<GraspPair>& pair : found[i]) {
      if (pair) keep(*pair);
    }
  }
  local.far_pairs = static_cast<std::size_t>(
      std::count_if(found.begin(), found.end(), [](const auto& f) { return f[1].has_value(); }));

  if (stats) *stats = local;
  return pairs;
}

std::optional<Eigen::Vector3d> ApproachAlong(const GraspPair& pair,
                                             const Eigen::Vector3d& direction_P) {
  const Eigen::Vector3d x = pair.axis();
  const Eigen::Vector3d z = direction_P - direction_P.dot(x) * x;
  if (!(z.norm() > 1e-6 * direction_P.norm())) return std::nullopt;
  return z.normalized();
}

Eigen::Isometry3d GraspFrame(const GraspPair& pair, int index, int count,
                             const Eigen::Vector2d& pad_offset,
                             const std::optional<Eigen::Vector3d>& aligned_P) {
  ASSEMBLE_THROW_UNLESS(count >= 1 && index >= 0 && (index < count || (index == count && aligned_P)),
                        "approach {} of {} does not exist", index, count);
  const Eigen::Vector3d x = pair.axis();
  Eigen::Vector3d z;
  if (index == count) {
    z = *aligned_P;
    ASSEMBLE_THROW_UNLESS(std::abs(z.dot(x)) < 1e-6 && std::abs(z.norm() - 1) < 1e-6,
                          "an aligned approach must be a unit vector across the closing axis");
  } else {
    Eigen::Vector3d t1, t2;
    OrthonormalTangents(x, &t1, &t2);
    const double angle = 2 * std::numbers::pi * index / count;
    z = std::cos(angle) * t1 + std::sin(angle) * t2;
  }
  Eigen::Isometry3d X_PG = Eigen::Isometry3d::Identity();
  X_PG.linear().col(0) = x;
  X_PG.linear().col(1) = z.cross(x);
  X_PG.linear().col(2) = z;
  ASSEMBLE_THROW_UNLESS(pad_offset.allFinite(), "pad offset must be finite");
  X_PG.translation() =
      0.5 * (pair.points[0] + pair.points[1]) - pad_offset.x() * X_PG.linear().col(1) -
      pad_offset.y() * z;
  return X_PG;
}

std::array<ToolBox, 3> GripperBoxes(const GraspPair& pair, const Eigen::Isometry3d& X_PG,
                                    const Gripper& gripper) {
  const Eigen::Vector3d x = X_PG.linear().col(0);
  const Eigen::Vector3d y = X_PG.linear().col(1);
  const Eigen::Vector3d z = X_PG.linear().col(2);
  const double half_w = gripper.pad_width / 2;
  const double half_h = gripper.pad_height / 2;
  // A pad offset (GraspFrame): the contacts lie this far from the pads' centres in y and z.
  const Eigen::Vector3d offset = 0.5 * (pair.points[0] + pair.points[1]) - X_PG.translation();
  const double reach_y = half_w + std::abs(y.dot(offset));
  const double reach_z = half_h + std::abs(z.dot(offset));
  // Set-back of a pad's inner face from its contact, along the closing axis: the pad's corners
  // (at most reach_y along y and reach_z along z from the contact) sit at
  // set_back·cos θ − reach_y|y·n| − reach_z|z·n| above the tangent plane (θ the angle between
  // the axis and the normal); make that the standoff.
  auto set_back = [&](const Eigen::Vector3d& normal) {
    const double cos_theta = std::max(std::abs(x.dot(normal)), 1e-3);
    return (gripper.standoff + reach_y * std::abs(y.dot(normal)) +
            reach_z * std::abs(z.dot(normal))) /
           cos_theta;
  };
  const double half_width = pair.width / 2;
  const double inner0 = -half_width - set_back(pair.normals[0]);  // finger 0's inner face, G's x
  const double inner1 = half_width + set_back(pair.normals[1]);
  const double t = gripper.finger_thickness;
  const double tip = half_h;
  const double base = half_h - gripper.finger_length;
  const double palm_half = std::max({gripper.max_opening / 2, -inner0, inner1}) + t;
  auto box = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    return ToolBox{X_PG * Eigen::Translation3d(0.5 * (lo + hi)), hi - lo};
  };
  return {box({inner0 - t, -half_w, base}, {inner0, half_w, tip}),
          box({inner1, -half_w, base}, {inner1 + t, half_w, tip}),
          box({-palm_half, -half_w, base - gripper.palm_thickness}, {palm_half, half_w, base})};
}

geometry::TriangleMesh GripperMesh(const GraspPair& pair, const Eigen::Isometry3d& X_PG,
                                   const Gripper& gripper) {
  geometry::TriangleMesh mesh;
  for (const ToolBox& b : GripperBoxes(pair, X_PG, gripper)) {
    mesh.Append(geometry::MakeBox(b.size).Transformed(b.X_PB));
  }
  return mesh;
}

Eigen::Isometry3d PusherPose(const Eigen::Vector3d& p_PC, const Eigen::Vector3d& n_P,
                             const Gripper& gripper) {
  const Eigen::Vector3d n = n_P.normalized();
  Eigen::Vector3d t1, t2;
  OrthonormalTangents(n, &t1, &t2);
  Eigen::Isometry3d X_PQ = Eigen::Isometry3d::Identity();
  X_PQ.linear().col(0) = t1;
  X_PQ.linear().col(1) = t2;
  X_PQ.linear().col(2) = n;
  X_PQ.translation() = p_PC + n * (gripper.standoff + gripper.pusher_length / 2);
  return X_PQ;
}

geometry::TriangleMesh PusherShape(const Gripper& gripper) {
  return geometry::MakeCylinder(gripper.pusher_radius, gripper.pusher_length, 16);
}

}  // namespace assemble::contact
