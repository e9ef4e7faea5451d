// `assemble dataset` as a user runs it: bad input, a run killed with SIGKILL and resumed, and a
// two-rank MPI run, each compared with an uninterrupted single-process run.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "assemble/dataset/reader.h"
#include "tests/dataset/corpus_util.h"
#include "tests/test_util.h"

namespace assemble::dataset {
namespace {

namespace fs = std::filesystem;
using namespace testing_corpus;
using testing::CommandResult;
using testing::Assemble;
using testing::ExpectBadInput;
using testing::RunCommand;

TEST(DatasetCliTest, BadInputExitsTwoWithOneLine) {
  testing::TempDir dir;
  const std::string out = " -o " + (dir / "out").string();
  ExpectBadInput(RunCommand(Assemble("dataset " + (dir / "missing").string() + out)),
                 "missing: no such corpus folder");
  WriteBlueprint(dir / "corpus" / "cup2", CupPeg(false));
  const std::string corpus = (dir / "corpus").string();
  ExpectBadInput(RunCommand(Assemble("dataset " + corpus + out + " --time-limit -3")),
                 "--time-limit");
  ExpectBadInput(RunCommand(Assemble("dataset " + corpus + out + " --part-points 0")),
                 "--part-points");
  ExpectBadInput(RunCommand(Assemble("dataset " + corpus + out + " --test-count -2")),
                 "--test-count");
  // Options CLI11 cannot parse are usage errors: exit 2 too.
  EXPECT_EQ(RunCommand(Assemble("dataset " + corpus + out + " --threads many")).exit_code, 2);
  // A negative count is refused, not read as the largest unsigned value (no limit at all).
  for (const std::string option : {"--max-simulations", "--max-states", "--threads"}) {
    const CommandResult r = RunCommand(Assemble("dataset " + corpus + out + " " + option + " -1"));
    EXPECT_EQ(r.exit_code, 2) << option;
    EXPECT_NE(r.err.find(option + ": expected a whole number >= 0, got -1"), std::string::npos)
        << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "options.json"));
  EXPECT_EQ(RunCommand(Assemble("dataset " + corpus)).exit_code, 2);  // no -o
  // An unreadable blueprint description stops the run before any work.
  testing::WriteFile(dir / "corpus" / "cup2" / "blueprint.json", "{\"family\": [");
  ExpectBadInput(RunCommand(Assemble("dataset " + corpus + out)), "blueprint.json: malformed JSON");
  EXPECT_FALSE(fs::exists(dir / "out" / "index.json"));
}

// A corpus that takes some seconds, so that a run can be killed midway.
class DatasetCliSlowTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    for (int k = 0; k < 4; ++k) {
      WriteBlueprint(Corpus() / fmt::format("cup3_{}", k), CupPeg(true, 3.0 * k));
      WriteBlueprint(Corpus() / fmt::format("cup2_{}", k), CupPeg(false, 3.0 * k));
    }
    WriteBrokenBlueprint(Corpus() / "broken");
    reference_ = RunCommand(
        Assemble("dataset " + Corpus().string() + " -o " + Reference().string() + Options()));
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path Corpus() { return dir_->path() / "corpus"; }
  static fs::path Reference() { return dir_->path() / "reference"; }
  static std::string Options() {
    return " --threads 1 --target-points 256 --part-points 64 --test-count 2 --seed 5";
  }

  static void ExpectSameAsReference(const fs::path& out) {
    ASSERT_EQ(reference_.exit_code, 0) << reference_.err;
    const Dataset a = Dataset::Open(Reference());
    const Dataset b = Dataset::Open(out);
    ASSERT_EQ(a.num_blueprints(), 8u);
    ASSERT_EQ(b.num_blueprints(), a.num_blueprints());
    for (std::size_t k = 0; k < a.num_blueprints(); ++k) {
      const BlueprintRecord& x = a.blueprint(k);
      const BlueprintRecord& y = b.blueprint(k);
      EXPECT_EQ(x.id, y.id);
      EXPECT_EQ(x.target, y.target) << x.id;
      for (std::size_t i = 0; i < x.part_clouds.size(); ++i)
        EXPECT_EQ(x.part_clouds[i], y.part_clouds.at(i)) << x.id;
      EXPECT_EQ(x.feasible_states, y.feasible_states) << x.id;
      EXPECT_EQ(x.next_parts, y.next_parts) << x.id;
      EXPECT_EQ(a.is_test(k), b.is_test(k)) << x.id;
    }
    const std::vector<Sample> sa = a.samples(Split::kAll), sb = b.samples(Split::kAll);
    ASSERT_EQ(sa.size(), sb.size());
    for (std::size_t k = 0; k < sa.size(); ++k) {
      EXPECT_EQ(sa[k].blueprint, sb[k].blueprint);
      EXPECT_EQ(sa[k].assembled, sb[k].assembled);
      EXPECT_EQ(sa[k].labels, sb[k].labels);
    }
    ASSERT_EQ(b.failures().size(), 1u);
    EXPECT_EQ(b.failures()[0].id, "broken");
    // Nothing temporary left behind.
    for (const auto& entry : fs::recursive_directory_iterator(out)) {
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    }
  }

  static testing::TempDir* dir_;
  static CommandResult reference_;
};
testing::TempDir* DatasetCliSlowTest::dir_ = nullptr;
CommandResult DatasetCliSlowTest::reference_;

TEST_F(DatasetCliSlowTest, UninterruptedRunPrintsTheSummary) {
  ASSERT_EQ(reference_.exit_code, 0) << reference_.err;
  EXPECT_NE(reference_.out.find("blueprints  8 done, 1 failed (load 1)"), std::string::npos)
      << reference_.out;
  EXPECT_NE(reference_.out.find("| <= 3 steps | 8 |"), std::string::npos) << reference_.out;
  EXPECT_NE(reference_.out.find("split       train 6 blueprints"), std::string::npos)
      << reference_.out;
  EXPECT_NE(reference_.out.find("blueprints/s"), std::string::npos);
  // A rerun finds everything finished.
  const CommandResult again = RunCommand(
      Assemble("dataset " + Corpus().string() + " -o " + Reference().string() + Options()));
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("0 finished, 9 already finished"), std::string::npos) << again.out;
}

TEST_F(DatasetCliSlowTest, KilledRunResumesToTheSameSamples) {
  const fs::path out = dir_->path() / "killed";
  const std::string command =
      Assemble("dataset " + Corpus().string() + " -o " + out.string() + Options());
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + command + " >/dev/null 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once two blueprints are finished.
  std::size_t finished = 0;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(300)) {
    finished = 0;
    std::error_code ec;
    for (fs::directory_iterator it(out / "work", ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.find(".tmp") == std::string::npos &&
          (name.ends_with(".h5") || name.ends_with(".failed.json"))) {
        ++finished;
      }
    }
    if (finished >= 2) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it could be killed";
  ASSERT_GE(finished, 2u);
  ASSERT_LT(finished, 9u) << "every blueprint finished before the kill";
  EXPECT_FALSE(fs::exists(out / "index.json"));
  const CommandResult resumed = RunCommand(command);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("already finished"), std::string::npos) << resumed.out;
  ExpectSameAsReference(out);
}

TEST_F(DatasetCliSlowTest, TwoMpiRanksEqualOneProcess) {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "mpirun is not installed (apt-get install openmpi-bin): MPI run not tested";
  }
  const fs::path out = dir_->path() / "mpi";
  // As root Open MPI needs the two ALLOW variables; 2 ranks on fewer cores need oversubscribe;
  // keep its transports on loopback and shared memory (DEPENDENCIES.md Part 2 §6).
  const std::string env =
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
      "OMPI_MCA_rmaps_base_oversubscribe=1 "
      "OMPI_MCA_btl=self,vader OMPI_MCA_oob_tcp_if_include=lo OMPI_MCA_btl_tcp_if_include=lo ";
  const CommandResult r =
      RunCommand(env + "mpirun -n 2 " +
                 Assemble("dataset " + Corpus().string() + " -o " + out.string() + Options()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 processes"), std::string::npos) << r.out;
  ExpectSameAsReference(out);
}

}  // namespace
}  // namespace assemble::dataset
