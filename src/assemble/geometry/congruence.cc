#include "assemble/geometry/congruence.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <vector>

#include <Eigen/Eigenvalues>
#include <openvdb/math/Proximity.h>

#include "assemble/geometry/point_grid.h"

namespace assemble::geometry {
namespace {

using Face = std::array<int, 3>;

Face Sorted(int a, int b, int c) {
  Face f = {a, b, c};
  std::sort(f.begin(), f.end());
  return f;
}

double Distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                const Eigen::Vector3d& c) {
  openvdb::Vec3d uvw;
  const openvdb::Vec3d q = openvdb::math::closestPointOnTriangleToPoint(
      openvdb::Vec3d(a.data()), openvdb::Vec3d(b.data()), openvdb::Vec3d(c.data()),
      openvdb::Vec3d(p.data()), uvw);
  return (Eigen::Vector3d(q.x(), q.y(), q.z()) - p).norm();
}

// Whether X carries `from` onto `to` (see CongruentPose). First the vertices, matched one to one
// within the tolerance through a hash grid. Then every face of `to`: the image of a face of
// `from` (the same three matched vertices), or else its centroid and edge midpoints lie within
// the tolerance of the surface of `from`: first tried on the faces of `from` around its three
// vertices (a quad cut along its other diagonal), then on the whole surface (a long face of a
// planar region triangulated differently), with FCL.
bool Carries(const CollisionMesh& from_surface, const TriangleMesh& to, const Eigen::Isometry3d& X,
             double tolerance) {
  const TriangleMesh& from = from_surface.mesh();
  std::vector<Eigen::Vector3d> moved;
  moved.reserve(from.vertices.size());
  for (const Eigen::Vector3d& v : from.vertices) moved.push_back(X * v);
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : moved) box.extend(v);
  PointGrid grid(tolerance, box.min(), &moved);
  for (std::size_t i = 0; i < moved.size(); ++i) grid.Insert(static_cast<int>(i), moved[i]);
  std::vector<int> match(to.vertices.size(), -1);
  std::vector<char> used(moved.size(), 0);
  for (std::size_t i = 0; i < to.vertices.size(); ++i) {
    const int j = grid.Find(to.vertices[i], [&](int k) { return used[k] == 0; });
    if (j < 0) return false;
    used[j] = 1;
    match[i] = j;
  }
  std::vector<Face> faces;
  faces.reserve(from.faces.size());
  for (const Eigen::Vector3i& f : from.faces) faces.push_back(Sorted(f[0], f[1], f[2]));
  std::sort(faces.begin(), faces.end());
  std::vector<std::vector<int>> faces_at;  // vertex of `from` -> its faces, built on first need
  const Eigen::Isometry3d X_inverse = X.inverse();
  auto near_faces_at = [&](const Eigen::Vector3d& p, std::initializer_list<int> corners) {
    for (const int v : corners) {
      for (const int k : faces_at[v]) {
        const Eigen::Vector3i& g = from.faces[k];
        if (Distance(p, moved[g[0]], moved[g[1]], moved[g[2]]) <= tolerance) return true;
      }
    }
    return false;
  };
  for (const Eigen::Vector3i& f : to.faces) {
    const int a = match[f[0]], b = match[f[1]], c = match[f[2]];
    if (std::binary_search(faces.begin(), faces.end(), Sorted(a, b, c))) continue;
    if (faces_at.empty()) {
      faces_at.resize(from.vertices.size());
      for (std::size_t k = 0; k < from.faces.size(); ++k) {
        for (int corner = 0; corner < 3; ++corner) {
          faces_at[from.faces[k][corner]].push_back(static_cast<int>(k));
        }
      }
    }
    const Eigen::Vector3d& p0 = to.vertices[f[0]];
    const Eigen::Vector3d& p1 = to.vertices[f[1]];
    const Eigen::Vector3d& p2 = to.vertices[f[2]];
    for (const Eigen::Vector3d& p :
         {Eigen::Vector3d((p0 + p1 + p2) / 3), Eigen::Vector3d(0.5 * (p0 + p1)),
          Eigen::Vector3d(0.5 * (p1 + p2)), Eigen::Vector3d(0.5 * (p2 + p0))}) {
      if (near_faces_at(p, {a, b, c})) continue;
      if (PointToSurfaceDistance(from_surface, X_inverse * p) > tolerance) return false;
    }
  }
  return true;
}

struct Spread {
  Eigen::Vector3d centroid;
  Eigen::Vector3d variances;  // ascending
  Eigen::Matrix3d axes;       // columns
};

Spread SpreadOf(const Eigen::Map<const Eigen::Matrix3Xd>& points) {
  Spread s;
  s.centroid = points.rowwise().mean();
  const Eigen::Matrix3Xd centred = points.colwise() - s.centroid;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(centred * centred.transpose() /
                                                             static_cast<double>(points.cols()));
  s.variances = eigen.eigenvalues();
  s.axes = eigen.eigenvectors();
  return s;
}

// Least-squares rigid fit of src onto dst, column for column (Umeyama, a proper rotation), then
// refitted up to four times on the pairs within max(tolerance, the median residual): the fit of
// the pairs in file order when at least half of them are. nullopt when it does not settle with
// every kept pair within the tolerance.
std::optional<Eigen::Isometry3d> TrimmedFit(const Eigen::Matrix3Xd& src,
                                            const Eigen::Matrix3Xd& dst, double tolerance) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.matrix() = Eigen::umeyama(src, dst, /*with_scaling=*/false);
  const Eigen::Index n = src.cols();
  std::vector<double> residual(static_cast<std::size_t>(n));
  for (int round = 0; round < 5 && X.matrix().allFinite(); ++round) {
    for (Eigen::Index i = 0; i < n; ++i) residual[i] = (X * src.col(i) - dst.col(i)).norm();
    std::vector<double> sorted = residual;
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    if (sorted[n / 2] <= tolerance) return X;
    const double keep_below = sorted[n / 2];
    std::vector<Eigen::Index> kept;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (residual[i] <= keep_below) kept.push_back(i);
    }
    if (kept.size() < 4) break;
    X.matrix() = Eigen::umeyama(src(Eigen::all, kept), dst(Eigen::all, kept), false);
  }
  return std::nullopt;
}

}  // namespace

std::optional<Eigen::Isometry3d> CongruentPose(const CollisionMesh& from_surface,
                                               const TriangleMesh& to, double tolerance) {
  const TriangleMesh& from = from_surface.mesh();
  if (from.empty() || !(tolerance > 0) || from.vertices.size() != to.vertices.size() ||
      from.faces.size() != to.faces.size()) {
    return std::nullopt;
  }
  // Same area first: one pass that turns away most meshes of equal counts. Coincident surfaces
  // differ in area by rounding only; a tolerance band around the boundary bounds the rest.
  const double area = from.SurfaceArea();
  if (std::abs(to.SurfaceArea() - area) > 1e-6 * area + tolerance * std::sqrt(area)) {
    return std::nullopt;
  }
  const auto n = static_cast<Eigen::Index>(from.vertices.size());
  // Eigen::Vector3d is three packed doubles, so a vertex array is a 3 x n column-major matrix.
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double));
  const Eigen::Map<const Eigen::Matrix3Xd> src(from.vertices.front().data(), 3, n);
  const Eigen::Map<const Eigen::Matrix3Xd> dst(to.vertices.front().data(), 3, n);

  // 1. The vertices in file order, which an exporter that moves a copy mostly keeps: a fit
  //    refined on its better half until the pairs it keeps agree (the vertices out of order are
  //    outliers), then the image of a reflection (a mirrored copy: x negated first).
  for (const double mirror : {1.0, -1.0}) {
    const Eigen::Matrix3Xd source = Eigen::Vector3d(mirror, 1, 1).asDiagonal() * src;
    if (const auto X = TrimmedFit(source, dst, tolerance)) {
      Eigen::Isometry3d X_full = *X;
      X_full.linear() = X->linear() * Eigen::Vector3d(mirror, 1, 1).asDiagonal();
      if (Carries(from_surface, to, X_full, tolerance)) return X_full;
    }
  }

  // 2. The principal axes of the two vertex sets, each axis up to its sign (eight choices, the
  //    four with a negative determinant for a mirrored copy). They are defined only where the
  //    variances are distinct.
  const Spread a = SpreadOf(src), b = SpreadOf(dst);
  const double largest = std::max(a.variances.z(), b.variances.z());
  if (!(largest > 0) || (a.variances - b.variances).cwiseAbs().maxCoeff() > 1e-3 * largest ||
      a.variances.y() - a.variances.x() < 1e-3 * largest ||
      a.variances.z() - a.variances.y() < 1e-3 * largest) {
    return std::nullopt;
  }
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d signs((k & 1) ? -1 : 1, (k & 2) ? -1 : 1, (k & 4) ? -1 : 1);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = b.axes * signs.asDiagonal() * a.axes.transpose();
    X.translation() = b.centroid - X.linear() * a.centroid;
    if (Carries(from_surface, to, X, tolerance)) return X;
  }
  return std::nullopt;
}

}  // namespace assemble::geometry
