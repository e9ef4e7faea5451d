#include "assemble/io/inspect.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "assemble/geometry/primitives.h"
#include "tests/test_util.h"

namespace assemble::io {
namespace {

using geometry::MakeBox;
using testing::TempDir;
using testing::WriteObj;

InspectReport InspectBoxes(double x_offset) {
  TempDir dir;
  WriteObj(MakeBox({1, 1, 1}), dir / "a.obj");
  WriteObj(MakeBox({1, 1, 1}).Transformed(Eigen::Isometry3d(Eigen::Translation3d(x_offset, 0, 0))),
           dir / "b.obj");
  WriteObj(MakeBox({1, 1, 1}).Transformed(Eigen::Isometry3d(Eigen::Translation3d(0, 5, 0))),
           dir / "far.obj");
  return Inspect(LoadAssembly(dir.path()));
}

TEST(InspectTest, TouchingPartsAreReportedAsTouching) {
  const InspectReport report = InspectBoxes(1.0);
  EXPECT_TRUE(report.usable());
  ASSERT_EQ(report.parts.size(), 3u);
  EXPECT_TRUE(report.parts[0].watertight);
  EXPECT_NEAR(report.parts[0].volume, 1, 1e-12);
  ASSERT_EQ(report.contacts.size(), 1u);
  EXPECT_EQ(report.contacts[0].a, "a");
  EXPECT_EQ(report.contacts[0].b, "b");
  EXPECT_FALSE(report.contacts[0].interpenetrating);
}

TEST(InspectTest, SmallGapCountsAsTouchingLargeGapDoesNot) {
  EXPECT_EQ(InspectBoxes(1.0 + 1e-5).contacts.size(), 1u);  // diagonal ~5.2: tolerance 5e-4
  EXPECT_TRUE(InspectBoxes(1.01).contacts.empty());
}

TEST(InspectTest, ShallowOverlapIsAWarningDeepOverlapIsAnError) {
  const InspectReport shallow = InspectBoxes(0.95);  // 0.05 deep, under 10% of 1 (and 1% of 5.3)
  EXPECT_TRUE(shallow.usable());
  ASSERT_EQ(shallow.contacts.size(), 1u);
  EXPECT_TRUE(shallow.contacts[0].interpenetrating);
  EXPECT_NEAR(shallow.contacts[0].penetration_depth, 0.05, 0.005);
  ASSERT_EQ(shallow.warnings.size(), 1u);

  const InspectReport deep = InspectBoxes(0.8);  // 0.2 deep
  EXPECT_FALSE(deep.usable());
  EXPECT_NE(deep.problem.find("parts 'a' and 'b' interpenetrate by"), std::string::npos)
      << deep.problem;
}

TEST(InspectTest, TextAndJsonReports) {
  const InspectReport report = InspectBoxes(1.0);
  const std::string text = FormatInspectReport(report);
  EXPECT_NE(text.find("3 parts"), std::string::npos);
  EXPECT_NE(text.find("usable: yes"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(InspectReportToJson(report));
  EXPECT_EQ(j["format"], "assemble-inspect/1");
  EXPECT_EQ(j["parts"].size(), 3u);
  EXPECT_EQ(j["contacts"][0]["kind"], "touch");
  EXPECT_EQ(j["usable"], true);
}

}  // namespace
}  // namespace assemble::io
