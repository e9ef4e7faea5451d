#include "assemble/contact/contact_planner.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/common/timer.h"
#include "assemble/contact/push.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/penetration.h"
#include "assemble/geometry/primitives.h"
#include "assemble/geometry/sampling.h"

namespace assemble::contact {

const char* ToString(ContactStatus status) {
  switch (status) {
    case ContactStatus::kGrasp:
      return "grasp";
    case ContactStatus::kSuction:
      return "suction";
    case ContactStatus::kPush:
      return "push";
    case ContactStatus::kNone:
      return "none";
  }
  return "none";
}

namespace internal {

// The motion-dependent part of a query, prepared once per Solve.
struct MotionContext {
  std::vector<Eigen::Isometry3d> poses;  // densified, X_WP
  std::vector<Obstacle> obstacles;
  std::vector<Eigen::AlignedBox3d> obstacle_boxes_W;
  std::optional<double> table_height;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
};

}  // namespace internal

namespace {

constexpr std::uint8_t kUnknown = 0;
constexpr std::uint8_t kClear = 1;
constexpr std::uint8_t kOverlaps = 2;

// Why a tool (gripper or pusher) rigidly attached to the part fails along a motion.
enum class Verdict : std::uint8_t {
  kFeasible,
  kHitsPart,
  kHitsTable,
  kHitsStart,
  kHitsMotion,
  kNoSeal
};

using internal::MotionContext;

// One solid of a tool (gripper or pusher), rigidly attached to the part: a shape in its own
// frame (its mesh for the table test, its collision mesh) at X_PS.
struct Solid {
  const geometry::TriangleMesh* shape = nullptr;
  const geometry::CollisionMesh* mesh = nullptr;
  Eigen::Isometry3d X_PS = Eigen::Isometry3d::Identity();
};

geometry::CollisionRequest NoContacts() {
  geometry::CollisionRequest request;
  request.compute_contacts = false;
  return request;
}

bool HitsPart(const std::vector<Solid>& tool, const geometry::PartGeometry& part) {
  return std::any_of(tool.begin(), tool.end(), [&](const Solid& solid) {
    return geometry::Collide(*solid.mesh, solid.X_PS, part.collision_mesh(),
                             Eigen::Isometry3d::Identity(), NoContacts())
        .collides;
  });
}

// A tool below the table at any pose of the motion: exact for convex solids against a
// half-space (some vertex is below). The lowest point of a solid's bounding box bounds its lowest
// vertex from below, so the vertices are transformed only where that bound is under the table
// (for the box-shaped fingers, palms and pushers the box is the solid). The box is kept in the
// part frame as a centre and three half-axes, so that bound costs a few products per pose.
bool HitsTable(const std::vector<Solid>& tool, const MotionContext& motion) {
  if (!motion.table_height) return false;
  const double table = *motion.table_height;
  std::vector<Eigen::Vector3d> centres_P;
  std::vector<Eigen::Matrix3d> half_axes_P;  // columns: the box's edges, halved, in the part frame
  for (const Solid& solid : tool) {
    const Eigen::AlignedBox3d b = solid.shape->Bounds();
    centres_P.push_back(solid.X_PS * b.center());
    half_axes_P.push_back(solid.X_PS.linear() * (0.5 * b.sizes()).asDiagonal());
  }
  for (const Eigen::Isometry3d& X_WP : motion.poses) {
    const Eigen::Vector3d up_P = X_WP.linear().transpose() * motion.up;
    const double base = motion.up.dot(X_WP.translation());
    for (std::size_t k = 0; k < tool.size(); ++k) {
      const double centre = base + up_P.dot(centres_P[k]);
      const double reach = (half_axes_P[k].transpose() * up_P).cwiseAbs().sum();
      // Rounding margin: the bound only skips the exact test where it is clearly above.
      if (centre - reach > table + 1e-12 * (std::abs(centre) + reach + std::abs(table))) continue;
      const Eigen::Isometry3d X_WS = X_WP * tool[k].X_PS;
      for (const Eigen::Vector3d& v : tool[k].shape->vertices) {
        if (motion.up.dot(X_WS * v) < table) return true;
      }
    }
  }
  return false;
}

// A tool crossing a static part's surface at one of the poses [begin, end) of the motion (FCL,
// after a box test). A solid entirely inside a static part without crossing its surface would
// need the grasped part to be that deep inside it too, which valid assemblies exclude, so no
// containment test is made.
bool HitsObstacle(const std::vector<Solid>& tool, const MotionContext& motion, std::size_t begin,
                  std::size_t end) {
  const geometry::CollisionRequest request = NoContacts();
  std::vector<Eigen::AlignedBox3d> bounds_S;  // once per call, not per pose
  for (const Solid& solid : tool) bounds_S.push_back(solid.shape->Bounds());
  for (std::size_t k = begin; k < end; ++k) {
    for (std::size_t s = 0; s < tool.size(); ++s) {
      const Eigen::Isometry3d X_WS = motion.poses[k] * tool[s].X_PS;
      const Eigen::AlignedBox3d box_W = geometry::TransformedBox(bounds_S[s], X_WS);
      for (std::size_t j = 0; j < motion.obstacles.size(); ++j) {
        if (!box_W.intersects(motion.obstacle_boxes_W[j])) continue;
        const Obstacle& obstacle = motion.obstacles[j];
        if (geometry::Collide(*tool[s].mesh, X_WS, *obstacle.mesh, obstacle.X_WO, request)
                .collides)
          return true;
      }
    }
  }
  return false;
}

// The checks of one candidate tool, cheapest and most often failing first: the table along the
// whole motion, the static parts at the first pose, the part itself (remembered per candidate, it
// does not depend on the motion), the static parts along the rest of the motion.
template <typename HitsPartMemo>
Verdict CheckTool(const std::vector<Solid>& tool, const MotionContext& motion,
                  const HitsPartMemo& hits_part) {
  if (HitsTable(tool, motion)) return Verdict::kHitsTable;
  if (HitsObstacle(tool, motion, 0, 1)) return Verdict::kHitsStart;
  if (hits_part()) return Verdict::kHitsPart;
  if (HitsObstacle(tool, motion, 1, motion.poses.size())) return Verdict::kHitsMotion;
  return Verdict::kFeasible;
}

// The first `wanted` indices in [0, count) whose evaluation is feasible and that `accept` (called
// in index order on feasible ones) takes, checking blocks in parallel (the first block as wide as
// the thread pool, then doubling up to 256). `available(end)` is asked before each block and may
// make the indices up to `end` as they are needed; fewer than `end` means that is all there are.
// Verdicts of every index up to and including the last one found (or all, when fewer are found)
// are appended to `verdicts`, so the counts do not depend on the number of threads.
template <typename Available, typename Evaluate, typename Accept>
std::vector<std::size_t> FeasibleInOrder(const Available& available, const Evaluate& evaluate,
                                         const Accept& accept, std::size_t wanted,
                                         std::vector<Verdict>* verdicts) {
  std::vector<std::size_t> found;
  std::size_t block =
      static_cast<std::size_t>(std::max(2, tbb::this_task_arena::max_concurrency()));
  for (std::size_t begin = 0; found.size() < wanted;
       begin += block, block = std::min<std::size_t>(2 * block, 256)) {
    const std::size_t end = std::min(available(begin + block), begin + block);
    if (end <= begin) break;
    std::vector<Verdict> local(end - begin);
    tbb::parallel_for(begin, end, [&](std::size_t i) { local[i - begin] = evaluate(i); });
    for (std::size_t i = begin; i < end; ++i) {
      verdicts->push_back(local[i - begin]);
      if (local[i - begin] == Verdict::kFeasible && accept(i)) {
        found.push_back(i);
        if (found.size() == wanted) break;
      }
    }
  }
  return found;
}

bool Memoised(std::atomic<std::uint8_t>& slot, const std::function<bool()>& compute) {
  std::uint8_t state = slot.load(std::memory_order_relaxed);
  if (state == kUnknown) {
    state = compute() ? kOverlaps : kClear;
    slot.store(state, std::memory_order_relaxed);
  }
  return state == kOverlaps;
}

// The suction cup's solids in the cup frame (Solid::X_PS holds X_CS) and its resolved values.
struct CupTool {
  const SuctionCup* cup = nullptr;
  std::size_t index = 0;  // into the planner's cups
  std::vector<Solid> solids_C;
};

// The unit directions of gravity in the part frame at the query's poses (the motion as given,
// not densified: a plan's path poses, at which `assemble verify` checks the load), each distinct
// one once.
std::vector<Eigen::Vector3d> GravityDirections(const std::vector<Eigen::Isometry3d>& motion_W,
                                               const Eigen::Vector3d& up) {
  std::vector<Eigen::Vector3d> directions;
  for (const Eigen::Isometry3d& X_WP : motion_W) {
    const Eigen::Vector3d g_P = X_WP.linear().transpose() * -up;
    if (directions.empty() || (directions.back() - g_P).norm() > 1e-12) directions.push_back(g_P);
  }
  return directions;
}

// The suction stage of ContactPlanner::Solve: every sample's largest utilisation along the
// motion; those at most 1 by utilisation (then sample index); the first that seals and whose
// cup clears the table, the static parts and the part itself along the motion. `counters` are
// the query's counts so far; `reason` gets why there is none.
ContactResult SolveSuction(const ContactQuery& query, const PartContactModel& model,
                           const MotionContext& motion, const CupTool& tool,
                           const ContactOptions& options, double metres_per_unit,
                           const ContactResult& counters, std::string* reason) {
  ContactResult result = counters;
  const geometry::SurfaceSamples& samples = model.samples();
  HeldLoad load;
  const double m3_per_unit3 = metres_per_unit * metres_per_unit * metres_per_unit;
  load.mass_kg = model.mass() * m3_per_unit3 * options.density;
  load.center_of_mass_P = model.frame().center_of_mass;
  load.metres_per_unit = metres_per_unit;
  load.load_factor = 1 + options.acceleration / 9.81;
  const std::vector<Eigen::Vector3d> gravity = GravityDirections(query.motion_W, motion.up);
  std::vector<double> utilisation(samples.size(), 0.0);
  tbb::parallel_for(std::size_t{0}, samples.size(), [&](std::size_t s) {
    const Eigen::Isometry3d X_PC = model.CupFrame(s);
    for (const Eigen::Vector3d& g_P : gravity) {
      utilisation[s] = std::max(utilisation[s], SuctionUtilisation(*tool.cup, X_PC, load, g_P));
    }
  });
  std::vector<std::size_t> order;
  for (std::size_t s = 0; s < samples.size(); ++s) {
    if (utilisation[s] <= 1) order.push_back(s);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return utilisation[a] < utilisation[b]; });
  result.suction_candidates = order.size();
  std::vector<Verdict> verdicts;
  const std::vector<std::size_t> found = FeasibleInOrder(
      [&](std::size_t end) { return std::min(end, order.size()); },
      [&](std::size_t c) {
        const std::size_t s = order[c];
        if (!model.SealsAt(tool.index, s)) return Verdict::kNoSeal;
        const Eigen::Isometry3d X_PC = model.CupFrame(s);
        std::vector<Solid> solids = tool.solids_C;
        for (Solid& solid : solids) solid.X_PS = X_PC * solid.X_PS;
        return CheckTool(solids, motion, [&] {
          return model.CupHitsPart(tool.index, s, [&] { return HitsPart(solids, *query.part); });
        });
      },
      [](std::size_t) { return true; }, 1, &verdicts);
  result.suction_tried = verdicts.size();
  for (Verdict v : verdicts) result.suction_no_seal += v == Verdict::kNoSeal;
  result.suction_rejected = result.suction_tried - result.suction_no_seal - found.size();
  if (found.empty()) {
    const double least =
        utilisation.empty() ? 0.0 : *std::min_element(utilisation.begin(), utilisation.end());
    if (order.empty()) {
      *reason = fmt::format(
          "the cup cannot hold the part's weight ({:.3g} kg, {:.3g} N rated, safety factor {:.3g}) "
          "at any surface point (least utilisation {:.3g})",
          load.mass_kg, tool.cup->vacuum_force, tool.cup->safety_factor, least);
    } else {
      *reason = fmt::format(
          "no cup position holds along the motion ({} hold the weight: {} do not seal, {} "
          "collide)",
          order.size(), result.suction_no_seal, result.suction_rejected);
    }
    return result;
  }
  const std::size_t s = order[found.front()];
  const Eigen::Isometry3d& X_WP0 = query.motion_W.front();
  result.status = ContactStatus::kSuction;
  result.cup = tool.index;
  result.points_P = {samples.points[s]};
  result.normals_P = {samples.normals[s]};
  result.points_W = {X_WP0 * samples.points[s]};
  result.normals_W = {X_WP0.linear() * samples.normals[s]};
  result.X_PC = model.CupFrame(s);
  result.X_PG = result.X_PC;
  result.X_WG = X_WP0 * result.X_PC;
  result.approach_W = result.X_WG.linear().col(2);
  result.utilisation = utilisation[s];
  result.quality = 1 - utilisation[s];
  return result;
}

}  // namespace

ContactOptions ForAssembly(ContactOptions options, const geometry::Assembly& assembly) {
  if (options.metres_per_unit == 0) {
    options.metres_per_unit = MetresPerUnit(assembly.units(), assembly.Diagonal());
  }
  return options;
}

double HoldScore(const ContactResult& contact, double best_epsilon) {
  switch (contact.status) {
    case ContactStatus::kGrasp:
      return best_epsilon > 0 ? std::clamp(contact.quality / best_epsilon, 0.0, 1.0) : 0.0;
    case ContactStatus::kSuction:
      return std::clamp(contact.quality, 0.0, 1.0);
    case ContactStatus::kPush:
    case ContactStatus::kNone:
      break;
  }
  return 0;
}

GraspPair GraspPairOf(const ContactResult& grasp) {
  ASSEMBLE_THROW_UNLESS(grasp.points_P.size() == 2 && grasp.normals_P.size() == 2,
                        "a grasp result has two contacts, this one {}", grasp.points_P.size());
  GraspPair pair;
  pair.points = {grasp.points_P[0], grasp.points_P[1]};
  pair.normals = {grasp.normals_P[0], grasp.normals_P[1]};
  pair.width = grasp.width;
  pair.epsilon = grasp.quality;
  return pair;
}

std::vector<Eigen::Isometry3d> DensifyMotion(const std::vector<Eigen::Isometry3d>& motion_W,
                                             double step, double radius,
                                             const std::vector<std::size_t>& jumps) {
  ASSEMBLE_THROW_UNLESS(step > 0 && radius >= 0, "densify: step {} must be > 0, radius {} >= 0",
                        step, radius);
  std::vector<Eigen::Isometry3d> poses;
  if (motion_W.empty()) return poses;
  poses.push_back(motion_W.front());
  for (std::size_t k = 1; k < motion_W.size(); ++k) {
    const Eigen::Isometry3d& X0 = motion_W[k - 1];
    const Eigen::Isometry3d& X1 = motion_W[k];
    if (std::binary_search(jumps.begin(), jumps.end(), k)) {
      poses.push_back(X1);
      continue;
    }
    const Eigen::Quaterniond q0(X0.linear());
    const Eigen::Quaterniond q1(X1.linear());
    const double travel =
        (X1.translation() - X0.translation()).norm() + q0.angularDistance(q1) * radius;
    const auto pieces = static_cast<std::size_t>(std::max(1.0, std::ceil(travel / step)));
    for (std::size_t j = 1; j < pieces; ++j) {
      const double s = static_cast<double>(j) / static_cast<double>(pieces);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = q0.slerp(s, q1).toRotationMatrix();
      X.translation() = (1 - s) * X0.translation() + s * X1.translation();
      poses.push_back(X);
    }
    poses.push_back(X1);
  }
  return poses;
}

PartContactModel::PartContactModel(const geometry::PartGeometry& part, const Gripper& gripper,
                                   const std::vector<SuctionCup>& cups,
                                   const ContactOptions& options)
    : part_(part), approaches_(gripper.approach_directions), cups_(cups) {
  const Stopwatch clock;
  const geometry::TriangleMesh& mesh = part.part().mesh;
  const geometry::MassProperties& mass = part.mass_properties();
  mass_ = mass.volume;
  inertia_ = mass.inertia;
  frame_ = ComputePartFrameData(mesh, mass.center_of_mass);
  for (const Eigen::Vector3d& v : mesh.vertices)
    origin_radius_ = std::max(origin_radius_, v.norm());
  hull_vertices_ = part.hull_vertices();  // flat: every vertex is extreme
  samples_ = geometry::SampleSurfaceEven(mesh, options.samples, options.seed);
  // Pairs closer than half the mean sample spacing at both ends are the same grasp.
  const double spacing = std::sqrt(mesh.SurfaceArea() /
                                   static_cast<double>(std::max<std::size_t>(1, samples_.size())));
  friction_ = FingerFriction(gripper);
  if (options.use_gripper) {
    candidates_ =
        FindAntipodalCandidates(mesh, samples_, gripper, 0.5 * spacing, &candidate_stats_);
  }
  for (const SuctionCup& cup : cups_) {
    seal_points_.push_back(SealTestPoints(cup));
    seal_memo_.emplace_back(samples_.size());
    cup_memo_.emplace_back(samples_.size());
  }
  upper_.resize(candidates_.size());
  tbb::parallel_for(std::size_t{0}, candidates_.size(), [&](std::size_t k) {
    upper_[k] = PairEpsilonUpperBound(candidates_[k], friction_, frame_);
  });
  by_upper_.resize(candidates_.size());
  std::iota(by_upper_.begin(), by_upper_.end(), std::size_t{0});
  std::stable_sort(by_upper_.begin(), by_upper_.end(),
                   [&](std::size_t a, std::size_t b) { return upper_[a] > upper_[b]; });
  epsilon_.assign(candidates_.size(), 0.0);
  gripper_memo_ = std::vector<std::atomic<std::uint8_t>>(
      candidates_.size() * static_cast<std::size_t>(approaches_) * kPadOffsetFractions.size());
  pusher_memo_ = std::vector<std::atomic<std::uint8_t>>(samples_.size());
  build_ms_ = clock.ElapsedMs();
}

const GraspPair* PartContactModel::RankedPair(std::size_t k) const {
  const std::lock_guard<std::mutex> lock(rank_mutex_);
  // The heap's order: `a` below `b` when b ranks before a (RanksBefore, then candidate index).
  const auto below = [&](std::size_t a, std::size_t b) {
    if (epsilon_[a] != epsilon_[b]) return epsilon_[a] < epsilon_[b];
    if (candidates_[a].sample != candidates_[b].sample)
      return candidates_[a].sample > candidates_[b].sample;
    return a > b;
  };
  const std::size_t batch =
      2 * static_cast<std::size_t>(std::max(1, tbb::this_task_arena::max_concurrency()));
  while (ranked_.size() <= k) {
    const bool pending = next_ < by_upper_.size();
    // No candidate without ε can beat the best computed one when its bound is below it (its ε
    // is at most its bound); a bound equal to it might tie, so that one is computed first.
    if (!computed_.empty()) {
      const std::size_t top = computed_.front();
      if (epsilon_[top] > 0 && (!pending || epsilon_[top] > upper_[by_upper_[next_]])) {
        std::pop_heap(computed_.begin(), computed_.end(), below);
        computed_.pop_back();
        GraspPair pair = candidates_[top];
        pair.epsilon = epsilon_[top];
        ranked_.push_back(pair);
        continue;
      }
    }
    if (!pending) break;  // what is left has ε = 0 (no force closure)
    const std::size_t end = std::min(by_upper_.size(), next_ + batch);
    // Isolated: this thread holds the lock, and must not pick up another task that wants it.
    tbb::this_task_arena::isolate([&] {
      tbb::parallel_for(next_, end, [&](std::size_t i) {
        const std::size_t c = by_upper_[i];
        epsilon_[c] = PairEpsilon(candidates_[c], friction_, frame_);
      });
    });
    for (std::size_t i = next_; i < end; ++i) {
      computed_.push_back(by_upper_[i]);
      std::push_heap(computed_.begin(), computed_.end(), below);
    }
    next_ = end;
  }
  return k < ranked_.size() ? &ranked_[k] : nullptr;
}

std::size_t PartContactModel::epsilons_computed() const {
  const std::lock_guard<std::mutex> lock(rank_mutex_);
  return next_;
}

const std::vector<GraspPair>& PartContactModel::pairs() const {
  RankedPair(candidates_.size());  // every ε
  const std::lock_guard<std::mutex> lock(rank_mutex_);
  if (!all_) {
    all_.emplace(ranked_.begin(), ranked_.end());
    stats_ = candidate_stats_;
    stats_.pairs = ranked_.size();
    stats_.no_closure = candidates_.size() - ranked_.size();
  }
  return *all_;
}

const AntipodalStats& PartContactModel::antipodal_stats() const {
  pairs();
  return stats_;
}

bool PartContactModel::GripperHitsPart(std::size_t pair, int approach, std::size_t shift,
                                       const std::function<bool()>& compute) const {
  ASSEMBLE_DEMAND(pair < candidates_.size() && approach >= 0 && approach < approaches_ &&
                  shift < kPadOffsetFractions.size());
  return Memoised(gripper_memo_[(pair * static_cast<std::size_t>(approaches_) +
                                 static_cast<std::size_t>(approach)) *
                                    kPadOffsetFractions.size() +
                                shift],
                  compute);
}

bool PartContactModel::PusherHitsPart(std::size_t sample,
                                      const std::function<bool()>& compute) const {
  ASSEMBLE_DEMAND(sample < samples_.size());
  return Memoised(pusher_memo_[sample], compute);
}

bool PartContactModel::CupHitsPart(std::size_t cup, std::size_t sample,
                                   const std::function<bool()>& compute) const {
  ASSEMBLE_DEMAND(cup < cups_.size() && sample < samples_.size());
  return Memoised(cup_memo_[cup][sample], compute);
}

Eigen::Isometry3d PartContactModel::CupFrame(std::size_t sample) const {
  ASSEMBLE_DEMAND(sample < samples_.size());
  return SuctionFrame(samples_.points[sample], samples_.normals[sample]);
}

bool PartContactModel::SealsAt(std::size_t cup, std::size_t sample) const {
  ASSEMBLE_DEMAND(cup < cups_.size() && sample < samples_.size());
  // The field first (a lookup is ~100 times cheaper than an exact test), with a voxel of slack
  // for its interpolation error; then the exact test on the mesh, the points the field puts
  // farthest from the surface first (where a leak is, so that it is found after a few tests).
  return !Memoised(seal_memo_[cup][sample], [&] {
    const geometry::SignedDistanceField& field = part_.sdf();
    const geometry::SignedDistanceField::Query sdf(field);
    const Eigen::Isometry3d X_PC = CupFrame(sample);
    const double compliance = cups_[cup].compliance;
    const std::vector<Eigen::Vector2d>& points = seal_points_[cup];
    std::vector<std::pair<double, std::size_t>> by_deviation(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const geometry::SdfSample s =
          sdf.Evaluate(X_PC * Eigen::Vector3d(points[i].x(), points[i].y(), 0));
      const double deviation = s.in_band ? std::abs(s.distance) : HUGE_VAL;
      if (deviation > compliance + field.voxel_size()) return true;
      by_deviation[i] = {-deviation, i};
    }
    std::sort(by_deviation.begin(), by_deviation.end());
    return !std::all_of(by_deviation.begin(), by_deviation.end(), [&](const auto& entry) {
      const Eigen::Vector2d& q = points[entry.second];
      return geometry::SurfaceWithin(part_.collision_mesh(), X_PC * Eigen::Vector3d(q.x(), q.y(), 0),
                                     compliance);
    });
  });
}

struct ContactPlanner::Slot {
  std::once_flag once;
  std::unique_ptr<PartContactModel> model;
};

// Every finger, every standard-width palm and every pusher has the same size: one collision mesh
// each, placed per candidate (building a BVH per candidate cost more than checking it).
struct ContactPlanner::Shapes {
  explicit Shapes(const Gripper& g)
      : finger_size(g.finger_thickness, g.pad_width, g.finger_length),
        palm_size(g.max_opening + 2 * g.finger_thickness, g.pad_width, g.palm_thickness),
        finger(geometry::MakeBox(finger_size)),
        palm(geometry::MakeBox(palm_size)),
        pusher(PusherShape(g)),
        finger_mesh(finger),
        palm_mesh(palm),
        pusher_mesh(pusher) {}
  Eigen::Vector3d finger_size, palm_size;
  geometry::TriangleMesh finger, palm, pusher;
  geometry::CollisionMesh finger_mesh, palm_mesh, pusher_mesh;
  // Per suction cup: its body, stem and flange (cylinders in their own frames) and where they
  // sit in the cup frame.
  struct Cup {
    std::vector<geometry::TriangleMesh> shapes;
    std::vector<std::unique_ptr<geometry::CollisionMesh>> meshes;
    std::vector<Eigen::Isometry3d> X_CS;
  };
  std::vector<Cup> cups;
};

ContactPlanner::ContactPlanner(const ContactOptions& options, double reference_length)
    : options_(options),
      gripper_(ResolveGripper(options.gripper, reference_length)),
      metres_per_unit_(options.metres_per_unit > 0
                           ? options.metres_per_unit
                           : MetresPerUnit(geometry::Units::kUnknown, reference_length)),
      shapes_(std::make_unique<Shapes>(gripper_)) {
  if (!options.use_gripper && options.suction.empty()) {
    throw InputError("the cell has no tool: neither a gripper nor a suction cup");
  }
  for (const SuctionParams& params : options.suction) {
    suction_.push_back(
        ResolveSuctionCup(params, reference_length, metres_per_unit_, gripper_.standoff));
    Shapes::Cup& cup = shapes_->cups.emplace_back();
    for (const CupCylinder& c : SuctionSolids(suction_.back())) {
      cup.shapes.push_back(geometry::MakeCylinder(c.radius, c.length, 24));
      cup.X_CS.push_back(c.X_CS);
    }
    for (const geometry::TriangleMesh& shape : cup.shapes) {
      cup.meshes.push_back(std::make_unique<geometry::CollisionMesh>(shape));
    }
  }
  ASSEMBLE_THROW_UNLESS(options.density > 0 && std::isfinite(options.density),
                        "contact planner: density must be > 0, got {}", options.density);
  ASSEMBLE_THROW_UNLESS(options.acceleration >= 0 && std::isfinite(options.acceleration),
                        "contact planner: acceleration must be >= 0, got {}", options.acceleration);
  ASSEMBLE_THROW_UNLESS(options.tool_change_cost >= 0 && std::isfinite(options.tool_change_cost),
                        "contact planner: tool change cost must be >= 0, got {}",
                        options.tool_change_cost);
  ASSEMBLE_THROW_UNLESS(options.samples >= 1, "contact planner: samples must be >= 1");
  ASSEMBLE_THROW_UNLESS(options.motion_step_fraction > 0,
                        "contact planner: motion step fraction must be > 0, got {}",
                        options.motion_step_fraction);
  ASSEMBLE_THROW_UNLESS(options.max_push_residual >= 0 && options.push_regularization >= 0,
                        "contact planner: push residual {} and regularisation {} must be >= 0",
                        options.max_push_residual, options.push_regularization);
}

ContactPlanner::~ContactPlanner() {
  if (log::GetLevel() > log::Level::kDebug) return;
  std::size_t computed = 0, candidates = 0;
  for (const auto& [part, slot] : models_) {
    if (!slot->model) continue;
    computed += slot->model->epsilons_computed();
    candidates += slot->model->pair_candidates();
  }
  log::Debug("contact: {} models, exact Ferrari-Canny epsilon of {} of their {} antipodal pairs",
             models_.size(), computed, candidates);
}

const PartContactModel& ContactPlanner::Model(const geometry::PartGeometry& part) const {
  Slot* slot = nullptr;
  {
    std::lock_guard lock(mutex_);
    std::unique_ptr<Slot>& entry = models_[&part];
    if (!entry) entry = std::make_unique<Slot>();
    slot = entry.get();
  }
  // Built in an isolated TBB region: the build runs parallel loops, and a thread waiting in one
  // must not pick up an outer task that asks for this same model (re-entering call_once).
  std::call_once(slot->once, [&] {
    tbb::this_task_arena::isolate([&] {
      slot->model = std::make_unique<PartContactModel>(part, gripper_, suction_, options_);
    });
  });
  return *slot->model;
}

std::size_t ContactPlanner::models() const {
  std::lock_guard lock(mutex_);
  return models_.size();
}

ContactResult ContactPlanner::Plan(const ContactQuery& query) const {
  return std::move(Solve(query, 1, Stages::kFirst).best);
}

ContactReport ContactPlanner::PlanEachTool(const ContactQuery& query) const {
  return Solve(query, 1, Stages::kEachHold);
}

ContactReport ContactPlanner::Report(const ContactQuery& query, std::size_t max_grasps) const {
  ASSEMBLE_THROW_UNLESS(max_grasps >= 1, "contact report: max_grasps must be at least 1");
  return Solve(query, max_grasps, Stages::kEverything);
}

ContactReport ContactPlanner::Solve(const ContactQuery& query, std::size_t max_grasps,
                                    Stages stages) const {
  ASSEMBLE_THROW_UNLESS(query.part != nullptr, "contact query without a part");
  ASSEMBLE_THROW_UNLESS(!query.motion_W.empty(), "contact query for part '{}' without a motion",
                        query.part->part().id);
  ASSEMBLE_THROW_UNLESS(query.up.norm() > 0, "contact query: up must be non-zero");
  for (const Obstacle& o : query.obstacles) {
    ASSEMBLE_THROW_UNLESS(o.mesh != nullptr, "contact query: obstacle without a mesh");
  }
  const PartContactModel& model = Model(*query.part);
  const Gripper& g = gripper_;
  ContactResult result;

  const internal::MotionContext motion = PrepareMotion(query, model, &result);

  // A motion that takes the part itself through the table cannot be carried out by any contact
  // (the removal level does not know the table). Its lowest point is a hull vertex.
  if (motion.table_height) {
    double deepest = 0;
    for (const Eigen::Isometry3d& X_WP : motion.poses) {
      for (const Eigen::Vector3d& v : model.hull_vertices()) {
        deepest = std::max(deepest, *motion.table_height - motion.up.dot(X_WP * v));
      }
    }
    if (deepest > 5 * g.standoff) {
      result.reason =
          fmt::format("the motion takes the part itself {:.3g} below the table", deepest);
      ContactReport report;
      report.best = result;
      report.push = result;
      return report;
    }
  }

  // ---- Grasps: pairs by ε, each pair's approaches from the highest palm down. ----
  ContactReport report;
  std::string grasp_reason;
  report.grasps = SolveGrasps(query, model, motion, max_grasps, &result, &grasp_reason);
  if (!report.grasps.empty()) {
    report.best = report.grasps.front();
    if (stages == Stages::kFirst) return report;
  }
  // ---- Suction: every cup. ----
  std::string suction_reason;
  report.suction = SolveSuctionCups(query, model, motion, &result, &suction_reason);
  if (report.suction.status == ContactStatus::kNone) {
    report.suction.reason = "no suction: " + suction_reason;
  }
  bool held = !report.grasps.empty() || report.suction.status == ContactStatus::kSuction;
  if (report.grasps.empty() && report.suction.status == ContactStatus::kSuction) {
    report.best = report.suction;
  }
  std::string hold_reason = "no grasp: " + grasp_reason + "; no suction: " + suction_reason;
  // ---- Press: a grasp up to where the part is captured, the pusher from there. ----
  if (!held && query.press_end != PressEnd::kNone && options_.allow_press && options_.use_gripper) {
    std::string press_reason;
    ContactResult press = SolvePress(query, model, result, &press_reason);
    result.press_releases = press.press_releases;
    result.presses_tried = press.presses_tried;
    if (press.status == ContactStatus::kGrasp) {
      report.grasps = {press};
      report.best = std::move(press);
      held = true;
      if (stages == Stages::kFirst) return report;
    } else {
      hold_reason += "; no press: " + press_reason;
    }
  }
  // Reports of the push stage go to report.push; with no hold it is also the best contact.
  const auto finish = [&](ContactResult push, const std::string& push_reason) {
    if (push.status == ContactStatus::kNone) {
      push.reason = held ? "no push: " + push_reason : hold_reason + "; no push: " + push_reason;
    }
    report.push = push;
    if (!held) report.best = std::move(push);
    return report;
  };
  if (held && stages != Stages::kEverything) {
    report.push = result;
    report.push.reason = "no push asked for (a hold was found)";
    return report;
  }
  if (!options_.use_gripper || !options_.allow_push || query.holds_only || !query.jumps.empty()) {
    if (!held) {
      result.reason = hold_reason;
      report.best = result;
    }
    report.push = result;
    report.push.reason = !options_.use_gripper  ? "the cell has no gripper to push with"
                         : !options_.allow_push ? "pushes are disabled"
                                                : "no push asked for (a holds-only query, or a "
                                                  "motion in pieces)";
    return report;
  }

  std::string push_reason;
  const ContactResult push = SolvePush(query, model, motion, result, &push_reason);
  return finish(push, push_reason);
}

internal::MotionContext ContactPlanner::PrepareMotion(const ContactQuery& query,
                                                      const PartContactModel& model,
                                                      ContactResult* result) const {
  const Gripper& g = gripper_;
  // The motion, densified for the largest tool: every gripper point lies within the part's
  // origin radius plus the gripper's reach (finger length, palm, opening).
  internal::MotionContext motion;
  motion.obstacles = query.obstacles;
  for (const Obstacle& o : query.obstacles) {
    motion.obstacle_boxes_W.push_back(geometry::TransformedBox(o.mesh->mesh().Bounds(), o.X_WO));
  }
  motion.table_height = query.table_height;
  motion.up = query.up.normalized();
  double tool_reach = g.finger_length + g.palm_thickness + g.max_opening + 2 * g.finger_thickness +
                      std::max(g.pusher_length, g.pad_height);
  for (const SuctionCup& cup : suction_) {
    tool_reach = std::max(tool_reach, cup.reach() + cup.flange_radius);
  }
  const double reach = model.origin_radius() + tool_reach;
  double step = options_.motion_step_fraction * g.finger_thickness;
  ASSEMBLE_THROW_UNLESS(std::is_sorted(query.jumps.begin(), query.jumps.end()),
                        "contact query: jumps must be sorted");
  motion.poses = DensifyMotion(query.motion_W, step, reach, query.jumps);
  if (motion.poses.size() > options_.max_motion_poses) {
    step *=
        static_cast<double>(motion.poses.size()) / static_cast<double>(options_.max_motion_poses);
    motion.poses = DensifyMotion(query.motion_W, step, reach, query.jumps);
  }
  result->motion_poses = motion.poses.size();
  result->motion_step = step;
  return motion;

}

// The grasp stage of Solve: up to `max_grasps` feasible grasps (distinct pairs) in ranking
// order; `result` gets the grasp counters, `reason` why there is none.
std::vector<ContactResult> ContactPlanner::SolveGrasps(const ContactQuery& query,
                                                      const PartContactModel& model,
                                                      const internal::MotionContext& motion,
                                                      std::size_t max_grasps,
                                                      ContactResult* counters,
                                                      std::string* reason) const {
  const Gripper& g = gripper_;
  ContactResult& result = *counters;
  const Eigen::Isometry3d& X_WP0 = query.motion_W.front();
  // ---- Grasps: pairs by ε, each pair's approaches from the highest palm down. ----
  // The pairs are taken from the model's ranking as the candidates are needed (RankedPair: the
  // exact ε only of pairs reached).
  result.grasp_pairs = model.pair_candidates();
  const int approaches = g.approach_directions;
  std::vector<const GraspPair*> pairs;  // the ranking's first pairs, as far as reached
  // (pair, approach) in ranking order. Approach `approaches` is the extra one pointing straight
  // down at the motion's start (with prefer_from_above; not memoised, its frame depends on the
  // query).
  std::vector<std::pair<std::size_t, int>> candidates;
  const Eigen::Vector3d down_P = X_WP0.linear().transpose() * -motion.up;
  std::vector<std::optional<Eigen::Vector3d>> aligned;
  std::vector<bool> pair_taken;  // a report lists each pair once
  // The candidates of the next pair of the ranking; false when there is none.
  const auto add_pair = [&]() -> bool {
    const std::size_t i = pairs.size();
    const GraspPair* pair = model.RankedPair(i);
    if (pair == nullptr) return false;
    pairs.push_back(pair);
    pair_taken.push_back(false);
    aligned.emplace_back();
    std::vector<int> order(static_cast<std::size_t>(approaches));
    std::iota(order.begin(), order.end(), 0);
    if (g.prefer_from_above) {
      aligned[i] = ApproachAlong(*pair, down_P);
      if (aligned[i]) order.insert(order.begin(), approaches);
      std::vector<double> downness(order.size());
      for (std::size_t o = 0; o < order.size(); ++o) {
        const Eigen::Vector3d z_W =
            X_WP0.linear() *
            GraspFrame(*pair, order[o], approaches, Eigen::Vector2d::Zero(), aligned[i])
                .linear()
                .col(2);
        downness[o] = -motion.up.dot(z_W);
      }
      std::vector<std::size_t> rank(order.size());
      std::iota(rank.begin(), rank.end(), 0);
      std::stable_sort(rank.begin(), rank.end(), [&](std::size_t a, std::size_t b) {
        return downness[a] > downness[b] + 1e-12;
      });
      for (std::size_t r : rank) candidates.emplace_back(i, order[r]);
    } else {
      for (int k : order) candidates.emplace_back(i, k);
    }
    return true;
  };
  // Candidates [0, end) exist, or all there are: how many.
  const auto available = [&](std::size_t end) {
    while (candidates.size() < end && add_pair()) {
    }
    return candidates.size();
  };
  std::vector<Verdict> verdicts;
  // Per candidate, the pad offset (index into kPadOffsetFractions) of its last variant checked:
  // centred pads first, the offset ones only when the previous reach below the table.
  std::vector<std::size_t> shift_used;
  const std::vector<std::size_t> grasps = FeasibleInOrder(
      [&](std::size_t end) {
        const std::size_t count = available(end);
        shift_used.resize(count, 0);
        return count;
      },
      [&](std::size_t c) {
        const auto [i, k] = candidates[c];
        const GraspPair& pair = *pairs[i];
        Verdict verdict = Verdict::kHitsTable;
        for (std::size_t v = 0; v < kPadOffsetFractions.size() && verdict == Verdict::kHitsTable;
             ++v) {
          shift_used[c] = v;
          const Eigen::Isometry3d X_PG = GraspFrame(
              pair, k, approaches, PadOffset(v, g.pad_width, g.pad_height), aligned[i]);
          const std::array<ToolBox, 3> boxes = GripperBoxes(pair, X_PG, g);
          // A palm wider than the standard one (a grasp at the full opening) gets its own mesh.
          std::optional<geometry::TriangleMesh> wide_palm;
          std::optional<geometry::CollisionMesh> wide_palm_mesh;
          const Shapes& shapes = *shapes_;
          std::vector<Solid> tool = {{&shapes.finger, &shapes.finger_mesh, boxes[0].X_PB},
                                     {&shapes.finger, &shapes.finger_mesh, boxes[1].X_PB},
                                     {&shapes.palm, &shapes.palm_mesh, boxes[2].X_PB}};
          if (boxes[2].size.x() > shapes.palm_size.x() * (1 + 1e-12)) {
            wide_palm.emplace(geometry::MakeBox(boxes[2].size));
            wide_palm_mesh.emplace(*wide_palm);
            tool[2] = {&*wide_palm, &*wide_palm_mesh, boxes[2].X_PB};
          }
          verdict = CheckTool(tool, motion, [&] {
            if (k == approaches) return HitsPart(tool, *query.part);
            return model.GripperHitsPart(i, k, v, [&] { return HitsPart(tool, *query.part); });
          });
        }
        return verdict;
      },
      [&](std::size_t c) {
        const std::size_t i = candidates[c].first;
        if (pair_taken[i]) return false;
        pair_taken[i] = true;
        return true;
      },
      max_grasps, &verdicts);
  result.grasps_tried = verdicts.size();
  for (Verdict v : verdicts) {
    result.grasps_hit_part += v == Verdict::kHitsPart;
    result.grasps_hit_table += v == Verdict::kHitsTable;
    result.grasps_hit_start += v == Verdict::kHitsStart;
    result.grasps_hit_motion += v == Verdict::kHitsMotion;
  }
  std::vector<ContactResult> grasps_found;
  for (std::size_t c : grasps) {
    const auto [i, k] = candidates[c];
    const GraspPair& pair = *pairs[i];
    ContactResult grasp = result;  // the counters so far
    grasp.status = ContactStatus::kGrasp;
    for (int f = 0; f < 2; ++f) {
      grasp.points_P.push_back(pair.points[static_cast<std::size_t>(f)]);
      grasp.normals_P.push_back(pair.normals[static_cast<std::size_t>(f)]);
      grasp.points_W.push_back(X_WP0 * pair.points[static_cast<std::size_t>(f)]);
      grasp.normals_W.push_back(X_WP0.linear() * pair.normals[static_cast<std::size_t>(f)]);
    }
    grasp.X_PG = GraspFrame(pair, k, approaches, PadOffset(shift_used[c], g.pad_width, g.pad_height),
                            aligned[i]);
    grasp.X_WG = X_WP0 * grasp.X_PG;
    grasp.approach_W = grasp.X_WG.linear().col(2);
    grasp.width = pair.width;
    grasp.quality = pair.epsilon;
    grasps_found.push_back(std::move(grasp));
  }
  *reason =
      !options_.use_gripper ? "the cell has no gripper"
      : pairs.empty()       ? "no antipodal pair within the opening"
                            : fmt::format(
                                  "every grasp collides along the motion ({} candidates: {} with the "
                                        "part itself, {} with the table, {} with static parts at the start, "
                                        "{} later)",
                                  result.grasps_tried, result.grasps_hit_part, result.grasps_hit_table,
                                  result.grasps_hit_start, result.grasps_hit_motion);
  return grasps_found;
}

// The suction stage of Solve: the hold of least utilisation over every cup (ties: the first
// cup); the counts add up over the cups, into `result` too; `reason` says why there is none.
ContactResult ContactPlanner::SolveSuctionCups(const ContactQuery& query,
                                               const PartContactModel& model,
                                               const internal::MotionContext& motion,
                                               ContactResult* counters, std::string* reason) const {
  ContactResult& result = *counters;  // its suction counts are 0 until the end
  std::string& suction_reason = *reason;
  suction_reason = suction_.empty() ? "the cell has no suction cup" : "";
  ContactResult best = result;
  ContactResult counts = result;
  for (std::size_t c = 0; c < suction_.size(); ++c) {
    const Shapes::Cup& shapes = shapes_->cups[c];
    CupTool tool{&suction_[c], c, {}};
    for (std::size_t k = 0; k < shapes.shapes.size(); ++k) {
      tool.solids_C.push_back({&shapes.shapes[k], shapes.meshes[k].get(), shapes.X_CS[k]});
    }
    std::string cup_reason;
    const ContactResult held =
        SolveSuction(query, model, motion, tool, options_, metres_per_unit_, result, &cup_reason);
    counts.suction_candidates += held.suction_candidates;
    counts.suction_tried += held.suction_tried;
    counts.suction_no_seal += held.suction_no_seal;
    counts.suction_rejected += held.suction_rejected;
    if (held.status == ContactStatus::kSuction &&
        (best.status != ContactStatus::kSuction ||
         held.utilisation < best.utilisation)) {
      best = held;
    }
    if (suction_.size() > 1) {
      cup_reason = fmt::format("cup {} (radius {:.3g}): {}", c, suction_[c].cup_radius, cup_reason);
    }
    suction_reason += (c == 0 ? "" : "; ") + cup_reason;
  }
  result.suction_candidates = counts.suction_candidates;
  result.suction_tried = counts.suction_tried;
  result.suction_no_seal = counts.suction_no_seal;
  result.suction_rejected = counts.suction_rejected;
  best.suction_candidates = counts.suction_candidates;
  best.suction_tried = counts.suction_tried;
  best.suction_no_seal = counts.suction_no_seal;
  best.suction_rejected = counts.suction_rejected;
  return best;
}

// The push stage of Solve: every sample solved, then the best within the residual,
// collision-checked; `counters` the counts so far; `reason` why there is none.
ContactResult ContactPlanner::SolvePush(const ContactQuery& query, const PartContactModel& model,
                                        const internal::MotionContext& motion,
                                        const ContactResult& counters, std::string* reason) const {
  const Gripper& g = gripper_;
  ContactResult result = counters;
  const Eigen::Isometry3d& X_WP0 = query.motion_W.front();
  // ---- Push: every sample solved, then the best within the residual, collision-checked. ----
  const std::optional<Wrench> wrench =
      RequiredWrench(query.motion_W, model.mass(), model.frame().center_of_mass, model.inertia(),
                     model.frame().characteristic_length);
  if (!wrench) {
    *reason = "the motion does not move the part";
    return result;
  }
  const geometry::SurfaceSamples& samples = model.samples();
  std::vector<PushSolution> solutions(samples.size());
  tbb::parallel_for(std::size_t{0}, samples.size(), [&](std::size_t s) {
    solutions[s] = SolvePushForce(
        samples.points[s] - model.frame().center_of_mass, -samples.normals[s], *wrench, g.mu,
        model.frame().characteristic_length, options_.push_regularization);
  });
  result.push_candidates = samples.size();
  std::vector<std::size_t> order;
  for (std::size_t s = 0; s < samples.size(); ++s) {
    if (solutions[s].residual <= options_.max_push_residual) order.push_back(s);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (solutions[a].residual != solutions[b].residual)
      return solutions[a].residual < solutions[b].residual;
    const double fa = solutions[a].force.norm(), fb = solutions[b].force.norm();
    if (fa != fb) return fa < fb;
    return a < b;
  });
  result.pushes_in_residual = order.size();
  std::vector<Verdict> push_verdicts;
  const std::vector<std::size_t> pushes = FeasibleInOrder(
      [&](std::size_t end) { return std::min(end, order.size()); },
      [&](std::size_t c) {
        const std::size_t s = order[c];
        const std::vector<Solid> tool = {{&shapes_->pusher, &shapes_->pusher_mesh,
                                          PusherPose(samples.points[s], samples.normals[s], g)}};
        return CheckTool(tool, motion, [&] {
          return model.PusherHitsPart(s, [&] { return HitsPart(tool, *query.part); });
        });
      },
      [](std::size_t) { return true; }, 1, &push_verdicts);
  const std::optional<std::size_t> push =
      pushes.empty() ? std::nullopt : std::optional<std::size_t>(pushes.front());
  result.pushes_tried = push_verdicts.size();
  result.pushes_rejected = result.pushes_tried - (push ? 1 : 0);
  if (push) {
    const std::size_t s = order[*push];
    result.status = ContactStatus::kPush;
    result.points_P = {samples.points[s]};
    result.normals_P = {samples.normals[s]};
    result.points_W = {X_WP0 * samples.points[s]};
    result.normals_W = {X_WP0.linear() * samples.normals[s]};
    result.force_P = solutions[s].force;
    result.force_W = X_WP0.linear() * solutions[s].force;
    result.quality = solutions[s].residual;
    *reason = "";
    return result;
  }
  const double best_residual =
      solutions.empty() ? 1.0
                        : std::min_element(solutions.begin(), solutions.end(),
                                           [](const PushSolution& a, const PushSolution& b) {
                                             return a.residual < b.residual;
                                           })
                              ->residual;
  const std::string push_reason =
      order.empty() ? fmt::format("no push point within the residual {} (best {:.3g})",
                                  options_.max_push_residual, best_residual)
                    : fmt::format(
                          "every push point within the residual collides along the motion ({} "
                          "tried)",
                          result.pushes_tried);
  *reason = push_reason;
  return result;
}

namespace {

// The straight end of a query's motion that a press may take: the segments from the assembled
// pose back along the motion that translate along one direction without turning (and are no
// jump). Positions q count poses from the assembled pose: q = 0 is it, q + 1 one pose farther.
struct PressStretch {
  const ContactQuery* query = nullptr;
  bool last = false;                              // the assembled pose is the motion's last
  Eigen::Isometry3d X_A = Eigen::Isometry3d::Identity();  // the assembled pose
  Eigen::Vector3d d_W = Eigen::Vector3d::Zero();  // the assembly direction (toward X_A)
  std::vector<double> ends;  // per segment q → q + 1: the distance from X_A to position q + 1

  double length() const { return ends.back(); }
  // The motion's index of the segment between positions q and q + 1.
  std::size_t SegmentOf(std::size_t q) const { return last ? query->motion_W.size() - 2 - q : q; }
  // The pose `s` from the assembled pose along the stretch.
  Eigen::Isometry3d At(double s) const {
    Eigen::Isometry3d X = X_A;
    X.translation() -= s * d_W;
    return X;
  }
  // The motion's segment that holds the pose `s` along the stretch.
  std::size_t SegmentAt(double s) const {
    std::size_t q = 0;
    while (q + 1 < ends.size() && ends[q] < s) ++q;
    return SegmentOf(q);
  }
};

std::optional<PressStretch> FindPressStretch(const ContactQuery& query) {
  const std::vector<Eigen::Isometry3d>& m = query.motion_W;
  const std::size_t n = m.size();
  PressStretch stretch;
  stretch.query = &query;
  stretch.last = query.press_end == PressEnd::kLast;
  const auto at = [&](std::size_t q) -> const Eigen::Isometry3d& {
    return stretch.last ? m[n - 1 - q] : m[q];
  };
  stretch.X_A = at(0);
  const auto rotated = [&](const Eigen::Isometry3d& X) {
    return Eigen::AngleAxisd(stretch.X_A.linear().transpose() * X.linear()).angle() > 1e-6;
  };
  for (std::size_t q = 0; q + 1 < n; ++q) {
    const bool jump =
        std::binary_search(query.jumps.begin(), query.jumps.end(), stretch.SegmentOf(q) + 1);
    if (jump || rotated(at(q + 1))) break;
    const Eigen::Vector3d t = at(q).translation() - at(q + 1).translation();
    const double length = t.norm();
    if (length > 0) {
      if (stretch.d_W.isZero()) {
        stretch.d_W = t / length;
      } else if (t.dot(stretch.d_W) < (1 - 1e-6) * length) {
        break;
      }
    }
    stretch.ends.push_back((stretch.ends.empty() ? 0.0 : stretch.ends.back()) + length);
  }
  if (stretch.ends.empty() || stretch.length() <= 0) return std::nullopt;
  return stretch;
}

// Whether the query's part at a pose is captured (ContactOptions::press_probe): moved `probe`
// across the press direction, eight directions 45° apart, it penetrates the static parts
// (geometry::PenetrationDepth on their fields) by at least a quarter of the probe more than where
// it is. Obstacles without their PartGeometry do not count.
bool Captured(const ContactQuery& query, const Eigen::Vector3d& d_W, double probe,
              const Eigen::Isometry3d& X) {
  const Eigen::AlignedBox3d part_box = query.part->part().mesh.Bounds();
  const auto depth = [&](const Eigen::Isometry3d& Y) {
    Eigen::AlignedBox3d box = geometry::TransformedBox(part_box, Y);
    box.min().array() -= probe;
    box.max().array() += probe;
    double deepest = 0;
    for (const Obstacle& o : query.obstacles) {
      if (o.part == nullptr) continue;
      if (!box.intersects(geometry::TransformedBox(o.part->part().mesh.Bounds(), o.X_WO))) continue;
      deepest =
          std::max(deepest, geometry::PenetrationDepth(*query.part, Y, *o.part, o.X_WO, 1024));
    }
    return deepest;
  };
  const Eigen::Vector3d e1 = d_W.unitOrthogonal(), e2 = d_W.cross(e1);
  const double base = depth(X);
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4;
    Eigen::Isometry3d Y = X;
    Y.translation() += probe * (std::cos(a) * e1 + std::sin(a) * e2);
    if (depth(Y) < base + 0.25 * probe) return false;
  }
  return true;
}

// The query for the grasp of a press released `s` along the stretch: the motion from its far end
// to the release pose (jumps kept where they still are), holds only, no press.
ContactQuery HoldUpTo(const ContactQuery& query, const PressStretch& stretch, double s) {
  const std::vector<Eigen::Isometry3d>& m = query.motion_W;
  const std::size_t segment = stretch.SegmentAt(s);
  ContactQuery hold = query;
  hold.press_end = PressEnd::kNone;
  hold.holds_only = true;
  hold.motion_W.clear();
  hold.jumps.clear();
  if (stretch.last) {
    hold.motion_W.assign(m.begin(), m.begin() + static_cast<long>(segment) + 1);
    hold.motion_W.push_back(stretch.At(s));
    for (std::size_t k : query.jumps) {
      if (k <= segment) hold.jumps.push_back(k);
    }
  } else {
    hold.motion_W.push_back(stretch.At(s));
    hold.motion_W.insert(hold.motion_W.end(), m.begin() + static_cast<long>(segment) + 1, m.end());
    for (std::size_t k : query.jumps) {
      if (k > segment + 1) hold.jumps.push_back(k - segment);
    }
  }
  return hold;
}

// The samples where a force along d_P (part frame) is inside the friction cone of μ, least lever
// arm about the centre of mass first (then sample order).
std::vector<std::size_t> PressPoints(const PartContactModel& model, const Eigen::Vector3d& d_P,
                                     double mu) {
  const double cone = 1.0 / std::sqrt(1.0 + mu * mu);
  const geometry::SurfaceSamples& samples = model.samples();
  std::vector<std::size_t> points;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (-samples.normals[i].dot(d_P) >= cone) points.push_back(i);
  }
  const Eigen::Vector3d com = model.frame().center_of_mass;
  const auto arm = [&](std::size_t i) { return (samples.points[i] - com).cross(d_P).norm(); };
  std::stable_sort(points.begin(), points.end(),
                   [&](std::size_t a, std::size_t b) { return arm(a) < arm(b); });
  return points;
}

}  // namespace

// The press stage of Solve (query.press_end set, no hold along the whole motion): the straight
// stretch of the motion that ends at the assembled pose; release poses along it every press_step,
// from the assembled pose out, as long as the part is captured there; the grasp up to the farthest
// of them, and a press point from there whose pusher is clear. When the pusher collides, releases
// nearer the assembled pose are tried (shorter presses, longer holds), at most four in all.
ContactResult ContactPlanner::SolvePress(const ContactQuery& query, const PartContactModel& model,
                                         const ContactResult& counters, std::string* reason) const {
  ContactResult result = counters;
  result.status = ContactStatus::kNone;
  const std::optional<PressStretch> stretch = FindPressStretch(query);
  if (!stretch) {
    *reason = "the motion does not end in a straight translation to press along";
    return result;
  }
  const double size = model.frame().characteristic_length;
  const double probe = options_.press_probe * size;
  const double spacing = std::max(options_.press_step * size, stretch->length() / 64);
  std::vector<double> releases;  // captured release distances, nearest first
  for (double s = spacing; s <= stretch->length() * (1 + 1e-9) && releases.size() < 64;
       s += spacing) {
    const double at = std::min(s, stretch->length());
    if (!Captured(query, stretch->d_W, probe, stretch->At(at))) break;
    releases.push_back(at);
  }
  result.press_releases = releases.size();
  if (releases.empty()) {
    *reason = fmt::format(
        "the part is not captured {:.3g} from its assembled pose (moved {:.3g} sideways it does "
        "not press into a static part)",
        spacing, probe);
    return result;
  }
  const Eigen::Vector3d d_P = stretch->X_A.linear().transpose() * stretch->d_W;
  const std::vector<std::size_t> points = PressPoints(model, d_P, gripper_.mu);
  if (points.empty()) {
    *reason = fmt::format(
        "no surface point where a press along the insertion is inside the friction cone (μ = "
        "{:g})",
        gripper_.mu);
    return result;
  }

  const geometry::SurfaceSamples& samples = model.samples();
  std::string last_reason;
  const std::size_t r = releases.size();
  std::size_t previous = r;
  for (const std::size_t t : {r - 1, (3 * r) / 4, r / 2, r / 4}) {
    if (t >= previous) continue;
    previous = t;
    const double s = releases[t];
    const Eigen::Isometry3d X_R = stretch->At(s);
    const ContactQuery hold = HoldUpTo(query, *stretch, s);
    ContactResult counts;
    const internal::MotionContext hold_motion = PrepareMotion(hold, model, &counts);
    std::string grasp_reason;
    std::vector<ContactResult> grasps =
        SolveGrasps(hold, model, hold_motion, 1, &counts, &grasp_reason);
    if (grasps.empty()) {
      // A release nearer the assembled pose only makes the grasp's motion longer.
      *reason = fmt::format(
          "no grasp holds the part up to {:.3g} from its assembled pose, where it is captured "
          "({})",
          s, grasp_reason);
      if (!last_reason.empty()) *reason = last_reason + "; " + *reason;
      return result;
    }
    // The press: the pusher at the point, rigidly with the part from X_R to the assembled pose.
    ContactQuery press = query;
    press.motion_W = {X_R, stretch->X_A};
    press.jumps.clear();
    ContactResult press_counts;
    const internal::MotionContext press_motion = PrepareMotion(press, model, &press_counts);
    std::vector<Verdict> verdicts;
    const std::vector<std::size_t> found = FeasibleInOrder(
        [&](std::size_t end) { return std::min(end, points.size()); },
        [&](std::size_t c) {
          const std::size_t i = points[c];
          const std::vector<Solid> tool = {
              {&shapes_->pusher, &shapes_->pusher_mesh,
               PusherPose(samples.points[i], samples.normals[i], gripper_)}};
          return CheckTool(tool, press_motion, [&] {
            return model.PusherHitsPart(i, [&] { return HitsPart(tool, *query.part); });
          });
        },
        [](std::size_t) { return true; }, 1, &verdicts);
    result.presses_tried += verdicts.size();
    if (found.empty()) {
      last_reason = fmt::format(
          "released {:.3g} from its assembled pose, every press point's pusher collides ({} "
          "tried)",
          s, verdicts.size());
      continue;
    }
    const std::size_t i = points[found.front()];
    ContactResult grasp = std::move(grasps.front());
    // The grasp's world data at the query's first pose, as for any result.
    const Eigen::Isometry3d& X_WP0 = query.motion_W.front();
    grasp.points_W.clear();
    grasp.normals_W.clear();
    for (std::size_t c = 0; c < grasp.points_P.size(); ++c) {
      grasp.points_W.push_back(X_WP0 * grasp.points_P[c]);
      grasp.normals_W.push_back(X_WP0.linear() * grasp.normals_P[c]);
    }
    grasp.X_WG = X_WP0 * grasp.X_PG;
    grasp.approach_W = grasp.X_WG.linear().col(2);
    Press p;
    p.segment = stretch->SegmentAt(s);
    p.X_WP_release = X_R;
    p.length = s;
    p.point_P = samples.points[i];
    p.normal_P = samples.normals[i];
    p.force_P = model.mass() * d_P;
    grasp.press = p;
    grasp.press_releases = result.press_releases;
    grasp.presses_tried = result.presses_tried;
    grasp.motion_poses = hold_motion.poses.size() + press_motion.poses.size();
    *reason = "";
    return grasp;
  }
  *reason = last_reason;
  return result;
}

}  // namespace assemble::contact
