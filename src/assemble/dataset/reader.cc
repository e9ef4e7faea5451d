#include "assemble/dataset/reader.h"

#include <algorithm>
#include <bit>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "assemble/dataset/blueprint.h"
#include "assemble/dataset/shard.h"

namespace assemble::dataset {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json ReadIndex(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": no dataset index here (is this an `assemble dataset` output folder?)");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: malformed JSON: {}", path.string(), e.what()));
  }
}

}  // namespace

const char* ToString(Split split) {
  switch (split) {
    case Split::kTrain: return "train";
    case Split::kTest: return "test";
    case Split::kAll: return "all";
  }
  return "?";
}

Dataset Dataset::Open(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": no such dataset folder");
  const fs::path index_path = dir / internal::kIndexFile;
  const json index = ReadIndex(index_path);
  const auto fail = [&](const std::string& what) -> void {
    throw InputError(fmt::format("{}: {}", index_path.string(), what));
  };
  Dataset dataset;
  dataset.dir_ = dir;
  try {
    if (!index.is_object() || index.value("format", "") != internal::kIndexFormat) {
      fail(fmt::format("not a dataset index (format is not {})", internal::kIndexFormat));
    }
    const std::vector<std::string> shards = index.at("shards").get<std::vector<std::string>>();
    dataset.options_json_ = index.at("options").dump();
    // Read each shard once, then place its records where the index says.
    std::vector<std::vector<BlueprintRecord>> shard_records;
    for (const std::string& name : shards) {
      if (name.find('/') != std::string::npos || name.empty()) fail("bad shard name '" + name + "'");
      shard_records.push_back(internal::ReadShard(dir / name));
    }
    std::vector<std::vector<bool>> taken(shard_records.size());
    for (std::size_t s = 0; s < shard_records.size(); ++s) taken[s].assign(shard_records[s].size(), false);
    for (const json& entry : index.at("blueprints")) {
      const std::string id = entry.at("id").get<std::string>();
      const std::size_t shard = entry.at("shard").get<std::size_t>();
      const std::size_t row = entry.at("row").get<std::size_t>();
      const std::string split = entry.at("split").get<std::string>();
      if (split != "train" && split != "test") fail(fmt::format("blueprint {}: split '{}'", id, split));
      if (shard >= shard_records.size() || row >= shard_records[shard].size() || taken[shard][row]) {
        fail(fmt::format("blueprint {}: shard {} row {} does not exist or is used twice", id, shard, row));
      }
      taken[shard][row] = true;
      BlueprintRecord& record = shard_records[shard][row];
      if (record.id != id) {
        throw InputError(fmt::format("{}: row {} holds blueprint '{}' but {} says '{}'",
                                     (dir / shards[shard]).string(), row, record.id,
                                     internal::kIndexFile, id));
      }
      dataset.records_.push_back(std::move(record));
      dataset.is_test_.push_back(split == "test");
    }
    for (const json& entry : index.at("failed")) {
      dataset.failures_.push_back({entry.at("id").get<std::string>(), entry.value("source", ""),
                                   entry.at("reason").get<std::string>(),
                                   entry.value("message", "")});
    }
  } catch (const json::exception& e) {
    fail(fmt::format("malformed index: {}", e.what()));
  }
  return dataset;
}

const BlueprintRecord& Dataset::blueprint(std::size_t index) const {
  ASSEMBLE_THROW_UNLESS(index < records_.size(), "blueprint index {} out of range (dataset has {})",
                        index, records_.size());
  return records_[index];
}

bool Dataset::is_test(std::size_t index) const {
  ASSEMBLE_THROW_UNLESS(index < records_.size(), "blueprint index {} out of range (dataset has {})",
                        index, records_.size());
  return is_test_[index];
}

std::vector<Sample> Dataset::samples(Split split) const {
  std::vector<Sample> all;
  for (std::size_t b = 0; b < records_.size(); ++b) {
    if ((split == Split::kTrain && is_test_[b]) || (split == Split::kTest && !is_test_[b])) continue;
    std::vector<Sample> some = MakeSamples(records_[b], static_cast<std::uint32_t>(b));
    all.insert(all.end(), std::make_move_iterator(some.begin()), std::make_move_iterator(some.end()));
  }
  return all;
}

std::optional<std::size_t> Dataset::find(const std::string& id) const {
  // Records are sorted by id (the writer's order), so a binary search suffices.
  const auto it = std::lower_bound(records_.begin(), records_.end(), id,
                                   [](const BlueprintRecord& r, const std::string& x) { return r.id < x; });
  if (it == records_.end() || it->id != id) return std::nullopt;
  return static_cast<std::size_t>(it - records_.begin());
}

DatasetStatistics Dataset::statistics() const {
  DatasetStatistics stats;
  stats.blueprints = records_.size();
  stats.failed_blueprints = failures_.size();
  for (std::size_t b = 0; b < records_.size(); ++b) {
    const BlueprintRecord& record = records_[b];
    (is_test_[b] ? stats.test_blueprints : stats.train_blueprints) += 1;
    stats.sequences += record.num_sequences;
    stats.max_parts = std::max<std::size_t>(stats.max_parts, record.num_parts);
    const PartBits all = record.num_parts >= 64 ? ~PartBits{0} : (PartBits{1} << record.num_parts) - 1;
    for (std::size_t k = 0; k < record.feasible_states.size(); ++k) {
      const std::size_t remaining = std::popcount(all & ~record.feasible_states[k]);
      if (remaining == 0) continue;
      (is_test_[b] ? stats.test_samples : stats.train_samples) += 1;
      if (record.num_parts == 2) ++stats.pose_only_samples;
      stats.labels += remaining;
      stats.positive_labels += std::popcount(record.next_parts[k] & ~record.feasible_states[k]);
    }
  }
  return stats;
}

}  // namespace assemble::dataset
