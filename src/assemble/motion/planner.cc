#include "assemble/motion/planner.h"

#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/base/spaces/SO3StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/common/timer.h"
#include "assemble/motion/path_check.h"
#include "assemble/motion/resting.h"
#include "assemble/motion/scene.h"

namespace assemble::motion {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using internal::PartShape;
using internal::Scene;

// OMPL's messages go to our log at debug level: the outcome is reported as a status.
class OmplToLog : public ompl::msg::OutputHandler {
 public:
  void log(const std::string& text, ompl::msg::LogLevel level, const char* filename,
           int line) override {
    (void)filename;
    (void)line;
    log::Debug("ompl ({}): {}", level >= ompl::msg::LOG_WARN ? "warning" : "info", text);
  }
};

// Once per process, before any OMPL object exists: our log handler, and the global seed. Every RNG
// whose numbers shape a path (the state samplers, RRT-Connect's and the simplifier's) is reseeded
// below from MotionOptions::seed; the global seed only reaches the nearest-neighbour structure's
// pivot choice (GNAT), which does not change its exact answers. Fixing it keeps that reproducible
// as well when the parts are planned in a fixed order.
void InitOmpl() {
  static std::once_flag once;
  std::call_once(once, [] {
    static OmplToLog handler;
    ompl::msg::useOutputHandler(&handler);
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(1);
  });
}

// SplitMix64: independent, reproducible seeds for each (step, use) from the user's seed.
std::uint_fast32_t MixSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (1 + a) + 0xBF58476D1CE4E5B9ull * (1 + b);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return static_cast<std::uint_fast32_t>((z ^ (z >> 31)) & 0xFFFFFFFFull);
}

// OMPL's samplers, planner and simplifier, with their RNG seeded explicitly (ompl::RNG's
// setLocalSeed) instead of from the process-wide seed sequence, so that a motion depends on the
// seed and the step only, not on how many OMPL objects were made before, or on which thread.
template <class Sampler>
class SeededSampler : public Sampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : Sampler(space) {
    this->rng_.setLocalSeed(seed);
  }
};

class SeededRrtConnect : public og::RRTConnect {
 public:
  SeededRrtConnect(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed)
      : og::RRTConnect(si) {
    rng_.setLocalSeed(seed);
  }
};

class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed)
      : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

// The state is the pose X_WC of the planning frame C: the part frame moved to its bounding-box
// centre, so that rotations turn the part about its middle.
Eigen::Isometry3d FromState(const ob::State* state, const Eigen::Vector3d& center_P) {
  const auto* se3 = state->as<ob::SE3StateSpace::StateType>();
  const ob::SO3StateSpace::StateType& r = se3->rotation();
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  X_WC.translation() = Eigen::Vector3d(se3->getX(), se3->getY(), se3->getZ());
  return X_WC * Eigen::Translation3d(-center_P);
}

void ToState(const Eigen::Isometry3d& X_WP, const Eigen::Vector3d& center_P, ob::State* state) {
  const Eigen::Isometry3d X_WC = X_WP * Eigen::Translation3d(center_P);
  auto* se3 = state->as<ob::SE3StateSpace::StateType>();
  se3->setXYZ(X_WC.translation().x(), X_WC.translation().y(), X_WC.translation().z());
  const Eigen::Quaterniond q = Eigen::Quaterniond(X_WC.linear()).normalized();
  ob::SO3StateSpace::StateType& r = se3->rotation();
  r.x = q.x();
  r.y = q.y();
  r.z = q.z();
  r.w = q.w();
}

bool SamePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double length_tolerance) {
  return (a.translation() - b.translation()).norm() <= length_tolerance &&
         (a.linear() - b.linear()).norm() <= 1e-6;
}

// How many pieces a segment of the free-space part is cut into for the output: no point moves more
// than `step` (planning metric), and the rotation per piece is small enough that the motion
// format's interpolation (lerp of X_WP's origin, slerp) stays within `deviation` of the planner's
// (lerp of the centre C, slerp): the two differ by the chord-versus-arc gap of the vector from the
// origin to C, |center_P| (1 − cos(θ/2)) ≤ |center_P| θ² / 8.
int Pieces(const PartShape& shape, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b,
           double step, double deviation) {
  const double distance = internal::PlanningDistance(shape, X_a, X_b);
  int count = std::max(1, static_cast<int>(std::ceil(distance / step)));
  const double offset = shape.center_P.norm();
  if (offset > 0 && deviation > 0) {
    const double max_angle = std::sqrt(8 * deviation / offset);
    const double angle =
        Eigen::Quaterniond(X_a.linear()).angularDistance(Eigen::Quaterniond(X_b.linear()));
    count = std::max(count, static_cast<int>(std::ceil(angle / max_angle)));
  }
  return count;
}

// The centre-frame interpolation the planner validates (lerp of C, slerp).
Eigen::Isometry3d InterpolateAboutCenter(const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b,
                                         double t, const Eigen::Vector3d& center_P) {
  const Eigen::Isometry3d X_C = internal::Interpolate(X_a * Eigen::Translation3d(center_P),
                                                      X_b * Eigen::Translation3d(center_P), t);
  return X_C * Eigen::Translation3d(-center_P);
}

// A straight segment is free when every pose at the validity step is.
std::optional<internal::Hit> SegmentHit(const Scene& scene, const PartShape& shape,
                                        const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b,
                                        double step, bool include_assembled,
                                        double table_allowance = 0) {
  const int count =
      std::max(1, static_cast<int>(std::ceil(internal::MotionBound(shape, X_a, X_b) / step)));
  for (int j = 1; j <= count; ++j) {
    if (std::optional<internal::Hit> hit =
            scene.FirstHit(internal::Interpolate(X_a, X_b, static_cast<double>(j) / count),
                           include_assembled, table_allowance)) {
      return hit;
    }
  }
  return std::nullopt;
}

struct StepInput {
  std::size_t step;
  std::size_t part;
  std::vector<std::size_t> assembled;
  std::vector<std::size_t> resting;
  const std::vector<Eigen::Isometry3d>* removal_path;
  const AttachedTool* tool;  // null: none
};

// One planning attempt for one step at a validity step of `fraction` × the thinnest width, with
// `budget_s` seconds for RRT-Connect.
Motion PlanAttempt(const geometry::Assembly& assembly, const std::vector<PartShape>& shapes,
                   const Table& table, const StepInput& input,
                   const std::vector<Eigen::Isometry3d>& X_WP_rest, const MotionOptions& options,
                   int attempt, double fraction, double budget_s) {
  const std::size_t part = input.part;
  const std::string& id = assembly.part(part).id;
  // With a tool, the moving body is the part and the tool: its shape (hull, centre, radius) for
  // the table, the metric and the planning frame; the part's own width and the tool's thinnest
  // solid for the validity step.
  const AttachedTool* tool = input.tool;
  std::vector<PartShape> with_tool;
  if (tool) {
    with_tool = shapes;
    geometry::TriangleMesh body = assembly.part(part).mesh;
    body.Append(tool->mesh_P);
    with_tool[part] = internal::ShapeOf(body);
  }
  const std::vector<PartShape>& moving_shapes = tool ? with_tool : shapes;
  const PartShape& shape = moving_shapes[part];
  const double diagonal = assembly.Diagonal();
  Motion motion;
  motion.part = part;
  motion.static_parts = input.assembled;
  motion.resting_parts = input.resting;
  Scene scene(assembly, moving_shapes, part, table, options.table_clearance_relative * diagonal,
              input.assembled, input.resting, X_WP_rest);
  std::vector<double> widths = scene.ObstacleWidths();
  if (tool) {
    scene.AttachTool(tool->mesh_P);
    widths.push_back(shapes[part].width);
    widths.push_back(tool->thinnest);
  }
  const double reach = tool ? 0.0 : options.tool_reach;
  const double step = internal::ValidityStep(shape, widths, fraction);
  motion.validity_step = step;
  const auto failed = [&](MotionStatus status, std::string message) {
    motion.status = status;
    motion.message = fmt::format("part {}: {}", id, message);
    motion.path_W.clear();
    return motion;
  };

  // Endpoints of the free-space part: the resting pose and the start of the insertion.
  const Eigen::Isometry3d& X_start = X_WP_rest[part];
  const std::vector<Eigen::Isometry3d>& removal = *input.removal_path;
  const Eigen::Isometry3d& X_goal = removal.empty() ? assembly.part(part).X_WP : removal.back();
  if (const std::optional<internal::Hit> hit = scene.FirstHit(X_start)) {
    return failed(MotionStatus::kStartInCollision,
                  "the resting pose collides with " + hit->Describe(assembly));
  }
  // The removal path may slide along the table within the insertion tolerance (the disassembly
  // level's penetration tolerance is about 2e-4 of the diagonal).
  const double insertion_allowance = options.insertion_tolerance_relative * diagonal;
  if (const std::optional<internal::Hit> hit =
          scene.FirstHit(X_goal, !removal.empty(), removal.empty() ? 0.0 : insertion_allowance)) {
    return failed(MotionStatus::kGoalInCollision,
                  fmt::format("the {} collides with {}",
                              removal.empty() ? "assembled pose" : "insertion start",
                              hit->Describe(assembly)));
  }
  // The insertion must also stay clear of the table and of the resting parts (the disassembly
  // level knew neither); the assembled parts are left to the tolerant check in CheckMotion.
  for (std::size_t i = 0; i + 1 < removal.size(); ++i) {
    if (const std::optional<internal::Hit> hit = SegmentHit(
            scene, shape, removal[i], removal[i + 1], step, false, insertion_allowance)) {
      return failed(MotionStatus::kGoalInCollision,
                    fmt::format("the insertion (removal pose {}) passes through {}", i,
                                hit->Describe(assembly)));
    }
  }
  // Straight lifts off the table: from the resting pose, and down to the goal when it is near
  // the table (the base part, parts assembled on the table), where that is free. RRT-Connect then
  // starts and ends clear of the table, which a discrete check at any resolution cannot guarantee
  // for poses that touch it. The lift is the part's radius (and at least the tool's reach) when
  // that is free, so that RRT-Connect may turn the part any way at once without bringing it back
  // down to the table; else at least the validity step and 1 % of the diagonal.
  const double low_lift = std::max(step, 0.01 * diagonal);
  const double lift = std::max({low_lift, shape.radius, reach});
  const auto lifted = [&](const Eigen::Isometry3d& X, bool include_assembled,
                          bool high) -> Eigen::Isometry3d {
    for (const double height : {high ? lift : low_lift, low_lift}) {
      const Eigen::Isometry3d X_up = Eigen::Translation3d(height * table.up_W) * X;
      if (!SegmentHit(scene, shape, X, X_up, step, include_assembled)) return X_up;
    }
    return X;
  };
  const auto lowest = [&](const Eigen::Isometry3d& X) {
    return table.LowestHeight(shape.hull_vertices_P, X);
  };
  const double goal_height = lowest(X_goal);
  // The insertion start of a non-base part is only raised off the table by the low lift: a high
  // lift there would stand in for the removal path the sequence level found. With a tool and
  // descend_onto_insertion, a straight descent from the tool's reach is added before it (where
  // free): an approach to the insertion start, which the motion still passes through.
  const Eigen::Isometry3d X_free_start = lifted(X_start, true, true);
  Eigen::Isometry3d X_free_goal =
      goal_height < low_lift || (removal.empty() && goal_height < lift)
          ? lifted(X_goal, true, removal.empty())
          : X_goal;
  if (reach > 0 && options.descend_onto_insertion && !removal.empty() && goal_height < reach) {
    const Eigen::Isometry3d X_up =
        Eigen::Translation3d((reach - goal_height) * table.up_W) * X_goal;
    if (!SegmentHit(scene, shape, X_goal, X_up, step, true)) X_free_goal = X_up;
  }
  // With a tool: every free-space state keeps the part's lowest point the tool's reach above the
  // table, except near the endpoints, where the height asked for falls to theirs at half the
  // planning distance (which bounds how far any point has moved). So a grasp taken at the resting
  // pose is not turned down into the table far from both ends, while the part may still come in
  // low to an insertion start that is not lifted. A vertical lift or descent meets the rule with
  // room to spare.
  const double start_low = lowest(X_free_start), goal_low = lowest(X_free_goal);
  const auto high_enough = [&, reach, start_low, goal_low](const Eigen::Isometry3d& X) {
    if (reach <= 0) return true;
    const double asked =
        std::min({reach, start_low + 0.5 * internal::PlanningDistance(shape, X, X_free_start),
                  goal_low + 0.5 * internal::PlanningDistance(shape, X, X_free_goal)}) -
        1e-9 * diagonal;
    // The bounding sphere about the centre first (most states are far above the table).
    if (table.HeightOf(X * shape.center_P) - shape.radius >= asked) return true;
    return lowest(X) >= asked;
  };

  // The SE(3) space of the planning frame C. Bounds: every obstacle, both endpoints, plus the
  // part's radius and a margin; positions below the table plane are cut off when up is an axis.
  auto space = std::make_shared<ob::SE3StateSpace>();
  Eigen::AlignedBox3d box = scene.Bounds();
  box.extend(X_free_start * shape.center_P);
  box.extend(X_free_goal * shape.center_P);
  const double margin = shape.radius + options.workspace_margin_relative * diagonal;
  box.min().array() -= margin;
  box.max().array() += margin;
  for (int axis = 0; axis < 3; ++axis) {
    if (table.up_W[axis] == 1) box.min()[axis] = std::max(box.min()[axis], table.height);
    if (table.up_W[axis] == -1) box.max()[axis] = std::min(box.max()[axis], -table.height);
  }
  ob::RealVectorBounds bounds(3);
  for (int axis = 0; axis < 3; ++axis) {
    bounds.setLow(axis, box.min()[axis]);
    bounds.setHigh(axis, box.max()[axis]);
  }
  space->setBounds(bounds);
  // SO(3)'s distance is half the rotation angle: weight 2 × radius makes the metric translation
  // of C + radius × angle, a bound on every point's displacement.
  space->setSubspaceWeight(1, 2 * std::max(shape.radius, 1e-12));
  auto sampler_count = std::make_shared<std::atomic<std::uint64_t>>(0);
  const std::uint64_t seed = options.seed;
  const std::uint64_t step_index = 8 * input.step + static_cast<std::uint64_t>(attempt);
  space->setStateSamplerAllocator([seed, step_index, sampler_count](const ob::StateSpace* s) {
    const std::uint64_t k = (*sampler_count)++;
    const auto* se3 = s->as<ob::SE3StateSpace>();
    const double total = se3->getSubspaceWeight(0) + se3->getSubspaceWeight(1);
    auto sampler = std::make_shared<ob::CompoundStateSampler>(s);
    sampler->addSampler(std::make_shared<SeededSampler<ob::RealVectorStateSampler>>(
                            se3->getSubspace(0).get(), MixSeed(seed, step_index, 2 * k)),
                        se3->getSubspaceWeight(0) / total);
    sampler->addSampler(std::make_shared<SeededSampler<ob::SO3StateSampler>>(
                            se3->getSubspace(1).get(), MixSeed(seed, step_index, 2 * k + 1)),
                        se3->getSubspaceWeight(1) / total);
    return sampler;
  });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  const Eigen::Vector3d center_P = shape.center_P;
  si->setStateValidityChecker([&scene, &high_enough, center_P](const ob::State* state) {
    const Eigen::Isometry3d X = FromState(state, center_P);
    return high_enough(X) && !scene.FirstHit(X).has_value();
  });
  si->setStateValidityCheckingResolution(step / space->getMaximumExtent());
  si->setup();

  ob::ScopedState<ob::SE3StateSpace> start(space), goal(space);
  ToState(X_free_start, center_P, start.get());
  ToState(X_free_goal, center_P, goal.get());
  auto problem = std::make_shared<ob::ProblemDefinition>(si);
  problem->setStartAndGoalStates(start, goal);
  auto planner = std::make_shared<SeededRrtConnect>(si, MixSeed(seed, step_index, 1u << 20));
  planner->setProblemDefinition(problem);
  planner->setup();

  const Stopwatch rrt_clock;
  const ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(budget_s));
  motion.rrt_ms = rrt_clock.ElapsedMs();
  {
    ob::PlannerData data(si);
    planner->getPlannerData(data);
    motion.rrt_states = data.numVertices();
  }
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    switch (ob::PlannerStatus::StatusType(status)) {
      case ob::PlannerStatus::INVALID_START:
        return failed(MotionStatus::kStartInCollision, "RRT-Connect rejected the resting pose");
      case ob::PlannerStatus::INVALID_GOAL:
      case ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE:
        return failed(MotionStatus::kGoalInCollision, "RRT-Connect rejected the insertion start");
      case ob::PlannerStatus::TIMEOUT:
      case ob::PlannerStatus::APPROXIMATE_SOLUTION:
        return failed(MotionStatus::kTimeout,
                      fmt::format("RRT-Connect found no path in {:.3g} s ({} states)",
                                  options.time_budget_s, motion.rrt_states));
      default:
        return failed(MotionStatus::kNoPath,
                      fmt::format("RRT-Connect ended without a path: {}", status.asString()));
    }
  }

  og::PathGeometric path = *problem->getSolutionPath()->as<og::PathGeometric>();
  motion.length_raw = path.length();
  const Stopwatch simplify_clock;
  SeededSimplifier simplifier(si, MixSeed(seed, step_index, 1u << 21));
  for (int round = 0; round < options.simplify_rounds; ++round) {
    const bool reduced = simplifier.reduceVertices(path);
    const bool shortcut = simplifier.shortcutPath(path);
    if (!reduced && !shortcut) break;
  }
  if (options.simplify_rounds > 0) simplifier.collapseCloseVertices(path);
  motion.simplify_ms = simplify_clock.ElapsedMs();
  motion.length_simplified = path.length();

  // Output: the lift, the free-space part and the descent at the validity step (about C, as
  // validated), exact endpoints, then the reversed removal path.
  std::vector<Eigen::Isometry3d> waypoints = {X_start};
  for (std::size_t i = 0; i < path.getStateCount(); ++i)
    waypoints.push_back(FromState(path.getState(i), center_P));
  waypoints[1] = X_free_start;
  waypoints.back() = X_free_goal;
  waypoints.push_back(X_goal);
  const double deviation = 0.1 * options.table_clearance_relative * diagonal;
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    const Eigen::Isometry3d& X_a = waypoints[i];
    const Eigen::Isometry3d& X_b = waypoints[i + 1];
    if (SamePose(X_a, X_b, 0)) continue;  // no lift there
    const int count = Pieces(shape, X_a, X_b, step, deviation);
    for (int j = 0; j < count; ++j) {
      motion.path_W.push_back(
          InterpolateAboutCenter(X_a, X_b, static_cast<double>(j) / count, center_P));
    }
  }
  if (motion.path_W.empty()) motion.path_W.push_back(X_start);
  motion.path_W.front() = X_start;
  motion.path_W.push_back(X_goal);
  motion.insertion_begin = motion.path_W.size() - 1;
  for (std::size_t i = removal.size() - std::min<std::size_t>(removal.size(), 1); i-- > 0;) {
    motion.path_W.push_back(removal[i]);
    motion.insertion_length +=
        internal::PlanningDistance(shapes[part], removal[i + 1], removal[i]);
  }
  motion.path_W.back() = assembly.part(part).X_WP;

  const Stopwatch check_clock;
  const PathCheck check =
      internal::CheckMotionWithShapes(assembly, shapes, motion, X_WP_rest, options);
  motion.check_ms = check_clock.ElapsedMs();
  motion.checked_poses = check.checked_poses;
  if (!check.valid)
    return failed(MotionStatus::kCheckFailed, "independent check: " + check.message);
  motion.status = MotionStatus::kSolved;
  return motion;
}

// The planner validates poses `validity_step` apart while the independent check looks 4× finer,
// so a path may graze an obstacle between the planner's samples (shallow, in tight spots). Then
// the part is planned again at the check's resolution (fresh seeds, the remaining budget), at most
// twice; deterministic like every attempt.
Motion PlanStep(const geometry::Assembly& assembly, const std::vector<PartShape>& shapes,
                const Table& table, const StepInput& input,
                const std::vector<Eigen::Isometry3d>& X_WP_rest, const MotionOptions& options) {
  const Stopwatch clock;
  double fraction = options.resolution_fraction;
  double rrt_ms = 0;
  Motion motion;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const double budget_s = options.time_budget_s - clock.ElapsedSeconds();
    if (attempt > 0 && budget_s <= 0) break;
    const std::string previous = motion.message;
    motion = PlanAttempt(assembly, shapes, table, input, X_WP_rest, options, attempt, fraction,
                         std::max(budget_s, 1e-3));
    rrt_ms += motion.rrt_ms;
    motion.rrt_ms = rrt_ms;
    motion.attempts = attempt + 1;
    if (!previous.empty() && motion.status != MotionStatus::kSolved)
      motion.message += " (earlier: " + previous + ")";
    if (motion.status != MotionStatus::kCheckFailed) break;
    fraction *= options.check_fraction;
  }
  return motion;
}

}  // namespace

const char* ToString(MotionStatus status) {
  switch (status) {
    case MotionStatus::kSolved:
      return "solved";
    case MotionStatus::kStartInCollision:
      return "start in collision";
    case MotionStatus::kGoalInCollision:
      return "goal in collision";
    case MotionStatus::kTimeout:
      return "timeout";
    case MotionStatus::kNoPath:
      return "no path";
    case MotionStatus::kCheckFailed:
      return "check failed";
  }
  return "?";
}

MotionPlan PlanMotions(const geometry::Assembly& assembly, const std::vector<std::size_t>& order,
                       const std::vector<std::vector<Eigen::Isometry3d>>& removal_paths,
                       const std::vector<Eigen::Isometry3d>& X_WP_rest,
                       const MotionOptions& options) {
  const Stopwatch clock;
  const std::size_t n = assembly.num_parts();
  ASSEMBLE_THROW_UNLESS(X_WP_rest.size() == n, "PlanMotions: {} resting poses for {} parts",
                        X_WP_rest.size(), n);
  ASSEMBLE_THROW_UNLESS(removal_paths.size() == order.size(),
                        "PlanMotions: {} removal paths for {} steps", removal_paths.size(),
                        order.size());
  ASSEMBLE_THROW_UNLESS(
      options.time_budget_s > 0 && options.resolution_fraction > 0 && options.check_fraction > 0,
      "PlanMotions: time budget, resolution and check fractions must be positive");
  for (std::size_t k = 0; k < options.tools.size(); ++k) {
    const AttachedTool& tool = options.tools[k];
    if (tool.empty()) continue;
    ASSEMBLE_THROW_UNLESS(std::isfinite(tool.thinnest) && tool.thinnest > 0,
                          "PlanMotions: the tool of step {} needs a finite thinnest width > 0, "
                          "got {}",
                          k, tool.thinnest);
    for (const Eigen::Vector3d& v : tool.mesh_P.vertices) {
      ASSEMBLE_THROW_UNLESS(v.allFinite(), "PlanMotions: the tool of step {} has a non-finite "
                                           "vertex",
                            k);
    }
  }
  std::vector<bool> seen(n, false);
  const double tolerance = 1e-6 * assembly.Diagonal();
  std::vector<StepInput> steps;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t part = order[k];
    ASSEMBLE_THROW_UNLESS(part < n && !seen[part],
                          "PlanMotions: step {} names part {} twice or out of range", k, part);
    seen[part] = true;
    const std::vector<Eigen::Isometry3d>& removal = removal_paths[k];
    ASSEMBLE_THROW_UNLESS(k == 0 || !removal.empty(),
                          "PlanMotions: part {} (step {}) has no removal path",
                          assembly.part(part).id, k);
    ASSEMBLE_THROW_UNLESS(
        removal.empty() || SamePose(removal.front(), assembly.part(part).X_WP, tolerance),
        "PlanMotions: the removal path of part {} does not start at its assembled pose",
        assembly.part(part).id);
    StepInput input{k,
                    part,
                    {order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k)},
                    {order.begin() + static_cast<std::ptrdiff_t>(k) + 1, order.end()},
                    &removal,
                    k < options.tools.size() && !options.tools[k].empty() ? &options.tools[k]
                                                                          : nullptr};
    steps.push_back(std::move(input));
  }
  InitOmpl();
  const std::vector<PartShape> shapes = internal::ShapesOf(assembly);
  const Table table = TableOf(assembly);
  MotionPlan plan;
  plan.motions.resize(steps.size());
  std::vector<bool> wanted(steps.size(), options.only_steps.empty());
  for (std::size_t k : options.only_steps) {
    ASSEMBLE_THROW_UNLESS(k < steps.size(), "PlanMotions: step {} of {} asked for", k,
                          steps.size());
    wanted[k] = true;
  }
  const auto run = [&](std::size_t k) {
    if (!wanted[k]) {
      plan.motions[k].part = steps[k].part;
      plan.motions[k].message = "not planned in this call";
      return;
    }
    plan.motions[k] = PlanStep(assembly, shapes, table, steps[k], X_WP_rest, options);
  };
  if (options.parallel) {
    tbb::parallel_for(std::size_t{0}, steps.size(), run);
  } else {
    for (std::size_t k = 0; k < steps.size(); ++k) run(k);
  }
  for (std::size_t k = 0; k < plan.motions.size(); ++k) {
    const Motion& motion = plan.motions[k];
    if (motion.status == MotionStatus::kSolved) {
      ++plan.solved;
    } else if (wanted[k]) {
      log::Debug("motion: {} ({})", motion.message, ToString(motion.status));
    }
  }
  plan.time_ms = clock.ElapsedMs();
  return plan;
}

}  // namespace assemble::motion
