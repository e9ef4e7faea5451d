#pragma once

#include "tests/test_util.h"

// Small assemblies from primitives, labelled by the real planner (enumeration), for the PAST tests.

#include <string>
#include <utility>
#include <vector>

#include "assemble/dataset/blueprint.h"
#include "assemble/disassembly/planner.h"
#include "assemble/disassembly/removal.h"
#include "assemble/geometry/assembly.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"
#include "assemble/learn/config.h"

namespace assemble::learn::testing {

inline geometry::TriangleMesh Moved(geometry::TriangleMesh mesh, const Eigen::Vector3d& offset) {
  return mesh.Transformed(Eigen::Isometry3d(Eigen::Translation3d(offset)));
}

inline geometry::TriangleMesh Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  return Moved(geometry::MakeBox(max - min), 0.5 * (min + max));
}

inline geometry::Assembly MakeAssembly(
    const std::string& name, std::vector<std::pair<std::string, geometry::TriangleMesh>> meshes) {
  return assemble::testing::MakeWorldAssembly(std::move(meshes), name);
}

/// A cup (block with a blind hole) at x = `x` and its peg.
inline std::vector<std::pair<std::string, geometry::TriangleMesh>> CupAndPeg(double x,
                                                                             const std::string& tag) {
  geometry::TriangleMesh cup =
      Moved(geometry::MakePlateWithHole({40, 40, 20}, 5.0, 24), {x, 0, 10});
  cup.Append(Box({x - 20, -20, -5}, {x + 20, 20, 0}));
  return {{"cup" + tag, cup},
          {"peg" + tag, Moved(geometry::MakeCylinder(4.8, 25, 24), {x, 0, 12.5})}};
}

/// Cups with pegs side by side, optionally with a free block.
inline geometry::Assembly Cups(int cups, bool block) {
  std::vector<std::pair<std::string, geometry::TriangleMesh>> meshes;
  for (int c = 0; c < cups; ++c) {
    for (auto& m : CupAndPeg(60.0 * c, std::to_string(c))) meshes.push_back(std::move(m));
  }
  if (block) meshes.push_back({"block", Box({-10, 30, -5}, {10, 40, 5})});
  return MakeAssembly(fmt::format("cups{}{}", cups, block ? "b" : ""), std::move(meshes));
}

/// The record of an assembly, labelled by the planner's enumeration.
inline dataset::BlueprintRecord Record(const geometry::Assembly& assembly, int target_points,
                                       int part_points) {
  const disassembly::PhysicsRemovalOracle oracle(assembly, {});
  disassembly::PlannerOptions options;
  options.enumerate_all = true;
  const disassembly::DisassemblyResult result =
      disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{}, options);
  dataset::CloudOptions clouds;
  clouds.target_points = target_points;
  clouds.part_points = part_points;
  dataset::BlueprintRecord record = dataset::MakeBlueprintGeometry(assembly, clouds);
  dataset::SetLabels(result, &record);
  return record;
}

/// A configuration small enough for unit tests.
inline PastConfig TinyConfig() {
  PastConfig c;
  c.hidden = 16;
  c.layers = 1;
  c.heads = 2;
  c.feedforward = 32;
  c.knn = 8;
  c.edge_channels = {8, 16};
  c.target_points = 64;
  c.part_points = 32;
  return c;
}

}  // namespace assemble::learn::testing
