#include "assemble/geometry/convex_hull.h"

#include <cstdio>
#include <unordered_map>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace assemble::geometry {

TriangleMesh ConvexHull(const std::vector<Eigen::Vector3d>& points) {
  TriangleMesh hull;
  if (points.size() < 4) return hull;
  std::vector<coordT> coords;
  coords.reserve(points.size() * 3);
  for (const Eigen::Vector3d& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});

  qhT qh_storage;
  qhT* qh = &qh_storage;
  QHULL_LIB_CHECK
  qh_zero(qh, stderr);
  // Qt: triangulated output. Errors go to a null stream; a failure just yields an empty hull.
  std::FILE* null_stream = std::fopen("/dev/null", "w");
  char options[] = "qhull Qt";
  const int status = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False,
                                  options, nullptr, null_stream);
  if (status == 0) {
    std::unordered_map<int, int> index;  // qhull point id -> hull vertex
    facetT* facet;
    FORALLfacets {
      Eigen::Vector3i face;
      int k = 0;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) {
        const int id = qh_pointid(qh, vertex->point);
        auto [it, inserted] = index.try_emplace(id, static_cast<int>(hull.vertices.size()));
        if (inserted) hull.vertices.push_back(points[static_cast<std::size_t>(id)]);
        if (k < 3) face[k] = it->second;
        ++k;
      }
      if (k != 3) continue;
      // Orient by the facet's outward normal.
      const Eigen::Vector3d n(facet->normal[0], facet->normal[1], facet->normal[2]);
      const Eigen::Vector3d& a = hull.vertices[face[0]];
      const Eigen::Vector3d e = (hull.vertices[face[1]] - a).cross(hull.vertices[face[2]] - a);
      if (e.dot(n) < 0) std::swap(face[1], face[2]);
      hull.faces.push_back(face);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (null_stream) std::fclose(null_stream);
  return hull;
}

}  // namespace assemble::geometry
