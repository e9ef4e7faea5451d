#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Geometry>

namespace assemble::geometry {

/// An indexed triangle mesh. Faces are counter-clockwise seen from outside (outward normals by the
/// right-hand rule). Coordinates are in the frame and units of the file it came from.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;

  std::size_t num_vertices() const { return vertices.size(); }
  std::size_t num_faces() const { return faces.size(); }
  bool empty() const { return faces.empty(); }

  /// Axis-aligned bounds of the vertices (empty box for an empty mesh).
  Eigen::AlignedBox3d Bounds() const;
  /// Length of the bounding-box diagonal, the mesh's characteristic size.
  double Diagonal() const;
  double SurfaceArea() const;
  double FaceArea(std::size_t face) const;
  /// Unit outward normal of a face (zero for a degenerate face).
  Eigen::Vector3d FaceNormal(std::size_t face) const;
  /// The mesh with every vertex mapped by `X` (`p' = X p`).
  TriangleMesh Transformed(const Eigen::Isometry3d& X) const;
  /// Appends `other`'s faces and vertices.
  void Append(const TriangleMesh& other);
};

/// The axis-aligned bounds of `box` moved by `X`: its centre moved and its half-extents through
/// |R| (the bounds of its eight moved corners, without moving them). Empty stays empty.
Eigen::AlignedBox3d TransformedBox(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& X);

}  // namespace assemble::geometry
