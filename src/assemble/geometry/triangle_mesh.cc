#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : vertices) box.extend(v);
  return box;
}

double TriangleMesh::Diagonal() const {
  const Eigen::AlignedBox3d box = Bounds();
  return box.isEmpty() ? 0.0 : box.diagonal().norm();
}

double TriangleMesh::FaceArea(std::size_t face) const {
  const Eigen::Vector3i& f = faces[face];
  return 0.5 * (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]).norm();
}

Eigen::Vector3d TriangleMesh::FaceNormal(std::size_t face) const {
  const Eigen::Vector3i& f = faces[face];
  const Eigen::Vector3d n = (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
  const double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

double TriangleMesh::SurfaceArea() const {
  double area = 0;
  for (std::size_t i = 0; i < faces.size(); ++i) area += FaceArea(i);
  return area;
}

TriangleMesh TriangleMesh::Transformed(const Eigen::Isometry3d& X) const {
  TriangleMesh result;
  result.faces = faces;
  result.vertices.reserve(vertices.size());
  for (const Eigen::Vector3d& v : vertices) result.vertices.push_back(X * v);
  return result;
}

void TriangleMesh::Append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const Eigen::Vector3i& f : other.faces) faces.push_back(f.array() + offset);
}

Eigen::AlignedBox3d TransformedBox(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& X) {
  if (box.isEmpty()) return box;
  const Eigen::Vector3d centre = X * box.center();
  const Eigen::Vector3d half = X.linear().cwiseAbs() * (0.5 * box.sizes());
  return Eigen::AlignedBox3d(centre - half, centre + half);
}

}  // namespace assemble::geometry
