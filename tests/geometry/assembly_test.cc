#include "assemble/geometry/assembly.h"

#include <thread>

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/geometry/penetration.h"
#include "assemble/geometry/primitives.h"

namespace assemble::geometry {
namespace {

Part MakePart(std::string id, TriangleMesh mesh, const Eigen::Vector3d& position) {
  Part part;
  part.id = std::move(id);
  part.mesh = std::move(mesh);
  part.mesh_report.topology = AnalyzeTopology(part.mesh);
  part.X_WP = Eigen::Translation3d(position) * Eigen::Isometry3d::Identity();
  return part;
}

Assembly TwoBoxes(double x_offset) {
  std::vector<Part> parts;
  parts.push_back(MakePart("a", MakeBox({1, 1, 1}), {0, 0, 0}));
  parts.push_back(MakePart("b", MakeBox({1, 1, 1}), {x_offset, 0.2, 0}));
  return Assembly("boxes", std::move(parts), Units::kMillimeter, {0, 0, 2});
}

TEST(AssemblyTest, BasicAccessors) {
  const Assembly assembly = TwoBoxes(1.0);
  EXPECT_EQ(assembly.num_parts(), 2u);
  EXPECT_EQ(assembly.FindPart("b"), 1u);
  EXPECT_FALSE(assembly.FindPart("c").has_value());
  EXPECT_EQ(assembly.up(), Eigen::Vector3d(0, 0, 1));  // normalised
  EXPECT_TRUE(assembly.Bounds().min().isApprox(Eigen::Vector3d(-0.5, -0.5, -0.5)));
  EXPECT_TRUE(assembly.Bounds().max().isApprox(Eigen::Vector3d(1.5, 0.7, 0.5)));
  EXPECT_STREQ(ToString(assembly.units()), "mm");
  EXPECT_EQ(ParseUnits("Millimetres"), Units::kMillimeter);
  EXPECT_FALSE(ParseUnits("furlong").has_value());
}

TEST(AssemblyTest, CachesAreBuiltOnceAndSharedAcrossThreads) {
  const Assembly assembly = TwoBoxes(1.0);
  std::vector<const SignedDistanceField*> fields(4);
  std::vector<double> volumes(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      fields[t] = &assembly.geometry(0).sdf();
      volumes[t] = assembly.geometry(0).mass_properties().volume;
      assembly.geometry(0).collision_mesh();
      assembly.geometry(0).samples();
    });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 1; t < 4; ++t) {
    EXPECT_EQ(fields[t], fields[0]);
    EXPECT_EQ(volumes[t], volumes[0]);
  }
  EXPECT_NEAR(volumes[0], 1.0, 1e-12);
  EXPECT_EQ(assembly.geometry(0).samples().size(), 1024u);
}

// Penetration depths along a path ask for the same uniform samples at every pose: they are drawn
// once per (count, seed), are the sampler's own points, and stay put while other sets are added.
TEST(AssemblyTest, UniformSamplesAreDrawnOncePerCountAndSeed) {
  const Assembly assembly = TwoBoxes(1.0);
  const PartGeometry& g = assembly.geometry(0);
  std::vector<const std::vector<Eigen::Vector3d>*> seen(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] { seen[t] = &g.uniform_samples(512, 11); });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 1; t < 4; ++t) EXPECT_EQ(seen[t], seen[0]);
  const SurfaceSamples direct = SampleSurfaceUniform(g.part().mesh, 512, 11);
  ASSERT_EQ(seen[0]->size(), 512u);
  for (std::size_t i = 0; i < direct.points.size(); ++i) {
    EXPECT_EQ((*seen[0])[i], direct.points[i]) << i;
  }
  const std::vector<Eigen::Vector3d>& other_seed = g.uniform_samples(512, 12);
  const std::vector<Eigen::Vector3d>& other_count = g.uniform_samples(64, 11);
  EXPECT_NE(other_seed, *seen[0]);
  EXPECT_EQ(other_count.size(), 64u);
  EXPECT_EQ(&g.uniform_samples(512, 11), seen[0]);  // still the first set's storage
}

TEST(PenetrationTest, TouchingBoxesDoNotOverlap) {
  const Assembly assembly = TwoBoxes(1.0);
  const double depth = PenetrationDepth(assembly.geometry(0), assembly.part(0).X_WP,
                                        assembly.geometry(1), assembly.part(1).X_WP);
  EXPECT_LT(depth, 1e-3);
  EXPECT_FALSE(OverlapsMoreThan(assembly.geometry(0), assembly.part(0).X_WP, assembly.geometry(1),
                                assembly.part(1).X_WP, 1e-3));
}

TEST(PenetrationTest, OverlappingBoxesMeasureTheOverlap) {
  const Assembly assembly = TwoBoxes(0.99);  // 0.01 overlap along x
  const double depth = PenetrationDepth(assembly.geometry(0), assembly.part(0).X_WP,
                                        assembly.geometry(1), assembly.part(1).X_WP);
  EXPECT_NEAR(depth, 0.01, 0.1 * assembly.geometry(0).sdf().voxel_size() + 1e-4);
  EXPECT_TRUE(OverlapsMoreThan(assembly.geometry(0), assembly.part(0).X_WP, assembly.geometry(1),
                               assembly.part(1).X_WP, 0.005));
  EXPECT_FALSE(OverlapsMoreThan(assembly.geometry(0), assembly.part(0).X_WP, assembly.geometry(1),
                                assembly.part(1).X_WP, 0.02));
}

TEST(PenetrationTest, OverlapDeeperThanTheSdfBandIsStillMeasured) {
  const Assembly assembly = TwoBoxes(0.6);  // overlap 0.4 along x, far beyond the band
  ASSERT_LT(assembly.geometry(0).sdf().interior_band(), 0.1);
  const double depth = PenetrationDepth(assembly.geometry(0), assembly.part(0).X_WP,
                                        assembly.geometry(1), assembly.part(1).X_WP);
  // The deepest surface point of b in a: on b's face x = 0.1, at distance 0.4 from a's x = 0.5 face
  // only where it is also 0.4 from a's other faces, i.e. never: the best is min(0.4, 0.5 - |y|,
  // 0.5 - |z|) with |y - 0.2| <= 0.5, reached at y = 0, z = 0: 0.4.
  EXPECT_NEAR(depth, 0.4, 0.03);
}

TEST(AssemblyTest, ZeroUpIsRefused) {
  std::vector<Part> parts;
  EXPECT_THROW(Assembly("x", std::move(parts), Units::kUnknown, Eigen::Vector3d::Zero()),
               PreconditionError);
}

}  // namespace
}  // namespace assemble::geometry
