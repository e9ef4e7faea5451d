#include "assemble/disassembly/planner.h"

#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/progress.h"
#include "assemble/common/timer.h"

namespace assemble::disassembly {

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kNoSolution: return "no-solution";
    case PlanStatus::kStateLimit: return "state-limit";
    case PlanStatus::kTimeLimit: return "time-limit";
    case PlanStatus::kInterrupted: return "interrupted";
  }
  return "unknown";
}

namespace {

// The two caches of the search, per part.
class RemovalCache {
 public:
  explicit RemovalCache(std::size_t num_parts) : successes_(num_parts), failures_(num_parts) {}

  // A stored success whose obstacles include all of `others`, or a failure whose blockers are
  // all in `others`.
  std::optional<Removal> Lookup(std::size_t part, PartSet others, bool* from_failure) const {
    for (const auto& [obstacles, index] : successes_[part]) {
      if (IsSubset(others, obstacles)) {
        *from_failure = false;
        return removals_[index];
      }
    }
    for (const PartSet blockers : failures_[part]) {
      if (IsSubset(blockers, others)) {
        *from_failure = true;
        return Removal{};
      }
    }
    return std::nullopt;
  }

  void Store(std::size_t part, PartSet others, const Removal& removal) {
    if (removal.feasible) {
      removals_.push_back(removal);
      successes_[part].emplace_back(others, removals_.size() - 1);
    } else {
      failures_[part].push_back(removal.blockers & others);
    }
  }

 private:
  std::vector<std::vector<std::pair<PartSet, std::size_t>>> successes_;
  std::vector<std::vector<PartSet>> failures_;
  std::vector<Removal> removals_;
};

struct Answer {
  bool removable = false;  // feasible and executable
  Removal removal;
};

class Search {
 public:
  Search(const geometry::Assembly& assembly, const RemovalOracle& oracle,
         const ExecutabilityCheck& exec, const PlannerOptions& options, DisassemblyResult* result)
      : n_(assembly.num_parts()), oracle_(oracle), exec_(exec), options_(options),
        result_(result), cache_(n_) {}

  // Answers "which parts of `state` can go" for a batch of states: cache lookups first, then the
  // misses in parallel, then the new answers stored in a fixed order.
  std::vector<std::vector<Answer>> Evaluate(const std::vector<PartSet>& states) {
    struct Job {
      std::size_t state, part;
      PartSet others;
    };
    std::vector<std::vector<Answer>> answers(states.size(), std::vector<Answer>(n_));
    std::vector<Job> misses;
    for (std::size_t s = 0; s < states.size(); ++s) {
      for (std::size_t p : Members(states[s])) {
        const PartSet others = states[s] & ~Bit(p);
        ++result_->stats.removal_queries;
        bool from_failure = false;
        if (std::optional<Removal> cached = cache_.Lookup(p, others, &from_failure)) {
          ++(from_failure ? result_->stats.cache_hits_failure : result_->stats.cache_hits_success);
          answers[s][p].removal = std::move(*cached);
        } else {
          misses.push_back({s, p, others});
        }
      }
    }
    std::vector<Removal> computed(misses.size());
    tbb::parallel_for(std::size_t{0}, misses.size(), [&](std::size_t k) {
      if (InterruptRequested() || OutOfTime()) return;
      computed[k] = oracle_.TryRemove(misses[k].part, misses[k].others);
    });
    for (std::size_t k = 0; k < misses.size(); ++k) {
      const Job& job = misses[k];
      ++result_->stats.oracle_calls;
      result_->stats.translation_sweeps += static_cast<std::size_t>(computed[k].translation_sweeps);
      result_->stats.simulations += static_cast<std::size_t>(computed[k].simulations);
      result_->stats.numerical_warnings += static_cast<std::size_t>(computed[k].numerical_warnings);
      if (!aborted() && !InterruptRequested() && !OutOfTime()) cache_.Store(job.part, job.others, computed[k]);
      answers[job.state][job.part].removal = std::move(computed[k]);
    }
    for (std::size_t s = 0; s < states.size(); ++s) {
      for (std::size_t p : Members(states[s])) {
        Answer& a = answers[s][p];
        if (!a.removal.feasible) continue;
        if (exec_.IsExecutable(p, states[s] & ~Bit(p), a.removal)) {
          a.removable = true;
        } else {
          ++result_->stats.exec_rejections;
        }
      }
    }
    return answers;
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
    }
    return abort_status_.has_value();
  }

  // First feasible sequence: depth first, trying a state's parts in index order, remembering
  // dead states (the paper's isNovel).
  bool FirstSequence(PartSet state, std::vector<std::size_t>* order, std::vector<Removal>* removals,
                     std::vector<PartSet>* statics) {
    if (Count(state) <= 1) {
      order->push_back(Members(state).front());
      return true;
    }
    if (dead_.count(state) || CheckLimits()) return false;
    ++result_->stats.states;
    std::vector<Answer> answers = std::move(Evaluate({state})[0]);
    if (CheckLimits()) return false;
    for (std::size_t p : Members(state)) {
      if (!answers[p].removable) continue;
      order->push_back(p);
      removals->push_back(answers[p].removal);
      statics->push_back(state & ~Bit(p));
      if (FirstSequence(state & ~Bit(p), order, removals, statics)) return true;
      order->pop_back();
      removals->pop_back();
      statics->pop_back();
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
      const std::vector<std::vector<Answer>> answers = Evaluate(level);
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
  Stopwatch clock_;
  std::unordered_set<PartSet> dead_;
  std::map<std::pair<PartSet, std::size_t>, Removal> first_removal_;
  std::optional<PlanStatus> abort_status_;
};

}  // namespace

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
    result.message = "no feasible disassembly sequence: every state reached leaves parts that "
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
