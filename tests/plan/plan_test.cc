#include "assemble/plan/plan.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "assemble/geometry/primitives.h"
#include "assemble/io/mesh_reader.h"
#include "assemble/plan/pipeline.h"
#include "assemble/plan/viewer.h"
#include "tests/plan/plan_fixture.h"
#include "tests/test_util.h"

namespace assemble::plan {
namespace {

std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(PhysicsSequencerTest, ItsContactCheckUsesASharedPlannerOnlyWithTheSameOptions) {
  // The fixture's block on its plate: sequencing asks the contact check about the block.
  const auto f = testing::MakeFixture();
  const geometry::Assembly& assembly = f->assembly;
  contact::ContactOptions options;
  PhysicsSequencer sequencer(disassembly::RemovalOptions{}, disassembly::PlannerOptions{}, options);
  const auto same = std::make_shared<const contact::ContactPlanner>(options, assembly.Diagonal());
  sequencer.ShareContactPlanner(same);
  const SequenceResult first = sequencer.Sequence(assembly);
  ASSERT_TRUE(first.solved) << first.message;
  EXPECT_GT(same->models(), 0u);
  // Other options (or a gripper resolved for another size): the check builds its own.
  contact::ContactOptions other_options = options;
  other_options.gripper.mu = 0.5;
  const auto other = std::make_shared<const contact::ContactPlanner>(other_options,
                                                                     assembly.Diagonal());
  const auto other_size =
      std::make_shared<const contact::ContactPlanner>(options, 2 * assembly.Diagonal());
  for (const auto& planner : {other, other_size}) {
    sequencer.ShareContactPlanner(planner);
    const SequenceResult again = sequencer.Sequence(assembly);
    EXPECT_EQ(again.order, first.order);
    EXPECT_EQ(planner->models(), 0u);
  }
  // RunPipeline offers its own planner and withdraws it afterwards.
  const PipelineResult result = RunPipeline(assembly, sequencer, PipelineOptions{});
  EXPECT_NE(result.status, PipelineResult::Status::kNoSequence) << result.message;
  EXPECT_EQ(result.plan.sequence, first.order);
  EXPECT_EQ(sequencer.shared_contact_planner(), nullptr);
}

TEST(PlanTest, WritesPlanJsonAndMeshesThatReadBack) {
  const auto f = testing::MakeFixture();
  const assemble::testing::TempDir dir;
  const std::filesystem::path json_path = WritePlan(f->plan, dir.path() / "out");
  const nlohmann::json j = nlohmann::json::parse(Slurp(json_path));
  EXPECT_EQ(j["format"], "assemble-plan/1");
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["sequence"], nlohmann::json({"plate", "block \"A\""}));
  ASSERT_EQ(j["steps"].size(), 2u);
  EXPECT_TRUE(j["steps"][0]["static"].empty());
  EXPECT_EQ(j["steps"][1]["static"], nlohmann::json({"plate"}));
  EXPECT_EQ(j["steps"][1]["contact"]["kind"], "grasp");
  EXPECT_EQ(j["steps"][1]["path"].size(), 11u);
  EXPECT_DOUBLE_EQ(j["steps"][1]["path"][10][2][3].get<double>(), 9.0);
  // Every mesh path is relative to the JSON's folder and reads back as the part's mesh.
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string mesh = j["assembly"]["parts"][i]["mesh"];
    EXPECT_EQ(mesh.find('"'), std::string::npos) << mesh;
    const geometry::TriangleMesh read = io::ReadMesh(json_path.parent_path() / mesh);
    EXPECT_EQ(read.num_faces(), f->assembly.part(i).mesh.num_faces());
    EXPECT_TRUE(read.vertices[0].isApprox(f->assembly.part(i).mesh.vertices[0]));
  }
  // Resting and assembled poses are both there.
  EXPECT_DOUBLE_EQ(j["assembly"]["parts"][1]["resting_pose"][0][3].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["assembly"]["parts"][1]["assembled_pose"][2][3].get<double>(), 9.0);
}

TEST(PlanTest, WritesAViewerThatCarriesThePlanAndTheMeshes) {
  const auto f = testing::MakeFixture();
  // ASSEMBLE_VIEWER_FIXTURE: where to leave the page for the browser test (viewer_browser_test).
  const char* fixture = std::getenv("ASSEMBLE_VIEWER_FIXTURE");
  const assemble::testing::TempDir dir;
  const std::filesystem::path out =
      fixture != nullptr ? std::filesystem::path(fixture) : dir.path() / "viewer";
  const std::filesystem::path index = WriteViewer(f->plan, out);
  WritePlan(f->plan, out);
  for (const char* name :
       {"index.html", "viewer.js", "three.min.js", "OrbitControls.js", "plan-data.js"}) {
    EXPECT_TRUE(std::filesystem::exists(out / name)) << name;
  }
  const std::string html = Slurp(index);
  EXPECT_NE(html.find("<script src=\"plan-data.js\">"), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos) << "the page must fetch nothing";
  const std::string data = Slurp(out / "plan-data.js");
  const std::string prefix = "window.ASSEMBLE_PLAN = ";
  const std::size_t start = data.find(prefix);
  ASSERT_NE(start, std::string::npos);
  std::string body = data.substr(start + prefix.size());
  body = body.substr(0, body.rfind(';'));
  const nlohmann::json j = nlohmann::json::parse(body);
  EXPECT_EQ(j["plan"]["format"], "assemble-plan/1");
  EXPECT_EQ(j["meshes"]["plate"]["indices"].size(), 3 * f->assembly.part(0).mesh.num_faces());
  EXPECT_EQ(j["meshes"]["block \"A\""]["positions"].size(),
            3 * f->assembly.part(1).mesh.num_vertices());
}

TEST(PlanTest, AMissingThreeJsIsAClearInputError) {
  ViewerOptions options;
  options.three_dir = "/nonexistent/three";
  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindThreeJs(options), InputError, "/nonexistent/three");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindThreeJs(options), InputError, "libjs-three");
  setenv("ASSEMBLE_THREE_DIR", "/nonexistent/either", 1);
  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindThreeJs(), InputError, "/nonexistent/either");
  unsetenv("ASSEMBLE_THREE_DIR");
}

}  // namespace
}  // namespace assemble::plan
