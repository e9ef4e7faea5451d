#include "assemble/plan/plan.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/geometry/primitives.h"
#include "assemble/io/assembly_loader.h"
#include "assemble/io/mesh_reader.h"
#include "assemble/plan/pipeline.h"
#include "assemble/plan/verify.h"
#include "assemble/plan/viewer.h"
#include "tests/plan/plan_fixture.h"
#include "tests/test_util.h"

namespace assemble::plan {
namespace {

// A two-part sequence: part 0 first, then part 1, whose removal lifts it from its assembled pose
// straight to At(0, 0, z).
class BaseThenLift : public Sequencer {
 public:
  explicit BaseThenLift(double z) : z_(z) {}
  SequenceResult Sequence(const geometry::Assembly& a) override {
    SequenceResult out;
    out.solved = true;
    out.order = {0, 1};
    out.removal_paths = {{}, {a.part(1).X_WP, testing::At(0, 0, z_)}};
    return out;
  }

 private:
  double z_;
};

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
  // The same options once the assembly's units are filled in (RunPipeline's planner has them).
  const auto same = std::make_shared<const contact::ContactPlanner>(
      contact::ForAssembly(options, assembly), assembly.Diagonal());
  sequencer.ShareContactPlanner(same);
  const SequenceResult first = sequencer.Sequence(assembly);
  ASSERT_TRUE(first.solved) << first.message;
  EXPECT_GT(same->models(), 0u);
  // Other options (or a gripper resolved for another size): the check builds its own.
  contact::ContactOptions other_options = options;
  other_options.gripper.mu = 0.5;
  const auto other =
      std::make_shared<const contact::ContactPlanner>(other_options, assembly.Diagonal());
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

TEST(RunPipelineTest, ARestingPlacementIsCheckedForAGraspAwayFromTheAssemblySite) {
  // A 1.5 mm tile on a 1 mm plate. Its grasps (by two opposite sides) hold it so low that,
  // checked where the tile is assembled but lowered onto the table, every finger would cross the
  // plate; on the table where the layout puts it, away from the site, they are clear. The
  // resting level's graspability test once checked the pick there, and rested the tile on a
  // placement it said left no grasp.
  std::vector<geometry::Part> parts(2);
  parts[0].id = "plate";
  parts[0].mesh = geometry::MakeBox({24, 24, 1});
  parts[0].X_WP = testing::At(0, 0, 0.5);
  parts[1].id = "tile";
  parts[1].mesh = geometry::MakeBox({16, 16, 1.5});
  parts[1].X_WP = testing::At(0, 0, 1.75);
  const geometry::Assembly assembly("tile", std::move(parts), geometry::Units::kMillimeter,
                                    {0, 0, 1});
  // The plate first, then the tile, lifted straight up (the physics sequencer, which ignores
  // gravity, may as well slide the plate in under a tile put in place first).
  BaseThenLift sequencer(20);
  PipelineOptions options;
  options.contact.suction.clear();  // the grasps are the point here (a cup would take the top)
  const PipelineResult result = RunPipeline(assembly, sequencer, options);
  ASSERT_EQ(result.plan.sequence, (std::vector<std::size_t>{0, 1}));
  for (const std::string& warning : result.resting_warnings) {
    EXPECT_NE(warning.rfind("part tile:", 0), 0u) << warning;
  }
  // Flat, its most stable placement (not on an edge, which it would need with that mistake).
  EXPECT_NEAR(std::abs(result.plan.X_WP_rest[1].linear()(2, 2)), 1.0, 1e-9);
  // The plan says how each resting pose was chosen.
  ASSERT_EQ(result.plan.resting_status.size(), 2u);
  EXPECT_EQ(result.plan.resting_status[1], "computed");
  EXPECT_EQ(result.plan.resting_note[1], "");
  const nlohmann::json j = nlohmann::json::parse(PlanToJson(result.plan));
  EXPECT_EQ(j["assembly"]["parts"][1]["resting_status"], "computed");
  EXPECT_FALSE(j["assembly"]["parts"][1].contains("resting_note"));
  EXPECT_EQ(result.steps[1].contact_status, contact::ContactStatus::kGrasp)
      << result.steps[1].contact_reason;
}

// The bundled beam with both tools: every step can be held by a grasp and by the suction cup.
// With tool changes free, each step takes its better hold by HoldScore; with changes dear, one
// tool serves every step; a plan of one tool's cell uses only that tool.
TEST(RunPipelineTest, EachStepsToolIsChosenByQualityAndToolChanges) {
  const io::LoadedAssembly loaded =
      io::LoadAssembly((assemble::testing::SourceDir() / "examples" / "beam").string());
  const geometry::Assembly& assembly = loaded.assembly;
  const auto plan_with = [&](double change_cost, bool suction) {
    PipelineOptions options;
    options.contact.tool_change_cost = change_cost;
    if (!suction) options.contact.suction.clear();
    PhysicsSequencer sequencer(disassembly::RemovalOptions{}, disassembly::PlannerOptions{},
                               options.contact);
    return RunPipeline(assembly, sequencer, options);
  };
  const auto tool = [](PlanContact::Kind kind) {
    return kind == PlanContact::Kind::kSuction ? 1 : 0;
  };
  const PipelineResult free = plan_with(0, true);
  ASSERT_EQ(free.status, PipelineResult::Status::kComplete) << free.message;
  contact::ContactOptions options;
  const contact::ContactPlanner planner(contact::ForAssembly(options, assembly),
                                        assembly.Diagonal());
  std::size_t both = 0;
  for (std::size_t k = 0; k < free.steps.size(); ++k) {
    const contact::ContactReport& choices = free.steps[k].choices;
    if (choices.grasps.empty() || choices.suction.status != contact::ContactStatus::kSuction) {
      continue;
    }
    ++both;
    const double best_epsilon =
        planner.Model(assembly.geometry(free.plan.steps[k].part)).RankedPair(0)->epsilon;
    const double grasp = contact::HoldScore(choices.grasps[0], best_epsilon);
    const double suction = contact::HoldScore(choices.suction, best_epsilon);
    EXPECT_EQ(free.plan.steps[k].contact.kind,
              suction > grasp ? PlanContact::Kind::kSuction : PlanContact::Kind::kGrasp)
        << "step " << k << ": grasp " << grasp << ", suction " << suction;
  }
  EXPECT_GT(both, 2u);
  const PipelineResult dear = plan_with(100, true);
  ASSERT_EQ(dear.status, PipelineResult::Status::kComplete) << dear.message;
  for (const PlanStep& step : dear.plan.steps) {
    EXPECT_EQ(tool(step.contact.kind), tool(dear.plan.steps[0].contact.kind));
  }
  const PipelineResult gripper_only = plan_with(0, false);
  for (const PlanStep& step : gripper_only.plan.steps) {
    EXPECT_NE(step.contact.kind, PlanContact::Kind::kSuction);
  }
  EXPECT_TRUE(gripper_only.plan.suction.empty());
  const nlohmann::json j = nlohmann::json::parse(PlanToJson(free.plan));
  EXPECT_EQ(j["tools"], nlohmann::json::array({"gripper", "suction"}));
  EXPECT_EQ(j["suction_cups"].size(), 2u);
  EXPECT_TRUE(j.contains("loads"));
}

// A 20 x 20 x 60 mm peg that goes 55 mm deep into a pocket, given lying on its side, for a cell
// with one suction cup. Lying, the cup holds it only by a side (an end is too close to the table
// for the flange), and a side is inside the pocket at the insertion; only the top end carries it
// in. So the plan turns it upright at its spot with the cup on a side, releases it, and picks it
// up again by its top end.
class RegraspTest : public ::testing::Test {
 protected:
  static geometry::TriangleMesh Slab(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
    return geometry::MakeBox(max - min).Transformed(
        Eigen::Isometry3d(Eigen::Translation3d(0.5 * (min + max))));
  }
  static geometry::Assembly MakePegInPocket() {
    std::vector<geometry::Part> parts(2);
    parts[0].id = "base";
    parts[0].mesh = Slab({-50, -50, 0}, {50, 50, 5});
    parts[0].mesh.Append(Slab({-50, -50, 5}, {-10.5, 50, 60}));
    parts[0].mesh.Append(Slab({10.5, -50, 5}, {50, 50, 60}));
    parts[0].mesh.Append(Slab({-10.5, -50, 5}, {10.5, -10.5, 60}));
    parts[0].mesh.Append(Slab({-10.5, 10.5, 5}, {10.5, 50, 60}));
    parts[1].id = "peg";
    parts[1].mesh = Slab({-10, -10, 5}, {10, 10, 65});
    // Lying along y, beside the base.
    Eigen::Isometry3d lying(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
    lying.translation() = Eigen::Vector3d(200, 35, 10) - lying.linear() * Eigen::Vector3d(0, 0, 35);
    parts[1].X_WP_rest = lying;
    return geometry::Assembly("peg", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1});
  }
  static PipelineOptions CupOnly() {
    PipelineOptions options;
    options.contact.use_gripper = false;
    options.contact.density = 200;  // the base weighs 0.12 kg, the peg 5 g
    contact::SuctionParams cup;
    cup.cup_radius = 6;
    cup.cup_height = 5;
    cup.stem_radius = 3;
    cup.stem_length = 60;
    cup.flange_radius = 16;  // wider than the peg: no hold on an end while it lies
    cup.flange_thickness = 8;
    cup.rated_force = 60;  // the base is held off its centre (the pocket)
    options.contact.suction = {cup};
    return options;
  }
};

TEST_F(RegraspTest, APegGivenLyingIsTurnedUprightAndPickedUpAgain) {
  const geometry::Assembly assembly = MakePegInPocket();
  BaseThenLift sequencer(80);
  const PipelineResult result = RunPipeline(assembly, sequencer, CupOnly());
  ASSERT_EQ(result.status, PipelineResult::Status::kComplete) << result.message;
  const PlanStep& peg = result.plan.steps[1];
  ASSERT_TRUE(peg.regrasp.has_value());
  // The turn starts at the given resting pose and ends at the placement, standing on an end (the
  // peg's long axis, its part-frame z, vertical), where the step's own path begins.
  EXPECT_TRUE(peg.regrasp->path.front().isApprox(*assembly.part(1).X_WP_rest, 1e-12));
  EXPECT_TRUE(peg.regrasp->path.back().isApprox(peg.regrasp->X_WP_place, 1e-12));
  EXPECT_TRUE(peg.path.front().isApprox(peg.regrasp->X_WP_place, 1e-12));
  EXPECT_NEAR(std::abs(peg.regrasp->X_WP_place.linear()(2, 2)), 1, 1e-9);
  // Two different holds: a side for the turn, the top end for the insertion.
  ASSERT_EQ(peg.regrasp->contact.kind, PlanContact::Kind::kSuction);
  ASSERT_EQ(peg.contact.kind, PlanContact::Kind::kSuction);
  const Eigen::Vector3d turn_normal = peg.regrasp->contact.normals_P[0];
  const Eigen::Vector3d insert_normal = peg.contact.normals_P[0];
  EXPECT_LT(std::abs(turn_normal.z()), 1e-6) << turn_normal.transpose();
  EXPECT_NEAR(insert_normal.z(), 1, 1e-6) << insert_normal.transpose();

  // The written plan verifies; a regrasp that moves the part between release and re-pick, or
  // leaves it where it cannot stand, does not.
  const assemble::testing::TempDir dir;
  const std::filesystem::path path = WritePlan(result.plan, dir.path());
  const VerifyReport ok = VerifyPlan(path);
  std::string violations;
  for (const Violation& v : ok.violations) violations += v.what + "\n";
  EXPECT_TRUE(ok.ok()) << violations;
  nlohmann::json j = nlohmann::json::parse(Slurp(path));
  ASSERT_TRUE(j["steps"][1].contains("regrasp"));
  nlohmann::json moved = j;
  moved["steps"][1]["regrasp"]["placement"][0][3] =
      moved["steps"][1]["regrasp"]["placement"][0][3].get<double>() + 3;
  moved["steps"][1]["regrasp"]["path"].back()[0][3] =
      moved["steps"][1]["regrasp"]["placement"][0][3];
  std::ofstream(path) << moved.dump(1);
  const VerifyReport shifted = VerifyPlan(path);
  bool says = false;
  for (const Violation& v : shifted.violations) {
    says |= v.what.find("does not start where the regrasp put the part down") != std::string::npos;
  }
  EXPECT_TRUE(says);
  nlohmann::json tipped = j;
  // Placed on its edge: a quarter turn about y of the standing placement... simply raised
  // 5 mm off the table, and tilted 30°, it neither lies on the table nor stands.
  Eigen::Isometry3d X_bad = result.plan.steps[1].regrasp->X_WP_place;
  X_bad.linear() =
      Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitY()).toRotationMatrix() * X_bad.linear();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c)
      tipped["steps"][1]["regrasp"]["placement"][r][c] = X_bad.matrix()(r, c);
  }
  std::ofstream(path) << tipped.dump(1);
  const VerifyReport fallen = VerifyPlan(path);
  bool off = false;
  for (const Violation& v : fallen.violations) {
    off |= v.what.find("regrasp placement") != std::string::npos;
  }
  EXPECT_TRUE(off);
}

// A peg sunk flush into a plate's hole (0.5 mm radial clearance), by a gripper-only cell: the
// fingers cannot follow it into the hole, so the gripper lets go where the hole has captured it
// and the pusher presses it home.
TEST(PressTest, APegSunkInAHoleIsGraspedThenPressedHomeAndVerified) {
  std::vector<geometry::Part> parts(2);
  parts[0].id = "plate";
  parts[0].mesh = geometry::MakePlateWithHole({100, 100, 20}, 10.5, 64);
  parts[1].id = "peg";
  parts[1].mesh = geometry::MakeCylinder(10, 20, 64);
  const geometry::Assembly assembly("press", std::move(parts), geometry::Units::kMillimeter,
                                    {0, 0, 1});
  BaseThenLift sequencer(60);
  PipelineOptions options;
  options.contact.suction.clear();
  const PipelineResult result = RunPipeline(assembly, sequencer, options);
  ASSERT_EQ(result.status, PipelineResult::Status::kComplete) << result.message;
  const PlanStep& peg = result.plan.steps[1];
  ASSERT_EQ(peg.contact.kind, PlanContact::Kind::kGrasp);
  ASSERT_TRUE(peg.contact.press.has_value());
  const PlanPress& press = *peg.contact.press;
  ASSERT_LT(press.from + 1, peg.path.size());
  // The release pose is in the path, straight above the assembled pose by the press length, with
  // the peg still in the hole; the pusher presses the top face down.
  const Eigen::Vector3d lift =
      peg.path[press.from].translation() - assembly.part(1).X_WP.translation();
  EXPECT_LT((lift - Eigen::Vector3d(0, 0, press.length)).norm(), 1e-6) << lift.transpose();
  EXPECT_GT(press.length, 1);
  EXPECT_LT(press.length, 20);
  EXPECT_NEAR(press.normal_P.z(), 1, 1e-6);
  EXPECT_LT(press.force_P.normalized().z(), -0.999);

  const assemble::testing::TempDir dir;
  const std::filesystem::path path = WritePlan(result.plan, dir.path());
  const auto says = [&](const nlohmann::json& plan, const std::string& what) {
    std::ofstream(path) << plan.dump(1);
    const VerifyReport report = VerifyPlan(path);
    std::string all;
    for (const Violation& v : report.violations) all += v.what + "\n";
    return all.find(what) != std::string::npos ? std::string() : "no \"" + what + "\" in:\n" + all;
  };
  const VerifyReport ok = VerifyPlan(path);
  std::string violations;
  for (const Violation& v : ok.violations) violations += v.what + "\n";
  EXPECT_TRUE(ok.ok()) << violations;
  const nlohmann::json j = nlohmann::json::parse(Slurp(path));
  ASSERT_TRUE(j["steps"][1]["contact"].contains("press"));
  // The whole path as a press: not straight.
  nlohmann::json early = j;
  early["steps"][1]["contact"]["press"]["from"] = 0;
  EXPECT_EQ(says(early, "the press is not one straight translation"), "");
  // ... and the path is still checked, with the grasp along all of it: its fingers reach the plate.
  EXPECT_EQ(says(early, "the gripper hits \"plate\""), "");
  // A press force pulling the peg out.
  nlohmann::json pulled = j;
  for (int i = 0; i < 3; ++i) {
    pulled["steps"][1]["contact"]["press"]["force"][i] =
        -pulled["steps"][1]["contact"]["press"]["force"][i].get<double>();
  }
  EXPECT_EQ(says(pulled, "the press force does not point along the press"), "");
  // Let go 40 mm higher up the same line: out of the hole, not captured.
  nlohmann::json high = j;
  high["steps"][1]["path"][press.from][2][3] =
      high["steps"][1]["path"][press.from][2][3].get<double>() + 40;
  EXPECT_EQ(says(high, "the part is not captured where the gripper lets go"), "");
  // A press whose release index is not an index: bad input, one line naming the field.
  nlohmann::json garbled = j;
  garbled["steps"][1]["contact"]["press"]["from"] = "x";
  std::ofstream(path) << garbled.dump(1);
  ASSEMBLE_EXPECT_THROWS_MESSAGE(VerifyPlan(path), InputError, "press.from: expected a path index");
  // Without the press the fingers follow the peg into the plate.
  nlohmann::json unpressed = j;
  unpressed["steps"][1]["contact"].erase("press");
  EXPECT_EQ(says(unpressed, "the gripper hits \"plate\""), "");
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
