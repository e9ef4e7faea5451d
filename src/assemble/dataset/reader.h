#pragma once

// Reading a dataset written by `assemble dataset` (layout in docs/formats.md) for training.
// Plain types only: no HDF5 here.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "assemble/dataset/sample.h"

namespace assemble::dataset {

enum class Split { kTrain, kTest, kAll };
const char* ToString(Split split);

/// A blueprint the writer gave up on, with why ("load", "no_sequence", "time_limit",
/// "state_limit", "error") and the one-line message.
struct BlueprintFailure {
  std::string id;
  std::string source;  ///< the blueprint folder as given on the command line
  std::string reason;
  std::string message;
};

struct DatasetStatistics {
  std::size_t blueprints = 0;
  std::size_t train_blueprints = 0;
  std::size_t test_blueprints = 0;
  std::size_t failed_blueprints = 0;
  std::size_t train_samples = 0;
  std::size_t test_samples = 0;
  std::size_t pose_only_samples = 0;  ///< of all samples, those of two-part blueprints
  double sequences = 0;               ///< feasible assembly sequences over all blueprints
  std::size_t labels = 0;             ///< (sample, remaining part) pairs over all samples
  std::size_t positive_labels = 0;    ///< of those, the ones with y = 1
  std::size_t max_parts = 0;
};

/// A whole dataset held in memory: every record of every shard the index lists, in the index's
/// order (sorted by blueprint id). Immutable after Open, so safe to read from many threads.
class Dataset {
 public:
  /// Reads `dir`/index.json and every shard it names. Throws InputError naming the file when the
  /// folder, the index or a shard is missing, malformed or disagrees with the index.
  static Dataset Open(const std::filesystem::path& dir);

  std::size_t num_blueprints() const { return records_.size(); }
  /// Throws PreconditionError when `index` >= num_blueprints().
  const BlueprintRecord& blueprint(std::size_t index) const;
  bool is_test(std::size_t index) const;
  /// One sample per stored feasible partial assembly of each blueprint in the split, blueprints
  /// in index order (MakeSamples); Sample::blueprint indexes blueprint().
  std::vector<Sample> samples(Split split) const;
  /// The index of the blueprint with this id, if any.
  std::optional<std::size_t> find(const std::string& id) const;
  /// Blueprints the writer recorded as failed (not in blueprint()).
  const std::vector<BlueprintFailure>& failures() const { return failures_; }
  DatasetStatistics statistics() const;
  const std::filesystem::path& dir() const { return dir_; }
  /// Options the dataset was written with, as the index's "options" object (JSON text).
  const std::string& options_json() const { return options_json_; }

 private:
  std::filesystem::path dir_;
  std::vector<BlueprintRecord> records_;
  std::vector<bool> is_test_;
  std::vector<BlueprintFailure> failures_;
  std::string options_json_;
};

}  // namespace assemble::dataset
