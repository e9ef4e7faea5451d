// Micro-benchmarks of the geometry core on generated shapes. Lengths in mm: a 50 x 50 x 20 plate
// with a radius-10 hole and a radius-9.9 peg in it (0.1 mm radial clearance), 128 segments each.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <benchmark/benchmark.h>

#include "assemble/geometry/collision.h"
#include "assemble/geometry/mass_properties.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/sdf.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {
namespace {

constexpr int kSegments = 128;

TriangleMesh Plate() { return MakePlateWithHole(Eigen::Vector3d(50, 50, 20), 10, kSegments); }
TriangleMesh Peg() { return MakeCylinder(9.9, 30, kSegments); }

// The mesh as an unindexed soup (three fresh vertices per face), the way STL files arrive, so that
// CleanMesh has every vertex to weld.
TriangleMesh Soup(const TriangleMesh& mesh) {
  TriangleMesh soup;
  soup.vertices.reserve(3 * mesh.num_faces());
  for (const Eigen::Vector3i& f : mesh.faces) {
    const int first = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(mesh.vertices[f[k]]);
    soup.faces.emplace_back(first, first + 1, first + 2);
  }
  return soup;
}

// 4 triangles per segment: 5000 segments give 20k triangles.
TriangleMesh Cylinder20k() { return MakeCylinder(10, 40, 5000); }

void BM_CleanMeshSoup20k(benchmark::State& state) {
  const TriangleMesh soup = Soup(Cylinder20k());
  for (auto _ : state) {
    MeshReport report;
    TriangleMesh clean = CleanMesh(soup, CleanOptions{}, &report);
    benchmark::DoNotOptimize(clean);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(soup.num_faces()));
}
BENCHMARK(BM_CleanMeshSoup20k)->Unit(benchmark::kMillisecond);

void BM_ComputeMassProperties20k(benchmark::State& state) {
  const TriangleMesh mesh = Cylinder20k();
  const MeshTopology topology = AnalyzeTopology(mesh);
  for (auto _ : state) {
    MassProperties mass = ComputeMassProperties(mesh, topology);
    benchmark::DoNotOptimize(mass);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(mesh.num_faces()));
}
BENCHMARK(BM_ComputeMassProperties20k)->Unit(benchmark::kMicrosecond);

void BM_SampleSurfaceEven1024(benchmark::State& state) {
  const TriangleMesh plate = Plate();
  for (auto _ : state) {
    SurfaceSamples samples = SampleSurfaceEven(plate, 1024, /*seed=*/0);
    benchmark::DoNotOptimize(samples);
  }
}
BENCHMARK(BM_SampleSurfaceEven1024)->Unit(benchmark::kMillisecond);

void BM_CollidePegInHole(benchmark::State& state) {
  const CollisionMesh plate(Plate());
  const CollisionMesh peg(Peg());
  const Eigen::Isometry3d X_WA = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  bool collides = false;
  for (auto _ : state) {
    CollisionResult result = Collide(plate, X_WA, peg, X_WB);
    collides = result.collides;
    benchmark::DoNotOptimize(result);
  }
  if (collides) state.SkipWithError("the peg at 0.1 mm clearance should not touch the plate");
}
BENCHMARK(BM_CollidePegInHole)->Unit(benchmark::kMicrosecond);

void BM_DistancePegInHole(benchmark::State& state) {
  const CollisionMesh plate(Plate());
  const CollisionMesh peg(Peg());
  const Eigen::Isometry3d X_WA = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  double distance = 0;
  for (auto _ : state) {
    DistanceResult result = Distance(plate, X_WA, peg, X_WB);
    distance = result.distance;
    benchmark::DoNotOptimize(result);
  }
  state.counters["distance_mm"] = distance;
}
BENCHMARK(BM_DistancePegInHole)->Unit(benchmark::kMicrosecond);

void BM_SdfBuildPlate(benchmark::State& state) {
  const TriangleMesh plate = Plate();
  std::size_t active_voxels = 0;
  for (auto _ : state) {
    std::vector<std::string> warnings;
    std::shared_ptr<const SignedDistanceField> sdf =
        SignedDistanceField::Build(plate, SdfOptions{}, &warnings);
    active_voxels = sdf->active_voxels();
    benchmark::DoNotOptimize(sdf);
  }
  state.counters["active_voxels"] = static_cast<double>(active_voxels);
}
BENCHMARK(BM_SdfBuildPlate)->Unit(benchmark::kMillisecond);

void BM_SdfEvaluate2000(benchmark::State& state) {
  const TriangleMesh plate = Plate();
  std::vector<std::string> warnings;
  const std::shared_ptr<const SignedDistanceField> sdf =
      SignedDistanceField::Build(plate, SdfOptions{}, &warnings);
  // Points spread over the plate's bounds grown by 1 mm: inside, outside, in and beyond the band.
  std::mt19937_64 rng(0);
  const Eigen::AlignedBox3d box = plate.Bounds();
  std::uniform_real_distribution<double> x(box.min().x() - 1, box.max().x() + 1);
  std::uniform_real_distribution<double> y(box.min().y() - 1, box.max().y() + 1);
  std::uniform_real_distribution<double> z(box.min().z() - 1, box.max().z() + 1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 2000; ++i) points.emplace_back(x(rng), y(rng), z(rng));
  const SignedDistanceField::Query query(*sdf);
  for (auto _ : state) {
    double sum = 0;
    for (const Eigen::Vector3d& p : points) sum += query.Evaluate(p).distance;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_SdfEvaluate2000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace assemble::geometry
