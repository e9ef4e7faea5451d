#include "assemble/geometry/collision.h"

#include <algorithm>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include "assemble/geometry/winding_number.h"

namespace assemble::geometry {

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

struct CollisionMesh::Impl {
  std::shared_ptr<Bvh> bvh;
  TriangleMesh mesh;
  Eigen::AlignedBox3d bounds;  // of the mesh, kept: recomputing it is O(vertices) per query
};

CollisionMesh::CollisionMesh(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->mesh = mesh;
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces) {
    triangles.emplace_back(static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]),
                           static_cast<std::size_t>(f[2]));
  }
  impl_->bvh = std::make_shared<Bvh>();
  impl_->bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(mesh.vertices.size()));
  impl_->bvh->addSubModel(mesh.vertices, triangles);
  impl_->bvh->endModel();
  impl_->bvh->computeLocalAABB();
  impl_->bounds = mesh.Bounds();
}

CollisionMesh::~CollisionMesh() = default;
CollisionMesh::CollisionMesh(CollisionMesh&&) noexcept = default;
CollisionMesh& CollisionMesh::operator=(CollisionMesh&&) noexcept = default;

std::size_t CollisionMesh::num_faces() const { return impl_->mesh.faces.size(); }
const TriangleMesh& CollisionMesh::mesh() const { return impl_->mesh; }

namespace {

fcl::Transform3d ToFcl(const Eigen::Isometry3d& X) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = X.linear();
  t.translation() = X.translation();
  return t;
}

}  // namespace

CollisionResult Collide(const CollisionMesh& a, const Eigen::Isometry3d& X_WA,
                        const CollisionMesh& b, const Eigen::Isometry3d& X_WB,
                        const CollisionRequest& request) {
  CollisionResult result;
  if (a.num_faces() == 0 || b.num_faces() == 0) return result;
  fcl::CollisionRequestd fcl_request(request.compute_contacts ? std::max<std::size_t>(request.max_contacts, 1) : 1,
                                     request.compute_contacts);
  fcl::CollisionResultd fcl_result;
  // The geometry-and-transform overload: a CollisionObject would recompute each model's local
  // AABB over all its vertices on construction, O(vertices) per query.
  fcl::collide(a.impl().bvh.get(), ToFcl(X_WA), b.impl().bvh.get(), ToFcl(X_WB), fcl_request,
               fcl_result);
  result.collides = fcl_result.isCollision();
  if (request.compute_contacts) {
    for (std::size_t i = 0; i < fcl_result.numContacts(); ++i) {
      const fcl::Contactd& c = fcl_result.getContact(i);
      Contact contact;
      contact.point_W = c.pos;
      contact.normal_W = c.normal;
      contact.depth = std::max(0.0, c.penetration_depth);
      result.max_depth = std::max(result.max_depth, contact.depth);
      result.contacts.push_back(contact);
    }
  }
  return result;
}

DistanceResult Distance(const CollisionMesh& a, const Eigen::Isometry3d& X_WA,
                        const CollisionMesh& b, const Eigen::Isometry3d& X_WB) {
  DistanceResult result;
  if (a.num_faces() == 0 || b.num_faces() == 0) return result;
  const fcl::CollisionObjectd object_a(a.impl().bvh, ToFcl(X_WA));
  const fcl::CollisionObjectd object_b(b.impl().bvh, ToFcl(X_WB));
  fcl::DistanceRequestd request(/*enable_nearest_points=*/true);
  fcl::DistanceResultd fcl_result;
  fcl::distance(&object_a, &object_b, request, fcl_result);
  result.distance = std::max(0.0, fcl_result.min_distance);
  result.colliding = fcl_result.min_distance <= 0;
  result.point_on_a_W = fcl_result.nearest_points[0];
  result.point_on_b_W = fcl_result.nearest_points[1];
  return result;
}

double PointToSurfaceDistance(const CollisionMesh& mesh, const Eigen::Vector3d& p_M) {
  if (mesh.num_faces() == 0) return 0;
  // A sphere of negligible radius stands in for the point (FCL has no point geometry).
  const double radius = 1e-9 * std::max(mesh.impl().bounds.diagonal().norm(), 1e-300);
  const fcl::Sphered point(radius);
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  // The geometry-and-transform overload (no CollisionObject: it would recompute the BVH's local
  // AABB over every vertex, O(vertices) per query).
  fcl::distance(&point, ToFcl(Eigen::Isometry3d(Eigen::Translation3d(p_M))), mesh.impl().bvh.get(),
                fcl::Transform3d::Identity(), request, result);
  return std::max(0.0, result.min_distance) + radius;
}

bool SurfaceWithin(const CollisionMesh& mesh, const Eigen::Vector3d& p_M, double radius) {
  if (mesh.num_faces() == 0) return false;
  const fcl::Sphered sphere(radius);
  fcl::CollisionRequestd request(1, false);
  fcl::CollisionResultd result;
  fcl::collide(&sphere, ToFcl(Eigen::Isometry3d(Eigen::Translation3d(p_M))), mesh.impl().bvh.get(),
               fcl::Transform3d::Identity(), request, result);
  return result.isCollision();
}

bool OneContainsTheOther(const CollisionMesh& a, const Eigen::Isometry3d& X_WA,
                         const CollisionMesh& b, const Eigen::Isometry3d& X_WB) {
  if (a.num_faces() == 0 || b.num_faces() == 0) return false;
  // Containment needs overlapping world bounds; skip the O(faces) winding numbers otherwise.
  auto world_bounds = [](const CollisionMesh& mesh, const Eigen::Isometry3d& X) {
    const Eigen::AlignedBox3d& local = mesh.impl().bounds;
    Eigen::AlignedBox3d world;
    for (int corner = 0; corner < 8; ++corner) {
      world.extend(X * local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner)));
    }
    return world;
  };
  if (!world_bounds(a, X_WA).intersects(world_bounds(b, X_WB))) return false;
  const Eigen::Isometry3d X_BA = X_WB.inverse() * X_WA;
  const Eigen::Vector3d& a0 = a.mesh().vertices[a.mesh().faces[0][0]];
  if (WindingNumber(b.mesh(), X_BA * a0) > 0.5) return true;
  const Eigen::Vector3d& b0 = b.mesh().vertices[b.mesh().faces[0][0]];
  return WindingNumber(a.mesh(), X_BA.inverse() * b0) > 0.5;
}

}  // namespace assemble::geometry
