// Every real assembly under ASSEMBLE_ASSEMBLIES_DIR gets a full disassembly sequence (the Factory
// nut off its bolt included). Skipped, with a message, when the folder is absent.
#include <filesystem>

#include <gtest/gtest.h>

#include "assemble/disassembly/planner.h"
#include "assemble/geometry/penetration.h"
#include "assemble/io/assembly_loader.h"
#include "tests/test_util.h"

namespace assemble::disassembly {
namespace {
namespace fs = std::filesystem;

class RealDisassemblyTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RealDisassemblyTest, FindsAFullSequence) {
  const fs::path folder = testing::AssembliesDir() / GetParam();
  if (!fs::is_directory(folder)) GTEST_SKIP() << "no assembly at " << folder;
  const io::LoadedAssembly loaded = io::LoadAssembly(folder);
  const geometry::Assembly& assembly = loaded.assembly;
  const PhysicsRemovalOracle oracle(assembly, RemovalOptions{});
  PlannerOptions options;
  options.time_limit_s = 300;
  const DisassemblyResult result = PlanDisassembly(assembly, oracle, AlwaysExecutable(), options);
  ASSERT_EQ(result.status, PlanStatus::kSolved) << result.message;
  EXPECT_EQ(result.sequence.size(), assembly.num_parts());
  ASSERT_EQ(result.removals.size(), assembly.num_parts() - 1);
  // Spot-check each removal independently of the planner's own sample loop: at a few poses along
  // the path, the SDF-and-FCL penetration depth against every static part stays within the
  // tolerance plus the overlap the parts already had.
  for (std::size_t k = 0; k < result.removals.size(); ++k) {
    const std::size_t p = result.removal_order[k];
    const std::vector<Eigen::Isometry3d>& path = result.removals[k].path_W;
    const std::size_t stride = std::max<std::size_t>(1, path.size() / 8);
    for (std::size_t i = 0; i < path.size(); i += stride) {
      for (std::size_t s : Members(result.removal_statics[k])) {
        const double depth = geometry::PenetrationDepth(assembly.geometry(p), path[i],
                                                        assembly.geometry(s), assembly.part(s).X_WP, 1024);
        const double allowed = oracle.initial_overlap(p, s) + 2 * oracle.penetration_tolerance() +
                               assembly.geometry(s).sdf().voxel_size() +
                               assembly.geometry(p).sdf().voxel_size();
        EXPECT_LE(depth, allowed) << assembly.part(p).id << " vs " << assembly.part(s).id
                                  << " at pose " << i << " of " << path.size();
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedAssemblies, RealDisassemblyTest,
    ::testing::Values("fabrica/beam", "fabrica/car", "fabrica/gamepad", "fabrica/plumbers_block",
                      "fabrica/stool_circular", "factory/nut_bolt_m16_loose",
                      "factory/rectangular_peg_8mm_loose", "factory/round_peg_16mm_loose",
                      "ikea_furniture/bookcase_billy_0190", "ikea_furniture/box_ivar_0666",
                      "ikea_furniture/chair_agne_0010", "ikea_furniture/table_liden_0921",
                      "industreal/gears_4part", "industreal/rectangular_peg_12mm",
                      "industreal/round_peg_8mm"),
    [](const ::testing::TestParamInfo<std::string>& param_info) {
      std::string name = param_info.param;
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

}  // namespace
}  // namespace assemble::disassembly
