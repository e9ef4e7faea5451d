// SimulatePush on a real assembly: the Factory M16 nut screwed down on its bolt (metres; the nut
// at z 0.016-0.029, pitch 2 mm). Skipped, with a message, when the assemblies are absent.
#include <cmath>
#include <ctime>
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>

#include "assemble/geometry/penetration.h"
#include "assemble/io/assembly_loader.h"
#include "assemble/physics/push_simulator.h"
#include "tests/physics/push_test_util.h"
#include "tests/test_util.h"

namespace assemble::physics {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr double kPitch = 2e-3;       // m per turn
constexpr double kTolerance = 5e-5;   // 0.05 mm
constexpr double kNutBottom = 0.016;  // m, at the assembled pose
constexpr double kBoltTop = 0.041;    // m


class NutOnBoltTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::filesystem::path folder =
        testing::AssembliesDir() / "factory" / "nut_bolt_m16_loose";
    if (!std::filesystem::exists(folder)) GTEST_SKIP() << "no " << folder;
    loaded_ = std::make_unique<io::LoadedAssembly>(io::LoadAssembly(folder));
    const geometry::Assembly& assembly = loaded_->assembly;
    nut_ = assembly.FindPart("factory_nut_m16_loose_subdiv_3x").value();
    bolt_ = assembly.FindPart("factory_bolt_m16_loose").value();
    for (std::size_t i = 0; i < assembly.num_parts(); ++i) {  // build caches before timing
      assembly.geometry(i).sdf();
      assembly.geometry(i).samples();
      assembly.geometry(i).collision_mesh();
    }
    statics_.push_back({&assembly.geometry(bolt_), assembly.part(bolt_).X_WP, 0.0});
  }

  const geometry::PartGeometry& nut() const { return loaded_->assembly.geometry(nut_); }
  const Isometry3d& nut_start() const { return loaded_->assembly.part(nut_).X_WP; }

  // Force along +z (the nut's mass m) and `sign` × a torque about z of m times the radius of
  // gyration about z (the scaling the disassembly planner uses; it knows no pitch).
  PushOptions Options(double sign) const {
    const geometry::MassProperties& mass = nut().mass_properties();
    const double gyration = std::sqrt(mass.inertia(2, 2) / mass.volume);
    PushOptions options;
    options.force_W = Vector3d(0, 0, mass.volume);
    options.torque_W = Vector3d(0, 0, sign * mass.volume * gyration);
    options.penetration_tolerance = kTolerance;
    options.step_length = 1e-4;
    options.clearance = 1e-4;
    options.path_resolution = 2e-4;
    options.max_steps = 40000;
    return options;
  }

  PushResult Push(const char* label, const PushOptions& options) const {
    return testing::TimedPush(label, nut(), nut_start(), statics_, options);
  }

  // Rise of the centre of mass and unwrapped turn about z along the path, per pose.
  struct Screw {
    std::vector<double> rise, turn;
  };
  Screw Unwrap(const PushResult& result) const {
    Screw screw;
    const Vector3d com_M = nut().mass_properties().center_of_mass;
    const double z0 = (result.path_W.front() * com_M).z();
    double turn = 0;
    for (std::size_t i = 0; i < result.path_W.size(); ++i) {
      if (i > 0) {
        const Eigen::AngleAxisd step(result.path_W[i].linear() *
                                     result.path_W[i - 1].linear().transpose());
        turn += step.angle() * step.axis().z();
      }
      screw.rise.push_back((result.path_W[i] * com_M).z() - z0);
      screw.turn.push_back(turn);
    }
    return screw;
  }

  // Turn per rise between the first poses past `from` and `to` (rad per m).
  static double TurnPerRise(const Screw& screw, double from, double to) {
    std::size_t a = 0, b = 0;
    while (a < screw.rise.size() && screw.rise[a] < from) ++a;
    b = a;
    while (b < screw.rise.size() && screw.rise[b] < to) ++b;
    if (b >= screw.rise.size() || b == a) return 0;
    return (screw.turn[b] - screw.turn[a]) / (screw.rise[b] - screw.rise[a]);
  }

  std::unique_ptr<io::LoadedAssembly> loaded_;
  std::size_t nut_ = 0, bolt_ = 0;
  std::vector<StaticBody> statics_;
};

TEST_F(NutOnBoltTest, ComesOffByUnscrewingOnly) {
  // Counter-clockwise seen from above (+z torque) unscrews this right-hand thread.
  const PushResult off = Push("nut +z force, +z torque", Options(1.0));
  ASSERT_EQ(off.status, PushStatus::kRemoved) << off.message;
  // The meshes overlap at the assembled pose (the nut's lowest thread cuts into the bolt's plain
  // shank); that overlap is forgiven, nothing else.
  EXPECT_GT(off.initial_penetration, 4e-4);
  EXPECT_LE(off.max_penetration, kTolerance);
  const Screw screw = Unwrap(off);
  EXPECT_GT(screw.rise.back(), kBoltTop - kNutBottom);
  // Over the threaded part of the way: 2π per 2 mm, within 15 %.
  const double expected = 2 * M_PI / kPitch;
  const double measured = TurnPerRise(screw, 1e-3, kBoltTop - kNutBottom - 2e-3);
  std::cout << "[push]   turn per rise " << measured << " rad/m (pitch "
            << 2 * M_PI / measured * 1e3 << " mm), total turn " << screw.turn.back() / (2 * M_PI)
            << " turns\n";
  EXPECT_NEAR(measured, expected, 0.15 * expected);
  // Independent check (geometry::PenetrationDepth): once clear of the overlapping shank, the
  // recorded poses stay within the tolerance (plus the lookups' accuracy, a tenth of a voxel).
  const geometry::Assembly& assembly = loaded_->assembly;
  double worst = 0;
  for (std::size_t i = 0; i < off.path_W.size(); i += 25) {
    if (screw.rise[i] < 2e-3) continue;
    worst =
        std::max(worst, geometry::PenetrationDepth(nut(), off.path_W[i], assembly.geometry(bolt_),
                                                   assembly.part(bolt_).X_WP));
  }
  std::cout << "[push]   independent check: deepest penetration past 2 mm of rise " << worst
            << "\n";
  EXPECT_LE(worst, kTolerance + 0.1 * assembly.geometry(bolt_).sdf().voxel_size());

  // Clockwise tightens it against the bolt's head.
  const PushResult tighten = Push("nut +z force, -z torque", Options(-1.0));
  EXPECT_EQ(tighten.status, PushStatus::kStuck) << tighten.message;
  EXPECT_LT(Unwrap(tighten).rise.back(), 0.5e-3);
}

TEST_F(NutOnBoltTest, AScrewTorqueThatMatchesThePitchIsFaster) {
  // A torque that alone would turn the nut by 2π per pitch of free axial travel.
  PushOptions options = Options(0.0);
  const geometry::MassProperties& mass = nut().mass_properties();
  options.torque_W = Vector3d(0, 0, mass.inertia(2, 2) * 2 * M_PI / kPitch);
  const PushResult off = Push("nut +z force, pitch-matched +z torque", options);
  ASSERT_EQ(off.status, PushStatus::kRemoved) << off.message;
  EXPECT_LE(off.max_penetration, kTolerance);
  const double measured = TurnPerRise(Unwrap(off), 1e-3, kBoltTop - kNutBottom - 2e-3);
  EXPECT_NEAR(measured, 2 * M_PI / kPitch, 0.15 * 2 * M_PI / kPitch);
}

TEST_F(NutOnBoltTest, DoesNotSlideStraightUpTheThreads) {
  // A pull along +z alone. With friction (0.2, above the thread's lead angle tan ≈ 0.04) the
  // thread is self-locking: stuck.
  PushOptions locked = Options(0.0);
  locked.friction = 0.2;
  const PushResult held = Push("nut +z force only, friction 0.2", locked);
  EXPECT_EQ(held.status, PushStatus::kStuck) << held.message;
  EXPECT_LT(Unwrap(held).rise.back(), 0.5e-3);
  // Frictionless threads are not self-locking: the pull makes the nut turn, and it creeps off as a
  // screw, slowly. What it must never do is slide straight up.
  PushOptions frictionless = Options(0.0);
  frictionless.max_steps = 3000;
  const PushResult pulled = Push("nut +z force only, frictionless (3000 steps)", frictionless);
  EXPECT_NE(pulled.status, PushStatus::kRemoved) << pulled.message;
  const Screw screw = Unwrap(pulled);
  std::cout << "[push]   rise " << screw.rise.back() * 1e3 << " mm, turn " << screw.turn.back()
            << " rad after " << pulled.steps << " steps\n";
  if (screw.rise.back() > 1e-3) {
    const double measured = TurnPerRise(screw, 0.5e-3, screw.rise.back());
    EXPECT_NEAR(measured, 2 * M_PI / kPitch, 0.15 * 2 * M_PI / kPitch);
  }
}

TEST_F(NutOnBoltTest, ABodyWideAllowanceAsDeepAsTheOverlapLetsItSlideOff) {
  // Why the overlap is forgiven per sample: allowing the bolt's whole surface the 0.74 mm the
  // modelled meshes overlap by is more than the threads' engagement, and a pull along +z alone
  // then slides the nut straight off (no turn). Callers should leave allowed_penetration at 0 for
  // modelling overlap and rely on PushOptions::forgive_initial_overlap.
  std::vector<StaticBody> allowing = statics_;
  allowing[0].allowed_penetration = 7.4e-4;
  const PushResult slid = SimulatePush(nut(), nut_start(), allowing, Options(0.0));
  EXPECT_EQ(slid.status, PushStatus::kRemoved) << slid.message;
  const Screw screw = Unwrap(slid);
  std::cout << "[push]   with a 0.74 mm allowance, +z only: " << ToString(slid.status) << " after "
            << slid.steps << " steps, rise " << screw.rise.back() * 1e3 << " mm, turn "
            << screw.turn.back() << " rad\n";
  EXPECT_LT(std::abs(screw.turn.back()), 0.5);
}

}  // namespace
}  // namespace assemble::physics
