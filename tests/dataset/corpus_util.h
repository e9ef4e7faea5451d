#pragma once

// Small blueprints written to disk as plain assembly folders (one OBJ per part, assembled pose),
// for the dataset builder and CLI tests.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "assemble/geometry/primitives.h"
#include "assemble/geometry/triangle_mesh.h"
#include "tests/test_util.h"

namespace assemble::dataset::testing_corpus {

using geometry::TriangleMesh;

inline TriangleMesh Moved(TriangleMesh mesh, const Eigen::Vector3d& offset) {
  return mesh.Transformed(Eigen::Isometry3d(Eigen::Translation3d(offset)));
}

inline TriangleMesh Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  return Moved(geometry::MakeBox(max - min), 0.5 * (min + max));
}

inline void WriteBlueprint(const std::filesystem::path& folder,
                           const std::vector<std::pair<std::string, TriangleMesh>>& parts) {
  std::filesystem::create_directories(folder);
  for (const auto& [id, mesh] : parts) testing::WriteObj(mesh, folder / (id + ".obj"));
}

/// A cup (plate with a blind hole), a peg in the hole sticking out above, optionally a free block
/// beside them: the cup must come before the peg; the block goes any time.
inline std::vector<std::pair<std::string, TriangleMesh>> CupPeg(bool with_block, double shift = 0) {
  TriangleMesh cup = Moved(geometry::MakePlateWithHole({40, 40, 20}, 5.0, 32), {shift, 0, 10});
  cup.Append(Box({shift - 20, -20, -5}, {shift + 20, 20, 0}));
  std::vector<std::pair<std::string, TriangleMesh>> parts = {
      {"cup", cup}, {"peg", Moved(geometry::MakeCylinder(4.8, 25, 32), {shift, 0, 12.5})}};
  if (with_block) parts.push_back({"block", Box({shift + 50, -5, -5}, {shift + 60, 5, 5})});
  return parts;
}

/// A base plate with `levels` boxes stacked on it (each shifted a little), and optionally a small
/// block beside the stack: many orders are feasible, so these make longer enumerations.
inline std::vector<std::pair<std::string, TriangleMesh>> Stack(int levels, bool side_block) {
  std::vector<std::pair<std::string, TriangleMesh>> parts;
  parts.push_back({"base", Box({-30, -30, -5}, {30, 30, 0})});
  for (int k = 0; k < levels; ++k) {
    parts.push_back({"box" + std::to_string(k),
                     Box({-10.0 + 2 * k, -10, 10.0 * k}, {10.0 + 2 * k, 10, 10.0 * k + 10})});
  }
  if (side_block) parts.push_back({"side", Box({20, -5, 0}, {28, 5, 8})});
  return parts;
}

/// A part file that cannot be read (a face naming a vertex that does not exist).
inline void WriteBrokenBlueprint(const std::filesystem::path& folder) {
  std::filesystem::create_directories(folder);
  testing::WriteObj(Box({0, 0, 0}, {1, 1, 1}), folder / "a.obj");
  testing::WriteFile(folder / "b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
}

}  // namespace assemble::dataset::testing_corpus
