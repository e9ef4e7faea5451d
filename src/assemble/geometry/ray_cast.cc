#include "assemble/geometry/ray_cast.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unsupported/Eigen/BVH>
#include <vector>

namespace assemble::geometry {

struct MeshRayCaster::Impl {
  const TriangleMesh& mesh;
  Eigen::KdBVH<double, 3, int> tree;
  explicit Impl(const TriangleMesh& m) : mesh(m) {}
};

namespace {

constexpr double kInfinity = std::numeric_limits<double>::max();

// Best-first query state for Eigen::BVMinimize: the smallest hit distance found so far.
class RayMinimizer {
 public:
  using Scalar = double;
  RayMinimizer(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
               const Eigen::Vector3d& direction, double t_min, double t_max)
      : mesh_(mesh), origin_(origin), direction_(direction), t_min_(t_min), t_max_(t_max) {
    for (int k = 0; k < 3; ++k) inverse_[k] = 1.0 / direction[k];  // ±inf for axis-parallel rays
  }

  // Slab test: where the ray enters the box within [t_min, t_max] (a lower bound for any hit
  // inside), or "infinitely far" when it misses.
  double minimumOnVolume(const Eigen::AlignedBox3d& box) const {
    double enter = t_min_, leave = t_max_;
    for (int k = 0; k < 3; ++k) {
      double t0 = (box.min()[k] - origin_[k]) * inverse_[k];
      double t1 = (box.max()[k] - origin_[k]) * inverse_[k];
      if (std::isnan(t0) || std::isnan(t1)) {  // 0 · inf: the ray runs in the slab's plane
        if (origin_[k] < box.min()[k] || origin_[k] > box.max()[k]) return kInfinity;
        continue;
      }
      if (t0 > t1) std::swap(t0, t1);
      enter = std::max(enter, t0);
      leave = std::min(leave, t1);
      if (enter > leave) return kInfinity;
    }
    return enter;
  }

  // Möller–Trumbore ray–triangle intersection.
  double minimumOnObject(int face) {
    const Eigen::Vector3i& f = mesh_.faces[static_cast<std::size_t>(face)];
    const Eigen::Vector3d& a = mesh_.vertices[static_cast<std::size_t>(f[0])];
    const Eigen::Vector3d e1 = mesh_.vertices[static_cast<std::size_t>(f[1])] - a;
    const Eigen::Vector3d e2 = mesh_.vertices[static_cast<std::size_t>(f[2])] - a;
    const Eigen::Vector3d p = direction_.cross(e2);
    const double det = e1.dot(p);
    const double scale = e1.squaredNorm() * e2.squaredNorm();
    if (det * det <= 1e-24 * scale) return kInfinity;  // ray parallel to the face
    const double inv = 1.0 / det;
    const Eigen::Vector3d s = origin_ - a;
    const double u = s.dot(p) * inv;
    if (u < 0 || u > 1) return kInfinity;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = direction_.dot(q) * inv;
    if (v < 0 || u + v > 1) return kInfinity;
    const double t = e2.dot(q) * inv;
    if (!(t > t_min_) || t > t_max_) return kInfinity;
    if (t < best_) {
      best_ = t;
      face_ = face;
    }
    return t;
  }

  int face() const { return face_; }

 private:
  const TriangleMesh& mesh_;
  Eigen::Vector3d origin_, direction_, inverse_;
  double t_min_, t_max_;
  double best_ = kInfinity;
  int face_ = -1;
};

}  // namespace

MeshRayCaster::MeshRayCaster(const TriangleMesh& mesh)
    : impl_(std::make_unique<Impl>(mesh)) {
  std::vector<int> faces(mesh.faces.size());
  std::iota(faces.begin(), faces.end(), 0);
  std::vector<Eigen::AlignedBox3d> boxes;
  boxes.reserve(faces.size());
  for (const Eigen::Vector3i& f : mesh.faces) {
    Eigen::AlignedBox3d box(mesh.vertices[static_cast<std::size_t>(f[0])]);
    box.extend(mesh.vertices[static_cast<std::size_t>(f[1])]);
    box.extend(mesh.vertices[static_cast<std::size_t>(f[2])]);
    boxes.push_back(box);
  }
  impl_->tree.init(faces.begin(), faces.end(), boxes.begin(), boxes.end());
}

MeshRayCaster::~MeshRayCaster() = default;
MeshRayCaster::MeshRayCaster(MeshRayCaster&&) noexcept = default;
MeshRayCaster& MeshRayCaster::operator=(MeshRayCaster&&) noexcept = default;

std::optional<MeshRayCaster::Hit> MeshRayCaster::Cast(const Eigen::Vector3d& origin,
                                                      const Eigen::Vector3d& direction,
                                                      double t_min, double t_max) const {
  if (impl_->mesh.faces.empty()) return std::nullopt;
  RayMinimizer minimizer(impl_->mesh, origin, direction, t_min, t_max);
  const double t = Eigen::BVMinimize(impl_->tree, minimizer);
  if (minimizer.face() < 0 || !(t < kInfinity)) return std::nullopt;
  return Hit{t, minimizer.face(), origin + t * direction};
}

}  // namespace assemble::geometry
