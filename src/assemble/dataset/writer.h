#pragma once

// Writing a finished dataset folder: the train/test split, the shards and index.json (layout in
// docs/formats.md). Used by the dataset builder at the end of a run (rank 0 under MPI).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "assemble/dataset/reader.h"
#include "assemble/dataset/sample.h"

namespace assemble::dataset {

/// FNV-1a 64-bit hash of `text` followed by the SplitMix64 finaliser: the split and seed hash,
/// written out in docs/formats.md so that Python can recompute it.
std::uint64_t IdHash(const std::string& text);

/// The seed of one blueprint: SplitMix64 finaliser of (IdHash(id) + seed · 0x9E3779B97F4A7C15).
std::uint64_t BlueprintSeed(std::uint64_t seed, const std::string& id);

/// How many blueprints are held out: `requested` (capped at the corpus) when given, else 500 or
/// a tenth of the corpus (rounded down) when that is smaller.
std::size_t TestCount(std::size_t num_blueprints, std::optional<std::size_t> requested);

/// The split rule: the `test_count` blueprints with the smallest (IdHash(id), id) are the test
/// set. Returns is_test per id, in the order given.
std::vector<bool> TestSplit(const std::vector<std::string>& ids, std::size_t test_count);

struct DatasetContents {
  /// Every finished blueprint, sorted by id, unique.
  std::vector<std::string> ids;
  /// Loads the record of ids[k] (called once per id, in shard order, so that only one shard's
  /// records are in memory at a time).
  std::function<BlueprintRecord(std::size_t)> load;
  std::vector<BlueprintFailure> failures;
  std::string options_json = "{}";  ///< stored as the index's "options"
  std::size_t test_count = 0;       ///< from TestCount
  std::size_t shard_blueprints = 1024;
};

/// What WriteDataset stored for one blueprint.
struct WrittenBlueprint {
  std::string id;
  std::uint32_t num_parts = 0;
  double num_sequences = 0;
  std::size_t num_samples = 0;
  bool is_test = false;
};

/// Writes `dir`/{train,test}-NNNNN.h5 and then `dir`/index.json. The old index is removed first
/// and the new one renamed into place last, so a folder with an index is always complete and
/// consistent (a killed write leaves no index; the next run writes it again). Shards of an
/// earlier write that the new index does not name are removed. Returns one entry per id.
std::vector<WrittenBlueprint> WriteDataset(const std::filesystem::path& dir,
                                           const DatasetContents& contents);

}  // namespace assemble::dataset
