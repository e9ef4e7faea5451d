#include "assemble/dataset/writer.h"

#include <algorithm>
#include <numeric>
#include <set>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "assemble/dataset/blueprint.h"
#include "assemble/dataset/shard.h"
#include "assemble/io/atomic_file.h"

namespace assemble::dataset {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::uint64_t SplitMix64Finalise(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

bool IsShardName(const std::string& name) {
  return (name.starts_with("train-") || name.starts_with("test-")) && name.ends_with(".h5");
}

}  // namespace

std::uint64_t IdHash(const std::string& text) {
  std::uint64_t h = 0xCBF29CE484222325ull;  // FNV-1a 64 offset basis
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001B3ull;  // FNV prime
  }
  return SplitMix64Finalise(h);
}

std::uint64_t BlueprintSeed(std::uint64_t seed, const std::string& id) {
  return SplitMix64Finalise(IdHash(id) + seed * 0x9E3779B97F4A7C15ull);
}

std::size_t TestCount(std::size_t num_blueprints, std::optional<std::size_t> requested) {
  if (requested) return std::min(*requested, num_blueprints);
  return std::min<std::size_t>(500, num_blueprints / 10);
}

std::vector<bool> TestSplit(const std::vector<std::string>& ids, std::size_t test_count) {
  std::vector<std::size_t> order(ids.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<std::uint64_t> hashes;
  for (const std::string& id : ids) hashes.push_back(IdHash(id));
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return hashes[a] != hashes[b] ? hashes[a] < hashes[b] : ids[a] < ids[b];
  });
  std::vector<bool> is_test(ids.size(), false);
  for (std::size_t k = 0; k < std::min(test_count, ids.size()); ++k) is_test[order[k]] = true;
  return is_test;
}

std::vector<WrittenBlueprint> WriteDataset(const fs::path& dir, const DatasetContents& contents) {
  ASSEMBLE_THROW_UNLESS(std::is_sorted(contents.ids.begin(), contents.ids.end()) &&
                            std::adjacent_find(contents.ids.begin(), contents.ids.end()) ==
                                contents.ids.end(),
                        "dataset ids must be sorted and unique");
  ASSEMBLE_THROW_UNLESS(contents.shard_blueprints > 0, "shard_blueprints must be positive");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create the folder: {}", dir.string(), ec.message()));
  const fs::path index_path = dir / internal::kIndexFile;
  fs::remove(index_path, ec);
  if (ec) throw InputError(fmt::format("{}: cannot remove the old index: {}", index_path.string(), ec.message()));

  const std::vector<bool> is_test = TestSplit(contents.ids, contents.test_count);
  std::vector<WrittenBlueprint> written(contents.ids.size());
  json entries = json::array();
  for (std::size_t k = 0; k < contents.ids.size(); ++k) entries.push_back(json::object());
  std::vector<std::string> shard_names;
  for (const bool test_split : {false, true}) {
    std::vector<std::size_t> members;
    for (std::size_t k = 0; k < contents.ids.size(); ++k) {
      if (is_test[k] == test_split) members.push_back(k);
    }
    const std::string split = test_split ? "test" : "train";
    for (std::size_t begin = 0, shard_number = 0; begin < members.size();
         begin += contents.shard_blueprints, ++shard_number) {
      const std::size_t end = std::min(members.size(), begin + contents.shard_blueprints);
      std::vector<BlueprintRecord> records;
      for (std::size_t m = begin; m < end; ++m) {
        BlueprintRecord record = contents.load(members[m]);
        ASSEMBLE_THROW_UNLESS(record.id == contents.ids[members[m]],
                              "loaded blueprint '{}' for id '{}'", record.id, contents.ids[members[m]]);
        records.push_back(std::move(record));
      }
      std::vector<const BlueprintRecord*> pointers;
      for (const BlueprintRecord& record : records) pointers.push_back(&record);
      const std::string name = fmt::format("{}-{:05d}.h5", split, shard_number);
      internal::WriteShard(dir / name, pointers, split);
      for (std::size_t m = begin; m < end; ++m) {
        const BlueprintRecord& record = records[m - begin];
        const std::size_t k = members[m];
        WrittenBlueprint& w = written[k];
        w.id = record.id;
        w.num_parts = record.num_parts;
        w.num_sequences = record.num_sequences;
        w.num_samples = MakeSamples(record, 0).size();
        w.is_test = test_split;
        entries[k] = {{"id", record.id},
                      {"family", record.family},
                      {"num_parts", record.num_parts},
                      {"num_sequences", record.num_sequences},
                      {"num_samples", w.num_samples},
                      {"split", split},
                      {"shard", shard_names.size()},
                      {"row", m - begin}};
      }
      shard_names.push_back(name);
    }
  }
  json failed = json::array();
  for (const BlueprintFailure& f : contents.failures) {
    failed.push_back({{"id", f.id}, {"source", f.source}, {"reason", f.reason}, {"message", f.message}});
  }
  json index;
  index["format"] = internal::kIndexFormat;
  index["options"] = json::parse(contents.options_json);
  index["split"] = {{"rule", "the test_count blueprints with the smallest (IdHash(id), id) are test"},
                    {"test_count", std::count(is_test.begin(), is_test.end(), true)}};
  index["shards"] = shard_names;
  index["blueprints"] = std::move(entries);
  index["failed"] = std::move(failed);
  io::WriteFileAtomically(index_path, index.dump(1) + "\n");

  // Shards of an earlier write that this index does not name.
  const std::set<std::string> keep(shard_names.begin(), shard_names.end());
  std::vector<fs::path> stale;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if ((IsShardName(name) && !keep.count(name)) ||
        (internal::IsShardTemporary(it->path()) && IsShardName(name.substr(0, name.find(".h5") + 3)))) {
      stale.push_back(it->path());
    }
  }
  for (const fs::path& path : stale) {
    std::error_code ignored;
    fs::remove(path, ignored);
  }
  return written;
}

}  // namespace assemble::dataset
