#include "assemble/geometry/sampling.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "assemble/common/rng.h"

namespace assemble::geometry {

SurfaceSamples SampleSurfaceUniform(const TriangleMesh& mesh, std::size_t count,
                                    std::uint64_t seed) {
  SurfaceSamples samples;
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0;
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    total += mesh.FaceArea(i);
    cumulative[i] = total;
  }
  if (!(total > 0) || count == 0) return samples;
  Rng rng(seed);
  samples.points.reserve(count);
  samples.normals.reserve(count);
  samples.faces.reserve(count);
  for (std::size_t n = 0; n < count; ++n) {
    const double pick = rng.Uniform() * total;
    auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    if (it == cumulative.end()) --it;
    const auto face = static_cast<std::size_t>(it - cumulative.begin());
    // Uniform point in a triangle: a = 1 - √u, b = √u (1 - v), c = √u v.
    const double su = std::sqrt(rng.Uniform());
    const double v = rng.Uniform();
    const Eigen::Vector3i& f = mesh.faces[face];
    samples.points.push_back((1 - su) * mesh.vertices[f[0]] + su * (1 - v) * mesh.vertices[f[1]] +
                             su * v * mesh.vertices[f[2]]);
    samples.normals.push_back(mesh.FaceNormal(face));
    samples.faces.push_back(static_cast<int>(face));
  }
  return samples;
}

SurfaceSamples SampleSurfaceEven(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed,
                                 int oversample) {
  const SurfaceSamples candidates =
      SampleSurfaceUniform(mesh, count * static_cast<std::size_t>(std::max(oversample, 1)), seed);
  SurfaceSamples samples;
  if (candidates.size() == 0) return samples;
  const std::size_t n = candidates.size();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : candidates.points) centroid += p;
  centroid /= static_cast<double>(n);
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  std::size_t next = 0;
  for (std::size_t i = 0; i < n; ++i) {
    nearest[i] = (candidates.points[i] - centroid).squaredNorm();
    if (nearest[i] < nearest[next]) next = i;
  }
  std::fill(nearest.begin(), nearest.end(), std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < std::min(count, n); ++k) {
    samples.points.push_back(candidates.points[next]);
    samples.normals.push_back(candidates.normals[next]);
    samples.faces.push_back(candidates.faces[next]);
    const Eigen::Vector3d chosen = candidates.points[next];
    std::size_t farthest = 0;
    double farthest_distance = -1;
    for (std::size_t i = 0; i < n; ++i) {
      nearest[i] = std::min(nearest[i], (candidates.points[i] - chosen).squaredNorm());
      if (nearest[i] > farthest_distance) {
        farthest_distance = nearest[i];
        farthest = i;
      }
    }
    next = farthest;
  }
  return samples;
}

}  // namespace assemble::geometry
