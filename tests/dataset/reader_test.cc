#include "assemble/dataset/reader.h"

#include <algorithm>
#include <map>

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/common/rng.h"
#include "assemble/dataset/blueprint.h"
#include "assemble/dataset/shard.h"
#include "assemble/dataset/writer.h"
#include "tests/test_util.h"

namespace assemble::dataset {
namespace {

namespace fs = std::filesystem;

// A record with random contents (the storage does not care what the numbers mean), states taken
// from a random set of partial assemblies.
BlueprintRecord RandomRecord(const std::string& id, std::uint32_t parts, std::uint64_t seed) {
  Rng rng(seed);
  BlueprintRecord record;
  record.id = id;
  record.family = seed % 2 ? "gear" : "real";
  record.units = "mm";
  record.num_parts = parts;
  record.target.resize(static_cast<Eigen::Index>(40 + seed % 7), 6);
  for (Eigen::Index k = 0; k < record.target.size(); ++k) record.target.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
  for (std::uint32_t i = 0; i < parts; ++i) {
    PointCloud cloud(static_cast<Eigen::Index>(10 + i), 6);
    for (Eigen::Index k = 0; k < cloud.size(); ++k) cloud.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
    record.part_clouds.push_back(cloud);
    PoseVector pose;
    for (int k = 0; k < 6; ++k) pose[k] = static_cast<float>(rng.Uniform(-2, 2));
    record.poses.push_back(pose);
  }
  const PartBits all = (PartBits{1} << parts) - 1;
  record.feasible_states.push_back(0);
  for (int k = 0; k < 5; ++k) record.feasible_states.push_back(rng.UniformIndex(all));  // never all
  std::sort(record.feasible_states.begin(), record.feasible_states.end());
  record.feasible_states.erase(std::unique(record.feasible_states.begin(), record.feasible_states.end()),
                               record.feasible_states.end());
  for (PartBits state : record.feasible_states) {
    record.next_parts.push_back((rng.Next() & all & ~state) | (PartBits{1} << std::countr_one(state)));
  }
  record.num_sequences = static_cast<double>(1 + seed % 11);
  return record;
}

void ExpectSameRecord(const BlueprintRecord& a, const BlueprintRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.family, b.family);
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.num_parts, b.num_parts);
  EXPECT_EQ(a.target, b.target);
  ASSERT_EQ(a.part_clouds.size(), b.part_clouds.size());
  for (std::size_t i = 0; i < a.part_clouds.size(); ++i) {
    EXPECT_EQ(a.part_clouds[i], b.part_clouds[i]) << a.id << " part " << i;
    EXPECT_EQ(a.poses[i], b.poses[i]) << a.id << " part " << i;
  }
  EXPECT_EQ(a.feasible_states, b.feasible_states);
  EXPECT_EQ(a.next_parts, b.next_parts);
  EXPECT_EQ(a.num_sequences, b.num_sequences);
}

std::vector<BlueprintRecord> SomeRecords(std::size_t count) {
  std::vector<BlueprintRecord> records;
  for (std::size_t k = 0; k < count; ++k) {
    records.push_back(RandomRecord(fmt::format("bp{:03d}", k), static_cast<std::uint32_t>(2 + k % 5), 100 + k));
  }
  return records;
}

DatasetContents Contents(const std::vector<BlueprintRecord>& records, std::size_t test_count,
                         std::size_t shard_blueprints) {
  DatasetContents contents;
  for (const BlueprintRecord& r : records) contents.ids.push_back(r.id);
  contents.load = [&records](std::size_t k) { return records[k]; };
  contents.failures.push_back({"broken", "corpus/broken", "load", "corpus/broken/a.obj: bad face"});
  contents.options_json = R"({"seed": 3})";
  contents.test_count = test_count;
  contents.shard_blueprints = shard_blueprints;
  return contents;
}

TEST(ShardTest, RoundTripsRecordsExactly) {
  testing::TempDir dir;
  const std::vector<BlueprintRecord> records = SomeRecords(4);
  std::vector<const BlueprintRecord*> pointers;
  for (const BlueprintRecord& r : records) pointers.push_back(&r);
  internal::WriteShard(dir / "s.h5", pointers, "train");
  const std::vector<BlueprintRecord> back = internal::ReadShard(dir / "s.h5");
  ASSERT_EQ(back.size(), records.size());
  for (std::size_t k = 0; k < records.size(); ++k) ExpectSameRecord(records[k], back[k]);
  // No temporary left behind.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1u);
}

TEST(ShardTest, EmptyRecordPartsRoundTrip) {
  testing::TempDir dir;
  BlueprintRecord record = RandomRecord("x", 3, 1);
  record.feasible_states.clear();
  record.next_parts.clear();
  record.target.resize(0, 6);
  internal::WriteShard(dir / "s.h5", {&record}, "");
  ExpectSameRecord(record, internal::ReadShard(dir / "s.h5").at(0));
}

TEST(ShardTest, BadFilesNameTheFile) {
  testing::TempDir dir;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(internal::ReadShard(dir / "none.h5"), InputError, "none.h5: no such");
  testing::WriteFile(dir / "junk.h5", "not hdf5 at all");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(internal::ReadShard(dir / "junk.h5"), InputError, "junk.h5: not an HDF5");
  // A truncated shard.
  const BlueprintRecord record = RandomRecord("x", 3, 1);
  internal::WriteShard(dir / "ok.h5", {&record}, "");
  const std::string bytes = testing::ReadFile(dir / "ok.h5");
  testing::WriteFile(dir / "cut.h5", bytes.substr(0, bytes.size() / 2));
  ASSEMBLE_EXPECT_THROWS_MESSAGE(internal::ReadShard(dir / "cut.h5"), InputError, "cut.h5:");
}

TEST(DatasetTest, RoundTripThroughWriterAndReader) {
  testing::TempDir dir;
  const std::vector<BlueprintRecord> records = SomeRecords(11);
  const std::vector<WrittenBlueprint> written = WriteDataset(dir.path(), Contents(records, 3, 4));
  ASSERT_EQ(written.size(), records.size());
  const Dataset dataset = Dataset::Open(dir.path());
  ASSERT_EQ(dataset.num_blueprints(), records.size());
  std::size_t tests = 0;
  for (std::size_t b = 0; b < records.size(); ++b) {
    ExpectSameRecord(records[b], dataset.blueprint(b));
    EXPECT_EQ(dataset.is_test(b), written[b].is_test);
    tests += dataset.is_test(b);
    EXPECT_EQ(dataset.find(records[b].id), b);
  }
  EXPECT_EQ(tests, 3u);
  EXPECT_FALSE(dataset.find("nope").has_value());
  // Samples equal MakeSamples of what was written, with dataset indices.
  std::vector<Sample> expected_train, expected_test;
  for (std::size_t b = 0; b < records.size(); ++b) {
    for (Sample& s : MakeSamples(records[b], static_cast<std::uint32_t>(b))) {
      (dataset.is_test(b) ? expected_test : expected_train).push_back(s);
    }
  }
  const auto same = [](const std::vector<Sample>& a, const std::vector<Sample>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (a[k].blueprint != b[k].blueprint || a[k].assembled != b[k].assembled ||
          a[k].remaining != b[k].remaining || a[k].labels != b[k].labels ||
          a[k].pose_only != b[k].pose_only) {
        return false;
      }
    }
    return true;
  };
  EXPECT_TRUE(same(dataset.samples(Split::kTrain), expected_train));
  EXPECT_TRUE(same(dataset.samples(Split::kTest), expected_test));
  EXPECT_EQ(dataset.samples(Split::kAll).size(), expected_train.size() + expected_test.size());
  const DatasetStatistics stats = dataset.statistics();
  EXPECT_EQ(stats.train_samples, expected_train.size());
  EXPECT_EQ(stats.test_samples, expected_test.size());
  EXPECT_EQ(stats.test_blueprints, 3u);
  EXPECT_EQ(stats.failed_blueprints, 1u);
  ASSERT_EQ(dataset.failures().size(), 1u);
  EXPECT_EQ(dataset.failures()[0].reason, "load");
  EXPECT_EQ(dataset.options_json(), R"({"seed":3})");
  // Two-part blueprints are pose-only.
  for (const Sample& s : dataset.samples(Split::kAll)) {
    EXPECT_EQ(s.pose_only, dataset.blueprint(s.blueprint).num_parts == 2);
  }
  // 8 train blueprints in shards of 4, 3 test in one.
  EXPECT_TRUE(fs::exists(dir / "train-00001.h5"));
  EXPECT_TRUE(fs::exists(dir / "test-00000.h5"));
  EXPECT_FALSE(fs::exists(dir / "train-00002.h5"));

  // Rewriting with bigger shards removes the stale ones and still reads back the same.
  WriteDataset(dir.path(), Contents(records, 3, 100));
  EXPECT_FALSE(fs::exists(dir / "train-00001.h5"));
  const Dataset again = Dataset::Open(dir.path());
  ASSERT_EQ(again.num_blueprints(), records.size());
  for (std::size_t b = 0; b < records.size(); ++b) {
    ExpectSameRecord(records[b], again.blueprint(b));
    EXPECT_EQ(again.is_test(b), dataset.is_test(b));
  }
}

TEST(DatasetTest, SplitRuleIsTheHashOrder) {
  std::vector<std::string> ids;
  for (int k = 0; k < 50; ++k) ids.push_back(fmt::format("{:06d}", k));
  const std::vector<bool> split = TestSplit(ids, 7);
  EXPECT_EQ(std::count(split.begin(), split.end(), true), 7);
  // Every test id hashes below every train id.
  std::uint64_t max_test = 0, min_train = UINT64_MAX;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    (split[k] ? max_test : min_train) =
        split[k] ? std::max(max_test, IdHash(ids[k])) : std::min(min_train, IdHash(ids[k]));
  }
  EXPECT_LT(max_test, min_train);
  // Independent of the order the ids come in.
  std::vector<std::string> reversed(ids.rbegin(), ids.rend());
  const std::vector<bool> split_reversed = TestSplit(reversed, 7);
  for (std::size_t k = 0; k < ids.size(); ++k) EXPECT_EQ(split[k], split_reversed[ids.size() - 1 - k]);
  // Known answers, computed with the Python snippet in docs/formats.md.
  EXPECT_EQ(IdHash(""), 0xf52a15e9a9b5e89bull);
  EXPECT_EQ(IdHash("beam"), 0xba2835664c107c8cull);
  EXPECT_EQ(TestCount(20000, std::nullopt), 500u);
  EXPECT_EQ(TestCount(1234, std::nullopt), 123u);
  EXPECT_EQ(TestCount(5, std::nullopt), 0u);
  EXPECT_EQ(TestCount(5, 9), 5u);
  EXPECT_NE(BlueprintSeed(1, "a"), BlueprintSeed(2, "a"));
  EXPECT_NE(BlueprintSeed(1, "a"), BlueprintSeed(1, "b"));
}

TEST(DatasetTest, BadFoldersNameTheFile) {
  testing::TempDir dir;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Dataset::Open(dir / "missing"), InputError, "missing: no such dataset folder");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Dataset::Open(dir.path()), InputError, "index.json: no dataset index");
  testing::WriteFile(dir / "index.json", "{\"format\": ");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Dataset::Open(dir.path()), InputError, "index.json: malformed JSON");
  testing::WriteFile(dir / "index.json", R"({"format": "something-else"})");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Dataset::Open(dir.path()), InputError, "not a dataset index");
  const std::vector<BlueprintRecord> records = SomeRecords(3);
  WriteDataset(dir.path(), Contents(records, 1, 10));
  fs::remove(dir / "train-00000.h5");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Dataset::Open(dir.path()), InputError, "train-00000.h5: no such shard");
}

}  // namespace
}  // namespace assemble::dataset
