#include "assemble/contact/grasp_quality.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>
// Boost.Geometry's 2-D convex hull, for FerrariCannyUpperBound's projections.
#include <boost/geometry/algorithms/convex_hull.hpp>
#include <boost/geometry/geometries/multi_point.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/ring.hpp>
#include <boost/geometry/strategies/strategies.hpp>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "assemble/common/error.h"

namespace assemble::contact {

namespace {

Wrench MakeWrench(const Eigen::Vector3d& force, const Eigen::Vector3d& torque,
                  double inverse_length) {
  Wrench w;
  w << force, torque * inverse_length;
  return w;
}

}  // namespace

void OrthonormalTangents(const Eigen::Vector3d& u, Eigen::Vector3d* t1, Eigen::Vector3d* t2) {
  const Eigen::Vector3d seed =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *t1 = seed.cross(u).normalized();
  *t2 = u.cross(*t1);
}

std::vector<Wrench> SoftFingerWrenches(const GraspContact& contact, const FrictionModel& friction,
                                       const Eigen::Vector3d& center,
                                       double characteristic_length) {
  ASSEMBLE_THROW_UNLESS(characteristic_length > 0, "characteristic length must be > 0, got {}",
                        characteristic_length);
  ASSEMBLE_THROW_UNLESS(friction.cone_edges >= 3, "a friction pyramid needs >= 3 edges, got {}",
                        friction.cone_edges);
  ASSEMBLE_THROW_UNLESS(friction.mu >= 0 && friction.torsional_coefficient >= 0,
                        "friction coefficients must be >= 0, got mu {} and torsion {}", friction.mu,
                        friction.torsional_coefficient);
  const Eigen::Vector3d u = contact.inward_normal.normalized();
  const Eigen::Vector3d r = contact.point - center;
  const double inverse_length = 1.0 / characteristic_length;
  Eigen::Vector3d t1, t2;
  OrthonormalTangents(u, &t1, &t2);
  std::vector<Wrench> wrenches;
  wrenches.reserve(static_cast<std::size_t>(friction.cone_edges) + 2);
  for (int j = 0; j < friction.cone_edges; ++j) {
    const double theta = 2 * std::numbers::pi * j / friction.cone_edges;
    const Eigen::Vector3d f = u + friction.mu * (std::cos(theta) * t1 + std::sin(theta) * t2);
    wrenches.push_back(MakeWrench(f, r.cross(f), inverse_length));
  }
  for (const double sign : {1.0, -1.0}) {
    wrenches.push_back(
        MakeWrench(u, r.cross(u) + sign * friction.torsional_coefficient * u, inverse_length));
  }
  return wrenches;
}

namespace {

// One Qhull run over the wrenches; nullopt when Qhull stops with an error (a flat input, or a
// precision problem it could not handle with these options).
std::optional<double> QhullEpsilon(std::vector<coordT>& coords, int count,
                                   const char* qhull_options) {
  constexpr int kDim = 6;
  qhT qh_storage;
  qhT* qh = &qh_storage;
  QHULL_LIB_CHECK
  qh_zero(qh, stderr);
  std::FILE* null_stream = std::fopen("/dev/null", "w");  // Qhull's messages go nowhere
  std::string options = qhull_options;
  const int status =
      qh_new_qhull(qh, kDim, count, coords.data(), False, options.data(), nullptr, null_stream);
  std::optional<double> epsilon;
  if (status == 0) {
    // Each facet's hyperplane is normal·x + offset = 0 with the unit normal pointing out, so the
    // origin's signed distance to it is offset; the origin is strictly inside when every offset
    // is negative, and then ε is the nearest facet's distance. Every input point must lie inside
    // every facet (up to Qhull's own roundoff bound): a cheap check that the run without
    // pre-merging below produced a true hull.
    double nearest = std::numeric_limits<double>::infinity();
    const double tolerance = 10 * std::max(qh->DISTround, qh->ONEmerge);
    bool valid = true;
    facetT* facet;
    FORALLfacets {
      nearest = std::min(nearest, -facet->offset);
      for (int i = 0; i < count && valid; ++i) {
        const coordT* p = coords.data() + static_cast<std::ptrdiff_t>(i) * kDim;
        double distance = facet->offset;
        for (int k = 0; k < kDim; ++k) distance += facet->normal[k] * p[k];
        valid = distance <= tolerance;
      }
    }
    if (valid) epsilon = (nearest > 0 && std::isfinite(nearest)) ? nearest : 0.0;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (null_stream) std::fclose(null_stream);
  return epsilon;
}

}  // namespace

double FerrariCannyEpsilon(const std::vector<Wrench>& wrenches) {
  constexpr int kDim = 6;
  if (wrenches.size() <= kDim) return 0;  // fewer than 7 points span no 6-D volume
  for (std::size_t i = 0; i < wrenches.size(); ++i) {
    ASSEMBLE_THROW_UNLESS(wrenches[i].allFinite(), "Ferrari-Canny: wrench {} is not finite", i);
  }
  std::vector<coordT> coords;
  coords.reserve(wrenches.size() * kDim);
  for (const Wrench& w : wrenches) coords.insert(coords.end(), w.data(), w.data() + kDim);
  const int count = static_cast<int>(wrenches.size());
  // First without pre-merging ("Q0", 3-4x faster on these small, highly structured inputs: each
  // contact's wrenches lie in a 3-D affine subspace); if Qhull reports a precision error or the
  // check fails, again with its default exact merging (Qx in 6-D). A flat input (the wrenches
  // span less than 6-D) fails both: no force closure, ε = 0.
  if (std::optional<double> epsilon = QhullEpsilon(coords, count, "qhull Q0")) return *epsilon;
  return QhullEpsilon(coords, count, "qhull").value_or(0.0);
}

std::vector<Wrench> GraspWrenches(const std::vector<GraspContact>& contacts,
                                  const FrictionModel& friction, const Eigen::Vector3d& center,
                                  double characteristic_length) {
  std::vector<Wrench> wrenches;
  for (const GraspContact& c : contacts) {
    const std::vector<Wrench> w = SoftFingerWrenches(c, friction, center, characteristic_length);
    wrenches.insert(wrenches.end(), w.begin(), w.end());
  }
  return wrenches;
}

double GraspEpsilon(const std::vector<GraspContact>& contacts, const FrictionModel& friction,
                    const Eigen::Vector3d& center, double characteristic_length) {
  return FerrariCannyEpsilon(GraspWrenches(contacts, friction, center, characteristic_length));
}

double FerrariCannyUpperBound(const std::vector<Wrench>& wrenches) {
  constexpr double kFloor = 1e-12;
  if (wrenches.size() <= 6) return kFloor;  // FerrariCannyEpsilon's 0
  Eigen::Matrix<double, 6, 6> moment = Eigen::Matrix<double, 6, 6>::Zero();
  for (const Wrench& w : wrenches) {
    ASSEMBLE_THROW_UNLESS(w.allFinite(), "Ferrari-Canny bound: a wrench is not finite");
    moment += w * w.transpose();
  }
  // Eigenvalues ascending: columns 0-2 are the directions in which the hull is thinnest.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(moment);
  using Point = boost::geometry::model::d2::point_xy<double>;
  double bound = std::numeric_limits<double>::infinity();
  for (const auto& [a, b] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}}) {
    const Wrench e1 = eigen.eigenvectors().col(a), e2 = eigen.eigenvectors().col(b);
    boost::geometry::model::multi_point<Point> points;
    for (const Wrench& w : wrenches) points.emplace_back(e1.dot(w), e2.dot(w));
    boost::geometry::model::ring<Point> hull;
    boost::geometry::convex_hull(points, hull);
    // Closed ring: the last point repeats the first. Each edge's line keeps the hull on the side
    // of the vertices' centroid; the origin's distance to it on that side (negative: outside).
    const std::size_t m = hull.size() >= 1 ? hull.size() - 1 : 0;
    if (m < 3) return kFloor;  // a flat projection: the hull has no 6-D interior
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < m; ++i) centroid += Eigen::Vector2d(hull[i].x(), hull[i].y());
    centroid /= static_cast<double>(m);
    double radius = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d p(hull[i].x(), hull[i].y()), q(hull[i + 1].x(), hull[i + 1].y());
      const Eigen::Vector2d edge = q - p;
      if (!(edge.norm() > 0)) continue;
      Eigen::Vector2d normal(edge.y(), -edge.x());
      normal.normalize();
      if (normal.dot(centroid - p) > 0) normal = -normal;  // outward
      radius = std::min(radius, normal.dot(p));              // origin's distance inside
    }
    if (!(radius > 0)) return kFloor;  // the origin is outside (or on) this projection
    bound = std::min(bound, radius);
  }
  return bound * (1 + 1e-9) + kFloor;
}

}  // namespace assemble::contact
