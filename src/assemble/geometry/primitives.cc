#include "assemble/geometry/primitives.h"

#include <cmath>
#include <numbers>

#include "assemble/common/error.h"

namespace assemble::geometry {

TriangleMesh MakeBox(const Eigen::Vector3d& size) {
  ASSEMBLE_THROW_UNLESS((size.array() > 0).all(), "MakeBox: size must be positive, got ({}, {}, {})",
                        size.x(), size.y(), size.z());
  TriangleMesh mesh;
  const Eigen::Vector3d h = 0.5 * size;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                               (i & 4) ? h.z() : -h.z());
  }
  // Outward CCW quads split in two.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

namespace {

// Adds a ring of `segments` vertices at height z and returns the index of the first.
int AddRing(TriangleMesh* mesh, double radius, double z, int segments) {
  const int first = static_cast<int>(mesh->vertices.size());
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * std::numbers::pi * i / segments;
    mesh->vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), z);
  }
  return first;
}

// Quad strip between two rings; `outward` says whether the wall faces away from the axis.
void AddWall(TriangleMesh* mesh, int bottom, int top, int segments, bool outward) {
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    if (outward) {
      mesh->faces.emplace_back(bottom + i, bottom + j, top + j);
      mesh->faces.emplace_back(bottom + i, top + j, top + i);
    } else {
      mesh->faces.emplace_back(bottom + i, top + j, bottom + j);
      mesh->faces.emplace_back(bottom + i, top + i, top + j);
    }
  }
}

// Annulus between an inner and an outer ring at the same height; `up` is the normal direction.
void AddAnnulus(TriangleMesh* mesh, int inner, int outer, int segments, bool up) {
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    if (up) {
      mesh->faces.emplace_back(inner + i, outer + i, outer + j);
      mesh->faces.emplace_back(inner + i, outer + j, inner + j);
    } else {
      mesh->faces.emplace_back(inner + i, outer + j, outer + i);
      mesh->faces.emplace_back(inner + i, inner + j, outer + j);
    }
  }
}

}  // namespace

TriangleMesh MakeCylinder(double radius, double height, int segments) {
  ASSEMBLE_THROW_UNLESS(radius > 0 && height > 0 && segments >= 3,
                        "MakeCylinder: bad radius {}, height {} or segments {}", radius, height,
                        segments);
  TriangleMesh mesh;
  const int bottom = AddRing(&mesh, radius, -0.5 * height, segments);
  const int top = AddRing(&mesh, radius, 0.5 * height, segments);
  const int bottom_center = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0, 0, -0.5 * height);
  const int top_center = bottom_center + 1;
  mesh.vertices.emplace_back(0, 0, 0.5 * height);
  AddWall(&mesh, bottom, top, segments, true);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    mesh.faces.emplace_back(bottom_center, bottom + j, bottom + i);
    mesh.faces.emplace_back(top_center, top + i, top + j);
  }
  return mesh;
}

TriangleMesh MakeTube(double inner_radius, double outer_radius, double height, int segments) {
  ASSEMBLE_THROW_UNLESS(0 < inner_radius && inner_radius < outer_radius && height > 0 &&
                            segments >= 3,
                        "MakeTube: bad radii {} / {}, height {} or segments {}", inner_radius,
                        outer_radius, height, segments);
  TriangleMesh mesh;
  const int ib = AddRing(&mesh, inner_radius, -0.5 * height, segments);
  const int it = AddRing(&mesh, inner_radius, 0.5 * height, segments);
  const int ob = AddRing(&mesh, outer_radius, -0.5 * height, segments);
  const int ot = AddRing(&mesh, outer_radius, 0.5 * height, segments);
  AddWall(&mesh, ob, ot, segments, true);
  AddWall(&mesh, ib, it, segments, false);
  AddAnnulus(&mesh, it, ot, segments, true);
  AddAnnulus(&mesh, ib, ob, segments, false);
  return mesh;
}

TriangleMesh MakePlateWithHole(const Eigen::Vector3d& size, double hole_radius, int segments) {
  ASSEMBLE_THROW_UNLESS(hole_radius > 0 && 2 * hole_radius < size.x() &&
                            2 * hole_radius < size.y() && size.z() > 0 && segments >= 4 &&
                            segments % 4 == 0,
                        "MakePlateWithHole: bad size, hole radius {} or segments {} (multiple of 4)",
                        hole_radius, segments);
  // The top and bottom faces join each hole vertex to the point where its ray from the axis meets
  // the plate's rectangular outline; the outline is sampled at the same angles, so the faces are
  // quads between two rings with matching indices, plus the outline's corners.
  TriangleMesh mesh;
  const double hx = 0.5 * size.x(), hy = 0.5 * size.y(), hz = 0.5 * size.z();
  auto outline_point = [&](double a) {
    const double c = std::cos(a), s = std::sin(a);
    const double t = std::min(std::abs(c) > 1e-12 ? hx / std::abs(c) : 1e300,
                              std::abs(s) > 1e-12 ? hy / std::abs(s) : 1e300);
    return Eigen::Vector2d(t * c, t * s);
  };
  // Outer ring: the outline at the hole's angles, plus the 4 corners inserted in angular order.
  std::vector<std::pair<double, Eigen::Vector2d>> outer;
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * std::numbers::pi * i / segments;
    outer.emplace_back(a, outline_point(a));
  }
  const double corner_angles[4] = {std::atan2(hy, hx), std::numbers::pi - std::atan2(hy, hx),
                                   std::numbers::pi + std::atan2(hy, hx),
                                   2 * std::numbers::pi - std::atan2(hy, hx)};
  const Eigen::Vector2d corners[4] = {{hx, hy}, {-hx, hy}, {-hx, -hy}, {hx, -hy}};
  std::vector<int> owner;  // for every outer vertex, the hole vertex whose fan it belongs to
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0, c = 0; i < segments; ++i) {
    ring.push_back(outer[i].second);
    owner.push_back(i);
    const double next = (i + 1 < segments) ? outer[i + 1].first : 2 * std::numbers::pi;
    while (c < 4 && corner_angles[c] > outer[i].first + 1e-12 && corner_angles[c] < next - 1e-12) {
      ring.push_back(corners[c]);
      owner.push_back(i);
      ++c;
    }
  }
  const int n_outer = static_cast<int>(ring.size());
  auto add_layer = [&](double z, int* hole_first, int* outer_first) {
    *hole_first = AddRing(&mesh, hole_radius, z, segments);
    *outer_first = static_cast<int>(mesh.vertices.size());
    for (const Eigen::Vector2d& p : ring) mesh.vertices.emplace_back(p.x(), p.y(), z);
  };
  int hole_b, outer_b, hole_t, outer_t;
  add_layer(-hz, &hole_b, &outer_b);
  add_layer(hz, &hole_t, &outer_t);
  // Top (normal +z) and bottom (normal -z) faces.
  for (int k = 0; k < n_outer; ++k) {
    const int k1 = (k + 1) % n_outer;
    const int h0 = owner[k];
    const int h1 = owner[k1];
    mesh.faces.emplace_back(hole_t + h0, outer_t + k, outer_t + k1);
    mesh.faces.emplace_back(hole_b + h0, outer_b + k1, outer_b + k);
    if (h1 != h0) {
      mesh.faces.emplace_back(hole_t + h0, outer_t + k1, hole_t + h1);
      mesh.faces.emplace_back(hole_b + h0, hole_b + h1, outer_b + k1);
    }
  }
  // Hole wall faces the axis; the outer wall faces away.
  AddWall(&mesh, hole_b, hole_t, segments, false);
  AddWall(&mesh, outer_b, outer_t, n_outer, true);
  return mesh;
}

}  // namespace assemble::geometry
