#pragma once

// Evaluation of PAST (`assemble eval`): the paper's Table I columns (1-Acc, Seq-Acc, CT) and its
// Figure 5 view (accuracy and pose error against the number of parts). No torch here: the model is
// used through PastModel::Predict.

#include <cstdint>
#include <string>
#include <vector>

#include "assemble/dataset/sample.h"
#include "assemble/learn/model.h"

namespace assemble::learn {

struct EvalOptions {
  std::uint64_t seed = 1;  ///< for the part drawn from the predicted probabilities (1-Acc)
  int batch_size = 32;
  /// Seq-Acc counts blueprints with at least this many parts (two-part blueprints are pose-only
  /// in the dataset).
  int min_sequence_parts = 3;
  bool show_progress = false;
};

struct PartCountRow {
  int parts = 0;
  std::size_t samples = 0;  ///< labelled samples (1-Acc)
  double one_acc = 0;
  std::size_t sequences = 0;  ///< blueprints (Seq-Acc)
  double seq_acc = 0;
  double ct_ms = 0;
  std::size_t posed_parts = 0;
  double translation_error = 0;  ///< mean |dt| as a fraction of the target's bounding radius
  double rotation_error_deg = 0;
};

struct EvalResult {
  std::size_t samples = 0;
  double one_acc = 0;  ///< the part drawn from P(M_i) / sum P is a feasible next part
  double expected_one_acc = 0;  ///< the same in expectation (no draw)
  std::size_t sequences = 0;
  double seq_acc = 0;  ///< the greedy sequence is feasible at every step
  double ct_ms = 0;    ///< mean wall time of one whole greedy sequence (features + network)
  std::size_t posed_parts = 0;  ///< 0 without the pose head
  double translation_error = 0;
  double rotation_error_deg = 0;
  std::vector<PartCountRow> by_parts;  ///< ascending part count
};

/// The model's greedy autoregressive assembly order for a record: from the empty assembly, the
/// most probable remaining part each step (lowest index on ties).
std::vector<std::uint32_t> GreedySequence(const PastModel& model,
                                          const dataset::BlueprintRecord& record);

/// Whether building the record's blueprint in `order` is feasible: every part once, and at each
/// step the partial assembly is one of the record's feasible states with the part among its next
/// parts (the exact state graph, not a list of sequences).
bool IsFeasibleSequence(const dataset::BlueprintRecord& record,
                        const std::vector<std::uint32_t>& order);

/// 1-Acc and pose error over `samples` (pose-only samples count for the pose error only),
/// Seq-Acc and CT over the distinct blueprints they come from.
EvalResult Evaluate(const PastModel& model, const std::vector<dataset::BlueprintRecord>& records,
                    const std::vector<dataset::Sample>& samples, const EvalOptions& options = {});

/// The Table I row(s) and the per-part-count table as text.
std::string FormatEvalTable(const std::string& name, const EvalResult& result);
/// Accuracy and pose error against the number of parts (SVG).
std::string EvalChartSvg(const EvalResult& result);
/// Everything in `result` as JSON (format "assemble-past-eval/1").
std::string EvalToJson(const std::string& name, const EvalResult& result);

}  // namespace assemble::learn
