#include "assemble/physics/push_simulator.h"

#include <ctime>
#include <cmath>
#include <iostream>
#include <limits>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/geometry/penetration.h"
#include "assemble/geometry/primitives.h"
#include "tests/physics/push_test_util.h"

namespace assemble::physics {
namespace {

using assemble::testing::ThreadSeconds;
using assemble::testing::TimedPush;

using Eigen::Isometry3d;
using Eigen::Vector3d;
using geometry::Assembly;
using geometry::Part;
using geometry::TriangleMesh;

Isometry3d Translation(double x, double y, double z) {
  return Isometry3d(Eigen::Translation3d(x, y, z));
}

Part MakePart(std::string id, TriangleMesh mesh, const Isometry3d& X_WP) {
  Part part;
  part.id = std::move(id);
  part.mesh = std::move(mesh);
  part.mesh_report.topology = geometry::AnalyzeTopology(part.mesh);
  part.X_WP = X_WP;
  return part;
}

// Every part but `moving`, fixed at its assembled pose.
std::vector<StaticBody> StaticsExcept(const Assembly& assembly, std::size_t moving) {
  std::vector<StaticBody> statics;
  for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
    if (i != moving) statics.push_back({&assembly.geometry(i), assembly.part(i).X_WP, 0.0});
  }
  return statics;
}

Isometry3d Interpolate(const Isometry3d& a, const Isometry3d& b, double t) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Isometry3d X = Isometry3d::Identity();
  X.linear() = qa.slerp(t, qb).toRotationMatrix();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  return X;
}


// Builds every cached field and sample set, so that timings measure the simulation only.
void WarmUp(const Assembly& assembly) {
  for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
    assembly.geometry(i).sdf();
    assembly.geometry(i).samples();
    assembly.geometry(i).mass_properties();
  }
}


// Checks, with geometry::PenetrationDepth (not the simulator's own lookups), that every recorded
// pose and the midpoint between consecutive ones stay within `limit` of `other`.
void ExpectPathClear(const PushResult& result, const geometry::PartGeometry& moving,
                     const geometry::PartGeometry& other, const Isometry3d& X_WO, double limit) {
  constexpr std::size_t kSamples = 2048;  // per part, plus the vertices
  double worst = 0;
  for (std::size_t i = 0; i < result.path_W.size(); ++i) {
    worst = std::max(worst,
                     geometry::PenetrationDepth(moving, result.path_W[i], other, X_WO, kSamples));
    if (i + 1 < result.path_W.size()) {
      const Isometry3d X = Interpolate(result.path_W[i], result.path_W[i + 1], 0.5);
      worst = std::max(worst, geometry::PenetrationDepth(moving, X, other, X_WO, kSamples));
    }
  }
  EXPECT_LE(worst, limit) << "deepest penetration along the path";
  std::cout << "[push]   independent check: deepest penetration along the path " << worst << "\n";
}

void ExpectFinitePath(const PushResult& result) {
  for (const Isometry3d& X : result.path_W) EXPECT_TRUE(X.matrix().allFinite());
}

// ---- peg in a blind hole ----

constexpr double kPegRadius = 5.0;      // mm
constexpr double kPegLength = 20.0;     // mm, z in [0, 20] at the assembled pose
constexpr double kCupDepth = 15.0;      // the hole's walls span z in [0, 15]
constexpr double kCupClearance = 0.25;  // radial

// A cup (a 30 x 30 x 5 base with a 15 mm plate with a hole on top, one part) and a peg whose
// bottom rests on the cup's floor.
Assembly PegInCup() {
  TriangleMesh cup = geometry::MakeBox({30, 30, 5}).Transformed(Translation(0, 0, -2.5));
  cup.Append(geometry::MakePlateWithHole({30, 30, kCupDepth}, kPegRadius + kCupClearance, 48)
                 .Transformed(Translation(0, 0, 0.5 * kCupDepth)));
  std::vector<Part> parts;
  parts.push_back(MakePart("cup", std::move(cup), Isometry3d::Identity()));
  parts.push_back(MakePart("peg", geometry::MakeCylinder(kPegRadius, kPegLength, 48),
                           Translation(0, 0, 0.5 * kPegLength)));
  return Assembly("peg_in_cup", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1});
}

PushOptions MillimetreOptions(const geometry::PartGeometry& moving, const Vector3d& direction) {
  PushOptions options;
  options.force_W = moving.mass_properties().volume * direction.normalized();
  options.penetration_tolerance = 0.05;
  options.step_length = 0.1;
  options.clearance = 0.1;
  options.path_resolution = 0.2;
  options.max_travel = 100;
  return options;
}

TEST(PushSimulatorTest, PegComesOutOfABlindHoleUpwardsOnly) {
  const Assembly assembly = PegInCup();
  const geometry::PartGeometry& peg = assembly.geometry(1);
  const geometry::PartGeometry& cup = assembly.geometry(0);
  ASSERT_TRUE(cup.sdf().sign_reliable());
  WarmUp(assembly);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  const Isometry3d X_start = assembly.part(1).X_WP;

  const PushResult up =
      TimedPush("peg +z", peg, X_start, statics, MillimetreOptions(peg, {0, 0, 1}));
  EXPECT_EQ(up.status, PushStatus::kRemoved) << up.message;
  ASSERT_GE(up.path_W.size(), 2u);
  EXPECT_TRUE(up.path_W.front().isApprox(X_start));
  // It ends above the cup, and it went straight up.
  EXPECT_GT(up.path_W.back().translation().z() - 0.5 * kPegLength, kCupDepth);
  EXPECT_LT(up.path_W.back().translation().head<2>().norm(), kCupClearance);
  ExpectPathClear(up, peg, cup, assembly.part(0).X_WP, 0.05);
  EXPECT_LE(up.max_penetration, 0.05);
  // Consecutive poses are close enough for interpolation.
  for (std::size_t i = 0; i + 1 < up.path_W.size(); ++i) {
    EXPECT_LE((up.path_W[i + 1].translation() - up.path_W[i].translation()).norm(), 0.2 + 1e-9);
  }

  const PushResult down =
      TimedPush("peg -z", peg, X_start, statics, MillimetreOptions(peg, {0, 0, -1}));
  EXPECT_EQ(down.status, PushStatus::kStuck) << down.message;
  EXPECT_LE(down.max_penetration, 0.05);
  EXPECT_LT((down.path_W.back().translation() - X_start.translation()).norm(), 0.1);

  const PushResult side =
      TimedPush("peg +x", peg, X_start, statics, MillimetreOptions(peg, {1, 0, 0}));
  EXPECT_EQ(side.status, PushStatus::kStuck) << side.message;
  EXPECT_LE(side.max_penetration, 0.05);
  // It crosses the clearance and stops at the wall.
  EXPECT_LT(side.path_W.back().translation().x(), kCupClearance + 0.05);
  ExpectPathClear(side, peg, cup, assembly.part(0).X_WP, 0.05);
}

// ---- L-shaped slot ----

constexpr double kSlotGap = 0.25;  // mm, around the block

// A 10 mm block on a floor, under a lip that ends at x = 12; a wall at x = 25 closes the channel.
// The way out: slide along +x under the lip until past its end, then up the shaft between the lip
// and the wall.
Assembly LSlot() {
  const double g = kSlotGap;
  std::vector<Part> parts;
  parts.push_back(MakePart("floor", geometry::MakeBox({40, 20, 5}), Translation(10, 0, -2.5)));
  parts.push_back(MakePart("lip", geometry::MakeBox({22, 20, 5 - 2 * g}),
                           Translation(1, 0, 0.5 * (10 + 2 * g + 15))));
  parts.push_back(MakePart("wall", geometry::MakeBox({5, 20, 15}), Translation(27.5, 0, 7.5)));
  parts.push_back(MakePart("block", geometry::MakeBox({10, 10, 10}), Translation(0, 0, 5 + g)));
  return Assembly("l_slot", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1});
}

TEST(PushSimulatorTest, LSlotNeedsACombinedDirection) {
  const Assembly assembly = LSlot();
  WarmUp(assembly);
  const std::size_t block_index = 3;
  const geometry::PartGeometry& block = assembly.geometry(block_index);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, block_index);
  const Isometry3d X_start = assembly.part(block_index).X_WP;

  // +x alone: slides under the lip to the wall and stops in the corner.
  const PushResult along_x =
      TimedPush("block +x", block, X_start, statics, MillimetreOptions(block, {1, 0, 0}));
  EXPECT_EQ(along_x.status, PushStatus::kStuck) << along_x.message;
  EXPECT_NEAR(along_x.path_W.back().translation().x(), 20.0, 0.1);
  EXPECT_NEAR(along_x.path_W.back().translation().z(), 5 + kSlotGap, 0.3);
  // +z alone: the lip is right above.
  const PushResult along_z =
      TimedPush("block +z", block, X_start, statics, MillimetreOptions(block, {0, 0, 1}));
  EXPECT_EQ(along_z.status, PushStatus::kStuck) << along_z.message;
  EXPECT_LT(along_z.path_W.back().translation().z(), 5 + 2 * kSlotGap + 0.05);
  // Diagonal: slides along the lip, then up the shaft and out.
  const PushResult diagonal =
      TimedPush("block +x+z", block, X_start, statics, MillimetreOptions(block, {1, 0, 1}));
  EXPECT_EQ(diagonal.status, PushStatus::kRemoved) << diagonal.message;
  EXPECT_LE(diagonal.max_penetration, 0.05);
  // The path is an L: along x while under the lip (z stays put), then up.
  double z_while_under_lip = 0;
  for (const Isometry3d& X : diagonal.path_W) {
    if (X.translation().x() < 12 - 5) {
      z_while_under_lip = std::max(z_while_under_lip, X.translation().z());
    }
  }
  EXPECT_LT(z_while_under_lip, 5 + 2 * kSlotGap + 0.05);
  EXPECT_GT(diagonal.path_W.back().translation().z(), 15 + 5);
  for (std::size_t i = 0; i < 3; ++i) {
    ExpectPathClear(diagonal, block, assembly.geometry(i), assembly.part(i).X_WP, 0.05);
  }
}

TEST(PushSimulatorTest, ReportsTheBodiesThatResistedAndStopsAtAForbiddenPose) {
  const Assembly assembly = LSlot();
  WarmUp(assembly);
  const std::size_t block_index = 3;
  const geometry::PartGeometry& block = assembly.geometry(block_index);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, block_index);  // floor, lip, wall
  const Isometry3d X_start = assembly.part(block_index).X_WP;
  // +x: it slides in the gap between floor and lip (neither pushes back) and stops at the wall.
  const PushResult along_x =
      TimedPush("block +x", block, X_start, statics, MillimetreOptions(block, {1, 0, 0}));
  ASSERT_EQ(along_x.status, PushStatus::kStuck) << along_x.message;
  EXPECT_EQ(along_x.statics_touched, (std::vector<std::size_t>{2}));
  // +z: the lip.
  const PushResult along_z =
      TimedPush("block +z", block, X_start, statics, MillimetreOptions(block, {0, 0, 1}));
  ASSERT_EQ(along_z.status, PushStatus::kStuck) << along_z.message;
  EXPECT_EQ(along_z.statics_touched, (std::vector<std::size_t>{1}));
  // The same +x push with every pose past x = 8 forbidden ends there, before the wall.
  PushOptions options = MillimetreOptions(block, {1, 0, 0});
  options.forbidden = [](const Isometry3d& X) { return X.translation().x() > 8; };
  const PushResult stopped = TimedPush("block +x, x > 8 forbidden", block, X_start, statics, options);
  EXPECT_EQ(stopped.status, PushStatus::kForbidden) << stopped.message;
  ASSERT_GE(stopped.path_W.size(), 2u);
  EXPECT_GT(stopped.path_W.back().translation().x(), 8);
  EXPECT_LT(stopped.path_W.back().translation().x(), 8.5);
  EXPECT_TRUE(stopped.statics_touched.empty());
  ExpectFinitePath(stopped);
}

// ---- numerical trouble, determinism, threads ----

// A block on a floor that ends at x = 30.
Assembly BlockOnFloor() {
  std::vector<Part> parts;
  parts.push_back(MakePart("floor", geometry::MakeBox({40, 20, 5}), Translation(10, 0, -2.5)));
  parts.push_back(MakePart("block", geometry::MakeBox({10, 10, 10}), Translation(0, 0, 5)));
  return Assembly("block_on_floor", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1});
}

TEST(PushSimulatorTest, NonFiniteInputsGiveANumericalFailureWithoutNaNs) {
  const Assembly assembly = BlockOnFloor();
  const geometry::PartGeometry& block = assembly.geometry(1);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  const Isometry3d X_start = assembly.part(1).X_WP;
  const double nan = std::numeric_limits<double>::quiet_NaN();

  PushOptions options = MillimetreOptions(block, {1, 0, 0});
  options.force_W.y() = nan;
  PushResult result = SimulatePush(block, X_start, statics, options);
  EXPECT_EQ(result.status, PushStatus::kNumericalFailure);
  EXPECT_GE(result.numerical_warnings, 1);
  ASSERT_EQ(result.path_W.size(), 1u);  // the start pose only
  EXPECT_TRUE(result.path_W[0].isApprox(X_start));
  ExpectFinitePath(result);
  EXPECT_NE(result.message.find("not finite"), std::string::npos) << result.message;

  options = MillimetreOptions(block, {1, 0, 0});
  options.torque_W.z() = std::numeric_limits<double>::infinity();
  result = SimulatePush(block, X_start, statics, options);
  EXPECT_EQ(result.status, PushStatus::kNumericalFailure);
  EXPECT_GE(result.numerical_warnings, 1);
  ExpectFinitePath(result);

  options = MillimetreOptions(block, {1, 0, 0});
  options.step_length = nan;
  result = SimulatePush(block, X_start, statics, options);
  EXPECT_EQ(result.status, PushStatus::kNumericalFailure);
  ExpectFinitePath(result);

  std::vector<StaticBody> bad_statics = statics;
  bad_statics[0].X_WS.translation().x() = nan;
  result = SimulatePush(block, X_start, bad_statics, MillimetreOptions(block, {1, 0, 0}));
  EXPECT_EQ(result.status, PushStatus::kNumericalFailure);
  ExpectFinitePath(result);

  Isometry3d bad_start = X_start;
  bad_start.linear()(0, 0) = nan;
  result = SimulatePush(block, bad_start, statics, MillimetreOptions(block, {1, 0, 0}));
  EXPECT_EQ(result.status, PushStatus::kNumericalFailure);
  EXPECT_TRUE(result.path_W.empty());
}

TEST(PushSimulatorTest, BadOptionsThrowAndAZeroPushIsStuck) {
  const Assembly assembly = BlockOnFloor();
  const geometry::PartGeometry& block = assembly.geometry(1);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  const Isometry3d X_start = assembly.part(1).X_WP;
  PushOptions options = MillimetreOptions(block, {1, 0, 0});
  options.step_length = -1;
  EXPECT_THROW(SimulatePush(block, X_start, statics, options), PreconditionError);
  options = MillimetreOptions(block, {1, 0, 0});
  options.max_steps = 0;
  EXPECT_THROW(SimulatePush(block, X_start, statics, options), PreconditionError);
  std::vector<StaticBody> null_statics = {StaticBody{}};
  EXPECT_THROW(SimulatePush(block, X_start, null_statics, MillimetreOptions(block, {1, 0, 0})),
               PreconditionError);

  const PushResult none = SimulatePush(block, X_start, statics, PushOptions{});
  EXPECT_EQ(none.status, PushStatus::kStuck);
  EXPECT_EQ(none.path_W.size(), 1u);
  EXPECT_STREQ(ToString(PushStatus::kStepLimit), "step limit");
}

TEST(PushSimulatorTest, StepAndTravelLimits) {
  const Assembly assembly = BlockOnFloor();
  const geometry::PartGeometry& block = assembly.geometry(1);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  const Isometry3d X_start = assembly.part(1).X_WP;
  PushOptions options = MillimetreOptions(block, {1, 0, 0});
  options.max_steps = 10;
  const PushResult steps = SimulatePush(block, X_start, statics, options);
  EXPECT_EQ(steps.status, PushStatus::kStepLimit) << steps.message;
  EXPECT_EQ(steps.steps, 10);
  EXPECT_NEAR(steps.path_W.back().translation().x(), 1.0, 1e-6);  // ten full steps
  options = MillimetreOptions(block, {1, 0, 0});
  options.max_travel = 2.0;
  const PushResult travel = SimulatePush(block, X_start, statics, options);
  EXPECT_EQ(travel.status, PushStatus::kStepLimit) << travel.message;
  EXPECT_NEAR(travel.path_W.back().translation().x(), 2.0, 0.11);
  // Defaults derived from the part's size: it slides off the end of the floor.
  PushOptions defaults;
  defaults.force_W = Vector3d(1, 0, 0);
  const PushResult derived = SimulatePush(block, X_start, statics, defaults);
  EXPECT_EQ(derived.status, PushStatus::kRemoved) << derived.message;
  EXPECT_GT(derived.path_W.back().translation().x(), 35.0);
}

// A wheel on an axle between two collars: a screw torque spins it, and it cannot advance.
Assembly WheelOnAxle() {
  TriangleMesh axle = geometry::MakeCylinder(5.0, 40.0, 48);
  for (double z : {-11.25, 11.25}) {
    axle.Append(geometry::MakeBox({30, 30, 2}).Transformed(Translation(0, 0, z)));
  }
  std::vector<Part> parts;
  parts.push_back(MakePart("axle", std::move(axle), Isometry3d::Identity()));
  parts.push_back(MakePart("wheel", geometry::MakeTube(5.3, 12.0, 20.0, 48), Isometry3d::Identity()));
  return Assembly("wheel_on_axle", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1});
}

TEST(PushSimulatorTest, AScrewPushThatOnlySpinsThePartEndsStuckSoon) {
  const Assembly assembly = WheelOnAxle();
  const geometry::PartGeometry& wheel = assembly.geometry(1);
  WarmUp(assembly);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  PushOptions options = MillimetreOptions(wheel, {0, 0, 1});
  const double moment = wheel.mass_properties().inertia(2, 2);
  options.torque_W = Vector3d(0, 0, moment * 2 * M_PI / 2.0);  // one turn per 2 mm, free
  options.min_advance_per_turn = 0.4;
  options.max_steps = 40000;
  const PushResult spin = TimedPush("wheel screw", wheel, Isometry3d::Identity(), statics, options);
  EXPECT_EQ(spin.status, PushStatus::kStuck) << spin.message;
  EXPECT_LT(spin.steps, 5000) << spin.message;  // a few turns, not the step limit
  ExpectFinitePath(spin);
  ExpectPathClear(spin, wheel, assembly.geometry(0), Isometry3d::Identity(), 0.1);
  // Without the screw torque it is stopped by the collar as well.
  options.torque_W.setZero();
  const PushResult push = TimedPush("wheel +z", wheel, Isometry3d::Identity(), statics, options);
  EXPECT_EQ(push.status, PushStatus::kStuck) << push.message;
}

TEST(PushSimulatorTest, ACancelledPushStopsWithAFinitePath) {
  const Assembly assembly = BlockOnFloor();
  const geometry::PartGeometry& block = assembly.geometry(1);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  PushOptions options = MillimetreOptions(block, {1, 0, 0});
  int polls = 0;
  options.cancelled = [&polls] { return ++polls > 3; };
  const PushResult result = SimulatePush(block, assembly.part(1).X_WP, statics, options);
  EXPECT_EQ(result.status, PushStatus::kCancelled) << result.message;
  EXPECT_GT(result.steps, 0);
  EXPECT_LT(result.steps, 100);
  ASSERT_FALSE(result.path_W.empty());
  ExpectFinitePath(result);
  // The same push with a sample cache gives the same path as without one.
  ContactSampleCache cache;
  options.cancelled = nullptr;
  const PushResult plain = SimulatePush(block, assembly.part(1).X_WP, statics, options);
  options.sample_cache = &cache;
  const PushResult cached = SimulatePush(block, assembly.part(1).X_WP, statics, options);
  const PushResult again = SimulatePush(block, assembly.part(1).X_WP, statics, options);
  ASSERT_EQ(plain.path_W.size(), cached.path_W.size());
  ASSERT_EQ(plain.path_W.size(), again.path_W.size());
  for (std::size_t i = 0; i < plain.path_W.size(); ++i) {
    EXPECT_TRUE(plain.path_W[i].isApprox(cached.path_W[i], 0));
    EXPECT_TRUE(plain.path_W[i].isApprox(again.path_W[i], 0));
  }
}

TEST(PushSimulatorTest, FrictionHoldsOnlyWhenTheCoefficientIsLargeEnough) {
  const Assembly assembly = BlockOnFloor();
  WarmUp(assembly);
  const geometry::PartGeometry& block = assembly.geometry(1);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  const Isometry3d X_start = assembly.part(1).X_WP;
  // Pushed along (1, 0, -2) into the floor (the force's line meets the floor well inside the
  // block, so it cannot tip): it slides unless the coefficient exceeds 1/2.
  for (const double friction : {0.0, 0.25, 1.0}) {
    PushOptions options = MillimetreOptions(block, {1, 0, -2});
    options.friction = friction;
    const std::string label = "block on floor, mu " + std::to_string(friction);
    const PushResult result = TimedPush(label.c_str(), block, X_start, statics, options);
    if (friction < 0.5) {
      EXPECT_EQ(result.status, PushStatus::kRemoved) << friction << ": " << result.message;
      EXPECT_GT(result.path_W.back().translation().x(), 35.0);
    } else {
      EXPECT_EQ(result.status, PushStatus::kStuck) << result.message;
      EXPECT_LT((result.path_W.back().translation() - X_start.translation()).norm(), 0.1);
    }
    EXPECT_LE(result.max_penetration, 0.05);
  }
}

TEST(PushSimulatorTest, InitialOverlapIsForgivenButNeverDeepened) {
  // A block sunk 0.3 mm into a base (a modelling overlap), far beyond the 0.05 mm tolerance.
  std::vector<Part> parts;
  parts.push_back(MakePart("base", geometry::MakeBox({40, 20, 5}), Translation(10, 0, -2.5)));
  parts.push_back(MakePart("block", geometry::MakeBox({10, 10, 10}), Translation(0, 0, 4.7)));
  const Assembly assembly("sunk", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1});
  WarmUp(assembly);
  const geometry::PartGeometry& block = assembly.geometry(1);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  const Isometry3d X_start = assembly.part(1).X_WP;

  const PushResult up =
      TimedPush("sunk block +z", block, X_start, statics, MillimetreOptions(block, {0, 0, 1}));
  EXPECT_EQ(up.status, PushStatus::kRemoved) << up.message;
  EXPECT_NEAR(up.initial_penetration, 0.3, 0.03);
  EXPECT_LE(up.max_penetration, 0.05);
  // Pushed down it stays where it is: the allowance covers the overlap, not more.
  const PushResult down =
      TimedPush("sunk block -z", block, X_start, statics, MillimetreOptions(block, {0, 0, -1}));
  EXPECT_EQ(down.status, PushStatus::kStuck) << down.message;
  EXPECT_LE(geometry::PenetrationDepth(block, down.path_W.back(), assembly.geometry(0),
                                       assembly.part(0).X_WP),
            0.3 + 0.05);
  // Sideways, the forgiven samples may stay where they are, but the base's surface ahead is new:
  // the block has to climb out of the groove it sits in (frictionless, it does).
  const PushResult side =
      TimedPush("sunk block +x", block, X_start, statics, MillimetreOptions(block, {1, 0, 0}));
  EXPECT_LE(side.max_penetration, 0.05);
  std::cout << "[push]   sunk block +x ends at z " << side.path_W.back().translation().z() << "\n";
  // To slide while overlapping, the overlap must be allowed for the whole body.
  std::vector<StaticBody> allowing = statics;
  allowing[0].allowed_penetration = 0.3 + 0.01;
  const PushResult slide = TimedPush("sunk block +x, base allows 0.31", block, X_start, allowing,
                                     MillimetreOptions(block, {1, 0, 0}));
  EXPECT_EQ(slide.status, PushStatus::kRemoved) << slide.message;
  for (const Isometry3d& X : slide.path_W) EXPECT_NEAR(X.translation().z(), 4.7, 0.05);
  // Not forgiven: the overlap counts, and the contacts lift the block out of it.
  PushOptions strict = MillimetreOptions(block, {1, 0, 0});
  strict.forgive_initial_overlap = false;
  const PushResult lifted =
      TimedPush("sunk block +x, not forgiven", block, X_start, statics, strict);
  EXPECT_GE(lifted.max_penetration, 0.25);
  EXPECT_GT(lifted.path_W.back().translation().z(), 4.7 + 0.2);
}

TEST(PushSimulatorTest, SameInputsGiveTheSamePathOnAnyThread) {
  const Assembly assembly = LSlot();
  const std::size_t block_index = 3;
  const geometry::PartGeometry& block = assembly.geometry(block_index);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, block_index);
  const Isometry3d X_start = assembly.part(block_index).X_WP;
  const PushOptions options = MillimetreOptions(block, {1, 0, 1});
  const PushResult reference = SimulatePush(block, X_start, statics, options);
  ASSERT_EQ(reference.status, PushStatus::kRemoved);
  auto same = [&reference](const PushResult& result) {
    if (result.status != reference.status || result.steps != reference.steps ||
        result.path_W.size() != reference.path_W.size()) {
      return false;
    }
    for (std::size_t i = 0; i < result.path_W.size(); ++i) {
      if (result.path_W[i].matrix() != reference.path_W[i].matrix()) return false;
    }
    return true;
  };
  EXPECT_TRUE(same(SimulatePush(block, X_start, statics, options)));
  // Four threads at once on the same geometry (fresh caches: the first calls build them).
  const Assembly fresh = LSlot();
  const std::vector<StaticBody> fresh_statics = StaticsExcept(fresh, block_index);
  std::vector<PushResult> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      results[t] = SimulatePush(fresh.geometry(block_index), X_start, fresh_statics, options);
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (const PushResult& result : results) EXPECT_TRUE(same(result));
}

// Not a check: prints the cost of the set-up and of a step (the numbers in the report).
TEST(PushSimulatorTest, CostReport) {
  const Assembly assembly = PegInCup();
  WarmUp(assembly);
  const geometry::PartGeometry& peg = assembly.geometry(1);
  const std::vector<StaticBody> statics = StaticsExcept(assembly, 1);
  PushOptions options = MillimetreOptions(peg, {0, 0, 1});
  options.max_steps = 1;
  const double t0 = ThreadSeconds();
  for (int i = 0; i < 5; ++i) SimulatePush(peg, assembly.part(1).X_WP, statics, options);
  const double setup = (ThreadSeconds() - t0) / 5;
  std::cout << "[push] set-up and one step (peg in cup): " << setup * 1e3 << " ms\n";
  options.max_steps = 20000;
  const double t1 = ThreadSeconds();
  PushResult result;
  for (int i = 0; i < 5; ++i) result = SimulatePush(peg, assembly.part(1).X_WP, statics, options);
  const double seconds = (ThreadSeconds() - t1) / 5 - setup;
  std::cout << "[push] peg +z: " << result.steps << " steps, " << seconds * 1e3 << " ms, "
            << result.sdf_lookups / result.steps << " lookups/step, "
            << seconds * 1e9 / result.sdf_lookups << " ns/lookup\n";
}

}  // namespace
}  // namespace assemble::physics
