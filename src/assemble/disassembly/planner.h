#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "assemble/disassembly/part_set.h"
#include "assemble/disassembly/removal.h"
#include "assemble/geometry/assembly.h"

namespace assemble::disassembly {

/// The paper's `isExec`: can the robot act on `part` along this removal while the parts in
/// `others` are present? The contact level supplies the real check; the default accepts all.
class ExecutabilityCheck {
 public:
  virtual ~ExecutabilityCheck() = default;
  virtual bool IsExecutable(std::size_t part, PartSet others, const Removal& removal) const = 0;
};

class AlwaysExecutable : public ExecutabilityCheck {
 public:
  bool IsExecutable(std::size_t, PartSet, const Removal&) const override { return true; }
};

struct PlannerOptions {
  /// false: stop at the first feasible sequence. true: explore every reachable state and count
  /// every feasible sequence.
  bool enumerate_all = false;
  double time_limit_s = 120;
  std::size_t max_states = 200000;
  /// Pushes simulated before giving up (0: no limit). A work budget, unlike time_limit_s: it is
  /// checked between rounds of oracle questions, whose pushes do not depend on the threads or the
  /// machine's load, so a blueprint stops at the same point everywhere.
  std::size_t max_simulations = 0;
  /// Print a progress bar on a terminal.
  bool show_progress = false;
  /// Remember each failed sweep and push with the parts it came near (AttemptMemory), so that
  /// no attempt is run again in a state that still holds them. false: only whole questions are
  /// cached (for measuring what the memory saves; the answers are the same).
  bool remember_attempts = true;
};

enum class PlanStatus { kSolved, kNoSolution, kStateLimit, kTimeLimit, kWorkLimit, kInterrupted };
const char* ToString(PlanStatus status);

/// One reachable state of the search (enumeration mode).
struct StateInfo {
  PartSet parts = 0;
  std::vector<std::size_t> removable;      ///< parts that can be removed (and executed) from here
  std::vector<std::size_t> feasible_next;  ///< of those, the ones after which the rest can follow
  double sequences = 0;  ///< complete removal sequences from here (exact below 2^53)
};

struct PlannerStats {
  std::size_t states = 0;
  std::size_t removal_queries = 0;   ///< removal questions asked by the search
  std::size_t oracle_calls = 0;      ///< of those, answered by the removal oracle
  std::size_t cache_hits_success = 0;  ///< answered from a success on a superset of obstacles
  std::size_t cache_hits_failure = 0;  ///< answered from a failure against a subset of obstacles
  std::size_t translation_sweeps = 0;
  std::size_t simulations = 0;
  std::size_t sweeps_skipped = 0;       ///< sweeps not run: remembered failures
  std::size_t simulations_skipped = 0;  ///< pushes not simulated: remembered failures
  std::size_t cage_proofs = 0;  ///< questions whose pushes a cage proof made needless
  std::size_t exec_rejections = 0;   ///< removals the executability check refused
  std::size_t numerical_warnings = 0;
  double time_ms = 0;
};

/// A disassembly plan. `removal_order` lists removed parts first to last and ends with the base
/// part that stays; `sequence` is its reverse, the assembly order. `removals[k]` is the motion of
/// `removal_order[k]` (the base has none) with `removal_statics[k]` present.
struct DisassemblyResult {
  PlanStatus status = PlanStatus::kNoSolution;
  std::string message;
  std::vector<std::size_t> removal_order;
  std::vector<std::size_t> sequence;
  std::vector<Removal> removals;
  std::vector<PartSet> removal_statics;
  /// Enumeration mode: every state reached, full set first, and the count of feasible sequences.
  std::vector<StateInfo> states;
  double num_sequences = 0;
  PlannerStats stats;
};

/// The removal paths of a solved result in assembly order: element k is the path of
/// `result.sequence[k]` (from its assembled pose out to clear of the parts assembled before it),
/// empty for the base, `sequence[0]`. The reversed path is that part's final insertion.
std::vector<std::vector<Eigen::Isometry3d>> RemovalPathsInAssemblyOrder(
    const DisassemblyResult& result);

/// Assembly-by-disassembly (Algorithm 1 of Zhu et al., ICRA 2024, after Tian et al.'s
/// Assemble-Them-All): the state is the set of parts still present; a part may be removed when the
/// oracle finds a motion and the executability check accepts it. Results are cached both ways: a
/// part removable from a set is removable by the same path from every subset of it, and a part
/// that failed while touching only parts B fails in every state that still contains B. The same
/// rule holds for each sweep direction and each push on its own (AttemptMemory), which settles
/// far more: a push that failed against one neighbour is not run again while that neighbour is
/// there, whatever else was removed. Candidate removals of a state run in parallel (TBB); caches are read before and written after
/// each batch in a fixed order, so the result is the same for any number of threads.
DisassemblyResult PlanDisassembly(const geometry::Assembly& assembly, const RemovalOracle& oracle,
                                  const ExecutabilityCheck& exec, const PlannerOptions& options);

}  // namespace assemble::disassembly
