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
#include "assemble/plan/viewer.h"
#include "tests/test_util.h"

namespace assemble::plan {
namespace {

Eigen::Isometry3d At(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

// A 40 mm base plate and a block that sits on it; the block rests beside the plate first.
struct Fixture {
  explicit Fixture(geometry::Assembly a) : assembly(std::move(a)) { plan.assembly = &assembly; }
  geometry::Assembly assembly;
  Plan plan;
};

std::unique_ptr<Fixture> MakeFixture() {
  std::vector<geometry::Part> parts(2);
  parts[0].id = "plate";
  parts[0].mesh = geometry::MakeBox({40, 40, 4});
  parts[0].X_WP = At(0, 0, 2);
  parts[1].id = "block \"A\"";  // an id that needs escaping and a safe file name
  parts[1].mesh = geometry::MakeBox({10, 10, 10});
  parts[1].X_WP = At(0, 0, 9);
  auto f = std::make_unique<Fixture>(
      geometry::Assembly("demo", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1}));
  Plan& plan = f->plan;
  plan.X_WP_rest = {At(0, 0, 2), At(40, 0, 5)};
  plan.sequence = {0, 1};
  PlanStep base;
  base.part = 0;
  base.path = {At(0, 0, 2), At(0, 0, 2)};
  PlanStep block;
  block.part = 1;
  block.statics = {0};
  for (int i = 0; i <= 10; ++i) {
    const double t = i / 10.0;
    block.path.push_back(At(40 * (1 - t), 0, 5 + 20 * std::sin(M_PI * t) + 4 * t));
  }
  block.insertion_start = 8;
  block.contact.kind = PlanContact::Kind::kGrasp;
  block.contact.points_P = {{0, -5, 0}, {0, 5, 0}};
  block.contact.normals_P = {{0, -1, 0}, {0, 1, 0}};
  block.contact.quality = 0.12;
  block.path_length = PathLength(f->assembly.part(1), block.path);
  plan.steps = {base, block};
  return f;
}

std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(PlanTest, WritesPlanJsonAndMeshesThatReadBack) {
  const auto f = MakeFixture();
  const testing::TempDir dir;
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
  const auto f = MakeFixture();
  // ASSEMBLE_VIEWER_FIXTURE: where to leave the page for the browser test (viewer_browser_test).
  const char* fixture = std::getenv("ASSEMBLE_VIEWER_FIXTURE");
  const testing::TempDir dir;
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
