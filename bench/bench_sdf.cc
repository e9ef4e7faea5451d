// bench_sdf: the signed distance field of every part of the real assemblies, built from every
// triangle of the mesh and from the mesh simplified as the default SdfOptions say, one thread per
// build (as the planner's set-up runs them, one part per core). Printed as a Markdown table.
//
//   bench_sdf [FOLDER...]   assembly folders (default: every one under ASSEMBLE_ASSEMBLIES_DIR)
//
// Columns: the mesh's triangles and the triangles voxelised after simplification; each build's
// time; the largest difference between the two fields at points within half a voxel of the
// surface (where the planner's sweeps and contacts read them), in voxels; and, for scale, the
// full field's own largest |φ| on the surface (trilinear interpolation rounds sharp edges).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "assemble/common/timer.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/sdf.h"
#include "assemble/io/assembly_loader.h"
#include "bench/bench_util.h"

namespace assemble::bench {
namespace {

namespace fs = std::filesystem;
using geometry::SdfOptions;
using geometry::SignedDistanceField;

struct Totals {
  double full_ms = 0, simplified_ms = 0, worst_change = 0;
  std::size_t parts = 0;
};

void MeasurePart(const std::string& label, const geometry::Part& part, Totals* totals) {
  SdfOptions full_options;
  full_options.simplify_error_voxels = 0;
  Stopwatch clock;
  const auto full = SignedDistanceField::Build(part.mesh, full_options, nullptr);
  const double full_ms = clock.ElapsedMs();
  clock.Restart();
  const auto simplified = SignedDistanceField::Build(part.mesh, SdfOptions{}, nullptr);
  const double simplified_ms = clock.ElapsedMs();

  const double voxel = full->voxel_size();
  const geometry::SurfaceSamples samples = geometry::SampleSurfaceUniform(part.mesh, 4000, 3);
  const SignedDistanceField::Query full_query(*full), simplified_query(*simplified);
  double change = 0, own = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    own = std::max(own, std::abs(full_query.Distance(samples.points[k])));
    for (const double offset : {-0.5, -0.25, 0.0, 0.25, 0.5}) {
      const Eigen::Vector3d p = samples.points[k] + offset * voxel * samples.normals[k];
      change = std::max(change, std::abs(simplified_query.Distance(p) - full_query.Distance(p)));
    }
  }
  const double density = geometry::TrianglesPerVoxel2(part.mesh, voxel);
  std::printf("| %s | %s | %zu | %.3f | %zu | %.0f | %.0f | %.1fx | %.3f | %.3f |\n",
              label.c_str(), part.id.c_str(), part.mesh.num_faces(), density,
              simplified->voxelised_triangles(), full_ms, simplified_ms,
              full_ms / std::max(simplified_ms, 1e-3), change / voxel, own / voxel);
  std::fflush(stdout);
  totals->full_ms += full_ms;
  totals->simplified_ms += simplified_ms;
  totals->worst_change = std::max(totals->worst_change, change / voxel);
  ++totals->parts;
}

int Main(int argc, char** argv) {
  CLI::App app{"bench_sdf: signed distance field build time and accuracy, full and simplified"};
  std::vector<fs::path> folders;
  app.add_option("folders", folders, "Assembly folders (default: all real assemblies)");
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  if (folders.empty()) folders = io::FindAssemblyFolders(ASSEMBLE_ASSEMBLIES_DIR);
  if (folders.empty()) {
    std::printf("bench_sdf: skipped: no assembly folders under %s\n", ASSEMBLE_ASSEMBLIES_DIR);
    return 0;
  }
  const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  std::printf("## bench_sdf\n\nmachine: %s, one thread per build\n\n", MachineLine().c_str());
  std::printf(
      "Each part's field at the default resolution (diagonal / %.0f), from every triangle and from "
      "the mesh simplified with at most %.2f voxel of quadric error. change = largest |Δφ| "
      "between the two within half a voxel of the surface; own error = the full field's largest "
      "|φ| on the surface. Both in voxels. Moved copies build their own field here.\n\n",
      SdfOptions{}.resolution, SdfOptions{}.simplify_error_voxels);
  std::printf(
      "| assembly | part | triangles | per voxel² | voxelised | full ms | simplified ms | speed-up "
      "| change | own error |\n|---|---|--:|--:|--:|--:|--:|--:|--:|--:|\n");
  Totals totals;
  int result = 0;
  for (const fs::path& folder : folders) {
    try {
      const io::LoadedAssembly loaded = io::LoadAssembly(folder);
      for (std::size_t i = 0; i < loaded.assembly.num_parts(); ++i) {
        MeasurePart(Label(folder), loaded.assembly.part(i), &totals);
      }
    } catch (const std::exception& e) {
      std::printf("| %s | failed: %s |\n", Label(folder).c_str(), e.what());
      result = 2;
    }
  }
  if (totals.parts == 0) return result;
  std::printf("| **all** | %zu parts | | | | %.0f | %.0f | %.1fx | %.3f (worst) | |\n",
              totals.parts, totals.full_ms, totals.simplified_ms,
              totals.full_ms / std::max(totals.simplified_ms, 1e-3), totals.worst_change);
  return result;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
