#include "assemble/motion/resting.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "assemble/geometry/collision.h"
#include "tests/motion/motion_test_util.h"

namespace assemble::motion {
namespace {

using testing::Box;
using testing::MakeAssembly;
using testing::Moved;

// Independent of the module's polygon code: p lies inside the convex hull of the points `support`
// (2-D) iff every half plane through p holds some of them, i.e. the largest angular gap between
// the directions from p to the points is below π. Returns how far below π (0 when outside).
double AngularSlack(const std::vector<Eigen::Vector2d>& support, const Eigen::Vector2d& p) {
  std::vector<double> angles;
  for (const Eigen::Vector2d& s : support) {
    if ((s - p).norm() > 1e-12) angles.push_back(std::atan2(s.y() - p.y(), s.x() - p.x()));
  }
  if (angles.size() < 3) return 0;
  std::sort(angles.begin(), angles.end());
  double gap = angles.front() + 2 * std::numbers::pi - angles.back();
  for (std::size_t i = 1; i < angles.size(); ++i) gap = std::max(gap, angles[i] - angles[i - 1]);
  return std::max(0.0, std::numbers::pi - gap);
}

// An L-shaped part (centre of mass off its middle), a long box standing on end, a cylinder
// lying on its side, and a wedge-like tilted box, all assembled in a stack on a base plate.
geometry::Assembly Shelf() {
  geometry::TriangleMesh l_shape = Box({0, 0, 0}, {40, 10, 10});
  l_shape.Append(Box({0, 0, 10}, {10, 10, 40}));
  const Eigen::Isometry3d tilted(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  return MakeAssembly({
      {"base", Box({-50, -50, 0}, {50, 50, 5}), Eigen::Isometry3d::Identity(), {}},
      {"post", Box({-5, -5, 5}, {5, 5, 65}), Eigen::Isometry3d::Identity(), {}},
      {"ell", Moved(l_shape, {10, 10, 5}), Eigen::Isometry3d::Identity(), {}},
      {"roller",
       Moved(geometry::MakeCylinder(6, 40, 24).Transformed(Eigen::Isometry3d(
                 Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()))),
             {-20, 30, 11}),
       Eigen::Isometry3d::Identity(),
       {}},
      {"brick", geometry::MakeBox({30, 12, 8}), Eigen::Translation3d(-30, -30, 15) * tilted, {}},
  });
}

TEST(StablePlacementsTest, BoxRestsOnItsLargestFaceFirst) {
  const geometry::TriangleMesh box = geometry::MakeBox({40, 20, 10});
  const std::vector<StablePlacement> placements =
      StablePlacements(box, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  ASSERT_EQ(placements.size(), 6u);  // the 12 hull triangles merged into 6 faces
  EXPECT_NEAR(std::abs(placements[0].normal_P.z()), 1, 1e-12);
  EXPECT_NEAR(placements[0].area, 800, 1e-9);
  EXPECT_NEAR(placements[0].com_height, 5, 1e-12);
  EXPECT_NEAR(placements[0].com_to_edge, 10, 1e-12);
  EXPECT_NEAR(std::abs(placements.back().normal_P.x()), 1,
              1e-12);  // the 20×10 ends are least stable
  for (const StablePlacement& p : placements) {
    EXPECT_NEAR((p.R_WP * p.normal_P - Eigen::Vector3d(0, 0, -1)).norm(), 0, 1e-12);
  }
}

TEST(StablePlacementsTest, ComOutsideAFaceMakesItUnstable) {
  // A sheared box (a leaning parallelepiped): its 10×10 bottom spans x in [-5, 5] but the centre
  // of mass sits at x = 15, so standing on the bottom it tips over; the slanted sides hold it.
  geometry::TriangleMesh leaning = geometry::MakeBox({10, 10, 10});
  for (Eigen::Vector3d& v : leaning.vertices) v.x() += 3 * (v.z() + 5);
  const Eigen::Vector3d com(15, 0, 0);
  const std::vector<StablePlacement> placements =
      StablePlacements(leaning, com, Eigen::Vector3d::UnitZ());
  ASSERT_EQ(placements.size(), 6u);
  const auto bottom =
      std::find_if(placements.begin(), placements.end(),
                   [](const StablePlacement& p) { return p.normal_P.z() < -0.999; });
  ASSERT_NE(bottom, placements.end());
  EXPECT_NEAR(bottom->com_to_edge, -10, 1e-9);
  EXPECT_LT(bottom->stability(), 0);
  EXPECT_GT(placements.front().com_to_edge, 0);
  EXPECT_GT(placements.front().stability(), 0);
  EXPECT_NE(bottom, placements.begin());
}

TEST(RestingTest, ComputedPosesAreStableOnTheTableAndApart) {
  const geometry::Assembly assembly = Shelf();
  const RestingLayout layout = ComputeRestingPoses(assembly);
  ASSERT_EQ(layout.poses.size(), assembly.num_parts());
  EXPECT_DOUBLE_EQ(layout.table.height, 0);
  const double tolerance = 1e-9 * assembly.Diagonal();
  for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
    const geometry::Part& part = assembly.part(i);
    const RestingPose& pose = layout.poses[i];
    EXPECT_EQ(pose.status, RestingStatus::kComputed) << part.id << ": " << pose.message;
    // On the table: the lowest vertex exactly on the plane.
    double lowest = INFINITY;
    for (const Eigen::Vector3d& v : part.mesh.vertices)
      lowest = std::min(lowest, (pose.X_WP * v).z());
    EXPECT_NEAR(lowest, 0, tolerance) << part.id;
    // Stable: the COM projects inside the convex hull of the vertices touching the table.
    std::vector<Eigen::Vector2d> support;
    for (const Eigen::Vector3d& v : part.mesh.vertices) {
      const Eigen::Vector3d p = pose.X_WP * v;
      if (p.z() < tolerance) support.push_back(p.head<2>());
    }
    const Eigen::Vector3d com_W = pose.X_WP * assembly.geometry(i).mass_properties().center_of_mass;
    EXPECT_GT(AngularSlack(support, com_W.head<2>()), 0.05) << part.id << " would tip over";
    EXPECT_GT(pose.stability, 0) << part.id;
    // Within the workspace radius of the site centre.
    for (const Eigen::Vector3d& v : part.mesh.vertices) {
      EXPECT_LE(((pose.X_WP * v) - layout.site_center_W).head<2>().norm(), layout.workspace_radius)
          << part.id;
    }
    // Clear of the assembly site and of every other resting part.
    const geometry::CollisionMesh& mesh = assembly.geometry(i).collision_mesh();
    for (std::size_t j = 0; j < assembly.num_parts(); ++j) {
      EXPECT_FALSE(geometry::Collide(mesh, pose.X_WP, assembly.geometry(j).collision_mesh(),
                                     assembly.part(j).X_WP, {1, false})
                       .collides)
          << part.id << " rests inside assembled " << assembly.part(j).id;
      if (j == i) continue;
      EXPECT_FALSE(geometry::Collide(mesh, pose.X_WP, assembly.geometry(j).collision_mesh(),
                                     layout.poses[j].X_WP, {1, false})
                       .collides)
          << part.id << " rests on " << assembly.part(j).id;
    }
  }
  // The post (10×10×60) lies on a long side, not on its end; the roller on its side is marginal
  // (24 narrow facets) so it stands on an end face instead.
  const Eigen::Vector3d post_axis = layout.poses[1].X_WP.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(post_axis.z(), 0, 1e-9);
  const Eigen::Vector3d roller_axis = layout.poses[3].X_WP.linear() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::abs(roller_axis.z()), 1, 1e-9);
}

TEST(RestingTest, SameSeedSameLayoutOtherSeedOtherLayout) {
  const geometry::Assembly assembly = Shelf();
  const std::vector<Eigen::Isometry3d> a = ComputeRestingPoses(assembly, {.seed = 3}).X_WP_rest();
  const std::vector<Eigen::Isometry3d> b = ComputeRestingPoses(assembly, {.seed = 3}).X_WP_rest();
  const std::vector<Eigen::Isometry3d> c = ComputeRestingPoses(assembly, {.seed = 4}).X_WP_rest();
  EXPECT_TRUE(testing::SamePath(a, b));
  EXPECT_FALSE(testing::SamePath(a, c));
}

TEST(RestingTest, TheGraspTieBreakPicksTheMostStablePlacementThatLeavesAGrasp) {
  const geometry::Assembly assembly = Shelf();
  const std::size_t post = *assembly.FindPart("post");  // 10 × 10 × 60: lies on a long side
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // Without the tie-break the post lies down: its long axis (part z) ends horizontal.
  const RestingLayout plain = ComputeRestingPoses(assembly);
  EXPECT_LT(std::abs((plain.poses[post].X_WP.linear() * Eigen::Vector3d::UnitZ()).dot(up)), 1e-6);
  // A "gripper" that can only take the post standing on end.
  RestingOptions options;
  std::size_t asked = 0;
  options.graspable = [&](std::size_t part, const Eigen::Matrix3d& R_WP) {
    if (part != post) return true;
    ++asked;
    return std::abs((R_WP * Eigen::Vector3d::UnitZ()).dot(up)) > 0.99;
  };
  const RestingLayout standing = ComputeRestingPoses(assembly, options);
  EXPECT_GT(asked, 1u);
  EXPECT_GT(std::abs((standing.poses[post].X_WP.linear() * Eigen::Vector3d::UnitZ()).dot(up)), 0.99);
  EXPECT_EQ(standing.poses[post].status, RestingStatus::kComputed);
  // Nothing graspable: the most stable placement, as without the tie-break.
  options.graspable = [](std::size_t, const Eigen::Matrix3d&) { return false; };
  const RestingLayout none = ComputeRestingPoses(assembly, options);
  EXPECT_TRUE(none.poses[post].X_WP.linear().isApprox(plain.poses[post].X_WP.linear()));
  // ... and it says so, for every part (none passes the test).
  EXPECT_EQ(none.poses[post].status, RestingStatus::kComputed);
  EXPECT_NE(none.poses[post].message.find("no stable hull face leaves a grasp"), std::string::npos)
      << none.poses[post].message;
  EXPECT_TRUE(std::any_of(none.warnings.begin(), none.warnings.end(), [](const std::string& w) {
    return w.find("part post: no stable hull face leaves a grasp") != std::string::npos;
  }));
}

TEST(RestingTest, ANarrowPlacementIsTakenOnlyWhenNoStableOneLeavesAGraspAndItStandsWell) {
  // A 100 × 4 × 60 panel standing in the assembly on its long edge. Lying flat is the most stable
  // placement; on its long edge the centre of mass is 2 inside, below the margin (2 % of its
  // 116.7 diagonal, 2.33), and it falls when tipped by atan(2 / 30) = 3.8°.
  const geometry::Assembly assembly = MakeAssembly({
      {"base", Box({-80, -80, -5}, {80, 80, 0}), Eigen::Isometry3d::Identity(), {}},
      {"panel", Box({-50, -2, 0}, {50, 2, 60}), Eigen::Isometry3d::Identity(), {}},
  });
  const std::size_t panel = 1;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  auto standing = [&](const Eigen::Matrix3d& R_WP) {
    return std::abs((R_WP * Eigen::Vector3d::UnitZ()).dot(up)) > 0.99;
  };
  RestingOptions options;
  options.holder_fallback = true;  // a cell with a holder
  options.graspable = [&](std::size_t part, const Eigen::Matrix3d& R_WP) {
    return part != panel || standing(R_WP);  // a gripper that takes the panel only upright
  };
  const RestingLayout layout = ComputeRestingPoses(assembly, options);
  const RestingPose& pose = layout.poses[panel];
  EXPECT_TRUE(standing(pose.X_WP.linear()));
  EXPECT_EQ(pose.status, RestingStatus::kMarginal);
  EXPECT_NEAR(pose.stability, 2.0 / 30.0, 1e-9);
  EXPECT_NE(pose.message.find("tips over at 3.8°"), std::string::npos) << pose.message;
  ASSERT_EQ(layout.warnings.size(), 1u);
  EXPECT_NE(layout.warnings[0].find("part panel: "), std::string::npos) << layout.warnings[0];
  // On its long edge, not on an end: the long axis stays horizontal.
  EXPECT_LT(std::abs((pose.X_WP.linear() * Eigen::Vector3d::UnitX()).dot(up)), 1e-9);
  // Balanced more finely than narrow_min_tip_angle: it stands in a holder (kHeld), or without
  // the holder fallback, the most stable placement (flat) is kept, without a grasp.
  options.narrow_min_tip_angle = 5.0 * std::numbers::pi / 180;
  const RestingLayout held = ComputeRestingPoses(assembly, options);
  EXPECT_TRUE(standing(held.poses[panel].X_WP.linear()));
  EXPECT_EQ(held.poses[panel].status, RestingStatus::kHeld);
  EXPECT_STREQ(ToString(held.poses[panel].status), "in a holder");
  EXPECT_NE(held.poses[panel].message.find("waits in a holder"), std::string::npos)
      << held.poses[panel].message;
  EXPECT_NE(held.poses[panel].message.find("tip over at 3.81°"), std::string::npos)
      << held.poses[panel].message;
  options.holder_fallback = false;
  const RestingLayout strict = ComputeRestingPoses(assembly, options);
  EXPECT_FALSE(standing(strict.poses[panel].X_WP.linear()));
  EXPECT_EQ(strict.poses[panel].status, RestingStatus::kComputed);
  EXPECT_NE(strict.poses[panel].message.find("no stable hull face leaves a grasp"),
            std::string::npos)
      << strict.poses[panel].message;
  options.holder_fallback = true;
  // A face that does not hold the centre of mass at all is never taken, holder or not: a gripper
  // that takes the panel only on its end (the 4 × 60 face: the COM 2 inside, it tips at 3.8° too),
  // with the threshold above that, stands it on its end in a holder; one that takes it only
  // at an angle no hull face gives leaves it flat.
  options.graspable = [&](std::size_t part, const Eigen::Matrix3d& R_WP) {
    return part != panel || std::abs((R_WP * Eigen::Vector3d::UnitX()).dot(up)) > 0.99;
  };
  const RestingLayout on_end = ComputeRestingPoses(assembly, options);
  EXPECT_EQ(on_end.poses[panel].status, RestingStatus::kHeld);
  EXPECT_GT(std::abs((on_end.poses[panel].X_WP.linear() * Eigen::Vector3d::UnitX()).dot(up)), 0.99);
  options.graspable = [&](std::size_t part, const Eigen::Matrix3d&) { return part != panel; };
  const RestingLayout never = ComputeRestingPoses(assembly, options);
  EXPECT_EQ(never.poses[panel].status, RestingStatus::kComputed);
  EXPECT_FALSE(standing(never.poses[panel].X_WP.linear()));
  // A placement within the margin that leaves a grasp is always preferred.
  options.narrow_min_tip_angle = 0;
  options.graspable = [](std::size_t, const Eigen::Matrix3d&) { return true; };
  EXPECT_FALSE(standing(ComputeRestingPoses(assembly, options).poses[panel].X_WP.linear()));
}

TEST(RestingTest, GivenPosesAreKeptWhenValidAndReplacedWhenNot) {
  const Eigen::Isometry3d on_table(Eigen::Translation3d(200, 0, 5));  // a 10 mm cube centred at z 5
  const Eigen::Isometry3d floating(Eigen::Translation3d(-200, 0, 25));
  const Eigen::Isometry3d inside_base(Eigen::Translation3d(0, 0, 5));  // on the table, in the base
  const geometry::Assembly assembly = MakeAssembly({
      {"base", Box({-50, -50, 0}, {50, 50, 5}), Eigen::Isometry3d::Identity(), {}},
      {"cube", geometry::MakeBox({10, 10, 10}),
       Eigen::Translation3d(0, 0, 10) * Eigen::Isometry3d::Identity(), on_table},
      {"floater", geometry::MakeBox({10, 10, 10}),
       Eigen::Isometry3d(Eigen::Translation3d(20, 0, 10)), floating},
      {"sunk", geometry::MakeBox({10, 10, 10}), Eigen::Isometry3d(Eigen::Translation3d(-20, 0, 10)),
       inside_base},
  });
  const RestingLayout layout = ComputeRestingPoses(assembly);
  EXPECT_EQ(layout.poses[1].status, RestingStatus::kGiven);
  EXPECT_TRUE(layout.poses[1].X_WP.matrix() == on_table.matrix());
  EXPECT_EQ(layout.poses[2].status, RestingStatus::kGivenRejected);
  EXPECT_NE(layout.poses[2].message.find("from the table plane"), std::string::npos)
      << layout.poses[2].message;
  EXPECT_EQ(layout.poses[3].status, RestingStatus::kGivenRejected);
  EXPECT_NE(layout.poses[3].message.find("collides with part base"), std::string::npos)
      << layout.poses[3].message;
  EXPECT_EQ(layout.warnings.size(), 2u);
  for (std::size_t i : {2u, 3u}) {
    double lowest = INFINITY;
    for (const Eigen::Vector3d& v : assembly.part(i).mesh.vertices) {
      lowest = std::min(lowest, (layout.poses[i].X_WP * v).z());
    }
    EXPECT_NEAR(lowest, 0, 1e-9);
    EXPECT_FALSE(geometry::Collide(assembly.geometry(i).collision_mesh(), layout.poses[i].X_WP,
                                   assembly.geometry(1).collision_mesh(), on_table, {1, false})
                     .collides);
  }
}

}  // namespace
}  // namespace assemble::motion
