#include "assemble/motion/planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "assemble/common/error.h"
#include "assemble/geometry/collision.h"
#include "assemble/motion/path_check.h"
#include "assemble/motion/resting.h"
#include "tests/motion/motion_test_util.h"

namespace assemble::motion {
namespace {

using testing::Box;
using testing::ExpectCollisionFree;
using testing::MakeAssembly;
using testing::Moved;
using testing::SamePath;

std::vector<Eigen::Isometry3d> StraightRemoval(const Eigen::Isometry3d& X_WP,
                                               const Eigen::Vector3d& offset) {
  return {X_WP, testing::Shifted(X_WP, offset)};
}

// A 60×60×10 plate with a Ø10 hole on the table, a Ø9.9 peg in the hole (0.05 mm radial
// clearance) and a block on the plate. The peg's part frame is its own centre, so its assembled
// pose is a real transform.
struct PegScene {
  geometry::Assembly assembly;
  std::vector<std::size_t> order = {0, 1, 2};
  std::vector<std::vector<Eigen::Isometry3d>> removal_paths;

  PegScene()
      : assembly(MakeAssembly({
            {"plate",
             Moved(geometry::MakePlateWithHole({60, 60, 10}, 5.0, 32), {0, 0, 5}),
             Eigen::Isometry3d::Identity(),
             {}},
            {"peg",
             geometry::MakeCylinder(4.95, 30, 32),
             Eigen::Isometry3d(Eigen::Translation3d(0, 0, 17)),
             {}},
            {"block", Box({15, 15, 10}, {28, 28, 20}), Eigen::Isometry3d::Identity(), {}},
        })) {
    removal_paths = {{},
                     StraightRemoval(assembly.part(1).X_WP, {0, 0, 40}),
                     StraightRemoval(assembly.part(2).X_WP, {0, 0, 15})};
  }
};

MotionOptions TestOptions() {
  MotionOptions options;
  options.time_budget_s = 10;
  return options;
}

TEST(MotionPlannerTest, EveryPartReachesItsPlaceFromItsRestingPose) {
  const PegScene scene;
  const geometry::Assembly& assembly = scene.assembly;
  const std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(assembly).X_WP_rest();
  const MotionPlan plan =
      PlanMotions(assembly, scene.order, scene.removal_paths, rest, TestOptions());
  ASSERT_EQ(plan.motions.size(), 3u);
  EXPECT_TRUE(plan.all_solved());
  for (std::size_t k = 0; k < plan.motions.size(); ++k) {
    const Motion& motion = plan.motions[k];
    SCOPED_TRACE(assembly.part(motion.part).id);
    ASSERT_EQ(motion.status, MotionStatus::kSolved) << motion.message;
    EXPECT_EQ(motion.part, scene.order[k]);
    // Exact endpoints.
    EXPECT_TRUE(motion.path_W.front().matrix() == rest[motion.part].matrix());
    EXPECT_TRUE(motion.path_W.back().matrix() == assembly.part(motion.part).X_WP.matrix());
    EXPECT_EQ(motion.static_parts,
              std::vector<std::size_t>(scene.order.begin(), scene.order.begin() + k));
    EXPECT_EQ(motion.resting_parts.size(), scene.order.size() - k - 1);
    EXPECT_GT(motion.length_raw, 0);
    EXPECT_LE(motion.length_simplified, motion.length_raw + 1e-9);
    // Collision-free under the test's own check at 0.1 mm, and under the module's.
    ExpectCollisionFree(assembly, motion, rest, 0.0, 0.1, 1e-3);
    const PathCheck check = CheckMotion(assembly, motion, rest, TestOptions());
    EXPECT_TRUE(check.valid) << check.message;
    EXPECT_GT(check.checked_poses, motion.path_W.size() - 1);
    // Consecutive poses are close: no point moves more than the validity step in the free part.
    double reach = 0;
    for (const Eigen::Vector3d& v : assembly.part(motion.part).mesh.vertices)
      reach = std::max(reach, v.norm());
    for (std::size_t i = 0; i < motion.insertion_begin; ++i) {
      const Eigen::Isometry3d& a = motion.path_W[i];
      const Eigen::Isometry3d& b = motion.path_W[i + 1];
      double moved = 0;
      for (const Eigen::Vector3d& v : assembly.part(motion.part).mesh.vertices)
        moved = std::max(moved, (a * v - b * v).norm());
      EXPECT_LE(moved, motion.validity_step * (1 + 1e-6)) << "segment " << i;
    }
  }
  // The base's motion ends at its assembled pose with no insertion; the others end with their
  // removal path reversed.
  EXPECT_EQ(plan.motions[0].insertion_begin, plan.motions[0].path_W.size() - 1);
  for (std::size_t k = 1; k < 3; ++k) {
    const Motion& motion = plan.motions[k];
    const std::vector<Eigen::Isometry3d>& removal = scene.removal_paths[k];
    ASSERT_EQ(motion.path_W.size() - motion.insertion_begin, removal.size());
    for (std::size_t i = 0; i < removal.size(); ++i) {
      EXPECT_TRUE(motion.path_W[motion.insertion_begin + i].matrix() ==
                  removal[removal.size() - 1 - i].matrix());
    }
  }
}

TEST(MotionPlannerTest, AToolReachKeepsTheTurningPartHighAndEndsAsAsked) {
  // The block (13 × 13 × 10, inserted from 15 mm above its place) held by a tool reaching 50 mm
  // below it: wherever the part turns in free space, its lowest point stays 50 mm above the
  // table (up to one validity step between checked states), so no grasp taken at the resting
  // pose is turned into the table. Only the block's step is planned.
  const PegScene scene;
  const geometry::Assembly& assembly = scene.assembly;
  const std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(assembly).X_WP_rest();
  MotionOptions options = TestOptions();
  options.tool_reach = 50;
  options.only_steps = {2};
  const auto lowest = [&](const Eigen::Isometry3d& X) {
    double h = INFINITY;
    for (const Eigen::Vector3d& v : assembly.part(2).mesh.vertices) h = std::min(h, (X * v).z());
    return h;
  };
  const Eigen::Vector3d centre_P = assembly.part(2).mesh.Bounds().center();
  const auto angle = [](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  };
  for (const bool descend : {true, false}) {
    SCOPED_TRACE(descend ? "straight descent" : "free descent");
    options.descend_onto_insertion = descend;
    const MotionPlan plan = PlanMotions(assembly, scene.order, scene.removal_paths, rest, options);
    for (std::size_t k : {0u, 1u}) {
      EXPECT_NE(plan.motions[k].status, MotionStatus::kSolved);
      EXPECT_EQ(plan.motions[k].message, "not planned in this call");
    }
    const Motion& motion = plan.motions[2];
    ASSERT_EQ(motion.status, MotionStatus::kSolved) << motion.message;
    ExpectCollisionFree(assembly, motion, rest, 0.0, 0.1, 1e-3);
    const Eigen::Isometry3d& X_rest = motion.path_W.front();
    const Eigen::Isometry3d& X_insert = motion.path_W[motion.insertion_begin];
    EXPECT_NEAR(lowest(X_insert), 25, 1e-9);  // the plate's top at 10, plus the 15 mm removal
    // A straight lift of the tool's reach off the table first.
    bool lifted = false;
    for (std::size_t i = 1; i < motion.insertion_begin && !lifted; ++i) {
      lifted = angle(motion.path_W[i], X_rest) < 1e-9 && lowest(motion.path_W[i]) >= 50 - 1e-9;
    }
    EXPECT_TRUE(lifted);
    std::size_t turned = 0;
    for (std::size_t i = 0; i <= motion.insertion_begin; ++i) {
      const Eigen::Isometry3d& X = motion.path_W[i];
      if (angle(X, X_rest) < 1e-9 || angle(X, X_insert) < 1e-9) continue;
      ++turned;
      // Near the insertion start a free descent may come lower: down to its height at half the
      // distance (the centre's translation + radius × angle) from it; the centre's translation
      // alone gives a looser bound.
      const double centre_moved = (X * centre_P - X_insert * centre_P).norm();
      const double bound = descend ? 50 : std::min(50.0, 25 + 0.5 * centre_moved);
      EXPECT_GE(lowest(X), bound - motion.validity_step - 1e-9) << "pose " << i;
    }
    EXPECT_GT(turned, 0u);
    if (descend) {  // ... and a straight descent onto the insertion start
      const Eigen::Isometry3d& X_before = motion.path_W[motion.insertion_begin - 1];
      EXPECT_LT(angle(X_before, X_insert), 1e-9);
      EXPECT_LT((X_before.translation() - X_insert.translation()).head<2>().norm(), 1e-9);
    }
  }
}

TEST(MotionPlannerTest, AHeldToolIsKeptClearOfTheTableAndThePartsAlongTheFreeSpaceMotion) {
  // The block (13 × 13 × 10) held by a tool: a 70 mm bar, 4 mm thick, 6 mm above its top, across
  // the block and out over the peg's side, and a finger from the bar down the block's side to
  // 2 mm above its bottom. Planned for the block alone the motion never looks at the tool; held,
  // every pose of the free-space motion keeps the tool's vertices above the table and its mesh off
  // the plate and the peg, and the validity step respects the 4 mm bar.
  const PegScene scene;
  const geometry::Assembly& assembly = scene.assembly;
  const std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(assembly).X_WP_rest();
  const Eigen::AlignedBox3d block = assembly.part(2).mesh.Bounds();
  const double top = block.max().z(), bottom = block.min().z();
  const Eigen::Vector3d mid = block.center();
  AttachedTool tool;
  tool.mesh_P = Box({mid.x() - 35, mid.y() - 5, top + 6}, {mid.x() + 35, mid.y() + 5, top + 10});
  tool.mesh_P.Append(Box({block.max().x() + 1, mid.y() - 5, bottom + 2},
                         {block.max().x() + 5, mid.y() + 5, top + 6}));
  tool.thinnest = 4;
  MotionOptions options = TestOptions();
  options.only_steps = {2};
  options.tools.resize(3);
  options.tools[2] = tool;
  const MotionPlan plan = PlanMotions(assembly, scene.order, scene.removal_paths, rest, options);
  const Motion& motion = plan.motions[2];
  ASSERT_EQ(motion.status, MotionStatus::kSolved) << motion.message;
  ExpectCollisionFree(assembly, motion, rest, 0.0, 0.1, 1e-3);
  EXPECT_LE(motion.validity_step, options.resolution_fraction * 4 + 1e-12);
  const geometry::CollisionMesh tool_mesh(tool.mesh_P);
  for (std::size_t i = 0; i <= motion.insertion_begin; ++i) {
    const Eigen::Isometry3d& X = motion.path_W[i];
    for (const Eigen::Vector3d& v : tool.mesh_P.vertices) {
      EXPECT_GE((X * v).z(), -1e-9) << "pose " << i;
    }
    for (std::size_t q : {0u, 1u}) {
      EXPECT_FALSE(geometry::Collide(tool_mesh, X, assembly.geometry(q).collision_mesh(),
                                     assembly.part(q).X_WP)
                       .collides)
          << "pose " << i << " against " << assembly.part(q).id;
    }
  }
  // A tool reaching below the resting block is in the table at the start.
  AttachedTool low = tool;
  low.mesh_P = Box({block.max().x() + 1, mid.y() - 5, bottom - 3},
                   {block.max().x() + 5, mid.y() + 5, top});
  options.tools[2] = low;
  const Motion blocked =
      PlanMotions(assembly, scene.order, scene.removal_paths, rest, options).motions[2];
  EXPECT_EQ(blocked.status, MotionStatus::kStartInCollision);
  EXPECT_NE(blocked.message.find("the table (the tool"), std::string::npos) << blocked.message;
  // A tool without a usable thinnest width would make the validity step 0: refused.
  AttachedTool unsized = tool;
  unsized.thinnest = 0;
  options.tools[2] = unsized;
  EXPECT_THROW(PlanMotions(assembly, scene.order, scene.removal_paths, rest, options),
               PreconditionError);
}

TEST(MotionPlannerTest, PegEntersItsHoleOnlyThroughTheReversedRemoval) {
  const PegScene scene;
  const geometry::Assembly& assembly = scene.assembly;
  const std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(assembly).X_WP_rest();
  MotionOptions options = TestOptions();
  options.time_budget_s = 1;
  // Without the removal path the 0.05 mm clearance is a passage RRT-Connect does not find (paths
  // that graze the hole's wall between the planner's samples are caught by the independent check).
  const MotionPlan direct = PlanMotions(
      assembly, {0, 1, 2}, {{}, {assembly.part(1).X_WP}, scene.removal_paths[2]}, rest, options);
  EXPECT_TRUE(direct.motions[1].status == MotionStatus::kTimeout ||
              direct.motions[1].status == MotionStatus::kCheckFailed)
      << direct.motions[1].message;
  EXPECT_NE(direct.motions[1].message.find("part peg"), std::string::npos);
  // With it, the free part ends above the hole, and every free pose keeps the peg out of the
  // plate's thickness (its bottom above the plate's top, or beside the plate).
  const MotionPlan plan =
      PlanMotions(assembly, scene.order, scene.removal_paths, rest, TestOptions());
  const Motion& peg = plan.motions[1];
  ASSERT_EQ(peg.status, MotionStatus::kSolved) << peg.message;
  EXPECT_TRUE(peg.path_W[peg.insertion_begin].matrix() == scene.removal_paths[1].back().matrix());
  for (std::size_t i = 0; i < peg.insertion_begin; ++i) {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& v : assembly.part(1).mesh.vertices) box.extend(peg.path_W[i] * v);
    const bool above_plate = box.min().z() >= 10;
    const bool beside_plate =
        box.min().x() >= 30 || box.max().x() <= -30 || box.min().y() >= 30 || box.max().y() <= -30;
    EXPECT_TRUE(above_plate || beside_plate) << "free pose " << i << " reaches into the plate";
  }
}

TEST(MotionPlannerTest, SameSeedSamePathOnAnyThreadCount) {
  const PegScene scene;
  const std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(scene.assembly).X_WP_rest();
  MotionOptions options = TestOptions();
  options.seed = 7;
  const MotionPlan a = PlanMotions(scene.assembly, scene.order, scene.removal_paths, rest, options);
  options.parallel = false;
  const MotionPlan b = PlanMotions(scene.assembly, scene.order, scene.removal_paths, rest, options);
  const MotionPlan c = PlanMotions(scene.assembly, scene.order, scene.removal_paths, rest, options);
  ASSERT_TRUE(a.all_solved() && b.all_solved() && c.all_solved());
  for (std::size_t k = 0; k < a.motions.size(); ++k) {
    EXPECT_GT(a.motions[k].rrt_states, 2u);  // the planner had to sample
    EXPECT_TRUE(SamePath(a.motions[k].path_W, b.motions[k].path_W)) << "step " << k;
    EXPECT_TRUE(SamePath(b.motions[k].path_W, c.motions[k].path_W)) << "step " << k;
    EXPECT_EQ(a.motions[k].length_raw, c.motions[k].length_raw);
  }
}

TEST(MotionPlannerTest, EnclosedGoalTimesOut) {
  // A closed cage (six walls, one part) with a cube assembled inside it, clear of every wall; the
  // cube's "removal path" is only its assembled pose: no way in.
  geometry::TriangleMesh cage = Box({-30, -30, 0}, {30, 30, 5});
  cage.Append(Box({-30, -30, 45}, {30, 30, 50}));
  cage.Append(Box({-30, -30, 5}, {-25, 30, 45}));
  cage.Append(Box({25, -30, 5}, {30, 30, 45}));
  cage.Append(Box({-25, -30, 5}, {25, -25, 45}));
  cage.Append(Box({-25, 25, 5}, {25, 30, 45}));
  const geometry::Assembly assembly = MakeAssembly({
      {"cage", cage, Eigen::Isometry3d::Identity(), {}},
      {"prisoner",
       geometry::MakeBox({10, 10, 10}),
       Eigen::Isometry3d(Eigen::Translation3d(0, 0, 25)),
       {}},
  });
  const std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(assembly).X_WP_rest();
  MotionOptions options = TestOptions();
  options.time_budget_s = 0.5;
  const MotionPlan plan =
      PlanMotions(assembly, {0, 1}, {{}, {assembly.part(1).X_WP}}, rest, options);
  EXPECT_EQ(plan.motions[0].status, MotionStatus::kSolved) << plan.motions[0].message;
  EXPECT_EQ(plan.motions[1].status, MotionStatus::kTimeout);
  EXPECT_NE(plan.motions[1].message.find("part prisoner"), std::string::npos)
      << plan.motions[1].message;
  EXPECT_TRUE(plan.motions[1].path_W.empty());
  EXPECT_EQ(plan.solved, 1u);
}

TEST(MotionPlannerTest, CollidingEndpointsGetTheirStatus) {
  const PegScene scene;
  const geometry::Assembly& assembly = scene.assembly;
  std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(assembly).X_WP_rest();
  // The block's removal ends inside the plate.
  std::vector<std::vector<Eigen::Isometry3d>> paths = scene.removal_paths;
  paths[2] = StraightRemoval(assembly.part(2).X_WP, {0, 0, -8});
  MotionPlan plan = PlanMotions(assembly, scene.order, paths, rest, TestOptions());
  EXPECT_EQ(plan.motions[2].status, MotionStatus::kGoalInCollision);
  EXPECT_NE(plan.motions[2].message.find("part plate"), std::string::npos)
      << plan.motions[2].message;
  // An insertion from below the table.
  paths = scene.removal_paths;
  paths[1] = {assembly.part(1).X_WP, testing::Shifted(assembly.part(1).X_WP, {0, 0, -20}),
              testing::Shifted(assembly.part(1).X_WP, {100, 0, -20})};
  plan = PlanMotions(assembly, scene.order, paths, rest, TestOptions());
  EXPECT_EQ(plan.motions[1].status, MotionStatus::kGoalInCollision);
  EXPECT_NE(plan.motions[1].message.find("the table"), std::string::npos)
      << plan.motions[1].message;
  // A resting pose inside the plate.
  rest[1] = assembly.part(1).X_WP * Eigen::Translation3d(20, 0, 0);
  plan = PlanMotions(assembly, scene.order, scene.removal_paths, rest, TestOptions());
  EXPECT_EQ(plan.motions[1].status, MotionStatus::kStartInCollision);
  EXPECT_NE(plan.motions[1].message.find("part peg: the resting pose collides with part plate"),
            std::string::npos)
      << plan.motions[1].message;
  // The plate's own motion meets the peg resting inside it at its assembled pose.
  EXPECT_EQ(plan.motions[0].status, MotionStatus::kGoalInCollision) << plan.motions[0].message;
}

TEST(MotionPlannerTest, InconsistentInputsThrow) {
  const PegScene scene;
  const std::vector<Eigen::Isometry3d> rest = ComputeRestingPoses(scene.assembly).X_WP_rest();
  std::vector<std::vector<Eigen::Isometry3d>> paths = scene.removal_paths;
  paths[1][0] = testing::Shifted(paths[1][0], {1, 0, 0});
  EXPECT_THROW(PlanMotions(scene.assembly, scene.order, paths, rest), PreconditionError);
  EXPECT_THROW(PlanMotions(scene.assembly, {0, 1}, scene.removal_paths, rest), PreconditionError);
  EXPECT_THROW(PlanMotions(scene.assembly, {0, 0, 2}, scene.removal_paths, rest),
               PreconditionError);
}

}  // namespace
}  // namespace assemble::motion
