// The procedural blueprints: closed meshes, no interpenetration, determinism, the folder form
// the loader reads, atomic reruns, bad options. Fast (label unit); the planner's checks of the
// expected precedence are in generate_planner_test.cc (label slow).
#include "assemble/generate/generator.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/mesh_penetration.h"
#include "assemble/io/assembly_loader.h"
#include "tests/test_util.h"

namespace assemble::generate {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

class FamilyTest : public ::testing::TestWithParam<Family> {};

// Every part is one closed, consistently oriented shell with positive volume (the loader's own
// mesh report), ids are unique and the precedence names existing parts.
TEST_P(FamilyTest, MeshesAreWatertight) {
  for (std::uint64_t k = 0; k < 6; ++k) {
    const Blueprint bp = GenerateBlueprint(GetParam(), 7, k);
    SCOPED_TRACE(bp.id + " " + bp.variant);
    EXPECT_GE(bp.parts.size(), 2u);
    EXPECT_LE(bp.parts.size(), 24u);
    std::set<std::string> ids;
    for (const GeneratedPart& p : bp.parts) {
      EXPECT_TRUE(ids.insert(p.id).second) << p.id;
      geometry::MeshReport report;
      const geometry::TriangleMesh cleaned = geometry::CleanMesh(p.mesh, {}, &report);
      EXPECT_TRUE(report.topology.watertight())
          << p.id << ": " << report.topology.open_edges << " open, "
          << report.topology.inconsistent_edges << " inconsistent";
      EXPECT_EQ(report.topology.shells, 1u) << p.id;
      EXPECT_FALSE(report.flipped_inside_out) << p.id;
      EXPECT_EQ(cleaned.num_faces(), p.mesh.num_faces()) << p.id;
      EXPECT_GT(geometry::SignedVolume(p.mesh), 1.0) << p.id;
      EXPECT_GE(p.mesh.Bounds().min().z(), -1e-9) << p.id << " is below the table";
    }
    // The counts the blueprint states are the parts it has.
    std::map<std::string, int> kinds;
    for (const GeneratedPart& p : bp.parts) ++kinds[p.kind];
    for (const auto& [name, value] : bp.parameters) {
      for (const auto& [param, kind] : {std::pair{"bolts", "bolt"},
                                        {"pins", "pin"},
                                        {"gears", "gear"},
                                        {"panels", "panel"},
                                        {"latches", "latch"},
                                        {"sliders", "slider"},
                                        {"bars", "bar"},
                                        {"brackets", "bracket"}}) {
        if (name == param) {
          EXPECT_EQ(kinds[kind], value) << name;
        }
      }
    }
    for (const Precedence& q : bp.precedence) {
      EXPECT_EQ(ids.count(q.before), 1u) << q.before;
      EXPECT_EQ(ids.count(q.after), 1u) << q.after;
      EXPECT_FALSE(q.reason.empty());
    }
  }
}

// No two parts interpenetrate or touch: FCL distance > 0 between every pair whose boxes meet,
// neither contains the other, and the FCL + winding-number penetration depth is 0.
TEST_P(FamilyTest, PartsNeverInterpenetrate) {
  for (std::uint64_t k = 0; k < 4; ++k) {
    const Blueprint bp = GenerateBlueprint(GetParam(), 11, k);
    SCOPED_TRACE(bp.id + " " + bp.variant);
    std::vector<std::unique_ptr<geometry::CollisionMesh>> meshes;
    std::vector<geometry::PenetrationBody> bodies;
    for (const GeneratedPart& p : bp.parts)
      meshes.push_back(std::make_unique<geometry::CollisionMesh>(p.mesh));
    for (const auto& m : meshes) bodies.push_back(geometry::MakePenetrationBody(*m, 2048));
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    double smallest_gap = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < bp.parts.size(); ++a) {
      for (std::size_t b = a + 1; b < bp.parts.size(); ++b) {
        Eigen::AlignedBox3d box_a = bp.parts[a].mesh.Bounds(), box_b = bp.parts[b].mesh.Bounds();
        box_a.extend(box_a.min() - Eigen::Vector3d::Constant(1))
            .extend(box_a.max() + Eigen::Vector3d::Constant(1));
        if (!box_a.intersects(box_b)) continue;
        const geometry::DistanceResult d = geometry::Distance(*meshes[a], I, *meshes[b], I);
        EXPECT_FALSE(d.colliding) << bp.parts[a].id << " / " << bp.parts[b].id;
        EXPECT_GT(d.distance, 0) << bp.parts[a].id << " / " << bp.parts[b].id;
        EXPECT_FALSE(geometry::OneContainsTheOther(*meshes[a], I, *meshes[b], I))
            << bp.parts[a].id << " / " << bp.parts[b].id;
        EXPECT_EQ(geometry::MeshPenetrationDepth(bodies[a], I, bodies[b], I, 1e-6), 0)
            << bp.parts[a].id << " / " << bp.parts[b].id;
        smallest_gap = std::min(smallest_gap, d.distance);
      }
    }
    // Gaps are the blueprint's fit (about 0.1 mm and up), not numerical noise.
    if (std::isfinite(smallest_gap)) {
      EXPECT_GT(smallest_gap, 0.05);
    }
  }
}

TEST_P(FamilyTest, SameSeedSameBytes) {
  const Blueprint a = GenerateBlueprint(GetParam(), 3, 5), b = GenerateBlueprint(GetParam(), 3, 5);
  EXPECT_EQ(BlueprintJson(a), BlueprintJson(b));
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (std::size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(MeshObj(a.parts[i].mesh, ""), MeshObj(b.parts[i].mesh, ""));
  }
  // Another index or seed gives another blueprint.
  EXPECT_NE(BlueprintJson(a), BlueprintJson(GenerateBlueprint(GetParam(), 3, 6)));
  EXPECT_NE(BlueprintJson(a), BlueprintJson(GenerateBlueprint(GetParam(), 4, 5)));
}

INSTANTIATE_TEST_SUITE_P(Families, FamilyTest, ::testing::ValuesIn(AllFamilies()),
                         [](const ::testing::TestParamInfo<Family>& param_info) {
                           return std::string(ToString(param_info.param));
                         });

// The families' random choices reach every part count from small to large.
TEST(GeneratorTest, PartCountsSpreadFromTwoToAboutTwenty) {
  std::map<Family, std::pair<std::size_t, std::size_t>> range;
  std::size_t smallest = 100, largest = 0;
  for (Family f : AllFamilies()) {
    for (std::uint64_t k = 0; k < 8; ++k) {
      const std::size_t n = GenerateBlueprint(f, 1, k).parts.size();
      smallest = std::min(smallest, n);
      largest = std::max(largest, n);
    }
  }
  EXPECT_LE(smallest, 3u);
  EXPECT_GE(largest, 14u);
  // Even the smallest part budget gives an assembly (two parts at least).
  for (std::uint64_t k = 0; k < 60; ++k)
    EXPECT_GE(GenerateBlueprint(Family::kBox, 3, k).parts.size(), 2u) << k;
}

TEST(GeneratorTest, APartBudgetCapsThePartCount) {
  GenerateOptions small;
  small.max_parts = 10;
  std::size_t largest = 0;
  for (Family f : AllFamilies()) {
    for (std::uint64_t k = 0; k < 8; ++k) {
      const std::size_t n = GenerateBlueprint(f, 1, k, small).parts.size();
      EXPECT_GE(n, 2u);
      EXPECT_LE(n, 11u) << ToString(f) << " " << k;  // a family may go one part over
      largest = std::max(largest, n);
    }
  }
  EXPECT_GE(largest, 8u);  // the budget is a cap, not a fixed size
  // The default budget is the full one: the same blueprint as without options.
  EXPECT_EQ(GenerateBlueprint(Family::kMix, 1, 3, GenerateOptions{}).parts.size(),
            GenerateBlueprint(Family::kMix, 1, 3).parts.size());
  GenerateOptions bad;
  bad.max_parts = 1;
  EXPECT_THROW(GenerateBlueprint(Family::kBox, 1, 0, bad), std::exception);
}

std::map<std::string, std::string> FolderBytes(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file())
      files[fs::relative(entry.path(), root).string()] = testing::ReadFile(entry.path());
  }
  return files;
}

TEST(GeneratorTest, CorpusIsTheSameOnOneThreadOrMany) {
  TempDir dir;
  CorpusOptions options;
  options.family = "all";
  options.count = 9;
  options.seed = 5;
  options.out = dir / "many";
  const CorpusResult many = GenerateCorpus(options);
  EXPECT_EQ(many.written, 9u);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    options.out = dir / "one";
    GenerateCorpus(options);
  }
  const auto a = FolderBytes(dir / "many"), b = FolderBytes(dir / "one");
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b);
  // k = 7 of "all" is the family cycle's first again.
  EXPECT_TRUE(fs::exists(dir / "many" / BlueprintId(Family::kPlates, 5, 7) / "blueprint.json"));
}

TEST(GeneratorTest, RerunSkipsFinishedBlueprintsAndCleansLeftovers) {
  TempDir dir;
  CorpusOptions options;
  options.family = "box";
  options.count = 2;
  options.out = dir.path();
  EXPECT_EQ(GenerateCorpus(options).written, 2u);
  const fs::path first = dir / BlueprintId(Family::kBox, 1, 0);
  const std::string json_before = testing::ReadFile(first / "blueprint.json");
  fs::create_directories(dir / ".tmp-box-s1-000002-1-0");  // an interrupted run's leftover
  options.count = 4;
  const CorpusResult r = GenerateCorpus(options);
  EXPECT_EQ(r.skipped, 2u);
  EXPECT_EQ(r.written, 2u);
  EXPECT_EQ(testing::ReadFile(first / "blueprint.json"), json_before);
  std::size_t folders = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_FALSE(e.path().filename().string().starts_with(".")) << e.path();
    ++folders;
  }
  EXPECT_EQ(folders, 4u);
}

TEST(GeneratorTest, InterruptKeepsOnlyCompleteBlueprints) {
  TempDir dir;
  CorpusOptions options;
  options.family = "plates";
  options.count = 3;
  options.out = dir.path();
  SetInterruptRequested(true);
  const CorpusResult r = GenerateCorpus(options);
  SetInterruptRequested(false);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.written, 0u);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// The folder is a plain assembly folder: the loader takes one part per mesh, ignores nothing it
// should read, and takes the units from blueprint.json.
TEST(GeneratorTest, LoaderReadsTheBlueprintFolder) {
  TempDir dir;
  const Blueprint bp = GenerateBlueprint(Family::kShaft, 2, 0);
  WriteBlueprint(bp, dir / bp.id);
  const io::LoadedAssembly loaded = io::LoadAssembly(dir / bp.id);
  EXPECT_EQ(loaded.format, io::AssemblyFormat::kPlainFolder);
  EXPECT_EQ(loaded.assembly.units(), geometry::Units::kMillimeter);
  ASSERT_EQ(loaded.assembly.num_parts(), bp.parts.size());
  for (const GeneratedPart& p : bp.parts) {
    const auto index = loaded.assembly.FindPart(p.id);
    ASSERT_TRUE(index.has_value()) << p.id;
    const geometry::Part& part = loaded.assembly.part(*index);
    EXPECT_TRUE(part.mesh_report.topology.watertight()) << p.id;
    EXPECT_EQ(part.mesh.num_faces(), p.mesh.num_faces()) << p.id;
    EXPECT_NEAR(geometry::SignedVolume(part.mesh), geometry::SignedVolume(p.mesh),
                1e-3 * geometry::SignedVolume(p.mesh));
  }
  const nlohmann::json j = nlohmann::json::parse(testing::ReadFile(dir / bp.id / "blueprint.json"));
  EXPECT_EQ(j["format"], "assemble-blueprint/1");
  EXPECT_EQ(j["family"], "shaft");
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["parts"].size(), bp.parts.size());
  EXPECT_EQ(j["precedence"].size(), bp.precedence.size());
  EXPECT_FALSE(j["precedence"].empty());

  // A blueprint.json with bad units is refused, naming the file.
  testing::WriteFile(dir / bp.id / "blueprint.json",
                     R"({"format": "assemble-blueprint/1", "units": "furlong"})");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(io::LoadAssembly(dir / bp.id), InputError,
                                 "blueprint.json: 'units'");
  // Any other JSON beside the meshes is not ours and is ignored.
  testing::WriteFile(dir / bp.id / "blueprint.json", R"({"something": "else"})");
  EXPECT_EQ(io::LoadAssembly(dir / bp.id).assembly.units(), geometry::Units::kUnknown);
}

TEST(GeneratorTest, BadOptionsAreInputErrors) {
  TempDir dir;
  CorpusOptions options;
  options.count = 1;
  options.out = dir / "out";
  options.family = "gearbox";
  ASSEMBLE_EXPECT_THROWS_MESSAGE(GenerateCorpus(options), InputError, "unknown family 'gearbox'");
  options.family = "mix";
  options.count = 0;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(GenerateCorpus(options), InputError, "--count: must be positive");
  options.count = -3;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(GenerateCorpus(options), InputError, "--count: must be positive");
  options.count = 1;
  options.generate.max_parts = 21;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(GenerateCorpus(options), InputError, "--max-parts: must be 2 to 20");
  options.generate.max_parts = 10;
  testing::WriteFile(dir / "file", "x");
  options.out = dir / "file";
  ASSEMBLE_EXPECT_THROWS_MESSAGE(GenerateCorpus(options), InputError, "is not a folder");
  options.out = dir / "file" / "below";
  ASSEMBLE_EXPECT_THROWS_MESSAGE(GenerateCorpus(options), InputError, "cannot create the folder");
}

// The verb: exit 0 and the folders; exit 2 with one error line for bad options.
TEST(GenerateCliTest, WritesBlueprintsAndRefusesBadOptions) {
  TempDir dir;
  const std::string bin = ASSEMBLE_BINARY;
  const testing::CommandResult ok = testing::RunCommand(
      bin + " generate --family gears --count 2 --seed 4 -o " + (dir / "g").string());
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(dir / "g" / BlueprintId(Family::kGears, 4, 1) / "blueprint.json"));
  EXPECT_NE(ok.out.find("2 written"), std::string::npos) << ok.out;
  const testing::CommandResult again = testing::RunCommand(
      bin + " generate --family gears --count 2 --seed 4 -o " + (dir / "g").string());
  EXPECT_NE(again.out.find("0 written"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("2 already there"), std::string::npos) << again.out;
  // The other verbs take the folder.
  const testing::CommandResult inspect = testing::RunCommand(
      bin + " inspect " + (dir / "g" / BlueprintId(Family::kGears, 4, 1)).string());
  EXPECT_EQ(inspect.exit_code, 0) << inspect.err;
  const std::string units_line = inspect.out.substr(inspect.out.find("\nunits"), 40);
  EXPECT_NE(units_line.find(" mm "), std::string::npos) << inspect.out;

  testing::WriteFile(dir / "file", "x");
  for (const std::string& args : {std::string("--family nope --count 1 -o ") + (dir / "x").string(),
                                  std::string("--count 0 -o ") + (dir / "x").string(),
                                  std::string("--count 1 --max-parts 1 -o ") + (dir / "x").string(),
                                  std::string("--count 1 -o ") + (dir / "file" / "x").string()}) {
    const testing::CommandResult bad = testing::RunCommand(bin + " generate " + args);
    EXPECT_EQ(bad.exit_code, 2) << args;
    EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
    EXPECT_TRUE(bad.err.starts_with("error: ")) << bad.err;
  }
}

}  // namespace
}  // namespace assemble::generate
