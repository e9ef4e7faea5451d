#include "assemble/disassembly/planner.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/progress.h"
#include "assemble/common/timer.h"

namespace assemble::disassembly {

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved:
      return "solved";
    case PlanStatus::kNoSolution:
      return "no-solution";
    case PlanStatus::kStateLimit:
      return "state-limit";
    case PlanStatus::kTimeLimit:
      return "time-limit";
    case PlanStatus::kWorkLimit:
      return "work-limit";
    case PlanStatus::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

namespace {

// The caches of the search, per part: successes (valid for every subset of their obstacles),
// failures of the straight sweeps alone, and failures of every method (both valid in every state
// that still holds their blockers).
class RemovalCache {
 public:
  explicit RemovalCache(std::size_t num_parts)
      : successes_(num_parts), sweep_failures_(num_parts), failures_(num_parts) {}

  enum class Hit { kNone, kSuccess, kSweepFailure, kFailure };

  // What the cache knows about removing `part` with `others` present. On kSuccess `*removal` is
  // the stored motion; on kSweepFailure `*blockers` are the parts that blocked the sweeps.
  Hit Lookup(std::size_t part, PartSet others, Removal* removal, PartSet* blockers) const {
    for (const auto& [obstacles, index] : successes_[part]) {
      if (IsSubset(others, obstacles)) {
        *removal = removals_[index];
        return Hit::kSuccess;
      }
    }
    for (const PartSet b : failures_[part]) {
      if (IsSubset(b, others)) return Hit::kFailure;
    }
    for (const PartSet b : sweep_failures_[part]) {
      if (IsSubset(b, others)) {
        *blockers = b;
        return Hit::kSweepFailure;
      }
    }
    return Hit::kNone;
  }

  // `sweep_blockers`: for a physics-only attempt, the blockers of the sweeps tried before it.
  void Store(std::size_t part, PartSet others, RemovalEffort effort, const Removal& removal,
             PartSet sweep_blockers) {
    if (removal.feasible) {
      removals_.push_back(removal);
      successes_[part].emplace_back(others, removals_.size() - 1);
    } else if (effort == RemovalEffort::kTranslation) {
      sweep_failures_[part].push_back(removal.blockers & others);
    } else {
      failures_[part].push_back((removal.blockers | sweep_blockers) & others);
    }
  }

 private:
  std::vector<std::vector<std::pair<PartSet, std::size_t>>> successes_;
  std::vector<std::vector<PartSet>> sweep_failures_;
  std::vector<std::vector<PartSet>> failures_;
  std::vector<Removal> removals_;
};

struct Answer {
  bool removable = false;      // feasible and executable
  bool sweeps_only = false;    // a failure of the sweeps alone: pushes not tried yet
  PartSet sweep_blockers = 0;  // with sweeps_only
  Removal removal;
};

class Search {
 public:
  Search(const geometry::Assembly& assembly, const RemovalOracle& oracle,
         const ExecutabilityCheck& exec, const PlannerOptions& options, DisassemblyResult* result)
      : n_(assembly.num_parts()),
        oracle_(oracle),
        exec_(exec),
        options_(options),
        result_(result),
        cache_(n_),
        memory_(n_) {}

  // Answers "which parts of `states[s]` can go" for the parts `asked[s]` of each state, trying
  // no more than `effort` (kTranslation: sweeps only; kPhysics: pushes for parts whose sweeps
  // failed). The cache answers first; the misses go to the oracle in rounds of at most one
  // question per part, in parallel, and after each round the answers are stored in a fixed order
  // and the remaining misses looked up again, so a failure found in one state settles that part
  // in every other state of the batch that still holds its blockers. The rounds do not depend on
  // the number of threads, so neither does the result.
  void Evaluate(const std::vector<PartSet>& states, const std::vector<PartSet>& asked,
                RemovalEffort effort, std::vector<std::vector<Answer>>* answers) {
    struct Job {
      std::size_t state, part;
      PartSet others;
      PartSet sweep_blockers;
    };
    answers->resize(states.size(), std::vector<Answer>(n_));
    // Looks a job up; true when the cache settled it.
    auto settle = [&](Job& job) {
      Answer& a = (*answers)[job.state][job.part];
      Removal cached;
      PartSet blockers = 0;
      switch (cache_.Lookup(job.part, job.others, &cached, &blockers)) {
        case RemovalCache::Hit::kSuccess:
          ++result_->stats.cache_hits_success;
          a = Answer{};
          a.removal = std::move(cached);
          return true;
        case RemovalCache::Hit::kFailure:
          ++result_->stats.cache_hits_failure;
          a = Answer{};
          return true;
        case RemovalCache::Hit::kSweepFailure:
          if (effort == RemovalEffort::kTranslation) {
            ++result_->stats.cache_hits_failure;
            a = Answer{};
            a.sweeps_only = true;
            a.sweep_blockers = blockers;
            return true;
          }
          job.sweep_blockers |= blockers;
          return false;
        case RemovalCache::Hit::kNone:
          return false;
      }
      return false;
    };
    std::vector<Job> pending;
    for (std::size_t s = 0; s < states.size(); ++s) {
      for (std::size_t p : Members(states[s] & asked[s])) {
        ++result_->stats.removal_queries;
        Job job{s, p, states[s] & ~Bit(p), (*answers)[s][p].sweep_blockers};
        if (!settle(job)) pending.push_back(job);
      }
    }
    const auto cancelled = [this] { return InterruptRequested() || OutOfTime(); };
    while (!pending.empty() && !CheckLimits()) {
      std::vector<Job> round, rest;
      PartSet taken = 0;
      for (const Job& job : pending) {
        if (taken & Bit(job.part)) {
          rest.push_back(job);
        } else {
          taken |= Bit(job.part);
          round.push_back(job);
        }
      }
      std::vector<Removal> computed(round.size());
      tbb::parallel_for(std::size_t{0}, round.size(), [&](std::size_t k) {
        if (cancelled()) {
          computed[k].cancelled = true;
          return;
        }
        computed[k] = oracle_.TryRemove(
            RemovalRequest{round[k].part, round[k].others, effort, cancelled,
                           options_.remember_attempts ? &memory_ : nullptr});
      });
      for (std::size_t k = 0; k < round.size(); ++k) {
        const Job& job = round[k];
        Removal& r = computed[k];
        ++result_->stats.oracle_calls;
        result_->stats.translation_sweeps += static_cast<std::size_t>(r.translation_sweeps);
        result_->stats.simulations += static_cast<std::size_t>(r.simulations);
        result_->stats.sweeps_skipped += static_cast<std::size_t>(r.sweeps_skipped);
        result_->stats.simulations_skipped += static_cast<std::size_t>(r.simulations_skipped);
        result_->stats.cage_proofs += r.caged ? 1 : 0;
        result_->stats.numerical_warnings += static_cast<std::size_t>(r.numerical_warnings);
        if (r.cancelled) continue;  // the limits stop the search below
        cache_.Store(job.part, job.others, effort, r, job.sweep_blockers);
        Answer& a = (*answers)[job.state][job.part];
        a = Answer{};
        if (!r.feasible && effort == RemovalEffort::kTranslation) {
          a.sweeps_only = true;
          a.sweep_blockers = r.blockers & job.others;
        }
        a.removal = std::move(r);
      }
      pending.clear();
      for (Job& job : rest) {
        if (!settle(job)) pending.push_back(job);
      }
    }
    for (std::size_t s = 0; s < states.size(); ++s) {
      for (std::size_t p : Members(states[s] & asked[s])) {
        Answer& a = (*answers)[s][p];
        if (!a.removal.feasible) continue;
        if (exec_.IsExecutable(p, states[s] & ~Bit(p), a.removal)) {
          a.removable = true;
        } else {
          ++result_->stats.exec_rejections;
        }
      }
    }
  }

  // Both stages for a batch of states: sweeps for every part, then pushes for the parts whose
  // sweeps failed.
  std::vector<std::vector<Answer>> EvaluateAll(const std::vector<PartSet>& states) {
    std::vector<std::vector<Answer>> answers;
    Evaluate(states, states, RemovalEffort::kTranslation, &answers);
    if (aborted()) return answers;
    Evaluate(states, SweepFailures(states, answers), RemovalEffort::kPhysics, &answers);
    return answers;
  }

  // Per state, the parts whose sweeps failed and whose pushes are still to try.
  std::vector<PartSet> SweepFailures(const std::vector<PartSet>& states,
                                     const std::vector<std::vector<Answer>>& answers) const {
    std::vector<PartSet> asked(states.size(), 0);
    for (std::size_t s = 0; s < states.size(); ++s) {
      for (std::size_t p : Members(states[s])) {
        if (answers[s][p].sweeps_only) asked[s] |= Bit(p);
      }
    }
    return asked;
  }

  bool OutOfTime() const { return clock_.ElapsedSeconds() > options_.time_limit_s; }
  bool aborted() const { return abort_status_.has_value(); }

  // Stops the search when a limit is hit; returns true if it must stop.
  bool CheckLimits() {
    if (abort_status_) return true;
    if (InterruptRequested()) {
      abort_status_ = PlanStatus::kInterrupted;
      result_->message = "interrupted";
    } else if (OutOfTime()) {
      abort_status_ = PlanStatus::kTimeLimit;
      result_->message = fmt::format("time limit of {:g} s reached", options_.time_limit_s);
    } else if (result_->stats.states > options_.max_states) {
      abort_status_ = PlanStatus::kStateLimit;
      result_->message = fmt::format("state limit of {} reached", options_.max_states);
    } else if (options_.max_simulations > 0 &&
               result_->stats.simulations >= options_.max_simulations) {
      abort_status_ = PlanStatus::kWorkLimit;
      result_->message = fmt::format("work limit of {} simulated pushes reached (after {})",
                                     options_.max_simulations, result_->stats.simulations);
    }
    return abort_status_.has_value();
  }

  // First feasible sequence: depth first, remembering dead states (the paper's isNovel). The
  // parts of a state that leave by a straight sweep are tried first, in index order; then, one
  // part at a time in index order, the pushes of the others, each explored as soon as it is
  // found (a push costs up to seconds, so none is simulated that the search does not need).
  bool FirstSequence(PartSet state, std::vector<std::size_t>* order, std::vector<Removal>* removals,
                     std::vector<PartSet>* statics) {
    if (Count(state) <= 1) {
      order->push_back(Members(state).front());
      return true;
    }
    if (dead_.count(state) || CheckLimits()) return false;
    ++result_->stats.states;
    std::vector<std::vector<Answer>> answers;
    Evaluate({state}, {state}, RemovalEffort::kTranslation, &answers);
    // Explores the removal of p if it is possible; true when that completes a sequence.
    auto explore = [&](std::size_t p) {
      if (!answers[0][p].removable) return false;
      order->push_back(p);
      removals->push_back(answers[0][p].removal);
      statics->push_back(state & ~Bit(p));
      if (FirstSequence(state & ~Bit(p), order, removals, statics)) return true;
      order->pop_back();
      removals->pop_back();
      statics->pop_back();
      return false;
    };
    if (CheckLimits()) return false;
    for (std::size_t p : Members(state)) {
      if (explore(p)) return true;
      if (abort_status_) return false;
    }
    for (std::size_t p : Members(SweepFailures({state}, answers)[0])) {
      Evaluate({state}, {Bit(p)}, RemovalEffort::kPhysics, &answers);
      if (CheckLimits()) return false;
      if (explore(p)) return true;
      if (abort_status_) return false;
    }
    dead_.insert(state);
    return false;
  }

  // Every reachable state, level by level (breadth first, each state once), then the number of
  // complete sequences through each by dynamic programming from the single-part states up.
  void Enumerate(PartSet full) {
    std::unordered_map<PartSet, std::size_t> index;  // state -> position in result_->states
    std::vector<PartSet> level = {full};
    std::optional<ProgressBar> progress;
    if (options_.show_progress) progress.emplace("enumerating", n_);
    std::vector<std::vector<PartSet>> levels;
    while (!level.empty() && Count(level.front()) > 1) {
      if (progress) {
        progress->Update(n_ - static_cast<std::size_t>(Count(level.front())),
                         fmt::format("{} states", result_->stats.states));
      }
      for (PartSet s : level) {
        index[s] = result_->states.size();
        result_->states.push_back({s, {}, {}, 0});
      }
      result_->stats.states += level.size();
      levels.push_back(level);
      if (CheckLimits()) break;
      const std::vector<std::vector<Answer>> answers = EvaluateAll(level);
      if (CheckLimits()) break;
      std::set<PartSet> next;
      for (std::size_t s = 0; s < level.size(); ++s) {
        StateInfo& info = result_->states[index[level[s]]];
        for (std::size_t p : Members(level[s])) {
          if (!answers[s][p].removable) continue;
          info.removable.push_back(p);
          next.insert(level[s] & ~Bit(p));
          first_removal_[{level[s], p}] = answers[s][p].removal;
        }
      }
      // Deterministic order: descending by set value.
      level.assign(next.rbegin(), next.rend());
    }
    if (progress) progress->Finish();
    for (PartSet s : level) {  // single-part states: complete
      if (Count(s) == 1 && !index.count(s)) {
        index[s] = result_->states.size();
        result_->states.push_back({s, {}, {}, 1});
        ++result_->stats.states;
      }
    }
    if (abort_status_) return;
    // Counting, bottom-up.
    for (auto it = levels.rbegin(); it != levels.rend(); ++it) {
      for (PartSet s : *it) {
        StateInfo& info = result_->states[index[s]];
        info.sequences = 0;
        for (std::size_t p : info.removable) {
          const auto child = index.find(s & ~Bit(p));
          const double child_sequences =
              child == index.end() ? 0.0 : result_->states[child->second].sequences;
          if (child_sequences > 0) {
            info.feasible_next.push_back(p);
            info.sequences += child_sequences;
          }
        }
      }
    }
    result_->num_sequences = result_->states[index[full]].sequences;
    // One feasible sequence for the plan: follow the first feasible part from the full set.
    if (result_->num_sequences > 0) {
      PartSet s = full;
      while (Count(s) > 1) {
        const StateInfo& info = result_->states[index[s]];
        const std::size_t p = info.feasible_next.front();
        result_->removal_order.push_back(p);
        result_->removals.push_back(first_removal_.at({s, p}));
        result_->removal_statics.push_back(s & ~Bit(p));
        s &= ~Bit(p);
      }
      result_->removal_order.push_back(Members(s).front());
    }
  }

  std::optional<PlanStatus> abort_status() const { return abort_status_; }

 private:
  std::size_t n_;
  const RemovalOracle& oracle_;
  const ExecutabilityCheck& exec_;
  PlannerOptions options_;
  DisassemblyResult* result_;
  RemovalCache cache_;
  AttemptMemory memory_;
  Stopwatch clock_;
  std::unordered_set<PartSet> dead_;
  std::map<std::pair<PartSet, std::size_t>, Removal> first_removal_;
  std::optional<PlanStatus> abort_status_;
};

}  // namespace

std::vector<std::vector<Eigen::Isometry3d>> RemovalPathsInAssemblyOrder(
    const DisassemblyResult& result) {
  // removals[k] moves removal_order[k]; the assembly order is the reverse, the base has none.
  const std::size_t n = result.sequence.size();
  std::vector<std::vector<Eigen::Isometry3d>> paths(n);
  for (std::size_t k = 0; k < result.removals.size() && k < n; ++k) {
    paths[n - 1 - k] = result.removals[k].path_W;
  }
  return paths;
}

DisassemblyResult PlanDisassembly(const geometry::Assembly& assembly, const RemovalOracle& oracle,
                                  const ExecutabilityCheck& exec, const PlannerOptions& options) {
  DisassemblyResult result;
  const Stopwatch clock;
  const std::size_t n = assembly.num_parts();
  ASSEMBLE_THROW_UNLESS(n >= 1 && n <= kMaxParts, "PlanDisassembly: {} parts (1 to {} supported)",
                        n, kMaxParts);
  Search search(assembly, oracle, exec, options, &result);
  const PartSet full = FullSet(n);
  if (options.enumerate_all) {
    search.Enumerate(full);
  } else {
    search.FirstSequence(full, &result.removal_order, &result.removals, &result.removal_statics);
  }
  if (search.abort_status()) {
    result.status = *search.abort_status();
  } else if (result.removal_order.size() == n) {
    result.status = PlanStatus::kSolved;
  } else {
    result.status = PlanStatus::kNoSolution;
    result.message =
        "no feasible disassembly sequence: every state reached leaves parts that "
        "cannot be removed";
  }
  if (result.status != PlanStatus::kSolved) {
    result.removal_order.clear();
    result.removals.clear();
    result.removal_statics.clear();
  }
  result.sequence.assign(result.removal_order.rbegin(), result.removal_order.rend());
  result.stats.time_ms = clock.ElapsedMs();
  return result;
}

}  // namespace assemble::disassembly
