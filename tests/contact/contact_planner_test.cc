#include "assemble/contact/contact_planner.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "assemble/common/error.h"
#include "assemble/contact/grasp.h"
#include "assemble/geometry/collision.h"
#include "tests/contact/contact_test_util.h"

namespace assemble::contact {
namespace {

using testing::Box;
using testing::StraightMotion;

geometry::CollisionRequest NoContacts() {
  geometry::CollisionRequest request;
  request.compute_contacts = false;
  return request;
}

// Independent check of a chosen grasp: its gripper, rebuilt from the result, against an obstacle
// at 4x finer steps than the planner uses.
bool GripperHitsAlong(const ContactResult& r, const ContactPlanner& planner,
                      const std::vector<Eigen::Isometry3d>& motion,
                      const geometry::CollisionMesh& obstacle) {
  const geometry::CollisionMesh gripper(GripperMesh(GraspPairOf(r), r.X_PG, planner.gripper()));
  for (const Eigen::Isometry3d& X : DensifyMotion(motion, r.motion_step / 4, 20)) {
    if (geometry::Collide(gripper, X, obstacle, Eigen::Isometry3d::Identity(), NoContacts())
            .collides)
      return true;
  }
  return false;
}

void ExpectSame(const ContactResult& a, const ContactResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.reason, b.reason);
  ASSERT_EQ(a.points_P.size(), b.points_P.size());
  for (std::size_t i = 0; i < a.points_P.size(); ++i) EXPECT_EQ(a.points_P[i], b.points_P[i]);
  EXPECT_EQ(a.quality, b.quality);
  EXPECT_EQ(a.force_P, b.force_P);
  EXPECT_TRUE(a.X_PG.isApprox(b.X_PG, 0));
  EXPECT_EQ(a.grasps_tried, b.grasps_tried);
  EXPECT_EQ(a.pushes_tried, b.pushes_tried);
}

// A peg (radius 0.45, z in [-0.5, 1.5], centre of mass at the plate's top) in a 4 x 4 x 1 plate
// with a hole of radius 0.5 (z in [-0.5, 0.5]); the peg leaves upwards.
class PegInHoleTest : public ::testing::Test {
 protected:
  PegInHoleTest()
      : assembly_(testing::MakeAssembly(
            {{"plate", geometry::MakePlateWithHole({4, 4, 1}, 0.5, 32)},
             {"peg",
              geometry::MakeCylinder(0.45, 2, 32).Transformed(testing::Translation(0, 0, 0.5))}})),
        planner_(ContactOptions{}, 6.0) {}

  ContactQuery Query(std::vector<Eigen::Isometry3d> motion) const {
    ContactQuery q;
    q.part = &assembly_.geometry(1);
    q.motion_W = std::move(motion);
    q.obstacles = {{&assembly_.geometry(0).collision_mesh(), Eigen::Isometry3d::Identity()}};
    q.table_height = -0.5;
    return q;
  }

  geometry::Assembly assembly_;
  ContactPlanner planner_;
};

TEST_F(PegInHoleTest, GraspsThePegAboveThePlate) {
  const std::vector<Eigen::Isometry3d> up = StraightMotion({0, 0, 2.5});
  const ContactResult r = planner_.Plan(Query(up));
  ASSERT_EQ(r.status, ContactStatus::kGrasp) << r.reason;
  EXPECT_GT(r.quality, 0);
  ASSERT_EQ(r.points_W.size(), 2u);
  // Both pads (half a pad height around each contact) are above the plate's top.
  const double pad_half = planner_.gripper().pad_height / 2;
  for (const Eigen::Vector3d& p : r.points_W) EXPECT_GT(p.z() - pad_half, 0.5);
  // The better-ranked grasps near the centre of mass put the fingers in the hole: rejected at
  // the start, before the motion even begins.
  EXPECT_GT(r.grasps_hit_start, 0u);
  EXPECT_GT(r.grasps_tried, r.grasps_hit_start);
  EXPECT_FALSE(GripperHitsAlong(r, planner_, up, assembly_.geometry(0).collision_mesh()));
  EXPECT_GT(r.motion_poses, up.size());
}

TEST_F(PegInHoleTest, AReportListsDistinctGraspsBestFirstAndThePushAnyway) {
  const ContactQuery q = Query(StraightMotion({0, 0, 2.5}));
  const ContactReport report = planner_.Report(q, 4);
  ASSERT_EQ(report.grasps.size(), 4u);
  // The same contact as Plan (the counters differ: a report tries candidates up to its last grasp).
  const ContactResult plan = planner_.Plan(q);
  EXPECT_EQ(report.best.status, plan.status);
  EXPECT_EQ(report.best.points_P, plan.points_P);
  EXPECT_EQ(report.best.quality, plan.quality);
  EXPECT_TRUE(report.best.X_PG.isApprox(plan.X_PG, 0));
  EXPECT_EQ(report.grasps.front().points_P, report.best.points_P);
  EXPECT_GE(report.best.grasps_tried, plan.grasps_tried);
  for (std::size_t i = 1; i < report.grasps.size(); ++i) {
    EXPECT_LE(report.grasps[i].quality, report.grasps[i - 1].quality);
    for (std::size_t j = 0; j < i; ++j) {  // distinct antipodal pairs
      EXPECT_FALSE(report.grasps[i].points_P[0] == report.grasps[j].points_P[0] &&
                   report.grasps[i].points_P[1] == report.grasps[j].points_P[1]);
    }
  }
  // Plan stops at the first grasp; the report also solved the push stage.
  EXPECT_GT(report.push.push_candidates, 0u);
  EXPECT_TRUE(report.push.status == ContactStatus::kPush || !report.push.reason.empty());
  EXPECT_THROW(planner_.Report(q, 0), PreconditionError);
}

TEST_F(PegInHoleTest, AGraspThatMeetsThePlateLaterIsRejected) {
  // The peg leaves downwards, through the hole: fingers holding its top (the grasps that are
  // free at the start) would be dragged into the plate.
  ContactQuery q = Query(StraightMotion({0, 0, -2.5}));
  q.table_height.reset();  // the plate is on a stand: no table under it
  const ContactResult r = planner_.Plan(q);
  EXPECT_NE(r.status, ContactStatus::kGrasp);
  EXPECT_GT(r.grasps_hit_motion, 0u);
  EXPECT_EQ(r.grasps_tried,
            r.grasps_hit_part + r.grasps_hit_table + r.grasps_hit_start + r.grasps_hit_motion);
  if (r.status == ContactStatus::kNone) {
    EXPECT_NE(r.reason.find("every grasp collides"), std::string::npos);
  }
}

TEST(ContactPlannerTest, AGraspIsRejectedWhenAFingerHitsANeighbourMidMotion) {
  // A cube slides +x on the table under a bar; grasps from above hit the bar half-way (not at the
  // start), so the planner takes one from the side.
  const geometry::Assembly assembly =
      testing::MakeAssembly({{"cube", Box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5})},
                             {"bar", Box({1.5, -3, 0.7}, {2.0, 3, 3})}});
  ContactPlanner planner(ContactOptions{}, 4.0);
  ContactQuery q;
  q.part = &assembly.geometry(0);
  q.motion_W = StraightMotion({3.5, 0, 0});
  q.obstacles = {{&assembly.geometry(1).collision_mesh(), Eigen::Isometry3d::Identity()}};
  q.table_height = -0.5;
  const ContactResult r = planner.Plan(q);
  ASSERT_EQ(r.status, ContactStatus::kGrasp) << r.reason;
  EXPECT_GT(r.grasps_hit_motion, 0u);
  EXPECT_LT(std::abs(r.approach_W.z()), 0.5) << "a grasp from above passed under the bar";
  EXPECT_FALSE(GripperHitsAlong(r, planner, q.motion_W, assembly.geometry(1).collision_mesh()));
  // Without the bar the first candidate, from above, is taken.
  q.obstacles.clear();
  const ContactResult free = planner.Plan(q);
  ASSERT_EQ(free.status, ContactStatus::kGrasp);
  EXPECT_LT(free.approach_W.z(), -0.9);
  EXPECT_EQ(free.grasps_tried, 1u);
}

TEST(ContactPlannerTest, TheTableRejectsGraspsReachingBelowIt) {
  // A 2 x 2 x 0.01 tile lying on the table (reference 6: pads 0.3 tall, 0.03 minimum opening):
  // side-to-side pairs reach below the table even with the contacts at the fingertips (the tip
  // 0.015 past a contact at most 0.01 above the table).
  const geometry::Assembly assembly =
      testing::MakeAssembly({{"tile", Box({-1, -1, -0.005}, {1, 1, 0.005})}});
  ContactOptions options;
  options.allow_push = false;
  options.suction.clear();  // a gripper-only cell (a cup on its top face would carry it)
  ContactPlanner planner(options, 6.0);
  ContactQuery q;
  q.part = &assembly.geometry(0);
  q.motion_W = StraightMotion({0.5, 0, 0});
  q.table_height = -0.005;
  const ContactResult r = planner.Plan(q);
  EXPECT_EQ(r.status, ContactStatus::kNone);
  EXPECT_GT(r.grasp_pairs, 0u);
  EXPECT_EQ(r.grasps_hit_table + r.grasps_hit_part, r.grasps_tried);
  EXPECT_GT(r.grasps_hit_table, 0u);
  EXPECT_NE(r.reason.find("every grasp collides along the motion"), std::string::npos);
  // A motion through the table is refused before any grasp is tried.
  q.motion_W = StraightMotion({0, 0, -0.5});
  const ContactResult down = planner.Plan(q);
  EXPECT_EQ(down.status, ContactStatus::kNone);
  EXPECT_EQ(down.grasps_tried, 0u);
  EXPECT_NE(down.reason.find("takes the part itself 0.5 below the table"), std::string::npos)
      << down.reason;
  q.motion_W = StraightMotion({0.5, 0, 0});
  // With the table 1 unit lower the tile can be held.
  q.table_height = -1.005;
  EXPECT_EQ(planner.Plan(q).status, ContactStatus::kGrasp);
}

TEST(ContactPlannerTest, AThickerTileOnTheTableIsHeldByTheFingertips) {
  // 0.1 thick: centred pads (0.15 below a side contact) reach below the table, but with the
  // contacts 0.45 of a pad height towards the tips (the tip 0.015 past them) and the approach
  // straight down, a side-to-side grasp clears it.
  const geometry::Assembly assembly =
      testing::MakeAssembly({{"tile", Box({-1, -1, -0.05}, {1, 1, 0.05})}});
  ContactOptions options;
  options.allow_push = false;
  ContactPlanner planner(options, 6.0);
  ContactQuery q;
  q.part = &assembly.geometry(0);
  q.motion_W = StraightMotion({0.5, 0, 0});
  q.table_height = -0.05;
  const ContactResult r = planner.Plan(q);
  ASSERT_EQ(r.status, ContactStatus::kGrasp) << r.reason;
  EXPECT_NEAR(r.approach_W.z(), -1.0, 1e-9);
  const double shift = (0.5 * (r.points_P[0] + r.points_P[1]) - r.X_PG.translation()).norm();
  EXPECT_NEAR(shift, kPadOffsetFractions[1][1] * planner.gripper().pad_height, 1e-9);
  const GraspPair pair = GraspPairOf(r);
  EXPECT_EQ(pair.epsilon, r.quality);
  for (const Eigen::Isometry3d& X : q.motion_W) {
    for (const Eigen::Vector3d& v : GripperMesh(pair, r.X_PG, planner.gripper()).vertices) {
      EXPECT_GE((X * v).z(), -0.05);
    }
  }
}

TEST(ContactPlannerTest, PushesABoxTooWideToGraspFromBehind) {
  // No width fits the opening: push along +x on the table, from the -x face.
  const geometry::Assembly assembly =
      testing::MakeAssembly({{"box", Box({-0.5, -0.5, -0.25}, {0.5, 0.5, 0.25})}});
  ContactOptions options;
  options.gripper.max_opening = 0.3;
  ContactPlanner planner(options, 4.0);
  ContactQuery q;
  q.part = &assembly.geometry(0);
  q.motion_W = StraightMotion({2, 0, 0});
  q.table_height = -0.25;
  const ContactResult r = planner.Plan(q);
  ASSERT_EQ(r.status, ContactStatus::kPush) << r.reason;
  EXPECT_EQ(r.grasp_pairs, 0u);
  ASSERT_EQ(r.points_W.size(), 1u);
  EXPECT_NEAR(r.points_W[0].x(), -0.5, 1e-9);  // on the -x face
  EXPECT_TRUE(r.normals_W[0].isApprox(Eigen::Vector3d(-1, 0, 0), 1e-9));
  EXPECT_LT(r.quality, options.max_push_residual);
  EXPECT_GT(r.force_W.x(), 0);      // pushes along the motion
  const double fn = r.force_W.x();  // inside the cone about +x
  EXPECT_LE(r.force_W.tail<2>().norm(), 0.2 * fn + 1e-9);
  EXPECT_NEAR(r.force_W.norm(), assembly.geometry(0).mass_properties().volume, 0.2 * fn);
  // Near the centre of mass's line: small offset in y and z.
  EXPECT_LT(std::hypot(r.points_W[0].y(), r.points_W[0].z()), 0.1);
  // Pulled back along -x, the push comes from the +x face.
  q.motion_W = StraightMotion({-2, 0, 0});
  const ContactResult back = planner.Plan(q);
  ASSERT_EQ(back.status, ContactStatus::kPush);
  EXPECT_NEAR(back.points_W[0].x(), 0.5, 1e-9);
}

TEST(ContactPlannerTest, ABlockedPushSaysWhy) {
  // The same box against a wall at its -x face: nowhere to put the pusher.
  const geometry::Assembly assembly =
      testing::MakeAssembly({{"box", Box({-0.5, -0.5, -0.25}, {0.5, 0.5, 0.25})},
                             {"wall", Box({-1.5, -3, -0.25}, {-0.5, 3, 3})}});
  ContactOptions options;
  options.gripper.max_opening = 0.3;
  ContactPlanner planner(options, 4.0);
  ContactQuery q;
  q.part = &assembly.geometry(0);
  q.motion_W = StraightMotion({2, 0, 0});
  q.obstacles = {{&assembly.geometry(1).collision_mesh(), Eigen::Isometry3d::Identity()}};
  q.table_height = -0.25;
  const ContactResult r = planner.Plan(q);
  EXPECT_EQ(r.status, ContactStatus::kNone);
  EXPECT_NE(r.reason.find("no antipodal pair within the opening"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("every push point within the residual collides"), std::string::npos)
      << r.reason;
  EXPECT_GT(r.pushes_rejected, 0u);
  // A motion that does not move has no push.
  q.motion_W = {Eigen::Isometry3d::Identity()};
  EXPECT_NE(planner.Plan(q).reason.find("does not move"), std::string::npos);
}

TEST_F(PegInHoleTest, SameSeedSameAnswerAndThreadSafe) {
  const ContactQuery q = Query(StraightMotion({0, 0, 2.5}));
  const ContactResult serial = planner_.Plan(q);
  ContactPlanner other(ContactOptions{}, 6.0);  // fresh models
  ExpectSame(other.Plan(q), serial);
  // Many threads at once on a third planner whose model is built by whichever thread comes
  // first.
  ContactPlanner shared(ContactOptions{}, 6.0);
  std::vector<ContactResult> results(16);
  tbb::parallel_for(std::size_t{0}, results.size(),
                    [&](std::size_t i) { results[i] = shared.Plan(q); });
  for (const ContactResult& r : results) ExpectSame(r, serial);
}

TEST_F(PegInHoleTest, TheLazyRankingIsExactlyTheRankingOfEveryEpsilon) {
  // The model's pairs, ranked as they are asked for, against FindAntipodalPairs (every ε
  // computed, then sorted) on the same samples: the same pairs in the same order with the same
  // ε, and the same counts; the first pair needs only a few exact ε.
  const ContactOptions options;
  const Gripper gripper = ResolveGripper(options.gripper, 6.0);
  for (std::size_t part : {0u, 1u}) {
    SCOPED_TRACE(assembly_.part(part).id);
    const PartContactModel model(assembly_.geometry(part), gripper, {}, options);
    const geometry::TriangleMesh& mesh = assembly_.part(part).mesh;
    const double spacing = std::sqrt(mesh.SurfaceArea() / model.samples().size());
    AntipodalStats eager_stats;
    const std::vector<GraspPair> eager = FindAntipodalPairs(
        mesh, model.samples(), gripper, model.frame(), 0.5 * spacing, &eager_stats);
    ASSERT_GT(eager.size(), 20u);
    EXPECT_EQ(model.epsilons_computed(), 0u);
    const GraspPair* first = model.RankedPair(0);
    ASSERT_NE(first, nullptr);
    EXPECT_LT(model.epsilons_computed(), model.pair_candidates() / 2);
    // Asked for from many threads at once, out of order.
    std::vector<const GraspPair*> ranked(eager.size() + 3);
    tbb::parallel_for(std::size_t{0}, ranked.size(), [&](std::size_t i) {
      const std::size_t k = ranked.size() - 1 - i;
      ranked[k] = model.RankedPair(k);
    });
    EXPECT_EQ(ranked[0], first);
    for (std::size_t k = 0; k < eager.size(); ++k) {
      ASSERT_NE(ranked[k], nullptr) << k;
      EXPECT_EQ(ranked[k]->sample, eager[k].sample) << k;
      EXPECT_EQ(ranked[k]->epsilon, eager[k].epsilon) << k;
      EXPECT_EQ(ranked[k]->points[1], eager[k].points[1]) << k;
    }
    for (std::size_t k = eager.size(); k < ranked.size(); ++k) EXPECT_EQ(ranked[k], nullptr);
    EXPECT_EQ(model.pairs().size(), eager.size());
    const AntipodalStats& stats = model.antipodal_stats();
    EXPECT_EQ(stats.pairs, eager_stats.pairs);
    EXPECT_EQ(stats.no_closure, eager_stats.no_closure);
    EXPECT_EQ(stats.duplicates, eager_stats.duplicates);
    EXPECT_EQ(stats.samples, eager_stats.samples);
    EXPECT_EQ(model.pair_candidates(), eager_stats.pairs + eager_stats.no_closure);
  }
}

TEST(ContactPlannerTest, AMotionInPiecesChecksItsPiecesOnly) {
  // The thicker tile of the test above, picked where it lies and set down 5 further along x, with
  // a wall in between. Joined by lerp, the way from one lift to the other takes every gripper
  // through the wall; as two pieces with a jump between them (the way is planned later), both
  // are checked and a grasp is found.
  const geometry::Assembly assembly =
      testing::MakeAssembly({{"tile", Box({-1, -1, -0.05}, {1, 1, 0.05})},
                             {"wall", Box({2.4, -3, -0.05}, {2.6, 3, 4})}});
  const geometry::CollisionMesh& wall = assembly.geometry(1).collision_mesh();
  ContactOptions options;
  ContactPlanner planner(options, 6.0);
  ContactQuery q;
  q.part = &assembly.geometry(0);
  q.table_height = -0.05;
  q.obstacles = {{&wall, Eigen::Isometry3d::Identity()}};
  const Eigen::Isometry3d placed(Eigen::Translation3d(5, 0, 0));
  const Eigen::Isometry3d lifted_placed(Eigen::Translation3d(5, 0, 0.5));
  q.motion_W = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.5)),
                lifted_placed, placed};
  q.holds_only = true;
  const ContactResult joined = planner.Plan(q);
  EXPECT_EQ(joined.status, ContactStatus::kNone);
  EXPECT_EQ(joined.grasps_hit_motion, joined.grasps_tried - joined.grasps_hit_table -
                                          joined.grasps_hit_part - joined.grasps_hit_start)
      << joined.reason;
  EXPECT_GT(joined.grasps_hit_motion, 0u) << joined.reason;
  q.jumps = {2};
  const ContactResult pieces = planner.Plan(q);
  ASSERT_EQ(pieces.status, ContactStatus::kGrasp) << pieces.reason;
  // Nothing is added across the jump: the densified pieces are those of each piece alone.
  const std::vector<Eigen::Isometry3d> all = DensifyMotion(q.motion_W, 0.05, 2, q.jumps);
  const std::size_t first = DensifyMotion({q.motion_W[0], q.motion_W[1]}, 0.05, 2).size();
  const std::size_t second = DensifyMotion({q.motion_W[2], q.motion_W[3]}, 0.05, 2).size();
  EXPECT_EQ(all.size(), first + second);
  EXPECT_TRUE(all[first].isApprox(lifted_placed));
  // A motion in pieces seeks no push (a push follows the part's way, which a jump leaves
  // unknown), nor does a grasp-only query: the thin tile, which no grasp holds on the table.
  const geometry::Assembly thin =
      testing::MakeAssembly({{"tile", Box({-1, -1, -0.005}, {1, 1, 0.005})}});
  ContactQuery t;
  t.part = &thin.geometry(0);
  t.table_height = -0.005;
  t.motion_W = StraightMotion({0.5, 0, 0});
  for (int variant = 0; variant < 3; ++variant) {
    t.holds_only = variant == 1;
    if (variant == 2) {
      t.motion_W.push_back(Eigen::Isometry3d(Eigen::Translation3d(3, 0, 0)));
      t.jumps = {t.motion_W.size() - 1};
    }
    const ContactReport report = planner.Report(t, 1);
    EXPECT_TRUE(report.grasps.empty());
    EXPECT_EQ(report.push.reason.find("no push asked for") != std::string::npos, variant > 0)
        << variant << ": " << report.push.reason;
  }
}

TEST(DensifyMotionTest, StepsBoundTheTravel) {
  Eigen::Isometry3d end(Eigen::Translation3d(1, 0, 0));
  end.rotate(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  const std::vector<Eigen::Isometry3d> poses =
      DensifyMotion({Eigen::Isometry3d::Identity(), end}, 0.05, 2);
  ASSERT_GE(poses.size(), 3u);
  EXPECT_TRUE(poses.front().isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_TRUE(poses.back().isApprox(end));
  const Eigen::Vector3d p(2, 0, 0);  // a point at the radius
  for (std::size_t k = 1; k < poses.size(); ++k)
    EXPECT_LE((poses[k] * p - poses[k - 1] * p).norm(), 0.05 + 1e-12);
}

}  // namespace
}  // namespace assemble::contact
