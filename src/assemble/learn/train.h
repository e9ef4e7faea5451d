#pragma once

// Training PAST (`assemble train`): AdamW with a one-cycle learning rate, the paper's
// augmentation, padded batches of varying part counts, fixed seeds, an atomic checkpoint every
// epoch and resume, a progress bar, metrics.csv / metrics.json and report.html.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "assemble/dataset/sample.h"
#include "assemble/learn/config.h"
#include "assemble/learn/features.h"

namespace assemble::learn {

struct TrainOptions {
  PastConfig config;
  int epochs = 30;
  int batch_size = 16;
  double max_lr = 1e-3;       ///< peak of the one-cycle schedule
  double pct_start = 0.3;     ///< fraction of the steps spent warming up
  double div_factor = 25;     ///< start lr = max_lr / div_factor
  double final_div_factor = 1e3;  ///< final lr = start lr / final_div_factor
  double weight_decay = 1e-2;
  std::uint64_t seed = 1;
  AugmentOptions augment;
  /// Stop after this many optimizer steps in total (0: no limit); for tests and benchmarks.
  std::int64_t max_steps = 0;
  /// Stop cleanly after this many epochs of this run (0: run to the end); a later run with the
  /// same options resumes from the checkpoint. Not part of the options a checkpoint must match.
  int stop_after_epochs = 0;
  bool show_progress = true;
  /// Continue from OUTDIR/checkpoint.pt when it exists (its options must match).
  bool resume = true;
  std::string command;  ///< the command line, recorded in the model's provenance
  /// Start from this model file's weights instead of fresh ones (fine-tuning, or a warm restart
  /// with a new learning-rate cycle); its configuration must equal `config`. The file's bytes
  /// are part of what a checkpoint must match, and its provenance is kept in the new model's.
  std::filesystem::path init;
};

/// The data: records and the training / validation samples drawn from them (Sample::blueprint
/// indexes `records`).
struct TrainData {
  const std::vector<dataset::BlueprintRecord>* records = nullptr;
  std::vector<dataset::Sample> train;
  std::vector<dataset::Sample> validation;
};

struct EpochMetrics {
  int epoch = 0;           ///< 1-based
  std::int64_t steps = 0;  ///< optimizer steps so far
  double lr = 0;           ///< learning rate at the epoch's last step
  double loss = 0, prob_loss = 0, aux_loss = 0;  ///< training means
  double train_acc = 0;    ///< expected 1-Acc on the training batches (augmented)
  double val_loss = 0, val_acc = 0;  ///< probability MSE and expected 1-Acc, no augmentation
  double seconds = 0;      ///< wall time of the epoch
};

struct TrainResult {
  bool completed = false;    ///< every epoch ran
  bool interrupted = false;  ///< Ctrl-C: the last finished epoch is kept
  bool resumed = false;
  std::vector<EpochMetrics> history;
  std::filesystem::path model_path;  ///< OUTDIR/model.pt (weights after the last full epoch)
  double train_seconds = 0;          ///< all epochs, including earlier runs when resumed
};

/// Trains into `outdir`: checkpoint.pt (weights, optimizer, history; rewritten atomically after
/// every epoch), model.pt, metrics.csv, metrics.json and report.html. Deterministic for a seed:
/// a run interrupted and resumed ends with the same weights as one that was not. Throws
/// InputError on bad options, an empty training set, or a checkpoint made with other options.
TrainResult Train(const TrainData& data, const TrainOptions& options,
                  const std::filesystem::path& outdir);

/// The one-cycle learning rate (Smith and Topin 2019) at `step` of `total_steps`: cosine from
/// max_lr / div_factor up to max_lr over pct_start of the steps, then cosine down to
/// max_lr / (div_factor * final_div_factor).
double OneCycleLr(const TrainOptions& options, std::int64_t step, std::int64_t total_steps);

}  // namespace assemble::learn
