#include "assemble/disassembly/planner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "assemble/disassembly/cage.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/primitives.h"
#include "tests/test_util.h"
#include "assemble/geometry/winding_number.h"

namespace assemble::disassembly {
namespace {

using geometry::Assembly;
using geometry::MakeBox;
using geometry::TriangleMesh;

TriangleMesh Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  return MakeBox(max - min).Transformed(Eigen::Isometry3d(Eigen::Translation3d(0.5 * (min + max))));
}

TriangleMesh Moved(TriangleMesh mesh, const Eigen::Vector3d& offset) {
  return mesh.Transformed(Eigen::Isometry3d(Eigen::Translation3d(offset)));
}

// A cup: a 40x40 plate with a hole of radius 5 over a floor, the hole's bottom at z = bottom.
TriangleMesh Cup(double bottom, double top) {
  TriangleMesh cup = Moved(geometry::MakePlateWithHole({40, 40, top - bottom}, 5.0, 32),
                           {0, 0, 0.5 * (top + bottom)});
  cup.Append(Box({-20, -20, bottom - 5}, {20, 20, bottom}));
  return cup;
}

TriangleMesh Peg(double bottom, double top) {
  return Moved(geometry::MakeCylinder(4.8, top - bottom, 32), {0, 0, 0.5 * (top + bottom)});
}

std::set<std::string> Names(const Assembly& assembly, const std::vector<std::size_t>& parts) {
  std::set<std::string> names;
  for (std::size_t p : parts) names.insert(assembly.part(p).id);
  return names;
}

const StateInfo& State(const DisassemblyResult& result, const Assembly& assembly,
                       const std::set<std::string>& parts) {
  for (const StateInfo& s : result.states) {
    if (Names(assembly, Members(s.parts)) == parts) return s;
  }
  ADD_FAILURE() << "state not reached";
  static const StateInfo none;
  return none;
}

// Deepest penetration between two posed meshes, from FCL and winding numbers only (independent of
// the planner's signed distance fields): vertices of each inside the other, their distance to the
// other's surface.
double IndependentDepth(const geometry::CollisionMesh& a, const Eigen::Isometry3d& X_WA,
                        const geometry::CollisionMesh& b, const Eigen::Isometry3d& X_WB) {
  geometry::CollisionRequest request;
  request.compute_contacts = false;
  const bool crossing = geometry::Collide(a, X_WA, b, X_WB, request).collides;
  if (!crossing && !geometry::OneContainsTheOther(a, X_WA, b, X_WB)) return 0;
  double deepest = 0;
  auto one_way = [&](const geometry::CollisionMesh& m, const Eigen::Isometry3d& X_WM,
                     const geometry::CollisionMesh& f, const Eigen::Isometry3d& X_WF) {
    const Eigen::Isometry3d X_FM = X_WF.inverse() * X_WM;
    const Eigen::AlignedBox3d box = f.mesh().Bounds();
    for (const Eigen::Vector3d& v : m.mesh().vertices) {
      const Eigen::Vector3d p = X_FM * v;
      if (!box.contains(p) || geometry::WindingNumber(f.mesh(), p) < 0.5) continue;
      deepest = std::max(deepest, geometry::PointToSurfaceDistance(f, p));
    }
  };
  one_way(a, X_WA, b, X_WB);
  one_way(b, X_WB, a, X_WA);
  return deepest;
}

// Every removal path, interpolated so that no point moves more than `step`, stays within the
// allowed penetration of every static part (independent check).
void ExpectPathsCollisionFree(const Assembly& assembly, const PhysicsRemovalOracle& oracle,
                              const DisassemblyResult& result) {
  const double step = 0.5 * assembly.Diagonal() * 1e-2;
  for (std::size_t k = 0; k < result.removals.size(); ++k) {
    const std::size_t p = result.removal_order[k];
    const std::vector<Eigen::Isometry3d>& path = result.removals[k].path_W;
    ASSERT_GE(path.size(), 2u);
    EXPECT_TRUE(path.front().isApprox(assembly.part(p).X_WP));
    const double radius = assembly.part(p).mesh.Diagonal();
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      const double travel = (path[i + 1].translation() - path[i].translation()).norm() +
                            radius * Eigen::AngleAxisd(path[i].linear().transpose() * path[i + 1].linear()).angle();
      const int substeps = std::max(1, static_cast<int>(std::ceil(travel / step)));
      const Eigen::Quaterniond q0(path[i].linear()), q1(path[i + 1].linear());
      for (int j = 0; j <= substeps; ++j) {
        const double t = static_cast<double>(j) / substeps;
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.linear() = q0.slerp(t, q1).toRotationMatrix();
        X.translation() = (1 - t) * path[i].translation() + t * path[i + 1].translation();
        for (std::size_t s : Members(result.removal_statics[k])) {
          const double depth = IndependentDepth(assembly.geometry(p).collision_mesh(), X,
                                                assembly.geometry(s).collision_mesh(),
                                                assembly.part(s).X_WP);
          const double allowed = 2 * oracle.penetration_tolerance() + oracle.initial_overlap(p, s) +
                                 assembly.geometry(s).sdf().voxel_size();
          EXPECT_LE(depth, allowed) << assembly.part(p).id << " vs " << assembly.part(s).id
                                    << " at path pose " << i << " + " << t;
        }
      }
    }
  }
}

struct Planned {
  DisassemblyResult result;
  std::unique_ptr<PhysicsRemovalOracle> oracle;
};

// `table`: the assembly stands on a table (RemovalOptions::table). The known answers below that
// let a part drop away downwards are for an assembly without one.
Planned Plan(const Assembly& assembly, bool all, bool physics = false, bool table = true,
             bool remember_attempts = true, bool cage_proofs = true) {
  RemovalOptions options;
  options.use_physics = physics;
  options.table = table;
  options.cage_proofs = cage_proofs;
  Planned planned;
  planned.oracle = std::make_unique<PhysicsRemovalOracle>(assembly, options);
  PlannerOptions planner;
  planner.enumerate_all = all;
  planner.time_limit_s = 120;
  planner.remember_attempts = remember_attempts;
  planned.result = PlanDisassembly(assembly, *planned.oracle, AlwaysExecutable(), planner);
  return planned;
}

// An oracle with scripted answers: `sweepable` parts leave by a sweep, `pushable` ones only by a
// push (a push that can be made to wait for cancellation), the rest never. Records what it was
// asked.
class ScriptedOracle : public RemovalOracle {
 public:
  ScriptedOracle(PartSet sweepable, PartSet pushable, bool pushes_hang = false)
      : sweepable_(sweepable), pushable_(pushable), pushes_hang_(pushes_hang) {}

  Removal TryRemove(const RemovalRequest& request) const override {
    Removal r;
    r.path_W = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
    if (request.effort != RemovalEffort::kPhysics) {
      sweeps_.fetch_add(1);
      r.translation_sweeps = 1;
      if (sweepable_ & Bit(request.part)) {
        r.feasible = true;
        return r;
      }
    }
    if (request.effort == RemovalEffort::kTranslation) {
      r.blockers = request.others;
      return r;
    }
    pushes_.fetch_add(1);
    r.simulations = 1;
    if (pushes_hang_) {
      // Waits (at most 30 s) for the planner to cancel it.
      for (int i = 0; i < 30000 && !(request.cancelled && request.cancelled()); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      r.cancelled = request.cancelled && request.cancelled();
      saw_cancel_.store(r.cancelled);
      return r;
    }
    r.feasible = (pushable_ & Bit(request.part)) != 0;
    r.method = RemovalMethod::kPhysics;
    r.blockers = request.others;
    return r;
  }

  int sweeps() const { return sweeps_.load(); }
  int pushes() const { return pushes_.load(); }
  bool saw_cancel() const { return saw_cancel_.load(); }

 private:
  PartSet sweepable_, pushable_;
  bool pushes_hang_;
  mutable std::atomic<int> sweeps_{0}, pushes_{0};
  mutable std::atomic<bool> saw_cancel_{false};
};

Assembly ThreeBlocks() {
  return testing::MakeWorldAssembly({{"a", Box({0, 0, 0}, {10, 10, 2})},
                       {"b", Box({0, 0, 2}, {10, 10, 4})},
                       {"c", Box({0, 0, 4}, {10, 10, 6})}});
}

TEST(DisassemblyTest, FirstSequencePushesOnlyWhenNoSweepLeadsToASolution) {
  const Assembly assembly = ThreeBlocks();
  PlannerOptions options;
  // a and b leave by sweeps: a sequence exists without a single push.
  {
    const ScriptedOracle oracle(Bit(0) | Bit(1), Bit(2));
    const DisassemblyResult result = PlanDisassembly(assembly, oracle, AlwaysExecutable(), options);
    ASSERT_EQ(result.status, PlanStatus::kSolved);
    EXPECT_EQ(oracle.pushes(), 0);
    EXPECT_EQ(result.stats.simulations, 0u);
  }
  // Only c sweeps: the first state needs pushes (for a, b), and then finds them.
  {
    const ScriptedOracle oracle(Bit(2), Bit(0) | Bit(1));
    const DisassemblyResult result = PlanDisassembly(assembly, oracle, AlwaysExecutable(), options);
    ASSERT_EQ(result.status, PlanStatus::kSolved);
    EXPECT_EQ(result.removal_order.front(), 2u);  // the sweep is tried first
    EXPECT_GT(oracle.pushes(), 0);
  }
  // Enumeration needs every answer, so the pushes run.
  {
    const ScriptedOracle oracle(Bit(0) | Bit(1), Bit(2));
    options.enumerate_all = true;
    const DisassemblyResult result = PlanDisassembly(assembly, oracle, AlwaysExecutable(), options);
    ASSERT_EQ(result.status, PlanStatus::kSolved);
    EXPECT_GT(oracle.pushes(), 0);
    EXPECT_EQ(result.num_sequences, 6);
  }
}

TEST(DisassemblyTest, ATimeLimitCancelsARunningPush) {
  const Assembly assembly = ThreeBlocks();
  const ScriptedOracle oracle(0, 0, /*pushes_hang=*/true);
  PlannerOptions options;
  options.time_limit_s = 0.2;
  const DisassemblyResult result = PlanDisassembly(assembly, oracle, AlwaysExecutable(), options);
  EXPECT_EQ(result.status, PlanStatus::kTimeLimit) << result.message;
  EXPECT_TRUE(oracle.saw_cancel());
  EXPECT_TRUE(result.sequence.empty());
}

TEST(DisassemblyTest, StackedBlocksComeApartInAnyOrder) {
  const Assembly assembly = testing::MakeWorldAssembly({{"bottom", Box({0, 0, 0}, {10, 10, 2})},
                                          {"middle", Box({0, 0, 2}, {10, 10, 4})},
                                          {"top", Box({0, 0, 4}, {10, 10, 6})}});
  const Planned planned = Plan(assembly, /*all=*/true);
  ASSERT_EQ(planned.result.status, PlanStatus::kSolved) << planned.result.message;
  EXPECT_EQ(planned.result.num_sequences, 6);  // 3! removal orders
  EXPECT_EQ(Names(assembly, State(planned.result, assembly, {"bottom", "middle", "top"}).feasible_next),
            (std::set<std::string>{"bottom", "middle", "top"}));
  ExpectPathsCollisionFree(assembly, *planned.oracle, planned.result);
}

TEST(DisassemblyTest, PegInBlindHoleLeavesUpwards) {
  const Assembly assembly = testing::MakeWorldAssembly({{"cup", Cup(-10, 10)}, {"peg", Peg(-10, 10)}});
  const Planned planned = Plan(assembly, /*all=*/false);
  ASSERT_EQ(planned.result.status, PlanStatus::kSolved) << planned.result.message;
  ASSERT_EQ(planned.result.removals.size(), 1u);
  const Removal& r = planned.result.removals[0];
  EXPECT_EQ(r.method, RemovalMethod::kTranslation);
  // Whichever part goes, the relative motion is along the hole's axis.
  EXPECT_NEAR(std::abs(r.direction_W.z()), 1, 1e-6);
  ExpectPathsCollisionFree(assembly, *planned.oracle, planned.result);
}

TEST(DisassemblyTest, StackedPegsInATallHoleLowerPegNeverFirst) {
  const Assembly assembly = testing::MakeWorldAssembly(
      {{"cup", Cup(-20, 20)}, {"lower", Peg(-20, 0)}, {"upper", Peg(0, 20)}});
  // On the table the cup cannot drop away: the upper peg must go first, then the lower one.
  const Planned on_table = Plan(assembly, /*all=*/true);
  ASSERT_EQ(on_table.result.status, PlanStatus::kSolved) << on_table.result.message;
  EXPECT_EQ(Names(assembly, State(on_table.result, assembly, {"cup", "lower", "upper"}).feasible_next),
            (std::set<std::string>{"upper"}));
  EXPECT_EQ(Names(assembly, State(on_table.result, assembly, {"cup", "lower"}).feasible_next),
            (std::set<std::string>{"lower"}));
  EXPECT_EQ(on_table.result.num_sequences, 1);
  ExpectPathsCollisionFree(assembly, *on_table.oracle, on_table.result);
  const Planned planned = Plan(assembly, /*all=*/true, /*physics=*/false, /*table=*/false);
  ASSERT_EQ(planned.result.status, PlanStatus::kSolved) << planned.result.message;
  // The lower peg is held by the upper one and the floor; the cup can drop away from both pegs
  // (the hole's walls slide along them), the upper peg can leave upwards.
  EXPECT_EQ(Names(assembly, State(planned.result, assembly, {"cup", "lower", "upper"}).feasible_next),
            (std::set<std::string>{"cup", "upper"}));
  EXPECT_EQ(Names(assembly, State(planned.result, assembly, {"cup", "lower"}).feasible_next),
            (std::set<std::string>{"cup", "lower"}));
  EXPECT_EQ(Names(assembly, State(planned.result, assembly, {"lower", "upper"}).feasible_next),
            (std::set<std::string>{"lower", "upper"}));
  EXPECT_EQ(planned.result.num_sequences, 4);
  EXPECT_NE(assembly.part(planned.result.sequence.back()).id, "lower");
  ExpectPathsCollisionFree(assembly, *planned.oracle, planned.result);
}

TEST(DisassemblyTest, PinLockedByACap) {
  const Assembly assembly = testing::MakeWorldAssembly({{"base", Cup(-10, 10)},
                                          {"pin", Peg(-10, 10)},
                                          {"cap", Box({-20, -20, 10}, {20, 20, 15})}});
  const Planned planned = Plan(assembly, /*all=*/true, /*physics=*/false, /*table=*/false);
  ASSERT_EQ(planned.result.status, PlanStatus::kSolved) << planned.result.message;
  // The pin cannot go first: the cap covers it and the hole holds it. The base can leave
  // downwards (away from both), the cap upwards or sideways.
  const StateInfo& full = State(planned.result, assembly, {"base", "pin", "cap"});
  EXPECT_EQ(Names(assembly, full.feasible_next), (std::set<std::string>{"base", "cap"}));
  EXPECT_EQ(planned.result.num_sequences, 4);
  ExpectPathsCollisionFree(assembly, *planned.oracle, planned.result);
  // Caches: every state after the first re-asks questions whose answers are known.
  EXPECT_GT(planned.result.stats.cache_hits_success + planned.result.stats.cache_hits_failure, 0u);
  EXPECT_LT(planned.result.stats.oracle_calls, planned.result.stats.removal_queries);
}

TEST(DisassemblyTest, LinkedRingsHaveNoSequence) {
  // Two square rings threaded through each other, like chain links.
  const TriangleMesh ring = geometry::MakeTube(6, 10, 2, 4);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translate(Eigen::Vector3d(8, 0, 0));
  X.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  const Assembly assembly = testing::MakeWorldAssembly({{"a", ring}, {"b", ring.Transformed(X)}});
  const Planned planned = Plan(assembly, /*all=*/true, /*physics=*/false);
  EXPECT_EQ(planned.result.status, PlanStatus::kNoSolution);
  EXPECT_EQ(planned.result.num_sequences, 0);
  EXPECT_TRUE(planned.result.sequence.empty());
  EXPECT_TRUE(State(planned.result, assembly, {"a", "b"}).removable.empty());
}

// A slider under a lip in a channel closed at its far end: it must slide along +x to the end of
// the lip, then rise along +z. No straight line gets it out; a diagonal push does.
TEST(DisassemblyTest, LShapedSlotNeedsThePush) {
  TriangleMesh channel = Box({-7, -7, -7}, {18, 7, -5});     // floor
  channel.Append(Box({-7, -7, -5}, {-5, 7, 7}));            // back wall
  channel.Append(Box({16, -7, -5}, {18, 7, 7}));            // end wall
  channel.Append(Box({-5, -7, -5}, {16, -5.2, 7}));          // side walls
  channel.Append(Box({-5, 5.2, -5}, {16, 7, 7}));
  channel.Append(Box({-5, -5.2, 5.2}, {5.5, 5.2, 7}));       // the lip over the slider
  const Assembly assembly = testing::MakeWorldAssembly({{"channel", channel}, {"slider", Box({-5, -5, -5}, {5, 5, 5})}});
  const Planned translations_only = Plan(assembly, /*all=*/false, /*physics=*/false);
  EXPECT_EQ(translations_only.result.status, PlanStatus::kNoSolution);
  const Planned planned = Plan(assembly, /*all=*/true, /*physics=*/true);
  ASSERT_EQ(planned.result.status, PlanStatus::kSolved) << planned.result.message;
  // The channel could drop away downwards, but it stands on the table.
  EXPECT_EQ(Names(assembly, State(planned.result, assembly, {"channel", "slider"}).feasible_next),
            (std::set<std::string>{"slider"}));
  ASSERT_EQ(planned.result.removals.size(), 1u);
  EXPECT_EQ(planned.result.removals[0].method, RemovalMethod::kPhysics);
  ExpectPathsCollisionFree(assembly, *planned.oracle, planned.result);
}

// A block under a cover (a box open at the bottom), both standing on the table: the block can
// only leave downwards. On the table only the cover can go first (1 sequence); without the table
// the block can also drop out (2 sequences).
TEST(DisassemblyTest, TheTableBlocksRemovalsDownwards) {
  TriangleMesh cover = Box({-10, -10, 10}, {10, 10, 12});
  cover.Append(Box({-10, -10, 0}, {-8, 10, 10}));
  cover.Append(Box({8, -10, 0}, {10, 10, 10}));
  cover.Append(Box({-8, -10, 0}, {8, -8, 10}));
  cover.Append(Box({-8, 8, 0}, {8, 10, 10}));
  const Assembly assembly =
      testing::MakeWorldAssembly({{"cover", cover}, {"block", Box({-7.9, -7.9, 0}, {7.9, 7.9, 9.9})}});
  const Planned on_table = Plan(assembly, /*all=*/true);
  ASSERT_EQ(on_table.result.status, PlanStatus::kSolved) << on_table.result.message;
  EXPECT_EQ(Names(assembly, State(on_table.result, assembly, {"cover", "block"}).feasible_next),
            (std::set<std::string>{"cover"}));
  EXPECT_EQ(on_table.result.num_sequences, 1);
  for (const Removal& r : on_table.result.removals) EXPECT_GE(r.direction_W.z(), 0);
  const Planned no_table = Plan(assembly, /*all=*/true, /*physics=*/false, /*table=*/false);
  ASSERT_EQ(no_table.result.status, PlanStatus::kSolved) << no_table.result.message;
  EXPECT_EQ(Names(assembly, State(no_table.result, assembly, {"cover", "block"}).feasible_next),
            (std::set<std::string>{"cover", "block"}));
  EXPECT_EQ(no_table.result.num_sequences, 2);
}

// Every removal the planner returns stays above the table.
TEST(DisassemblyTest, RemovalsNeverGoBelowTheTable) {
  const Assembly assembly = testing::MakeWorldAssembly({{"base", Cup(-10, 10)},
                                          {"pin", Peg(-10, 10)},
                                          {"cap", Box({-20, -20, 10}, {20, 20, 15})}});
  const Planned planned = Plan(assembly, /*all=*/true);
  ASSERT_EQ(planned.result.status, PlanStatus::kSolved);
  const double table = -15;  // the cup's floor
  for (const StateInfo& state : planned.result.states) {
    for (std::size_t p : state.removable) {
      // Re-ask the oracle for the path of each removal that was accepted.
      const Removal r = planned.oracle->TryRemove(p, state.parts & ~Bit(p));
      ASSERT_TRUE(r.feasible);
      for (const Eigen::Isometry3d& X : r.path_W) {
        for (const Eigen::Vector3d& v : assembly.part(p).mesh.vertices) {
          EXPECT_GE((X * v).z(), table - planned.oracle->penetration_tolerance() - 1e-9)
              << assembly.part(p).id;
        }
      }
    }
  }
}

// A pin in a 0.2-wide annulus of a 20-deep bore (sliding the whole way along the wall) leaves
// along its axis, and the sweep stops where the pin's box is first `clearance` clear of the
// cup's: exactly at 20 + clearance up, not a step beyond.
TEST(DisassemblyTest, ASweepSlidesAlongTheWallAndStopsWhereThePartIsFirstClear) {
  const Assembly assembly =
      testing::MakeWorldAssembly({{"cup", Cup(-10, 10)}, {"pin", Peg(-10, 10)}});
  const RemovalOptions options{.use_physics = false, .table = false};
  const PhysicsRemovalOracle oracle(assembly, options);
  const std::size_t pin = *assembly.FindPart("pin"), cup = *assembly.FindPart("cup");
  const Removal up = oracle.TryRemove(pin, Bit(cup));
  ASSERT_TRUE(up.feasible);
  EXPECT_EQ(up.method, RemovalMethod::kTranslation);
  ASSERT_EQ(up.path_W.size(), 2u);
  const Eigen::Vector3d travel = up.path_W.back().translation() - up.path_W.front().translation();
  const double clearance = options.clearance_relative * assembly.Diagonal();
  EXPECT_NEAR(travel.z(), 20 + clearance, 1e-6);
  EXPECT_NEAR(travel.head<2>().norm(), 0, 1e-9);
  // Under a cap, every sweep is blocked: up by the cap, the rest by the cup.
  const Assembly capped = testing::MakeWorldAssembly({{"cup", Cup(-10, 10)},
                                                      {"pin", Peg(-10, 10)},
                                                      {"cap", Box({-20, -20, 10}, {20, 20, 15})}});
  const PhysicsRemovalOracle capped_oracle(capped, options);
  RemovalRequest request;
  request.part = *capped.FindPart("pin");
  request.others = Bit(*capped.FindPart("cup")) | Bit(*capped.FindPart("cap"));
  request.effort = RemovalEffort::kTranslation;
  const Removal blocked = capped_oracle.TryRemove(request);
  EXPECT_FALSE(blocked.feasible);
  EXPECT_EQ(blocked.blockers, request.others);
}

TEST(DisassemblyTest, ScrewPushesOnlyAboutAxesThePartIsRoundButNotASolidOfRevolutionAbout) {
  // A collar on an axle between two stops, which hold it: every push fails. A screw push (± each
  // of 3 axes, 2 turning senses: 12) is for a thread. About the axis of a solid of revolution it
  // only spins the part, so the round collar's 4 about its axle are not simulated. About an axis
  // the part is not nearly round about (either collar's two transverse axes: it is 10 across
  // and 4 thick) it only jams the part in its seat, so those 8 are not simulated either
  // unless RemovalOptions::max_screw_anisotropy lets them. The square collar is round enough
  // about its axle (a square's spread is the same in every direction) and keeps those 4.
  const auto pushes_of = [](const TriangleMesh& collar, double max_anisotropy) {
    const Assembly assembly = testing::MakeWorldAssembly({
        {"axle", geometry::MakeCylinder(2, 40, 48)},
        {"collar", collar},
        {"stop1", Moved(geometry::MakePlateWithHole({12, 12, 2}, 2.05, 48), {0, 0, 3.3})},
        {"stop2", Moved(geometry::MakePlateWithHole({12, 12, 2}, 2.05, 48), {0, 0, -3.3})},
    });
    RemovalOptions options;
    options.chain_pushes = false;
    options.table = false;
    options.max_screw_anisotropy = max_anisotropy;
    const PhysicsRemovalOracle oracle(assembly, options);
    RemovalRequest request;
    request.part = *assembly.FindPart("collar");
    request.others = Bit(0) | Bit(2) | Bit(3);
    request.effort = RemovalEffort::kPhysics;
    const Removal r = oracle.TryRemove(request);
    EXPECT_FALSE(r.feasible);
    return r.simulations;
  };
  const TriangleMesh round = geometry::MakeTube(2.3, 5, 4, 48);
  const TriangleMesh square = geometry::MakePlateWithHole({10, 10, 4}, 2.3, 48);
  // 6 axis pushes, the screws, 12 diagonal pushes.
  EXPECT_EQ(pushes_of(round, RemovalOptions::kRoundScrewsOnly), 6 + 0 + 12);
  EXPECT_EQ(pushes_of(square, RemovalOptions::kRoundScrewsOnly), 6 + 4 + 12);
  EXPECT_EQ(RemovalOptions{}.max_screw_anisotropy, 1.0);  // every screw by default
  EXPECT_EQ(pushes_of(round, 1.0), 6 + 8 + 12);
  EXPECT_EQ(pushes_of(square, 1.0), 6 + 12 + 12);
}

TEST(DisassemblyTest, SameAnswerForAnyThreadCountAndRepeatedRuns) {
  const Assembly assembly = testing::MakeWorldAssembly({{"base", Cup(-10, 10)},
                                          {"pin", Peg(-10, 10)},
                                          {"cap", Box({-20, -20, 10}, {20, 20, 15})}});
  const Planned a = [&] {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    return Plan(assembly, true);
  }();
  const Planned b = Plan(assembly, true);  // all cores
  EXPECT_EQ(a.result.sequence, b.result.sequence);
  ASSERT_EQ(a.result.removals.size(), b.result.removals.size());
  for (std::size_t k = 0; k < a.result.removals.size(); ++k) {
    EXPECT_TRUE(a.result.removals[k].path_W.back().isApprox(b.result.removals[k].path_W.back()));
  }
  EXPECT_EQ(a.result.stats.oracle_calls, b.result.stats.oracle_calls);
}

TEST(DisassemblyTest, ExecutabilityCheckRejectsRemovals) {
  // Refuse every removal of the cap: then only the base can go first.
  class NoCap : public ExecutabilityCheck {
   public:
    explicit NoCap(std::size_t cap) : cap_(cap) {}
    bool IsExecutable(std::size_t part, PartSet, const Removal&) const override { return part != cap_; }

   private:
    std::size_t cap_;
  };
  const Assembly assembly = testing::MakeWorldAssembly({{"base", Cup(-10, 10)},
                                          {"pin", Peg(-10, 10)},
                                          {"cap", Box({-20, -20, 10}, {20, 20, 15})}});
  // Without a table, so that the base can drop away.
  const PhysicsRemovalOracle oracle(assembly, RemovalOptions{.use_physics = false, .table = false});
  PlannerOptions options;
  options.enumerate_all = true;
  const DisassemblyResult result =
      PlanDisassembly(assembly, oracle, NoCap(*assembly.FindPart("cap")), options);
  ASSERT_EQ(result.status, PlanStatus::kSolved);
  EXPECT_EQ(Names(assembly, State(result, assembly, {"base", "pin", "cap"}).feasible_next),
            (std::set<std::string>{"base"}));
  EXPECT_GT(result.stats.exec_rejections, 0u);
}

TEST(AttemptMemoryTest, AFailureHoldsInEveryStateWithItsBlockers) {
  AttemptMemory memory(4);
  EXPECT_FALSE(memory.KnownFailure(0, 3, 0b1110));
  memory.RecordFailure(0, 3, 0b0110);
  EXPECT_EQ(memory.KnownFailure(0, 3, 0b1110), PartSet{0b0110});
  EXPECT_EQ(memory.KnownFailure(0, 3, 0b0110), PartSet{0b0110});
  EXPECT_FALSE(memory.KnownFailure(0, 3, 0b1010));  // part 2 gone: run it again
  EXPECT_FALSE(memory.KnownFailure(0, 2, 0b1110));  // another attempt
  EXPECT_FALSE(memory.KnownFailure(1, 3, 0b1110));  // another part
  memory.RecordFailure(0, 3, 0b0010);               // a smaller set replaces the larger
  EXPECT_EQ(memory.KnownFailure(0, 3, 0b1010), PartSet{0b0010});
  memory.RecordFailure(0, 3, 0);  // blocked by nothing but the table: everywhere
  EXPECT_EQ(memory.KnownFailure(0, 3, 0b1000), PartSet{0});
}

// Both enumerations solved, with the same states, removable and feasible-next parts, sequence
// count and first sequence: a shortcut that must not change any answer.
void ExpectSameGraph(const DisassemblyResult& with, const DisassemblyResult& without) {
  ASSERT_EQ(with.status, PlanStatus::kSolved) << with.message;
  ASSERT_EQ(without.status, PlanStatus::kSolved) << without.message;
  EXPECT_EQ(with.num_sequences, without.num_sequences);
  ASSERT_EQ(with.states.size(), without.states.size());
  for (std::size_t k = 0; k < with.states.size(); ++k) {
    EXPECT_EQ(with.states[k].parts, without.states[k].parts);
    EXPECT_EQ(with.states[k].removable, without.states[k].removable);
    EXPECT_EQ(with.states[k].feasible_next, without.states[k].feasible_next);
  }
  EXPECT_EQ(with.sequence, without.sequence);
}

TEST(DisassemblyTest, RememberedAttemptsGiveTheSameGraphWithFewerSimulations) {
  // A pin locked by a cap in a cup on the table, and a block beside the cup: the cup and the pin
  // fail pushes in many states, against different neighbours.
  const Assembly assembly = testing::MakeWorldAssembly({{"base", Cup(-10, 10)},
                                                        {"pin", Peg(-10, 10)},
                                                        {"cap", Box({-20, -20, 10}, {20, 20, 15})},
                                                        {"side", Box({20.1, -20, -15}, {30, 20, 10})}});
  const Planned with = Plan(assembly, /*all=*/true, /*physics=*/true);
  const Planned without = Plan(assembly, /*all=*/true, /*physics=*/true, /*table=*/true,
                               /*remember_attempts=*/false);
  ExpectSameGraph(with.result, without.result);
  EXPECT_EQ(without.result.stats.simulations_skipped, 0u);
  EXPECT_GT(with.result.stats.simulations_skipped, 0u);
  EXPECT_LT(with.result.stats.simulations, without.result.stats.simulations);
  ExpectPathsCollisionFree(assembly, *with.oracle, with.result);
}

TEST(CageGridTest, AnItemShutInABoxIsCagedUntilTheLidGoes) {
  const Assembly assembly = testing::MakeWorldAssembly(testing::ItemInClosedBox(0));
  const std::size_t box = *assembly.FindPart("box"), item = *assembly.FindPart("item"),
                    lid = *assembly.FindPart("lid");
  const CageGrid cage(assembly, /*has_table=*/true, Eigen::Vector3d::UnitZ(), -4.0);
  ASSERT_FALSE(cage.balls(item).empty());
  // A ball inside the item: its centre is inside, and the ball does not cross the surface.
  for (const CageGrid::Ball& ball : cage.balls(item)) {
    EXPECT_GT(ball.radius, 2 * cage.cell_size());
    EXPECT_TRUE((ball.center_W.array() - ball.radius > Eigen::Array3d(-10, -10, 0.5)).all());
    EXPECT_TRUE((ball.center_W.array() + ball.radius < Eigen::Array3d(10, 10, 12)).all());
  }
  const std::optional<PartSet> shut = cage.Caged(item, Bit(box) | Bit(lid), 0.01);
  ASSERT_TRUE(shut.has_value());
  EXPECT_EQ(*shut, Bit(box) | Bit(lid));  // both close it
  EXPECT_FALSE(cage.Caged(item, Bit(box), 0.01));  // open at the top
  EXPECT_FALSE(cage.Caged(item, Bit(lid), 0.01));  // nothing around it
  EXPECT_FALSE(cage.Caged(lid, Bit(box) | Bit(item), 0.01));  // the lid lifts off
  // A slack as large as the ball gives no proof (a part that may sink that deep may get out).
  EXPECT_FALSE(cage.Caged(item, Bit(box) | Bit(lid), 10.0));

  // Without the table the box's floor still closes the bottom; the box itself sits on nothing.
  const CageGrid floating(assembly, /*has_table=*/false, Eigen::Vector3d::UnitZ(), 0.0);
  EXPECT_TRUE(floating.Caged(item, Bit(box) | Bit(lid), 0.01));
  EXPECT_FALSE(floating.Caged(box, Bit(item) | Bit(lid), 0.01));
}

TEST(CageGridTest, AHoleNarrowerThanTheBallKeepsTheCageShut) {
  // The balls are at most a sixteenth of the assembly's diagonal (about 4.3 here): through a hole
  // of radius 2 no ball centre passes, through one of radius 9 every one does.
  const Assembly narrow = testing::MakeWorldAssembly(testing::ItemInClosedBox(2.0));
  const Assembly wide = testing::MakeWorldAssembly(testing::ItemInClosedBox(9.0));
  const PartSet others = Bit(*narrow.FindPart("box")) | Bit(*narrow.FindPart("lid"));
  const std::size_t item = *narrow.FindPart("item");
  EXPECT_TRUE(CageGrid(narrow, true, Eigen::Vector3d::UnitZ(), -4.0).Caged(item, others, 0.01));
  EXPECT_FALSE(CageGrid(wide, true, Eigen::Vector3d::UnitZ(), -4.0).Caged(item, others, 0.01));
}

TEST(DisassemblyTest, CageProofsGiveTheSameGraphWithFewerSimulations) {
  // The item in the closed box fails every push until the lid is off: proved caged instead.
  const Assembly assembly = testing::MakeWorldAssembly(testing::ItemInClosedBox(0));
  const Planned with = Plan(assembly, /*all=*/true, /*physics=*/true);
  const Planned without = Plan(assembly, /*all=*/true, /*physics=*/true, /*table=*/true,
                               /*remember_attempts=*/true, /*cage_proofs=*/false);
  ExpectSameGraph(with.result, without.result);
  EXPECT_EQ(Names(assembly, with.result.sequence),
            (std::set<std::string>{"box", "item", "lid"}));
  EXPECT_EQ(assembly.part(with.result.sequence.back()).id, "lid");
  EXPECT_EQ(without.result.stats.cage_proofs, 0u);
  EXPECT_GT(with.result.stats.cage_proofs, 0u);
  EXPECT_LT(with.result.stats.simulations, without.result.stats.simulations);
}

TEST(DisassemblyTest, AWorkLimitStopsAtTheSamePushOnOneOrTwoThreads) {
  // The cup, pin, cap and side block above: the full enumeration simulates many pushes. A budget
  // below that stops it with kWorkLimit, checked between rounds of questions, so one thread and
  // two stop after the same pushes with the same states; without a budget it is solved.
  const Assembly assembly =
      testing::MakeWorldAssembly({{"base", Cup(-10, 10)},
                                  {"pin", Peg(-10, 10)},
                                  {"cap", Box({-20, -20, 10}, {20, 20, 15})},
                                  {"side", Box({20.1, -20, -15}, {30, 20, 10})}});
  RemovalOptions removal;
  removal.use_physics = true;
  const PhysicsRemovalOracle oracle(assembly, removal);
  PlannerOptions options;
  options.enumerate_all = true;
  const DisassemblyResult full = PlanDisassembly(assembly, oracle, AlwaysExecutable(), options);
  ASSERT_EQ(full.status, PlanStatus::kSolved) << full.message;
  ASSERT_GT(full.stats.simulations, 4u);
  options.max_simulations = full.stats.simulations / 2;
  auto limited = [&](int threads) {
    const tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
    const PhysicsRemovalOracle fresh(assembly, removal);  // no cache carried over
    return PlanDisassembly(assembly, fresh, AlwaysExecutable(), options);
  };
  const DisassemblyResult one = limited(1), two = limited(2);
  for (const DisassemblyResult* r : {&one, &two}) {
    EXPECT_EQ(r->status, PlanStatus::kWorkLimit);
    EXPECT_NE(r->message.find("work limit"), std::string::npos) << r->message;
    EXPECT_GE(r->stats.simulations, options.max_simulations);
    EXPECT_LT(r->stats.simulations, full.stats.simulations);
  }
  EXPECT_EQ(one.stats.simulations, two.stats.simulations);
  EXPECT_EQ(one.stats.oracle_calls, two.stats.oracle_calls);
  EXPECT_EQ(one.stats.states, two.stats.states);
  EXPECT_STREQ(ToString(PlanStatus::kWorkLimit), "work-limit");
}

}  // namespace
}  // namespace assemble::disassembly
