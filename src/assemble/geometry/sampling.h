#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// Points on a mesh surface with the outward unit normal of the face each lies on. Frame: the
/// mesh's.
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
  std::vector<int> faces;  ///< index of the face each point lies on
  std::size_t size() const { return points.size(); }
};

/// `count` points, uniform with respect to area (faces picked by area, then uniform barycentric
/// coordinates). Deterministic for a seed. Empty for a mesh without area.
SurfaceSamples SampleSurfaceUniform(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed);

/// `count` evenly spread points: farthest-point selection from `oversample` × count uniform
/// candidates, starting from the candidate nearest the centroid (so the result does not depend on
/// a lucky first pick). Deterministic for a seed. Cost O(count² · oversample).
SurfaceSamples SampleSurfaceEven(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed,
                                 int oversample = 4);

}  // namespace assemble::geometry
