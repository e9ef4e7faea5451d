#include "assemble/contact/grasp.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <utility>

#include "assemble/common/error.h"
#include "assemble/contact/grasp_quality.h"
#include "assemble/geometry/primitives.h"
#include "assemble/geometry/ray_cast.h"

namespace assemble::contact {

namespace {

enum class PairOutcome { kKept, kNoExit, kOutsideCone, kOutsideOpening };

constexpr float kBlocked = std::numeric_limits<float>::infinity();
constexpr float kNothing = -std::numeric_limits<float>::infinity();

// A pad's inner face set back along the closing axis x from its contact (normal `normal`) so
// that its corners, at most reach_y along y and reach_z along z from the contact, clear the
// contact's tangent plane by the standoff: the corners sit at set_back·cos θ − reach_y|y·n| −
// reach_z|z·n| above the plane (θ the angle between the axis and the normal).
double TangentSetBack(const Eigen::Vector3d& normal, const Eigen::Vector3d& x,
                      const Eigen::Vector3d& y, const Eigen::Vector3d& z, double reach_y,
                      double reach_z, double standoff) {
  const double cos_theta = std::max(std::abs(x.dot(normal)), 1e-3);
  return (standoff + reach_y * std::abs(y.dot(normal)) + reach_z * std::abs(z.dot(normal))) /
         cos_theta;
}

// The farthest a pad's corner lies from its contact, over the pad offsets (kPadOffsetFractions).
double PadReach(double pad_width, double pad_height) {
  double reach = 0;
  for (std::size_t v = 0; v < kPadOffsetFractions.size(); ++v) {
    const Eigen::Vector2d offset = PadOffset(v, pad_width, pad_height);
    reach = std::max(reach, std::hypot(pad_width / 2 + std::abs(offset.x()),
                                       pad_height / 2 + std::abs(offset.y())));
  }
  return reach;
}

}  // namespace

namespace internal {

struct ReliefSurface {
  explicit ReliefSurface(const geometry::TriangleMesh& part)
      : mesh(part), caster(mesh), diagonal(mesh.Diagonal()) {}
  ReliefSurface(const ReliefSurface&) = delete;
  ReliefSurface& operator=(const ReliefSurface&) = delete;
  const geometry::TriangleMesh mesh;
  const geometry::MeshRayCaster caster;  // of `mesh`
  const double diagonal;
};

}  // namespace internal

namespace {

// The surface's height at lateral offset v (across the closing axis) from a contact (point c,
// outward normal n), towards its finger (direction `out`), above the plane through the contact
// across the axis: the first face a ray meets coming down along −out from just above the highest
// surface a pad may bridge there (the tangent plane plus max_slope·|v|, plus the standoff).
// kBlocked when the ray starts inside the part (the surface rises higher), kNothing when it meets
// nothing.
float ReliefHeight(const internal::ReliefSurface& surface, const PadRelief::Layout& layout,
                   const Eigen::Vector3d& c, const Eigen::Vector3d& n, const Eigen::Vector3d& out,
                   const Eigen::Vector3d& v) {
  const double plane = -v.dot(n) / out.dot(n);  // the tangent plane's height at v
  const double start = plane + layout.max_slope * v.norm() + layout.standoff;
  const std::optional<geometry::MeshRayCaster::Hit> hit =
      surface.caster.Cast(c + v + start * out, -out, 0, start + 2 * surface.diagonal);
  if (!hit) return kNothing;
  if (surface.mesh.FaceNormal(static_cast<std::size_t>(hit->face)).dot(out) < 0) return kBlocked;
  return static_cast<float>(start - hit->distance);
}

// One contact's map (rings × sectors heights, PadRelief), or empty when the surface around it
// rises nowhere above its tangent plane (by an eighth of the standoff) at 16 probes: 8 directions
// at half the pad's smaller side and at the grid's reach.
std::vector<float> ReliefMap(const internal::ReliefSurface& surface,
                             const PadRelief::Layout& layout, const Eigen::Vector3d& c,
                             const Eigen::Vector3d& n, const Eigen::Vector3d& out) {
  const auto lateral = [&](double r, double angle) {
    return Eigen::Vector3d(r * (std::cos(angle) * layout.u + std::sin(angle) * layout.w));
  };
  bool concave = false;
  for (const double r : {0.5 * std::min(layout.pad_width, layout.pad_height), layout.radius}) {
    for (int i = 0; i < 8 && !concave; ++i) {
      const Eigen::Vector3d v = lateral(r, 2 * std::numbers::pi * i / 8);
      const float h = ReliefHeight(surface, layout, c, n, out, v);
      concave = std::isfinite(h) && h + v.dot(n) / out.dot(n) > layout.standoff / 8;
    }
  }
  if (!concave) return {};
  std::vector<float> heights(static_cast<std::size_t>(layout.rings * layout.sectors));
  for (int j = 0; j < layout.rings; ++j) {
    for (int i = 0; i < layout.sectors; ++i) {
      heights[static_cast<std::size_t>(j * layout.sectors + i)] =
          ReliefHeight(surface, layout, c, n, out,
                       lateral(layout.radius * (j + 1) / layout.rings,
                               2 * std::numbers::pi * i / layout.sectors));
    }
  }
  return heights;
}

// A map's height at lateral offset v from its contact: bilinear in radius and angle between the
// four nodes around it (the contact itself is height 0); kBlocked when any of them is, the
// highest of them when some have no surface (a rim or an edge between them).
double MapHeight(const PadRelief::Layout& layout, const std::vector<float>& heights,
                 const Eigen::Vector3d& v) {
  const double q =
      std::min(v.norm() / layout.radius * layout.rings, static_cast<double>(layout.rings));
  const int j0 = std::min(static_cast<int>(q), layout.rings - 1);  // 0: the contact
  const double f = q - j0;
  double a = std::atan2(v.dot(layout.w), v.dot(layout.u)) / (2 * std::numbers::pi);
  if (a < 0) a += 1;
  const double s = a * layout.sectors;
  const int i0 = std::min(static_cast<int>(s), layout.sectors - 1);
  const int i1 = (i0 + 1) % layout.sectors;
  const double g = s - i0;
  const auto node = [&](int j, int i) -> double {
    return j == 0 ? 0.0 : heights[static_cast<std::size_t>((j - 1) * layout.sectors + i)];
  };
  const double h[4] = {node(j0, i0), node(j0, i1), node(j0 + 1, i0), node(j0 + 1, i1)};
  const double weight[4] = {(1 - f) * (1 - g), (1 - f) * g, f * (1 - g), f * g};
  double highest = -std::numeric_limits<double>::infinity(), sum = 0;
  bool missing = false;
  for (int m = 0; m < 4; ++m) {
    if (h[m] == kBlocked) return kBlocked;
    if (h[m] == kNothing) {
      missing = true;
      continue;
    }
    highest = std::max(highest, h[m]);
    sum += weight[m] * h[m];
  }
  return missing ? highest : sum;
}

// The extra set-back of each pad (GraspFrame) over GripperBoxes' tangent-plane one in the frame
// X_PG (before any shift): where contact k has a map, the highest surface under its pad's
// rectangle (9 × 9 points) plus the standoff, less the tangent-plane set-back; 0 where the
// rectangle meets a blocked node.
std::array<double, 2> ConcaveSetBacks(const GraspPair& pair, const Eigen::Isometry3d& X_PG,
                                      const Eigen::Vector2d& pad_offset) {
  std::array<double, 2> extra = {0, 0};
  const PadRelief::Layout& layout = pair.relief->layout();
  const std::array<std::vector<float>, 2>& maps = pair.relief->heights();
  const Eigen::Vector3d x = X_PG.linear().col(0);
  const Eigen::Vector3d y = X_PG.linear().col(1);
  const Eigen::Vector3d z = X_PG.linear().col(2);
  const double half_w = layout.pad_width / 2;
  const double half_h = layout.pad_height / 2;
  constexpr int kSteps = 8;
  for (int k = 0; k < 2; ++k) {
    const std::vector<float>& heights = maps[static_cast<std::size_t>(k)];
    if (heights.empty()) continue;
    const Eigen::Vector3d& n = pair.normals[static_cast<std::size_t>(k)];
    // The pad spans [−half_w, half_w] × [−half_h, half_h] about G's origin in (y, z); the
    // contact lies at the pad offset from it.
    double highest = -std::numeric_limits<double>::infinity();
    for (int a = 0; a <= kSteps && highest != kBlocked; ++a) {
      for (int b = 0; b <= kSteps && highest != kBlocked; ++b) {
        const Eigen::Vector3d v = (-half_w + 2 * half_w * a / kSteps - pad_offset.x()) * y +
                                  (-half_h + 2 * half_h * b / kSteps - pad_offset.y()) * z;
        highest = std::max(highest, MapHeight(layout, heights, v));
      }
    }
    if (!std::isfinite(highest)) continue;  // blocked, or no surface under the pad at all
    const double cos_theta = std::max(std::abs(x.dot(n)), 1e-3);
    const double needed = highest + layout.standoff / cos_theta;
    const double tangent = TangentSetBack(n, x, y, z, half_w + std::abs(pad_offset.x()),
                                          half_h + std::abs(pad_offset.y()), layout.standoff);
    extra[static_cast<std::size_t>(k)] = std::max(0.0, needed - tangent);
  }
  return extra;
}

}  // namespace

PadRelief::PadRelief(std::shared_ptr<const internal::ReliefSurface> surface,
                     const std::array<Eigen::Vector3d, 2>& points,
                     const std::array<Eigen::Vector3d, 2>& normals, const Layout& layout)
    : surface_(std::move(surface)), points_(points), normals_(normals), layout_(layout) {
  ASSEMBLE_THROW_UNLESS(surface_ != nullptr, "a pad relief needs the part's surface");
  ASSEMBLE_THROW_UNLESS(layout_.radius > 0 && layout_.rings >= 1 && layout_.sectors >= 3,
                        "a pad relief needs a grid, got radius {}, {} rings, {} sectors",
                        layout_.radius, layout_.rings, layout_.sectors);
}

const std::array<std::vector<float>, 2>& PadRelief::heights() const {
  std::call_once(once_, [&] {
    const Eigen::Vector3d x = (points_[1] - points_[0]).normalized();
    for (int k = 0; k < 2; ++k) {
      const std::size_t c = static_cast<std::size_t>(k);
      heights_[c] = ReliefMap(*surface_, layout_, points_[c], normals_[c], k == 0 ? -x : x);
    }
  });
  return heights_;
}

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
  const auto surface = std::make_shared<const internal::ReliefSurface>(mesh);
  const geometry::MeshRayCaster& caster = surface->caster;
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

  // 3. The surface around each pair's contacts (PadRelief, cast when first asked for).
  PadRelief::Layout layout;
  layout.radius = PadReach(gripper.pad_width, gripper.pad_height);
  layout.pad_width = gripper.pad_width;
  layout.pad_height = gripper.pad_height;
  layout.standoff = gripper.standoff;
  layout.max_slope = gripper.mu;
  for (GraspPair& pair : pairs) {
    OrthonormalTangents(pair.axis(), &layout.u, &layout.w);
    pair.relief = std::make_shared<const PadRelief>(surface, pair.points, pair.normals, layout);
  }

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
  if (pair.relief) {
    // A pad bridging a concave surface stands back by `extra`; the origin moves half of it
    // towards that pad (GripperBoxes reads it back). Not both, and not by a negligible amount.
    const std::array<double, 2> extra = ConcaveSetBacks(pair, X_PG, pad_offset);
    const double negligible = 1e-3 * pair.relief->layout().standoff;
    if ((extra[0] > negligible) != (extra[1] > negligible)) {
      X_PG.translation() += (extra[0] > negligible ? -extra[0] : extra[1]) / 2 * x;
    }
  }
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
  // Set-back of a pad's inner face from its contact, along the closing axis: its corners clear
  // the tangent plane by the standoff.
  auto set_back = [&](const Eigen::Vector3d& normal) {
    return TangentSetBack(normal, x, y, z, reach_y, reach_z, gripper.standoff);
  };
  // G's origin off the contacts' midpoint along x by `shift` (GraspFrame: the pad on that side
  // bridges a concave surface): that pad stands 2|shift| further back. Rounding is no shift.
  double shift = -x.dot(offset);
  if (std::abs(shift) < 1e-6 * gripper.standoff) shift = 0;
  const double half_width = pair.width / 2;
  // The inner faces in G's x: finger 0's, then finger 1's.
  const double inner0 = -shift - half_width - set_back(pair.normals[0]) - 2 * std::max(0.0, -shift);
  const double inner1 = -shift + half_width + set_back(pair.normals[1]) + 2 * std::max(0.0, shift);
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
