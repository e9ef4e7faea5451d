#include "assemble/learn/past_sequencer.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <unordered_set>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/timer.h"
#include "assemble/dataset/blueprint.h"
#include "assemble/disassembly/contact_check.h"
#include "assemble/disassembly/part_set.h"

namespace assemble::learn {

dataset::BlueprintRecord RecordForAssembly(const geometry::Assembly& assembly,
                                           const PastConfig& config, std::uint64_t seed) {
  dataset::CloudOptions clouds;
  clouds.target_points = static_cast<std::size_t>(config.target_points);
  clouds.part_points = static_cast<std::size_t>(config.part_points);
  clouds.seed = seed;
  dataset::BlueprintRecord record = dataset::MakeBlueprintGeometry(assembly, clouds);
  const Eigen::Matrix3f R =
      Eigen::Quaterniond::FromTwoVectors(assembly.up().normalized(), Eigen::Vector3d::UnitZ())
          .toRotationMatrix()
          .cast<float>();
  for (Eigen::Index k = 0; k < record.target.rows(); ++k) {
    record.target.row(k).head<3>() = (R * record.target.row(k).head<3>().transpose()).transpose();
    record.target.row(k).tail<3>() = (R * record.target.row(k).tail<3>().transpose()).transpose();
  }
  for (dataset::PoseVector& pose : record.poses) {
    const Eigen::Isometry3d X = dataset::FromPoseVector(pose);
    Eigen::Isometry3d turned = Eigen::Isometry3d::Identity();
    turned.linear() = R.cast<double>();
    pose = dataset::ToPoseVector(turned * X);
  }
  return record;
}

PastSequencer::PastSequencer(std::shared_ptr<const PastModel> model, PastSequencerOptions options)
    : model_(std::move(model)), options_(std::move(options)) {
  ASSEMBLE_THROW_UNLESS(model_ != nullptr, "PastSequencer: no model");
}

plan::SequenceResult PastSequencer::Sequence(const geometry::Assembly& assembly) {
  stats_ = {};
  plan::SequenceResult out;
  const std::size_t n = assembly.num_parts();
  if (n > disassembly::kMaxParts) {
    out.message = fmt::format("{} parts; PAST supports at most {}", n, disassembly::kMaxParts);
    return out;
  }
  const Stopwatch total;
  const dataset::BlueprintRecord record = RecordForAssembly(assembly, model_->config(), options_.seed);
  // The encoders once; then remaining parts of a partial assembly, ranked by the network (most
  // probable first).
  std::vector<std::uint32_t> all(n);
  std::iota(all.begin(), all.end(), 0u);
  const Stopwatch encode_clock;
  const PastModel::Encoded encoded =
      model_->Encode(MakeExample(record, all, {}, {}, model_->config(), nullptr));
  stats_.network_ms += encode_clock.ElapsedMs();
  const auto ranked = [&](disassembly::PartSet assembled) {
    std::vector<std::uint32_t> remaining;
    std::vector<std::size_t> slots;
    for (std::uint32_t i = 0; i < n; ++i) {
      if (!((assembled >> i) & 1u)) {
        remaining.push_back(i);
        slots.push_back(i);
      }
    }
    if (remaining.size() <= 1) return remaining;
    const Stopwatch clock;
    const std::vector<float> p = model_->PredictSubset(encoded, slots).probability;
    stats_.network_ms += clock.ElapsedMs();
    ++stats_.network_calls;
    std::vector<std::size_t> idx(remaining.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return p[a] > p[b]; });
    std::vector<std::uint32_t> out_parts;
    for (std::size_t i : idx) out_parts.push_back(remaining[i]);
    return out_parts;
  };

  const disassembly::PhysicsRemovalOracle oracle(assembly, options_.removal);
  std::unique_ptr<disassembly::ContactExecutabilityCheck> exec;
  if (options_.mode == PastMode::kVerified && options_.contact_check) {
    exec = MakeContactCheck(assembly, options_.contact);
  }
  // A failed removal of `part` that touched only `blockers` fails in every state holding them
  // (the disassembly planner's failure cache, disassembly/planner.h).
  std::vector<std::vector<disassembly::PartSet>> failed(n);
  const auto insert = [&](std::uint32_t part, disassembly::PartSet assembled) {
    for (disassembly::PartSet blockers : failed[part]) {
      if ((blockers & ~assembled) == 0) {
        ++stats_.oracle_refusals;
        return disassembly::Removal{};
      }
    }
    const Stopwatch clock;
    disassembly::Removal removal = oracle.TryRemove(part, assembled);
    ++stats_.oracle_calls;
    if (!removal.feasible && !removal.cancelled && removal.blockers != 0) {
      failed[part].push_back(removal.blockers & assembled);
    }
    if (removal.feasible && exec && !exec->IsExecutable(part, assembled, removal)) {
      removal.feasible = false;
    }
    if (!removal.feasible) ++stats_.oracle_refusals;
    stats_.oracle_ms += clock.ElapsedMs();
    return removal;
  };
  const auto finish = [&](std::vector<std::size_t> order,
                          std::vector<std::vector<Eigen::Isometry3d>> paths) {
    out.solved = true;
    out.order = std::move(order);
    out.removal_paths = std::move(paths);
  };

  if (options_.mode == PastMode::kNetwork) {
    std::vector<std::size_t> order;
    std::vector<std::vector<Eigen::Isometry3d>> paths;
    disassembly::PartSet assembled = 0;
    std::string refuted;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t part = ranked(assembled).front();
      if (k > 0) {
        disassembly::Removal removal = insert(part, assembled);
        if (!removal.feasible && refuted.empty()) {
          refuted = fmt::format("step {}: the oracle finds no way for part {} to go in", k + 1,
                                assembly.part(part).id);
        }
        paths.push_back(std::move(removal.path_W));
      } else {
        paths.push_back({});
      }
      order.push_back(part);
      assembled |= disassembly::Bit(part);
    }
    if (refuted.empty()) {
      finish(std::move(order), std::move(paths));
    } else {
      out.message = "PAST's order is infeasible, " + refuted + " (try --sequencer past-verified)";
    }
  } else {
    // Depth-first over insertions, children in the network's order.
    struct Frame {
      disassembly::PartSet assembled;
      std::vector<std::uint32_t> candidates;
      std::size_t next = 0;
      std::vector<Eigen::Isometry3d> path;  // of the part that led here
    };
    std::vector<Frame> stack;
    std::unordered_set<disassembly::PartSet> dead_ends;  // partial assemblies that cannot be finished
    stack.push_back({0, ranked(0), 0, {}});
    std::string stop;
    while (!stack.empty() && stack.size() <= n) {
      if (stack.size() == n + 1) break;
      Frame& top = stack.back();
      if (InterruptRequested()) {
        stop = "interrupted";
        break;
      }
      if (stats_.oracle_calls >= options_.max_oracle_calls ||
          total.ElapsedMs() > 1000 * options_.time_limit_s) {
        stop = fmt::format("gave up after {} oracle calls, {:.0f} s", stats_.oracle_calls,
                           total.ElapsedMs() / 1000);
        break;
      }
      if (top.next >= top.candidates.size()) {
        dead_ends.insert(top.assembled);
        stack.pop_back();
        ++stats_.backtracks;
        continue;
      }
      const std::uint32_t part = top.candidates[top.next++];
      const disassembly::PartSet assembled = top.assembled;
      if (dead_ends.count(assembled | disassembly::Bit(part))) continue;
      std::vector<Eigen::Isometry3d> path;
      if (assembled != 0) {
        disassembly::Removal removal = insert(part, assembled);
        if (!removal.feasible) continue;
        path = std::move(removal.path_W);
      }
      const disassembly::PartSet next = assembled | disassembly::Bit(part);
      stack.push_back({next, ranked(next), 0, std::move(path)});
      if (disassembly::Count(next) == static_cast<int>(n)) break;
    }
    if (!stack.empty() && disassembly::Count(stack.back().assembled) == static_cast<int>(n)) {
      std::vector<std::size_t> order;
      std::vector<std::vector<Eigen::Isometry3d>> paths;
      for (std::size_t k = 1; k < stack.size(); ++k) {
        const Frame& parent = stack[k - 1];
        const std::uint32_t part = parent.candidates[parent.next - 1];
        if (parent.next != 1) ++stats_.overrides;
        order.push_back(part);
        paths.push_back(stack[k].path);
      }
      finish(std::move(order), std::move(paths));
    } else {
      out.message = stop.empty() ? "no feasible order: every branch the oracle allows is a dead end"
                                 : stop;
    }
  }
  out.summary = fmt::format(
      "PAST {} ({}): {} network calls in {:.1f} ms, {} oracle calls ({} refused) in {:.0f} ms, "
      "{} of {} steps override the network's first choice, {} backtracks",
      options_.mode == PastMode::kVerified ? "verified" : "network only", options_.model_name,
      stats_.network_calls, stats_.network_ms, stats_.oracle_calls, stats_.oracle_refusals,
      stats_.oracle_ms, stats_.overrides, n, stats_.backtracks);
  return out;
}

}  // namespace assemble::learn
