#include "assemble/dataset/blueprint.h"

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/disassembly/removal.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"
#include "tests/test_util.h"

namespace assemble::dataset {
namespace {

using geometry::TriangleMesh;

TriangleMesh Moved(TriangleMesh mesh, const Eigen::Vector3d& offset) {
  return mesh.Transformed(Eigen::Isometry3d(Eigen::Translation3d(offset)));
}

TriangleMesh Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  return Moved(geometry::MakeBox(max - min), 0.5 * (min + max));
}

// A cup (plate with a blind hole, z -5..20), a peg in the hole sticking out above, and a free
// block beside them, all on the table (z = -5). Part 0 cup, 1 peg, 2 block.
geometry::Assembly CupPegBlock(bool with_block) {
  TriangleMesh cup = Moved(geometry::MakePlateWithHole({40, 40, 20}, 5.0, 32), {0, 0, 10});
  cup.Append(Box({-20, -20, -5}, {20, 20, 0}));
  std::vector<std::pair<std::string, TriangleMesh>> meshes = {
      {"cup", cup}, {"peg", Moved(geometry::MakeCylinder(4.8, 25, 32), {0, 0, 12.5})}};
  if (with_block) meshes.push_back({"block", Box({50, -5, -5}, {60, 5, 5})});
  return testing::MakeWorldAssembly(std::move(meshes));
}

disassembly::DisassemblyResult Enumerate(const geometry::Assembly& assembly) {
  const disassembly::PhysicsRemovalOracle oracle(assembly, {});
  disassembly::PlannerOptions options;
  options.enumerate_all = true;
  return disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{}, options);
}

PartBits Bits(std::initializer_list<int> parts) {
  PartBits bits = 0;
  for (int p : parts) bits |= PartBits{1} << p;
  return bits;
}

TEST(BlueprintTest, LabelsFollowTheStateGraph) {
  const geometry::Assembly assembly = CupPegBlock(true);
  const disassembly::DisassemblyResult result = Enumerate(assembly);
  ASSERT_EQ(result.status, disassembly::PlanStatus::kSolved) << result.message;
  BlueprintRecord record = MakeBlueprintGeometry(assembly);
  SetLabels(result, &record);
  EXPECT_EQ(record.num_sequences, 3);  // cup peg block, cup block peg, block cup peg
  // The cup must come first (the peg sits in its blind hole); the block goes any time.
  const std::vector<PartBits> states = {0, Bits({0}), Bits({0, 1}), Bits({2}), Bits({0, 2})};
  const std::vector<PartBits> next = {Bits({0, 2}), Bits({1, 2}), Bits({2}), Bits({0}),
                                      Bits({1})};
  EXPECT_EQ(record.feasible_states, states);
  EXPECT_EQ(record.next_parts, next);

  const std::vector<Sample> samples = MakeSamples(record, 4);
  ASSERT_EQ(samples.size(), 5u);
  EXPECT_EQ(samples[0].blueprint, 4u);
  EXPECT_EQ(samples[0].remaining, (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(samples[0].labels, (std::vector<float>{1, 0, 1}));
  EXPECT_EQ(samples[3].remaining, (std::vector<std::uint32_t>{0, 1}));  // block assembled
  EXPECT_EQ(samples[3].labels, (std::vector<float>{1, 0}));
  EXPECT_FALSE(samples[0].pose_only);
}

TEST(BlueprintTest, TwoPartBlueprintsArePoseOnly) {
  const geometry::Assembly assembly = CupPegBlock(false);
  BlueprintRecord record = MakeBlueprintGeometry(assembly);
  SetLabels(Enumerate(assembly), &record);
  EXPECT_EQ(record.num_sequences, 1);
  const std::vector<Sample> samples = MakeSamples(record, 0);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_TRUE(samples[0].pose_only);
  EXPECT_EQ(samples[0].labels, (std::vector<float>{1, 0}));
}

TEST(BlueprintTest, LabelsNeedASolvedEnumeration) {
  const geometry::Assembly assembly = CupPegBlock(false);
  const disassembly::PhysicsRemovalOracle oracle(assembly, {});
  disassembly::DisassemblyResult first =
      disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{},
                                   disassembly::PlannerOptions{});
  BlueprintRecord record = MakeBlueprintGeometry(assembly);
  EXPECT_THROW(SetLabels(first, &record), PreconditionError);
}

TEST(BlueprintTest, CloudsAreCanonicalAndPosesPutThemBack) {
  const geometry::Assembly assembly = CupPegBlock(true);
  CloudOptions options;
  options.target_points = 300;
  options.part_points = 64;
  const BlueprintRecord record = MakeBlueprintGeometry(assembly, options);
  EXPECT_EQ(record.id, "test");
  EXPECT_EQ(record.units, "mm");
  EXPECT_EQ(record.num_parts, 3u);
  EXPECT_EQ(record.target.rows(), 300);
  ASSERT_EQ(record.part_clouds.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const PointCloud& cloud = record.part_clouds[i];
    EXPECT_EQ(cloud.rows(), 64);
    const Eigen::Isometry3d X_WC = FromPoseVector(record.poses[i]);
    Eigen::AlignedBox3d bounds = assembly.part(i).mesh.Bounds();
    bounds.min().array() -= 1e-3;
    bounds.max().array() += 1e-3;
    for (Eigen::Index k = 0; k < cloud.rows(); ++k) {
      const Eigen::Vector3d p = X_WC * cloud.row(k).head<3>().transpose().cast<double>();
      EXPECT_TRUE(bounds.contains(p)) << "part " << i << " point " << k;
      EXPECT_NEAR(cloud.row(k).tail<3>().norm(), 1.0f, 1e-4f);
    }
  }
  // The block is a box: its canonical axes are its edges, longest (smallest moment) first.
  const Eigen::Vector3f block_extent =
      record.part_clouds[2].leftCols<3>().cwiseAbs().colwise().maxCoeff();
  EXPECT_NEAR(block_extent.x(), 5.0f, 1e-3f);
  EXPECT_NEAR(block_extent.z(), 5.0f, 1e-3f);
  // Deterministic.
  const BlueprintRecord again = MakeBlueprintGeometry(assembly, options);
  EXPECT_EQ(again.target, record.target);
  EXPECT_EQ(again.part_clouds[1], record.part_clouds[1]);
}

TEST(BlueprintTest, PoseVectorsRoundTrip) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.1, -3, 7);
  const Eigen::Isometry3d back = FromPoseVector(ToPoseVector(X));
  EXPECT_TRUE(back.isApprox(X, 1e-6));
  EXPECT_TRUE(FromPoseVector(ToPoseVector(Eigen::Isometry3d::Identity()))
                  .isApprox(Eigen::Isometry3d::Identity()));
}

}  // namespace
}  // namespace assemble::dataset
