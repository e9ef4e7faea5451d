#pragma once

// `assemble dataset`: many blueprints -> every feasible sequence of each -> training records,
// resumable, in parallel (TBB) and across processes (MPI, see mpi_driver.h). Plain types only.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "assemble/dataset/sample.h"
#include "assemble/disassembly/removal.h"

namespace assemble::dataset {

struct BuildOptions {
  std::vector<std::filesystem::path> corpus;  ///< assembly folders or folders of them
  std::filesystem::path out;
  std::uint64_t seed = 1;
  double time_limit_s = 120;  ///< per blueprint, for the enumeration
  std::size_t max_states = 200000;
  /// Pushes simulated per blueprint before it fails with `work_limit` (0: no limit). Unlike the
  /// time limit, the same blueprint stops at the same point on any machine and thread count
  /// (PlannerOptions::max_simulations).
  std::size_t max_simulations = 0;
  std::optional<std::size_t> test_count;  ///< default: TestCount's rule
  std::size_t target_points = 1024;
  std::size_t part_points = 512;
  std::size_t max_samples_per_blueprint = 0;  ///< 0: every feasible partial assembly
  std::size_t threads = 0;                    ///< 0: every core
  std::size_t shard_blueprints = 1024;
  /// The removal oracle's second push from where a push stopped (RemovalOptions::chain_pushes);
  /// false reproduces the labels of datasets made before it existed.
  bool chain_pushes = true;
  /// Screw pushes only about axes a part is nearly round about below 1
  /// (RemovalOptions::max_screw_anisotropy; `--round-screws-only` sets 0.1).
  double max_screw_anisotropy = disassembly::RemovalOptions{}.max_screw_anisotropy;
  bool show_progress = false;  ///< progress bar on a terminal
};

/// Throws InputError (naming the option) for values out of range.
void ValidateOptions(const BuildOptions& options);

/// One blueprint of the corpus.
struct BlueprintSource {
  std::string id;  ///< the folder's name, unique in the corpus
  std::filesystem::path folder;
  std::string family = "real";  ///< from `folder`/blueprint.json when present
};

/// The corpus's blueprints sorted by id. A corpus argument that holds mesh files, assembly.json or
/// config.json is one blueprint; otherwise each of its (non-hidden) subfolders is one. Throws
/// InputError for a missing argument, one with no blueprints, a malformed blueprint.json and
/// duplicate ids.
std::vector<BlueprintSource> FindBlueprints(const std::vector<std::filesystem::path>& corpus);

/// What happened to one blueprint.
struct BlueprintOutcome {
  enum class Status { kDone, kFailed, kInterrupted };
  Status status = Status::kFailed;
  std::string
      reason;  ///< kFailed: load, too_many_parts, no_sequence, time_limit, state_limit, error
  std::string message;                  ///< kFailed: one line
  BlueprintRecord record;               ///< kDone
  std::size_t num_feasible_states = 0;  ///< kDone, before any --max-samples-per-blueprint cap
  double seconds = 0;
};

/// Loads the blueprint, enumerates every feasible sequence (PhysicsRemovalOracle, the time and
/// state limits of `options`) and builds its record with the blueprint's own seed
/// (BlueprintSeed(options.seed, id)). Writes nothing. Deterministic for a seed, whatever the
/// number of threads, as long as the enumeration finishes within its limits.
BlueprintOutcome ProcessBlueprint(const BlueprintSource& source, const BuildOptions& options);

/// The work folder `out`/work holds one file per finished blueprint: `<id>.h5` (a one-record
/// shard) or `<id>.failed.json`; both written atomically.
std::filesystem::path WorkFolder(const std::filesystem::path& out);
void StoreOutcome(const std::filesystem::path& out, const BlueprintSource& source,
                  const BlueprintOutcome& outcome);

/// Run-level preparation shared by the single-process and MPI drivers: creates `out`, checks
/// `out`/options.json against `options` (InputError when an earlier run used other options),
/// removes temporaries a killed run left, and returns the indices of the sources not finished yet.
std::vector<std::size_t> PrepareRun(const BuildOptions& options,
                                    const std::vector<BlueprintSource>& sources);

struct BuildSummary {
  std::size_t corpus_blueprints = 0;  ///< found in the corpus arguments
  std::size_t already_finished = 0;   ///< skipped: finished by an earlier run
  std::size_t processed = 0;          ///< finished by this run (done or failed)
  std::size_t interrupted = 0;        ///< left for the next run (Ctrl-C)
  double seconds = 0;                 ///< this run's wall time
  std::size_t threads = 0;            ///< worker threads over all processes
  std::size_t processes = 1;
  // The dataset as written (every finished blueprint in `out`, not only this run's):
  std::size_t blueprints = 0;
  std::map<std::string, std::size_t> failed;  ///< by reason
  /// By sequence length (= number of parts): [0] up to 3 steps, [1] 4–7, [2] more than 7.
  std::size_t band_blueprints[3] = {0, 0, 0};
  double band_sequences[3] = {0, 0, 0};
  std::size_t band_samples[3] = {0, 0, 0};
  std::size_t samples = 0;
  std::size_t pose_only_samples = 0;
  std::size_t train_blueprints = 0, test_blueprints = 0;
  std::size_t train_samples = 0, test_samples = 0;
  std::size_t shards = 0;
};

/// Collects every finished blueprint of `out`/work into shards and index.json (WriteDataset)
/// and summary.json, and fills the dataset half of `summary`.
void FinishDataset(const BuildOptions& options, BuildSummary* summary);

/// The whole run in this process: FindBlueprints, PrepareRun, the pending blueprints in
/// parallel over `options.threads` TBB threads (each blueprint's own search is parallel too),
/// then FinishDataset. Ctrl-C (InterruptRequested) stops handing out blueprints; what finished is
/// kept and written.
BuildSummary BuildDataset(const BuildOptions& options);

/// The D4PAS-style summary table.
std::string FormatSummary(const BuildOptions& options, const BuildSummary& summary);

}  // namespace assemble::dataset
