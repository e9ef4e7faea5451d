#include "assemble/geometry/congruence.h"

#include <numeric>
#include <utility>

#include <gtest/gtest.h>

#include "assemble/common/rng.h"
#include "assemble/geometry/assembly.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"
#include "assemble/geometry/sdf.h"

namespace assemble::geometry {
namespace {

// A plate with a hole and a small block floating over one corner: no isometry but the identity
// maps it onto itself, so a copy's pose is unique.
TriangleMesh Asymmetric() {
  TriangleMesh mesh = MakePlateWithHole({2.0, 1.0, 0.3}, 0.2, 16);
  mesh.Append(
      MakeBox({0.2, 0.2, 0.2}).Transformed(Eigen::Isometry3d(Eigen::Translation3d(0.8, 0.3, 0.4))));
  return mesh;
}

Eigen::Isometry3d SomePose() {
  return Eigen::Translation3d(3.0, -1.0, 0.5) *
         Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized());
}

// The mesh with its vertices renumbered by `order` (new vertex i is old vertex order[i]) and
// each face starting at its next corner (the same orientation).
TriangleMesh Renumbered(const TriangleMesh& mesh, const std::vector<int>& order) {
  std::vector<int> new_index(order.size());
  TriangleMesh result;
  for (std::size_t i = 0; i < order.size(); ++i) {
    result.vertices.push_back(mesh.vertices[order[i]]);
    new_index[order[i]] = static_cast<int>(i);
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    result.faces.emplace_back(new_index[f[1]], new_index[f[2]], new_index[f[0]]);
  }
  return result;
}

// Cuts the first quad of two coplanar faces along its other diagonal.
TriangleMesh WithOneQuadCutTheOtherWay(TriangleMesh mesh) {
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    for (std::size_t j = i + 1; j < mesh.faces.size(); ++j) {
      if (mesh.FaceNormal(i).dot(mesh.FaceNormal(j)) < 1 - 1e-12) continue;
      for (int e = 0; e < 3; ++e) {
        const int u = mesh.faces[i][e], v = mesh.faces[i][(e + 1) % 3];
        const int w1 = mesh.faces[i][(e + 2) % 3];
        for (int k = 0; k < 3; ++k) {
          if (mesh.faces[j][k] != v || mesh.faces[j][(k + 1) % 3] != u) continue;
          const int w2 = mesh.faces[j][(k + 2) % 3];
          mesh.faces[i] = Eigen::Vector3i(u, w2, w1);
          mesh.faces[j] = Eigen::Vector3i(w2, v, w1);
          return mesh;
        }
      }
    }
  }
  ADD_FAILURE() << "no coplanar pair of faces";
  return mesh;
}

constexpr double kTolerance = 1e-6;

TEST(CongruenceTest, AMovedCopyIsFoundInAnyVertexOrderAndTriangulation) {
  const TriangleMesh from = Asymmetric();
  const CollisionMesh from_surface(from);
  const Eigen::Isometry3d X = SomePose();
  // In file order.
  const auto same_order = CongruentPose(from_surface, from.Transformed(X), kTolerance);
  ASSERT_TRUE(same_order.has_value());
  EXPECT_TRUE(same_order->matrix().isApprox(X.matrix(), 1e-9));
  // Every vertex renumbered at random: the principal axes give the pose.
  std::vector<int> order(from.vertices.size());
  std::iota(order.begin(), order.end(), 0);
  Rng rng(5);
  for (std::size_t i = order.size() - 1; i > 0; --i) {
    std::swap(order[i], order[rng.UniformIndex(i + 1)]);
  }
  const auto shuffled =
      CongruentPose(from_surface, Renumbered(from.Transformed(X), order), kTolerance);
  ASSERT_TRUE(shuffled.has_value());
  EXPECT_TRUE(shuffled->matrix().isApprox(X.matrix(), 1e-9));
  // A fifth of the vertices swapped in pairs (the rest in order), and one quad cut along its
  // other diagonal: the fit refined on its better half, and the cut checked on the surface.
  std::iota(order.begin(), order.end(), 0);
  for (std::size_t i = 0; i + 1 < order.size(); i += 10) std::swap(order[i], order[i + 1]);
  const TriangleMesh recut = WithOneQuadCutTheOtherWay(Renumbered(from.Transformed(X), order));
  ASSERT_NE(recut.faces, Renumbered(from.Transformed(X), order).faces);
  const auto partly = CongruentPose(from_surface, recut, kTolerance);
  ASSERT_TRUE(partly.has_value());
  EXPECT_TRUE(partly->matrix().isApprox(X.matrix(), 1e-9));
}

TEST(CongruenceTest, AMirrorImageIsACopyThroughAReflection) {
  const TriangleMesh from = Asymmetric();
  TriangleMesh mirrored = from;
  for (Eigen::Vector3d& v : mirrored.vertices)
    v = SomePose() * Eigen::Vector3d(-v.x(), v.y(), v.z());
  for (Eigen::Vector3i& f : mirrored.faces) std::swap(f[1], f[2]);  // outward again
  const auto X = CongruentPose(CollisionMesh(from), mirrored, kTolerance);
  ASSERT_TRUE(X.has_value());
  EXPECT_NEAR(X->linear().determinant(), -1.0, 1e-9);
  for (std::size_t i = 0; i < from.vertices.size(); ++i) {
    EXPECT_LT((*X * from.vertices[i] - mirrored.vertices[i]).norm(), kTolerance);
  }
}

TEST(CongruenceTest, ADifferentMeshIsNotACopy) {
  const TriangleMesh from = Asymmetric();
  const CollisionMesh from_surface(from);
  // One vertex of the hole pushed out by ten tolerances (in the plate's plane, so the area barely
  // changes): no pose carries every vertex.
  TriangleMesh dented = from.Transformed(SomePose());
  const std::size_t hole_vertex = 8;
  dented.vertices[hole_vertex] += 10 * kTolerance * SomePose().linear() * Eigen::Vector3d::UnitX();
  EXPECT_FALSE(CongruentPose(from_surface, dented, kTolerance).has_value());
  EXPECT_TRUE(CongruentPose(from_surface, dented, 100 * kTolerance).has_value());
  // A bigger hole: the same counts, another shape.
  EXPECT_FALSE(CongruentPose(from_surface, MakePlateWithHole({2.0, 1.0, 0.3}, 0.25, 16), kTolerance)
                   .has_value());
  EXPECT_FALSE(CongruentPose(from_surface, TriangleMesh{}, kTolerance).has_value());
}

TEST(CongruenceTest, AMovedFieldReadsTheOriginalThroughThePose) {
  const TriangleMesh mesh = Asymmetric();
  std::vector<std::string> warnings;
  const auto field = SignedDistanceField::Build(mesh, SdfOptions{}, &warnings);
  const Eigen::Isometry3d X = SomePose();
  const auto moved = SignedDistanceField::Moved(field, X);
  EXPECT_TRUE(moved->moved());
  EXPECT_FALSE(field->moved());
  EXPECT_EQ(moved->voxel_size(), field->voxel_size());
  const SignedDistanceField::Query original(*field), copy(*moved);
  Rng rng(9);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-1.1, 1.1), rng.Uniform(-0.6, 0.6), rng.Uniform(-0.3, 0.6));
    const SdfSample a = original.Evaluate(p);
    const SdfSample b = copy.Evaluate(X * p);
    EXPECT_NEAR(b.distance, a.distance, 1e-12);
    EXPECT_TRUE(b.gradient.isApprox(X.linear() * a.gradient, 1e-9) || a.gradient.norm() == 0);
    EXPECT_EQ(b.in_band, a.in_band);
  }
  // Moving a moved field composes the poses.
  const Eigen::Isometry3d Y =
      Eigen::Translation3d(0, 0, 2) * Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ());
  const auto twice = SignedDistanceField::Moved(moved, Y);
  EXPECT_NEAR(SignedDistanceField::Query(*twice).Distance(Y * X * Eigen::Vector3d(0.1, 0.2, 0.15)),
              original.Distance(Eigen::Vector3d(0.1, 0.2, 0.15)), 1e-12);
  // The voxel moments move with the field.
  const VolumeMoments m = VoxelVolumeMoments(*field), n = VoxelVolumeMoments(*moved);
  EXPECT_NEAR(n.volume, m.volume, 1e-12 * m.volume);
  EXPECT_TRUE((n.first / n.volume).isApprox(X * (m.first / m.volume), 1e-9));
}

Part WorldPart(std::string id, TriangleMesh mesh) {
  Part part;
  part.id = std::move(id);
  part.mesh = std::move(mesh);
  part.mesh_report.topology = AnalyzeTopology(part.mesh);
  return part;
}

TEST(CongruenceTest, AnAssemblysCopiesShareOneFieldThatReadsTheirDistances) {
  // A 1 x 2 x 3 box, a moved copy of it, and a 1 x 1.5 x 3.8 box: the same counts and area (22),
  // so a candidate that sdf() must refuse.
  const Eigen::Vector3d size(1, 2, 3);
  const Eigen::Isometry3d X = SomePose();
  std::vector<Part> parts;
  parts.push_back(WorldPart("box", MakeBox(size)));
  parts.push_back(WorldPart("copy", MakeBox(size).Transformed(X)));
  parts.push_back(WorldPart("other", MakeBox({1, 1.5, 3.8})));
  const Assembly assembly("copies", std::move(parts), Units::kMillimeter, {0, 0, 1});
  EXPECT_EQ(assembly.geometry(0).copy_of(), nullptr);
  EXPECT_EQ(assembly.geometry(1).copy_of(), &assembly.geometry(0));
  EXPECT_EQ(assembly.geometry(2).copy_of(), &assembly.geometry(0));
  const SignedDistanceField& shared = assembly.geometry(1).sdf();
  EXPECT_TRUE(shared.moved());
  EXPECT_FALSE(assembly.geometry(0).sdf().moved());
  EXPECT_FALSE(assembly.geometry(2).sdf().moved());
  // Near the copy's surface the shared field reads the copy's exact distance, as a field of its
  // own would (SdfTest's bound: half a voxel).
  const SignedDistanceField::Query query(shared);
  const SurfaceSamples samples = SampleSurfaceUniform(assembly.part(1).mesh, 300, 4);
  const double h = shared.voxel_size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (const double side : {-1.0, 0.0, 1.0}) {
      const Eigen::Vector3d p = samples.points[i] + side * h * samples.normals[i];
      const Eigen::Vector3d q = (X.inverse() * p).cwiseAbs() - size / 2;  // exact box distance
      const double exact = q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
      EXPECT_NEAR(query.Distance(p), exact, 0.5 * h) << p.transpose();
    }
  }
}

}  // namespace
}  // namespace assemble::geometry
