#include "assemble/contact/suction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "assemble/common/error.h"
#include "assemble/contact/contact_planner.h"
#include "assemble/contact/tools.h"
#include "assemble/geometry/primitives.h"
#include "tests/contact/contact_test_util.h"

namespace assemble::contact {
namespace {

using testing::Box;
using testing::MakeAssembly;
using testing::StraightMotion;
using testing::Translation;

// A 10 mm cup (0.5 mm compliance) sized in millimetres, rated 60 kPa.
SuctionCup MillimetreCup() {
  SuctionParams params;
  params.cup_radius = 10;
  params.compliance = 0.5;
  params.cup_height = 8;
  params.stem_radius = 4;
  params.stem_length = 60;
  params.flange_radius = 15;
  params.flange_thickness = 10;
  return ResolveSuctionCup(params, 200, 1e-3, 0.02);
}

bool SealsAt(const geometry::Assembly& assembly, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
             const SuctionCup& cup, double* worst = nullptr) {
  const Eigen::Isometry3d X_PC = SuctionFrame(p, n);
  const std::vector<Eigen::Vector2d> points = SealTestPoints(cup);
  const geometry::SignedDistanceField::Query sdf(assembly.geometry(0).sdf());
  const bool field =
      Seals(sdf, X_PC, points, cup.compliance + assembly.geometry(0).sdf().voxel_size());
  const bool mesh =
      SealsOnMesh(assembly.geometry(0).collision_mesh(), X_PC, points, cup.compliance, worst);
  // The field's test (with a voxel of slack) never rejects what the exact one accepts.
  if (mesh) {
    EXPECT_TRUE(field);
  }
  return mesh;
}

TEST(SuctionTest, TheRatedForceIsPressureTimesTheLipArea) {
  const SuctionCup cup = MillimetreCup();
  EXPECT_NEAR(cup.vacuum_force, 60000 * std::numbers::pi * 0.01 * 0.01, 1e-9);
  SuctionParams rated;
  rated.rated_force = 12;
  EXPECT_EQ(ResolveSuctionCup(rated, 1, 1, 1e-4).vacuum_force, 12);
}

TEST(SuctionTest, SealsOnAPlateButNotAcrossAnEdgeOrAHole) {
  // A 100 x 100 x 5 mm plate (x from -75 to 25) with a 6 mm hole at (-25, 0): the cup (r = 10)
  // seals on the top face, not with its lip over the edge, and not over the hole.
  geometry::TriangleMesh plate = geometry::MakePlateWithHole({100, 100, 5}, 3, 32);
  plate = plate.Transformed(Translation(-25, 0, 0));  // the hole at x = -25
  const auto assembly = MakeAssembly({{"plate", plate}});
  const SuctionCup cup = MillimetreCup();
  const Eigen::Vector3d up(0, 0, 1);
  double worst = -1;
  EXPECT_TRUE(SealsAt(assembly, {10, 0, 2.5}, up, cup, &worst));
  EXPECT_LT(worst, 1e-6);
  EXPECT_FALSE(SealsAt(assembly, {-70 + 45, 0, 2.5}, up, cup));  // centred over the hole
  EXPECT_FALSE(SealsAt(assembly, {-25 + 12, 0, 2.5}, up, cup));  // the lip across the hole
  EXPECT_FALSE(SealsAt(assembly, {5, 45, 2.5}, up, cup));        // the lip over the edge
  EXPECT_TRUE(SealsAt(assembly, {5, 38, 2.5}, up, cup));         // just inside the edge
}

TEST(SuctionTest, SealsOnAGentleCurveWithinTheCompliance) {
  // On a cylinder of radius R the lip's plane leaves the surface by r²/(2R) at the rim: R = 200
  // gives 0.25 mm (within 0.5), R = 50 gives 1 mm (not).
  const SuctionCup cup = MillimetreCup();
  for (const auto& [radius, seals] : {std::pair{200.0, true}, std::pair{50.0, false}}) {
    SCOPED_TRACE(radius);
    const auto assembly = MakeAssembly({{"drum", geometry::MakeCylinder(radius, 100, 720)}});
    EXPECT_EQ(SealsAt(assembly, {radius, 0, 0}, {1, 0, 0}, cup), seals);
  }
}

TEST(SuctionTest, UtilisationGrowsWithTheWeightAndItsLever) {
  const SuctionCup cup = MillimetreCup();                             // 18.8 N
  const Eigen::Isometry3d X_PC = SuctionFrame({0, 0, 5}, {0, 0, 1});  // on top, pulling up
  HeldLoad load;
  load.mass_kg = 0.5;
  load.metres_per_unit = 1e-3;
  load.load_factor = 1;
  const Eigen::Vector3d down(0, 0, -1);
  // Straight pull: S m g / F_v.
  EXPECT_NEAR(SuctionUtilisation(cup, X_PC, load, down), 2 * 0.5 * 9.81 / cup.vacuum_force, 1e-9);
  // The centre of mass 20 mm to the side: a moment that lifts the lip.
  load.center_of_mass_P = {20, 0, 0};
  const double tilted = SuctionUtilisation(cup, X_PC, load, down);
  EXPECT_NEAR(tilted, 2 * (0.5 * 9.81 + 2 * 0.5 * 9.81 * 0.02 / 0.01) / cup.vacuum_force, 1e-9);
  // Held from the side (the weight along the lip's plane): friction, S m g / μ.
  load.center_of_mass_P = {0, 0, 5};
  EXPECT_NEAR(SuctionUtilisation(cup, X_PC, load, {1, 0, 0}),
              2 * 0.5 * 9.81 / 0.5 / cup.vacuum_force, 1e-9);
  // A weight that presses the part onto the cup needs nothing but friction.
  EXPECT_LE(SuctionUtilisation(cup, X_PC, load, {0, 0, 1}), 0);
}

// A panel lying flat on the table, wider both ways than the hand opens: no grasp can take it, a
// cup on its top face can, and a part too heavy for the cup cannot be lifted by it.
class FlatPanelTest : public ::testing::Test {
 protected:
  FlatPanelTest() : assembly_(MakeAssembly({{"panel", Box({-150, -100, 0}, {150, 100, 4})}})) {}

  ContactQuery Lift() const {
    ContactQuery q;
    q.part = &assembly_.geometry(0);
    q.motion_W = StraightMotion({0, 0, 80});
    q.table_height = 0;
    return q;
  }
  static ContactOptions Cell(double rated_force) {
    ContactOptions options;
    options.gripper.max_opening = 120;  // narrower than the panel both ways
    options.suction = {SuctionParams{}};
    options.suction[0].cup_radius = 15;
    options.suction[0].rated_force = rated_force;
    options.metres_per_unit = 1e-3;
    return options;
  }
  geometry::Assembly assembly_;
};

TEST_F(FlatPanelTest, OnlyTheSuctionCupCanCarryIt) {
  // 300 x 200 x 4 mm at 1000 kg/m³: 0.24 kg, 2.35 N; with the load factor 1.5 and S = 2, 7.1 N.
  const ContactPlanner planner(Cell(50), 360);
  const ContactReport report = planner.Report(Lift(), 3);
  EXPECT_TRUE(report.grasps.empty());
  ASSERT_EQ(report.suction.status, ContactStatus::kSuction) << report.suction.reason;
  EXPECT_EQ(report.best.status, ContactStatus::kSuction);
  // On the top face, facing up, within the lip's radius of the edge at most.
  EXPECT_NEAR(report.suction.points_W[0].z(), 4, 1e-6);
  EXPECT_NEAR(report.suction.normals_W[0].z(), 1, 1e-6);
  // The pull plus the lever of the centre of mass (d from the cup's axis) lifting the lip.
  const double d = report.suction.points_W[0].head<2>().norm() * 1e-3;
  EXPECT_NEAR(report.suction.utilisation, 2 * 1.5 * 0.24 * 9.81 * (1 + 2 * d / 0.015) / 50, 1e-3);
  // The best of the top face: no sample on it nearer the centre.
  for (std::size_t k = 0; k < planner.Model(assembly_.geometry(0)).samples().size(); ++k) {
    const geometry::SurfaceSamples& samples = planner.Model(assembly_.geometry(0)).samples();
    if (samples.normals[k].z() > 0.99) {
      EXPECT_GE(samples.points[k].head<2>().norm(), 1e3 * d - 1e-9);
    }
  }
  EXPECT_NEAR(report.suction.quality, 1 - report.suction.utilisation, 1e-12);

  // Without the cup: nothing holds it (the push is refused too: it only slides on the table).
  ContactOptions gripper_only = Cell(50);
  gripper_only.suction.clear();
  const ContactResult none = ContactPlanner(gripper_only, 360).Plan(Lift());
  EXPECT_NE(none.status, ContactStatus::kGrasp);
  EXPECT_NE(none.status, ContactStatus::kSuction);
}

TEST_F(FlatPanelTest, APartTooHeavyForTheCupIsNotLifted) {
  ContactOptions options = Cell(5);  // 5 N rated against 7.1 N needed
  options.use_gripper = false;
  const ContactPlanner planner(options, 360);
  const ContactResult r = planner.Plan(Lift());
  EXPECT_EQ(r.status, ContactStatus::kNone);
  // Only a cup under the panel, which the weight presses on, would hold it; the table is there.
  std::size_t below = 0;
  for (const Eigen::Vector3d& n : planner.Model(assembly_.geometry(0)).samples().normals) {
    below += n.z() < -0.99;
  }
  EXPECT_LE(r.suction_candidates, below);
  EXPECT_NE(r.reason.find("collide"), std::string::npos) << r.reason;
  // Without the table in the way, nothing holds it from above or the side: the message says the
  // weight is too much wherever the cup goes.
  ContactQuery hanging = Lift();
  hanging.table_height.reset();
  hanging.motion_W = {
      Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX())),
      Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                        Eigen::Translation3d(0, 0, -80))};
  // Upside down, then also the right way up: no point holds at both.
  hanging.motion_W.push_back(Translation(0, 0, 100));
  const ContactResult heavy = planner.Plan(hanging);
  EXPECT_EQ(heavy.status, ContactStatus::kNone);
  EXPECT_NE(heavy.reason.find("cannot hold the part's weight"), std::string::npos) << heavy.reason;
  // Lighter parts are: the same panel at a tenth of the density.
  options.density = 100;
  EXPECT_EQ(ContactPlanner(options, 360).Plan(Lift()).status, ContactStatus::kSuction);
}

TEST_F(FlatPanelTest, TheCupMustClearStaticParts) {
  // A lid resting on the panel's whole top face: no cup fits on it, and the bottom is on the
  // table.
  const auto covered = MakeAssembly({{"panel", Box({-150, -100, 0}, {150, 100, 4})},
                                     {"lid", Box({-160, -110, 4.01}, {160, 110, 10})}});
  ContactOptions options = Cell(50);
  options.use_gripper = false;
  ContactQuery q;
  q.part = &covered.geometry(0);
  q.motion_W = StraightMotion({0, 0, 0.001}, 1);
  q.obstacles = {{&covered.geometry(1).collision_mesh(), Eigen::Isometry3d::Identity()}};
  q.table_height = 0;
  const ContactResult r = ContactPlanner(options, 360).Plan(q);
  EXPECT_EQ(r.status, ContactStatus::kNone) << "held at " << r.points_W[0].transpose();
}

TEST(SuctionTest, TheCellNeedsATool) {
  ContactOptions options;
  options.use_gripper = false;
  options.suction.clear();
  EXPECT_THROW(ContactPlanner(options, 1), InputError);
}

// ---- tool files ----

std::string ToolError(const std::string& text) {
  try {
    ParseToolsJson(text, "cell.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ToolFileTest, ReadsBothToolsAndTheCell) {
  const ContactOptions options = ParseToolsJson(R"({
    "format": "assemble-tools/1",
    "tools": [{"kind": "gripper", "max_opening": 0.08, "mu": 0.4},
              {"kind": "suction", "cup_radius": 0.015, "rated_force": 40, "safety_factor": 3}],
    "density": 7850, "acceleration": 2, "tool_change_cost": 1})",
                                                "cell.json");
  EXPECT_TRUE(options.use_gripper);
  EXPECT_EQ(options.gripper.max_opening, 0.08);
  EXPECT_EQ(options.gripper.mu, 0.4);
  ASSERT_EQ(options.suction.size(), 1u);
  EXPECT_EQ(options.suction[0].cup_radius, 0.015);
  EXPECT_EQ(options.suction[0].rated_force, 40);
  EXPECT_EQ(options.suction[0].safety_factor, 3);
  EXPECT_EQ(options.density, 7850);
  EXPECT_EQ(options.acceleration, 2);
  EXPECT_EQ(options.tool_change_cost, 1);
  // A kind not listed is not in the cell.
  const ContactOptions cup_only =
      ParseToolsJson(R"({"tools": [{"kind": "suction", "cup_radius": 5}]})", "cell.json");
  EXPECT_FALSE(cup_only.use_gripper);
  EXPECT_EQ(cup_only.suction.size(), 1u);
  // A cup changer: several cups.
  const ContactOptions changer = ParseToolsJson(
      R"({"tools": [{"kind": "suction", "cup_radius": 5}, {"kind": "suction", "cup_radius": 20}]})",
      "cell.json");
  ASSERT_EQ(changer.suction.size(), 2u);
  EXPECT_EQ(changer.suction[1].cup_radius, 20);
}

TEST(ToolFileTest, BadFilesNameTheFileAndTheProblem) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"tools": []})", "no tools"},
      {R"({"density": 1000})", "no tools"},
      {R"({"tools": [{"kind": "magnet"}]})", "unknown tool kind \"magnet\""},
      {R"({"tools": [{"max_opening": 1}]})", "\"kind\""},
      {R"({"tools": [{"kind": "suction"}]})", "needs its 'cup_radius'"},
      {R"({"tools": [{"kind": "gripper"}]})", "needs its 'max_opening'"},
      {R"({"tools": [{"kind": "suction", "cup_radius": -2}]})",
       "'cup_radius': expected a positive"},
      {R"({"tools": [{"kind": "gripper", "max_opening": 0}]})", "max_opening"},
      {R"({"tools": [{"kind": "suction", "cup_radius": 1, "stem_length": -1}]})", "stem_length"},
      {R"({"tools": [{"kind": "suction", "cup_radius": 1, "safety_factor": 0.5}]})",
       "safety_factor"},
      {R"({"tools": [{"kind": "suction", "cup_radius": 1, "size": 3}]})",
       "unknown suction cup field 'size'"},
      {R"({"tools": [{"kind": "gripper", "max_opening": 1}, {"kind": "gripper", "max_opening": 2}]})",
       "a second gripper"},
      {R"({"tools": [{"kind": "suction", "cup_radius": 1}], "density": -3})", "density"},
      {R"({"format": "other/1", "tools": [{"kind": "suction", "cup_radius": 1}]})", "format"},
      {R"([1, 2])", "expected a JSON object"},
      {R"({"tools": )", "not valid JSON"},
  };
  for (const auto& [text, expected] : cases) {
    SCOPED_TRACE(text);
    const std::string error = ToolError(text);
    EXPECT_EQ(error.rfind("cell.json", 0), 0u) << error;
    EXPECT_NE(error.find(expected), std::string::npos) << error;
  }
}

TEST(ToolFileTest, ResolvingRefusesInconsistentSizes) {
  SuctionParams params;
  params.cup_radius = 1;
  params.compliance = 2;  // not below the radius
  EXPECT_THROW(ResolveSuctionCup(params, 10, 1, 1e-3), InputError);
  params.compliance = 0.1;
  params.stem_radius = 3;  // wider than the cup
  EXPECT_THROW(ResolveSuctionCup(params, 10, 1, 1e-3), InputError);
}

}  // namespace
}  // namespace assemble::contact
