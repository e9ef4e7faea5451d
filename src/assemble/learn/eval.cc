#include "assemble/learn/eval.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "assemble/common/progress.h"
#include "assemble/common/rng.h"
#include "assemble/common/timer.h"
#include "assemble/learn/report.h"

namespace assemble::learn {

std::vector<std::uint32_t> GreedySequence(const PastModel& model,
                                          const dataset::BlueprintRecord& record) {
  std::vector<std::uint32_t> all(record.num_parts);
  for (std::uint32_t i = 0; i < record.num_parts; ++i) all[i] = i;
  std::vector<std::uint32_t> order;
  if (all.empty()) return order;
  // Encoders once (the clouds do not change), then the attention blocks per step.
  const PastExample ex = MakeExample(record, all, {}, {}, model.config(), nullptr);
  const PastModel::Encoded encoded = model.Encode(ex);
  std::vector<std::size_t> remaining(all.begin(), all.end());
  while (!remaining.empty()) {
    if (remaining.size() == 1) {
      order.push_back(static_cast<std::uint32_t>(remaining[0]));
      break;
    }
    const PastPrediction p = model.PredictSubset(encoded, remaining);
    const std::size_t best = static_cast<std::size_t>(
        std::max_element(p.probability.begin(), p.probability.end()) - p.probability.begin());
    order.push_back(static_cast<std::uint32_t>(remaining[best]));
    remaining.erase(remaining.begin() + static_cast<std::ptrdiff_t>(best));
  }
  return order;
}

bool IsFeasibleSequence(const dataset::BlueprintRecord& record,
                        const std::vector<std::uint32_t>& order) {
  if (order.size() != record.num_parts) return false;
  dataset::PartBits assembled = 0;
  for (std::uint32_t part : order) {
    if (part >= record.num_parts || ((assembled >> part) & 1u)) return false;
    const auto it = std::lower_bound(record.feasible_states.begin(), record.feasible_states.end(),
                                     assembled);
    if (it == record.feasible_states.end() || *it != assembled) return false;
    const dataset::PartBits next = record.next_parts[it - record.feasible_states.begin()];
    if (!((next >> part) & 1u)) return false;
    assembled |= dataset::PartBits{1} << part;
  }
  return true;
}

EvalResult Evaluate(const PastModel& model, const std::vector<dataset::BlueprintRecord>& records,
                    const std::vector<dataset::Sample>& samples, const EvalOptions& options) {
  ASSEMBLE_THROW_UNLESS(options.batch_size >= 1, "Evaluate: batch size {}", options.batch_size);
  EvalResult result;
  struct Acc {
    std::size_t samples = 0, sequences = 0, posed = 0;
    double one = 0, seq = 0, ct = 0, t = 0, r = 0;
  };
  std::map<int, Acc> by_parts;
  Rng rng(options.seed);
  double expected = 0;
  ProgressBar bar("eval samples", samples.size());
  for (std::size_t begin = 0; begin < samples.size(); begin += options.batch_size) {
    const std::size_t end = std::min(samples.size(), begin + options.batch_size);
    std::vector<PastExample> examples;
    for (std::size_t k = begin; k < end; ++k) {
      const dataset::Sample& s = samples[k];
      ASSEMBLE_INPUT_UNLESS(s.blueprint < records.size(), "sample names blueprint {} of {}",
                            s.blueprint, records.size());
      examples.push_back(
          MakeExample(records[s.blueprint], s.remaining, s.labels, {}, model.config(), nullptr));
    }
    std::vector<const PastExample*> pointers;
    for (const PastExample& e : examples) pointers.push_back(&e);
    const std::vector<PastPrediction> predictions = model.Predict(pointers);
    for (std::size_t k = begin; k < end; ++k) {
      const dataset::Sample& s = samples[k];
      const PastExample& ex = examples[k - begin];
      const PastPrediction& p = predictions[k - begin];
      Acc& acc = by_parts[static_cast<int>(records[s.blueprint].num_parts)];
      if (!s.pose_only) {
        double total = 0;
        for (float v : p.probability) total += v;
        double e = 0;
        for (std::size_t i = 0; i < p.probability.size(); ++i) {
          e += (total > 0 ? p.probability[i] / total : 1.0 / p.probability.size()) * s.labels[i];
        }
        // Draw one part from the normalized probabilities.
        double u = rng.Uniform() * (total > 0 ? total : static_cast<double>(p.probability.size()));
        std::size_t drawn = p.probability.size() - 1;
        for (std::size_t i = 0; i < p.probability.size(); ++i) {
          u -= total > 0 ? p.probability[i] : 1.0;
          if (u < 0) {
            drawn = i;
            break;
          }
        }
        const double hit = s.labels[drawn] > 0.5 ? 1 : 0;
        acc.one += hit;
        ++acc.samples;
        result.one_acc += hit;
        expected += e;
        ++result.samples;
      }
      for (std::size_t i = 0; i < p.pose.size() && i < ex.poses.size(); ++i) {
        const double dt = (p.pose[i].head<3>() - ex.poses[i].head<3>()).norm();
        const double dr = RotationAngleBetween(p.pose[i].tail<3>(), ex.poses[i].tail<3>()) *
                          180 / std::numbers::pi;
        acc.t += dt;
        acc.r += dr;
        ++acc.posed;
        result.translation_error += dt;
        result.rotation_error_deg += dr;
        ++result.posed_parts;
      }
    }
    if (options.show_progress) bar.Update(end);
  }
  bar.Finish();
  std::set<std::uint32_t> blueprints;
  for (const dataset::Sample& s : samples) blueprints.insert(s.blueprint);
  for (std::uint32_t b : blueprints) {
    const dataset::BlueprintRecord& record = records[b];
    if (static_cast<int>(record.num_parts) < options.min_sequence_parts ||
        record.feasible_states.empty()) {
      continue;
    }
    const Stopwatch clock;
    const std::vector<std::uint32_t> order = GreedySequence(model, record);
    const double ms = clock.ElapsedMs();
    const double ok = IsFeasibleSequence(record, order) ? 1 : 0;
    Acc& acc = by_parts[static_cast<int>(record.num_parts)];
    acc.seq += ok;
    acc.ct += ms;
    ++acc.sequences;
    result.seq_acc += ok;
    result.ct_ms += ms;
    ++result.sequences;
  }
  const auto div = [](double a, std::size_t n) { return n ? a / static_cast<double>(n) : 0.0; };
  result.expected_one_acc = div(expected, result.samples);
  result.one_acc = div(result.one_acc, result.samples);
  result.seq_acc = div(result.seq_acc, result.sequences);
  result.ct_ms = div(result.ct_ms, result.sequences);
  result.translation_error = div(result.translation_error, result.posed_parts);
  result.rotation_error_deg = div(result.rotation_error_deg, result.posed_parts);
  for (const auto& [parts, a] : by_parts) {
    PartCountRow row;
    row.parts = parts;
    row.samples = a.samples;
    row.one_acc = div(a.one, a.samples);
    row.sequences = a.sequences;
    row.seq_acc = div(a.seq, a.sequences);
    row.ct_ms = div(a.ct, a.sequences);
    row.posed_parts = a.posed;
    row.translation_error = div(a.t, a.posed);
    row.rotation_error_deg = div(a.r, a.posed);
    result.by_parts.push_back(row);
  }
  return result;
}

std::string FormatEvalTable(const std::string& name, const EvalResult& r) {
  std::string out = fmt::format("{:<24} {:>8} {:>8} {:>9} {:>9} {:>9} {:>10} {:>9}\n", "model",
                                "1-Acc", "E[1-Acc]", "Seq-Acc", "CT (ms)", "samples", "sequences",
                                "pose err");
  const std::string pose =
      r.posed_parts ? fmt::format("{:.3f}/{:.0f}°", r.translation_error, r.rotation_error_deg) : "-";
  out += fmt::format("{:<24} {:>7.1f}% {:>7.1f}% {:>8.1f}% {:>9.1f} {:>9} {:>10} {:>9}\n", name,
                     100 * r.one_acc, 100 * r.expected_one_acc, 100 * r.seq_acc, r.ct_ms,
                     r.samples, r.sequences, pose);
  out += fmt::format("\n{:>6} {:>8} {:>8} {:>10} {:>8} {:>9} {:>10} {:>10}\n", "parts", "samples",
                     "1-Acc", "sequences", "Seq-Acc", "CT (ms)", "trans err", "rot err");
  for (const PartCountRow& row : r.by_parts) {
    out += fmt::format("{:>6} {:>8} {:>7.1f}% {:>10} {:>7.1f}% {:>9.1f} {:>10} {:>10}\n", row.parts,
                       row.samples, 100 * row.one_acc, row.sequences, 100 * row.seq_acc, row.ct_ms,
                       row.posed_parts ? fmt::format("{:.3f}", row.translation_error) : "-",
                       row.posed_parts ? fmt::format("{:.1f}°", row.rotation_error_deg) : "-");
  }
  return out;
}

std::string EvalChartSvg(const EvalResult& r) {
  std::vector<double> x;
  ChartSeries one{"1-Acc (%)", {}}, seq{"Seq-Acc (%)", {}}, t{"trans err x100", {}},
      rot{"rot err (deg)", {}};
  for (const PartCountRow& row : r.by_parts) {
    x.push_back(row.parts);
    one.y.push_back(row.samples ? 100 * row.one_acc : std::nan(""));
    seq.y.push_back(row.sequences ? 100 * row.seq_acc : std::nan(""));
    t.y.push_back(row.posed_parts ? 100 * row.translation_error : std::nan(""));
    rot.y.push_back(row.posed_parts ? row.rotation_error_deg : std::nan(""));
  }
  std::vector<ChartSeries> series = {one, seq};
  if (r.posed_parts) {
    series.push_back(t);
    series.push_back(rot);
  }
  return LineChartSvg("Accuracy and pose error against the number of parts", "parts", x, series);
}

std::string EvalToJson(const std::string& name, const EvalResult& r) {
  nlohmann::json j;
  j["format"] = "assemble-past-eval/1";
  j["model"] = name;
  j["samples"] = r.samples;
  j["one_acc"] = r.one_acc;
  j["expected_one_acc"] = r.expected_one_acc;
  j["sequences"] = r.sequences;
  j["seq_acc"] = r.seq_acc;
  j["ct_ms"] = r.ct_ms;
  j["posed_parts"] = r.posed_parts;
  j["translation_error"] = r.translation_error;
  j["rotation_error_deg"] = r.rotation_error_deg;
  j["by_parts"] = nlohmann::json::array();
  for (const PartCountRow& row : r.by_parts) {
    j["by_parts"].push_back({{"parts", row.parts},
                             {"samples", row.samples},
                             {"one_acc", row.one_acc},
                             {"sequences", row.sequences},
                             {"seq_acc", row.seq_acc},
                             {"ct_ms", row.ct_ms},
                             {"posed_parts", row.posed_parts},
                             {"translation_error", row.translation_error},
                             {"rotation_error_deg", row.rotation_error_deg}});
  }
  return j.dump(2) + "\n";
}

}  // namespace assemble::learn
