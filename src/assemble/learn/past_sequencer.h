#pragma once

// PAST as the plan's sequence level (plan::Sequencer): the network alone, or verified step by
// step by the physics removal oracle.

#include <cstdint>
#include <memory>
#include <string>

#include "assemble/contact/contact_planner.h"
#include "assemble/disassembly/removal.h"
#include "assemble/learn/model.h"
#include "assemble/plan/pipeline.h"

namespace assemble::learn {

enum class PastMode {
  /// The network's greedy order; each step's removal path is then asked of the oracle once (the
  /// motion level needs it), and the order fails when the oracle refutes a step.
  kNetwork,
  /// At every step the most probable part whose insertion the oracle (and the contact check)
  /// confirms, falling back to the next most probable, and backtracking on a dead end.
  kVerified,
};

struct PastSequencerOptions {
  PastMode mode = PastMode::kVerified;
  disassembly::RemovalOptions removal;
  contact::ContactOptions contact;
  bool contact_check = true;        ///< verified mode: a removal needs a grasp or push too
  std::size_t max_oracle_calls = 20000;
  double time_limit_s = 120;
  std::uint64_t seed = 1;           ///< the clouds sampled from the assembly's meshes
  std::string model_name;           ///< shown in the summary (the model file)
};

struct PastSequencerStats {
  std::size_t network_calls = 0;
  double network_ms = 0;
  std::size_t oracle_calls = 0;
  std::size_t oracle_refusals = 0;  ///< candidate insertions the oracle or contact check refused
  double oracle_ms = 0;
  std::size_t overrides = 0;   ///< steps of the answer that are not the network's first choice
  std::size_t backtracks = 0;  ///< dead ends left (verified mode)
};

class PastSequencer : public plan::Sequencer {
 public:
  PastSequencer(std::shared_ptr<const PastModel> model, PastSequencerOptions options);
  plan::SequenceResult Sequence(const geometry::Assembly& assembly) override;
  const PastSequencerStats& stats() const { return stats_; }

 private:
  std::shared_ptr<const PastModel> model_;
  PastSequencerOptions options_;
  PastSequencerStats stats_;
};

/// The record PAST sees for an assembly at plan time: the dataset's clouds
/// (dataset::MakeBlueprintGeometry at the model's N_t and N_r), turned so that up is +z as in
/// the generated dataset. No labels.
dataset::BlueprintRecord RecordForAssembly(const geometry::Assembly& assembly,
                                           const PastConfig& config, std::uint64_t seed);

}  // namespace assemble::learn
