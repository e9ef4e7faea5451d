// Loads and inspects every real assembly under ASSEMBLE_ASSEMBLIES_DIR (../shared/assemblies by
// default). Skipped, with a message, when that folder is absent.
#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "assemble/io/inspect.h"
#include "tests/test_util.h"

namespace assemble::io {
namespace {
namespace fs = std::filesystem;


TEST(RealAssembliesTest, EveryAssemblyLoadsAndIsUsable) {
  const std::vector<fs::path> folders = FindAssemblyFolders(testing::AssembliesDir());
  if (folders.empty()) {
    GTEST_SKIP() << "no real assemblies at " << testing::AssembliesDir()
                 << " (set -DASSEMBLE_ASSEMBLIES_DIR=... to run this test)";
  }
  std::set<std::string> with_open_meshes;
  for (const fs::path& folder : folders) {
    SCOPED_TRACE(folder.string());
    const LoadedAssembly loaded = LoadAssembly(folder);
    EXPECT_GE(loaded.assembly.num_parts(), 2u);
    const InspectReport report = Inspect(loaded);
    EXPECT_TRUE(report.usable()) << report.problem;
    for (const PartSummary& part : report.parts) {
      EXPECT_GT(part.volume, 0) << part.id;
      if (!part.watertight) with_open_meshes.insert(folder.filename().string());
    }
  }
  // The README of the assemblies names the open meshes: Factory's nuts and hole plates.
  if (fs::exists(testing::AssembliesDir() / "factory" / "nut_bolt_m16_loose")) {
    EXPECT_TRUE(with_open_meshes.count("nut_bolt_m16_loose"));
    EXPECT_TRUE(with_open_meshes.count("round_peg_16mm_loose"));
  }
  if (fs::exists(testing::AssembliesDir() / "fabrica")) {
    EXPECT_FALSE(with_open_meshes.count("beam"));
  }
}

TEST(RealAssembliesTest, FabricaBeamMatchesTheBundledCopy) {
  const fs::path shared = testing::AssembliesDir() / "fabrica" / "beam";
  if (!fs::exists(shared)) GTEST_SKIP() << "no " << shared;
  const LoadedAssembly a = LoadAssembly(shared);
  const LoadedAssembly b = LoadAssembly(testing::SourceDir() / "examples" / "beam");
  ASSERT_EQ(a.assembly.num_parts(), b.assembly.num_parts());
  for (std::size_t i = 0; i < a.assembly.num_parts(); ++i) {
    EXPECT_EQ(a.assembly.part(i).mesh.num_faces(), b.assembly.part(i).mesh.num_faces());
  }
}

// The car's four wheels and the stool's four legs and four rungs are moved copies: one field
// each, shared. The beam's two pairs have the same counts and area but are not copies.
TEST(RealAssembliesTest, MovedCopiesShareOneSignedDistanceField) {
  const fs::path fabrica = testing::AssembliesDir() / "fabrica";
  if (!fs::exists(fabrica / "car") || !fs::exists(fabrica / "stool_circular")) {
    GTEST_SKIP() << "no car or stool under " << fabrica;
  }
  auto moved = [](const geometry::Assembly& assembly) {
    std::set<std::string> ids;
    for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
      if (assembly.geometry(i).sdf().moved()) ids.insert(assembly.part(i).id);
    }
    return ids;
  };
  EXPECT_EQ(moved(LoadAssembly(fabrica / "car").assembly), (std::set<std::string>{"3", "4", "5"}));
  EXPECT_EQ(moved(LoadAssembly(fabrica / "stool_circular").assembly),
            (std::set<std::string>{"3", "4", "5", "6", "7", "8"}));
  if (fs::exists(fabrica / "beam")) {
    EXPECT_TRUE(moved(LoadAssembly(fabrica / "beam").assembly).empty());
  }
}

}  // namespace
}  // namespace assemble::io
