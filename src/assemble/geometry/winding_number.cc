#include "assemble/geometry/winding_number.h"

#include <cmath>
#include <numbers>

namespace assemble::geometry {

double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  // Van Oosterom & Strackee (1983): tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (b·c)|a| + (c·a)|b|).
  double total = 0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]] - p;
    const Eigen::Vector3d b = mesh.vertices[f[1]] - p;
    const Eigen::Vector3d c = mesh.vertices[f[2]] - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    total += 2 * std::atan2(numerator, denominator);
  }
  return total / (4 * std::numbers::pi);
}

}  // namespace assemble::geometry
