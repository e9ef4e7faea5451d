// Runs the `assemble` executable as a user would and checks exit codes and messages.
#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "assemble/geometry/primitives.h"
#include "tests/test_util.h"

namespace assemble {
namespace {

using testing::CommandResult;
using testing::Assemble;
using testing::ExpectBadInput;
using testing::RunCommand;
using testing::TempDir;

TEST(CliTest, InspectTheBundledExample) {
  TempDir dir;
  const CommandResult r =
      RunCommand(Assemble("inspect " + (testing::SourceDir() / "examples" / "beam").string() + " --json " +
                   (dir / "out" / "report.json").string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("beam (plain-folder), 5 parts"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("usable: yes"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(testing::ReadFile(dir / "out" / "report.json"));
  EXPECT_EQ(j["parts"].size(), 5u);
  EXPECT_EQ(j["units"], "unknown");
}

// train, eval and plan --sequencer past run in assemble-learn (assemble carries no libtorch).
// A build configured with ASSEMBLE_BUILD_LEARN=OFF (CI's sanitizer build) has no assemble-learn:
// there only the missing-binary half applies.
TEST(CliTest, LearnedVerbsRunInTheLearnBinary) {
  if (ASSEMBLE_HAS_LEARN) {
    const CommandResult help = RunCommand(Assemble("train --help"));
    EXPECT_EQ(help.exit_code, 0) << help.err;
    EXPECT_NE(help.out.find("Usage: assemble train"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("--epochs"), std::string::npos) << help.out;  // the real options
  }
  // Without assemble-learn beside it: one clear line, exit 2.
  TempDir dir;
  std::filesystem::copy_file(ASSEMBLE_BINARY, dir / "assemble");
  std::filesystem::permissions(dir / "assemble", std::filesystem::perms::owner_all);
  for (const std::string& args : {std::string(" eval model.pt data"),
                                  " plan " + (testing::SourceDir() / "examples" / "beam").string() +
                                      " --sequencer past -o " + (dir / "out").string()}) {
    const CommandResult r = RunCommand((dir / "assemble").string() + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out << r.err;
    EXPECT_NE(r.err.find("assemble-learn"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(CliTest, UnitsOverrideIsReported) {
  const CommandResult r = RunCommand(Assemble("inspect --units cm " + (testing::SourceDir() / "examples" / "beam").string()));
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("units      cm"), std::string::npos) << r.out;
}

TEST(CliTest, BadInputsExitTwoWithOneLine) {
  TempDir dir;
  ExpectBadInput(RunCommand(Assemble("inspect " + (dir / "missing").string())), "no such file or folder");
  ExpectBadInput(RunCommand(Assemble("inspect " + dir.path().string())), "no mesh files in the folder");
  testing::WriteObj(geometry::MakeBox({1, 1, 1}), dir / "a.obj");
  ExpectBadInput(RunCommand(Assemble("inspect " + dir.path().string())), "at least two parts");
  testing::WriteFile(dir / "b.obj", std::string("\x00\x01\x02garbage\xff", 12));
  ExpectBadInput(RunCommand(Assemble("inspect " + dir.path().string())), "b.obj");
  testing::WriteObj(geometry::MakeBox({1, 1, 1}), dir / "b.obj");
  ExpectBadInput(RunCommand(Assemble("inspect --units furlong " + dir.path().string())), "--units");
  ExpectBadInput(RunCommand(Assemble("inspect --up 0,0,0 " + dir.path().string())), "--up");
  ExpectBadInput(RunCommand(Assemble("inspect --max-triangles 5 " + dir.path().string())),
                 "more than the limit of 5");
}

TEST(CliTest, InterpenetratingPartsAreUnusable) {
  TempDir dir;
  testing::WriteObj(geometry::MakeBox({1, 1, 1}), dir / "a.obj");
  testing::WriteObj(geometry::MakeBox({1, 1, 1}).Transformed(
                        Eigen::Isometry3d(Eigen::Translation3d(0.5, 0, 0))),
                    dir / "b.obj");
  const CommandResult r = RunCommand(Assemble("inspect " + dir.path().string() + " --json " +
                                       (dir / "r.json").string()));
  ExpectBadInput(r, "parts 'a' and 'b' interpenetrate by");
  EXPECT_NE(r.out.find("usable: no"), std::string::npos);
  // The JSON report is still written, complete.
  EXPECT_EQ(nlohmann::json::parse(testing::ReadFile(dir / "r.json"))["usable"], false);
}

TEST(CliTest, DisassembleTheBundledExample) {
  TempDir dir;
  const CommandResult r = RunCommand(Assemble(
      "disassemble --all " + (testing::SourceDir() / "examples" / "beam").string() + " --json " +
      (dir / "d.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("status     solved"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(testing::ReadFile(dir / "d.json"));
  EXPECT_EQ(j["format"], "assemble-disassembly/1");
  EXPECT_EQ(j["sequence"].size(), 5u);
  EXPECT_EQ(j["removals"].size(), 4u);
  EXPECT_GT(j["enumeration"]["num_sequences"].get<double>(), 0);
  // The base part (first in assembly order) is the one that stays.
  EXPECT_EQ(j["sequence"][0], j["removal_order"][4]);
  for (const auto& removal : j["removals"]) {
    EXPECT_GE(removal["path"].size(), 2u);
    EXPECT_EQ(removal["path"][0].size(), 4u);
  }
}

TEST(CliTest, DisassembleExitsOneWhenNoSequenceExists) {
  TempDir dir;
  // Two square rings linked like chain links.
  const geometry::TriangleMesh ring = geometry::MakeTube(6, 10, 2, 4);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translate(Eigen::Vector3d(8, 0, 0));
  X.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  testing::WriteObj(ring, dir / "a.obj");
  testing::WriteObj(ring.Transformed(X), dir / "b.obj");
  const CommandResult r = RunCommand(Assemble("disassemble --no-physics " + dir.path().string()));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("no feasible disassembly sequence"), std::string::npos) << r.err;
  ExpectBadInput(RunCommand(Assemble("disassemble " + (dir / "nothing").string())),
                 "no such file or folder");
}

TEST(CliTest, DisassembleCountsCageProofsAndNoCageGivesTheSameGraph) {
  // An item shut in a box by a lid: proved caged until the lid is off
  // (RemovalOptions::cage_proofs).
  TempDir dir;
  for (const auto& [name, mesh] : testing::ItemInClosedBox(0)) {
    testing::WriteObj(mesh, dir / (name + ".obj"));
  }
  const auto run = [&](const std::string& flags, const std::string& json) {
    const CommandResult r = RunCommand(Assemble("disassemble --all " + flags + " " +
                                                dir.path().string() + " --json " +
                                                (dir / json).string()));
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return nlohmann::json::parse(testing::ReadFile(dir / json));
  };
  const nlohmann::json with = run("", "with.json");
  const nlohmann::json without = run("--no-cage", "without.json");
  EXPECT_GT(with["stats"]["cage_proofs"].get<int>(), 0);
  EXPECT_EQ(without["stats"]["cage_proofs"].get<int>(), 0);
  EXPECT_LT(with["stats"]["simulations"].get<int>(), without["stats"]["simulations"].get<int>());
  EXPECT_EQ(with["enumeration"], without["enumeration"]);
  EXPECT_EQ(with["sequence"], without["sequence"]);
}

TEST(CliTest, DisassembleWithContactsReportsAContactPerRemoval) {
  TempDir dir;
  const std::string beam = (testing::SourceDir() / "examples" / "beam").string();
  const CommandResult r = RunCommand(Assemble("disassemble --contacts --mu 0.3 " + beam + " --json " +
                                              (dir / "d.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("removals rejected by the contact check (mu 0.3"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(testing::ReadFile(dir / "d.json"));
  ASSERT_EQ(j["removals"].size(), 4u);
  for (const auto& removal : j["removals"]) {
    const std::string kind = removal["contact"]["kind"];
    EXPECT_TRUE(kind == "grasp" || kind == "suction" || kind == "push")
        << removal["contact"].dump();
    if (kind == "grasp") {
      EXPECT_EQ(removal["contact"]["points"].size(), 2u);
      EXPECT_GT(removal["contact"]["quality"].get<double>(), 0);
    }
  }
  EXPECT_GE(j["stats"]["exec_rejections"].get<int>(), 0);
  // A gripper file, and its errors.
  // Nothing fits a 0.05 opening (the beam's thinnest part is 1.15 thick): pushes only, or no
  // sequence; either way the planner ran with the file's gripper.
  testing::WriteFile(dir / "g.json", R"({"max_opening": 0.05, "min_opening": 0.01})");
  const CommandResult tiny = RunCommand(Assemble("disassemble --contacts --gripper " +
                                                 (dir / "g.json").string() + " " + beam));
  EXPECT_TRUE(tiny.exit_code == 0 || tiny.exit_code == 1) << tiny.out << tiny.err;
  EXPECT_NE(tiny.out.find("0 grasps"), std::string::npos) << tiny.out;
  testing::WriteFile(dir / "bad.json", R"({"max_opening": "wide"})");
  ExpectBadInput(RunCommand(Assemble("disassemble --contacts --gripper " + (dir / "bad.json").string() +
                                     " " + beam)),
                 "field 'max_opening'");
  EXPECT_EQ(RunCommand(Assemble("disassemble --mu 0.3 " + beam)).exit_code, 2);  // needs --contacts
  // A tool file: a suction-only cell (a cup narrower than the beam's 1.27 wide bars) lifts every
  // part by suction.
  testing::WriteFile(dir / "cup.json", R"({"tools": [{"kind": "suction", "cup_radius": 0.4}]})");
  const CommandResult cup = RunCommand(
      Assemble("disassemble --contacts --tools " + (dir / "cup.json").string() + " " + beam));
  EXPECT_EQ(cup.exit_code, 0) << cup.out << cup.err;
  EXPECT_NE(cup.out.find("0 grasps, 7 suction holds, 0 pushes accepted"), std::string::npos)
      << cup.out;
  // Bad tool files: one line naming the file and the problem, exit 2.
  const std::pair<const char*, const char*> bad_tools[] = {
      {R"({"tools": [{"kind": "suction"}]})", "needs its 'cup_radius'"},
      {R"({"tools": [{"kind": "gripper", "max_opening": -1}]})", "max_opening"},
      {R"({"tools": [{"kind": "suction", "cup_radius": 1, "stem_length": -3}]})", "stem_length"},
      {R"({"tools": [{"kind": "vacuum-gripper", "cup_radius": 1}]})", "unknown tool kind"},
      {R"({"tools": []})", "no tools"},
  };
  for (const auto& [text, what] : bad_tools) {
    testing::WriteFile(dir / "bad-tools.json", text);
    ExpectBadInput(RunCommand(Assemble("plan " + beam + " -o " + (dir / "never").string() +
                                       " --tools " + (dir / "bad-tools.json").string())),
                   what);
    EXPECT_FALSE(std::filesystem::exists(dir / "never" / "plan.json"));
  }
}

TEST(CliTest, ContactsListsRankedGraspsAndThePushFallback) {
  TempDir dir;
  const std::string beam = (testing::SourceDir() / "examples" / "beam").string();
  const CommandResult r =
      RunCommand(Assemble("contacts " + beam + " --part 2 --top 3 --json " + (dir / "c.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("rank"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("push "), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(testing::ReadFile(dir / "c.json"));
  EXPECT_EQ(j["format"], "assemble-contacts/1");
  EXPECT_EQ(j["motion"]["part"], "2");
  EXPECT_GT(j["motion"]["path"].size(), 1u);
  ASSERT_GE(j["grasps"].size(), 1u);
  ASSERT_LE(j["grasps"].size(), 3u);
  double previous = 1e300;
  for (const auto& g : j["grasps"]) {
    EXPECT_EQ(g["kind"], "grasp");
    EXPECT_EQ(g["points"].size(), 2u);
    const double epsilon = g["quality"];
    EXPECT_GT(epsilon, 0);
    EXPECT_LE(epsilon, previous);  // best first
    previous = epsilon;
  }
  EXPECT_EQ(j["best"], j["grasps"][0]);
  const std::string push = j["push"]["kind"];
  EXPECT_TRUE(push == "push" || (push == "none" && j["push"].contains("reason"))) << j["push"].dump();
  // The base part has no removal motion: its grasps are listed at the assembled pose.
  const nlohmann::json d = [&] {
    const CommandResult seq = RunCommand(Assemble("disassemble " + beam + " --json " +
                                                  (dir / "d.json").string()));
    EXPECT_EQ(seq.exit_code, 0) << seq.err;
    return nlohmann::json::parse(testing::ReadFile(dir / "d.json"));
  }();
  const std::string base = d["sequence"][0];
  const CommandResult b = RunCommand(Assemble("contacts " + beam + " --part " + base));
  EXPECT_EQ(b.exit_code, 0) << b.out << b.err;
  EXPECT_NE(b.out.find("base part"), std::string::npos) << b.out;
  EXPECT_TRUE(j["motion"]["contact_checked_sequence"].get<bool>());
  // --unchecked-sequence: the removal from the first sequence found without the contact check.
  const CommandResult u = RunCommand(Assemble(
      "contacts " + beam + " --part 2 --unchecked-sequence --json " + (dir / "u.json").string()));
  ASSERT_EQ(u.exit_code, 0) << u.out << u.err;
  const nlohmann::json uj = nlohmann::json::parse(testing::ReadFile(dir / "u.json"));
  EXPECT_FALSE(uj["motion"]["contact_checked_sequence"].get<bool>());
  EXPECT_GT(uj["motion"]["path"].size(), 1u);
  ExpectBadInput(RunCommand(Assemble("contacts " + beam + " --part nosuch")), "no part 'nosuch'");
  EXPECT_EQ(RunCommand(Assemble("contacts " + beam + " --part 2 --top 0")).exit_code, 2);
  EXPECT_EQ(RunCommand(Assemble("contacts " + beam)).exit_code, 2);  // --part is required
}

TEST(CliTest, UsageErrorsExitTwo) {
  EXPECT_EQ(RunCommand(Assemble("")).exit_code, 2);
  EXPECT_EQ(RunCommand(Assemble("frobnicate")).exit_code, 2);
  EXPECT_EQ(RunCommand(Assemble("inspect")).exit_code, 2);
  const CommandResult help = RunCommand(Assemble("inspect --help"));
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--max-triangles"), std::string::npos);
}

}  // namespace
}  // namespace assemble
