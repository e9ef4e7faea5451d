// Training loop (libtorch): AdamW, one-cycle learning rate, checkpoints and resume.
#include "assemble/learn/train.h"

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/progress.h"
#include "assemble/common/timer.h"
#include "assemble/dataset/writer.h"
#include "assemble/io/atomic_file.h"
#include "assemble/learn/model.h"
#include "assemble/learn/network.h"
#include "assemble/learn/report.h"

namespace assemble::learn {
namespace {

constexpr const char* kCheckpointFormat = "assemble-past-checkpoint/1";

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Everything that shapes the training trajectory; a checkpoint resumes only under the same.
std::string OptionsKey(const TrainOptions& o, std::size_t train_samples,
                       const std::string& init_digest) {
  nlohmann::json j;
  j["config"] = nlohmann::json::parse(ConfigToJson(o.config));
  j["epochs"] = o.epochs;
  j["batch_size"] = o.batch_size;
  j["max_lr"] = o.max_lr;
  j["pct_start"] = o.pct_start;
  j["div_factor"] = o.div_factor;
  j["final_div_factor"] = o.final_div_factor;
  j["weight_decay"] = o.weight_decay;
  j["seed"] = o.seed;
  j["augment"] = {o.augment.rotate, o.augment.jitter_sigma, o.augment.jitter_clip};
  j["max_steps"] = o.max_steps;
  j["train_samples"] = train_samples;
  if (!init_digest.empty()) j["init"] = init_digest;
  return j.dump();
}

// Size and hash of a file's bytes (the dataset's id hash: FNV-1a 64 and the SplitMix64
// finaliser): enough to tell one starting model from another.
std::string FileDigest(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  ASSEMBLE_INPUT_UNLESS(in.good() || in.eof(), "{}: cannot read", path.string());
  const std::string text = bytes.str();
  return fmt::format("{} bytes, hash {:016x}", text.size(), dataset::IdHash(text));
}

struct Run {
  const TrainData& data;
  const TrainOptions& options;
  std::vector<std::vector<int>> owners;  // per record, for Seg-PAST

  std::vector<PastExample> Examples(const std::vector<dataset::Sample>& samples,
                                    const std::vector<std::size_t>& order, std::size_t begin,
                                    std::size_t end, Rng* rng) const {
    std::vector<PastExample> examples;
    for (std::size_t k = begin; k < end; ++k) {
      const dataset::Sample& s = samples[order[k]];
      const dataset::BlueprintRecord& record = (*data.records)[s.blueprint];
      PastExample ex = MakeExample(record, s.remaining, s.labels,
                                   owners.empty() ? std::vector<int>{} : owners[s.blueprint],
                                   options.config, rng, options.augment);
      ex.pose_only = s.pose_only;
      examples.push_back(std::move(ex));
    }
    return examples;
  }
};

std::vector<const PastExample*> Pointers(const std::vector<PastExample>& examples) {
  std::vector<const PastExample*> out;
  for (const PastExample& e : examples) out.push_back(&e);
  return out;
}

void CheckSamples(const TrainData& data, const std::vector<dataset::Sample>& samples,
                  const char* what) {
  for (const dataset::Sample& s : samples) {
    ASSEMBLE_INPUT_UNLESS(s.blueprint < data.records->size(),
                          "{} sample names blueprint {} of {}", what, s.blueprint,
                          data.records->size());
    ASSEMBLE_INPUT_UNLESS(!s.remaining.empty() && s.labels.size() == s.remaining.size(),
                          "{} sample of blueprint {} has {} remaining parts and {} labels", what,
                          s.blueprint, s.remaining.size(), s.labels.size());
  }
}

}  // namespace

double OneCycleLr(const TrainOptions& o, std::int64_t step, std::int64_t total_steps) {
  const double start = o.max_lr / o.div_factor;
  const double end = start / o.final_div_factor;
  const double warm = std::max(1.0, o.pct_start * static_cast<double>(total_steps));
  const double s = static_cast<double>(step);
  const auto cosine = [](double from, double to, double t) {
    return to + (from - to) * 0.5 * (1 + std::cos(std::numbers::pi * std::clamp(t, 0.0, 1.0)));
  };
  if (s < warm) return cosine(start, o.max_lr, s / warm);
  const double rest = std::max(1.0, static_cast<double>(total_steps) - warm);
  return cosine(o.max_lr, end, (s - warm) / rest);
}

TrainResult Train(const TrainData& data, const TrainOptions& options,
                  const std::filesystem::path& outdir) {
  ASSEMBLE_THROW_UNLESS(data.records != nullptr, "Train: no records");
  ConfigureTorchThreads(TorchUse::kTraining);  // before any model sets it for inference
  ValidateConfig(options.config, "training configuration");
  ASSEMBLE_INPUT_UNLESS(options.epochs >= 1 && options.epochs <= 100000, "epochs {} out of range",
                        options.epochs);
  ASSEMBLE_INPUT_UNLESS(options.batch_size >= 1 && options.batch_size <= 4096,
                        "batch size {} out of range", options.batch_size);
  ASSEMBLE_INPUT_UNLESS(options.max_lr > 0 && options.max_lr < 10, "learning rate {} out of range",
                        options.max_lr);
  ASSEMBLE_INPUT_UNLESS(options.weight_decay >= 0 && options.pct_start > 0 &&
                            options.pct_start < 1 && options.div_factor >= 1 &&
                            options.final_div_factor >= 1,
                        "bad one-cycle or weight-decay setting");
  ASSEMBLE_INPUT_UNLESS(!data.train.empty(), "no training samples");
  CheckSamples(data, data.train, "training");
  CheckSamples(data, data.validation, "validation");

  Run run{data, options, {}};
  if (options.config.aux == AuxHead::kSegmentation) {
    for (const dataset::BlueprintRecord& r : *data.records) run.owners.push_back(TargetOwners(r));
  }
  std::string init_digest, init_provenance;
  PastModel model = options.init.empty() ? PastModel(options.config, options.seed)
                                         : PastModel::Load(options.init);
  if (!options.init.empty()) {
    ASSEMBLE_INPUT_UNLESS(ConfigToJson(model.config()) == ConfigToJson(options.config),
                          "{}: its sizes {} differ from the training configuration {}",
                          options.init.string(), ConfigToJson(model.config()),
                          ConfigToJson(options.config));
    init_digest = FileDigest(options.init);
    init_provenance = model.provenance();
  }
  internal::PastNet& net = model.impl().net;
  torch::optim::AdamW optimizer(
      net->parameters(),
      torch::optim::AdamWOptions(options.max_lr / options.div_factor)
          .weight_decay(options.weight_decay));
  const std::size_t n = data.train.size();
  const auto per_epoch = static_cast<std::int64_t>((n + options.batch_size - 1) / options.batch_size);
  std::int64_t total_steps = per_epoch * options.epochs;
  if (options.max_steps > 0) total_steps = std::min(total_steps, options.max_steps);
  const std::string key = OptionsKey(options, n, init_digest);
  const std::filesystem::path checkpoint = outdir / "checkpoint.pt";

  TrainResult result;
  result.model_path = outdir / "model.pt";
  int start_epoch = 0;
  std::int64_t step = 0;
  if (options.resume && std::filesystem::exists(checkpoint)) {
    const std::string name = checkpoint.string();
    torch::serialize::InputArchive archive;
    try {
      archive.load_from(name);
    } catch (const std::exception&) {
      throw InputError(fmt::format("{}: not a checkpoint (not a torch archive)", name));
    }
    c10::IValue format, stored_key, epoch, steps, history, seconds;
    ASSEMBLE_INPUT_UNLESS(archive.try_read("format", format) && format.isString() &&
                              format.toStringRef() == kCheckpointFormat,
                          "{}: not an {} file", name, kCheckpointFormat);
    ASSEMBLE_INPUT_UNLESS(archive.try_read("options", stored_key) && stored_key.isString() &&
                              stored_key.toStringRef() == key,
                          "{}: made with other training options or data; use another output "
                          "folder or --no-resume",
                          name);
    ASSEMBLE_INPUT_UNLESS(archive.try_read("epoch", epoch) && epoch.isInt() &&
                              archive.try_read("steps", steps) && steps.isInt() &&
                              archive.try_read("history", history) && history.isString() &&
                              archive.try_read("train_seconds", seconds) && seconds.isDouble(),
                          "{}: checkpoint fields missing", name);
    torch::serialize::InputArchive weights, optimizer_state;
    ASSEMBLE_INPUT_UNLESS(archive.try_read("weights", weights) &&
                              archive.try_read("optimizer", optimizer_state),
                          "{}: checkpoint holds no weights or optimizer state", name);
    try {
      net->load(weights);
      optimizer.load(optimizer_state);
    } catch (const std::exception& e) {
      std::string what = e.what();
      throw InputError(
          fmt::format("{}: unreadable checkpoint ({})", name, what.substr(0, what.find('\n'))));
    }
    start_epoch = static_cast<int>(epoch.toInt());
    step = steps.toInt();
    result.history = HistoryFromJson(history.toStringRef(), name);
    result.train_seconds = seconds.toDouble();
    result.resumed = true;
  }

  for (int epoch = start_epoch; epoch < options.epochs && step < total_steps; ++epoch) {
    if (options.stop_after_epochs > 0 && epoch - start_epoch >= options.stop_after_epochs) break;
    const Stopwatch clock;
    Rng rng(SplitMix(options.seed ^ SplitMix(static_cast<std::uint64_t>(epoch) + 1)));
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.UniformIndex(i)]);
    net->train();
    ProgressBar bar(fmt::format("epoch {}/{}", epoch + 1, options.epochs),
                    static_cast<std::size_t>(per_epoch));
    double loss_sum = 0, prob_sum = 0, aux_sum = 0, acc_sum = 0;
    int batches = 0, labelled = 0;
    double lr = 0;
    for (std::size_t begin = 0; begin < n && step < total_steps; begin += options.batch_size) {
      const std::size_t end = std::min(n, begin + options.batch_size);
      const std::vector<PastExample> examples = run.Examples(data.train, order, begin, end, &rng);
      const internal::Batch batch = internal::MakeBatch(Pointers(examples));
      lr = OneCycleLr(options, step, total_steps);
      for (auto& group : optimizer.param_groups()) {
        static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
      }
      optimizer.zero_grad();
      const internal::Output out = net->forward(batch);
      const internal::Losses losses = internal::ComputeLosses(options.config, out, batch);
      losses.total.backward();
      torch::nn::utils::clip_grad_norm_(net->parameters(), 1.0);
      optimizer.step();
      ++step;
      ++batches;
      loss_sum += losses.total.item<double>();
      prob_sum += losses.prob.item<double>();
      if (losses.aux.defined()) aux_sum += losses.aux.item<double>();
      acc_sum += losses.expected_accuracy_sum;
      labelled += losses.labelled_examples;
      if (options.show_progress) {
        bar.Update(static_cast<std::size_t>(batches),
                   fmt::format("loss {:.4f} acc {:.1f}%", loss_sum / batches,
                               labelled ? 100 * acc_sum / labelled : 0.0));
      }
      if (InterruptRequested()) break;
    }
    bar.Finish();
    if (InterruptRequested()) {
      result.interrupted = true;
      break;
    }
    EpochMetrics m;
    m.epoch = epoch + 1;
    m.steps = step;
    m.lr = lr;
    m.loss = loss_sum / std::max(batches, 1);
    m.prob_loss = prob_sum / std::max(batches, 1);
    m.aux_loss = aux_sum / std::max(batches, 1);
    m.train_acc = labelled ? acc_sum / labelled : 0;
    // Validation: no augmentation, evaluation mode.
    if (!data.validation.empty()) {
      torch::NoGradGuard no_grad;
      net->eval();
      std::vector<std::size_t> all(data.validation.size());
      for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
      double vloss = 0, vacc = 0;
      int vbatches = 0, vlabelled = 0;
      for (std::size_t begin = 0; begin < all.size(); begin += options.batch_size) {
        const std::size_t end = std::min(all.size(), begin + options.batch_size);
        const std::vector<PastExample> examples =
            run.Examples(data.validation, all, begin, end, nullptr);
        const internal::Batch batch = internal::MakeBatch(Pointers(examples));
        const internal::Losses losses =
            internal::ComputeLosses(options.config, net->forward(batch), batch);
        vloss += losses.prob.item<double>();
        ++vbatches;
        vacc += losses.expected_accuracy_sum;
        vlabelled += losses.labelled_examples;
      }
      m.val_loss = vloss / std::max(vbatches, 1);
      m.val_acc = vlabelled ? vacc / vlabelled : 0;
    }
    m.seconds = clock.ElapsedMs() / 1000.0;
    result.train_seconds += m.seconds;
    result.history.push_back(m);
    if (options.show_progress) {
      std::printf("epoch %3d  lr %.2e  loss %.4f (prob %.4f aux %.4f)  train 1-Acc %.1f%%  "
                  "val loss %.4f  val 1-Acc %.1f%%  %.1f s\n",
                  m.epoch, m.lr, m.loss, m.prob_loss, m.aux_loss, 100 * m.train_acc, m.val_loss,
                  100 * m.val_acc, m.seconds);
      std::fflush(stdout);
    }

    // Checkpoint (atomic), the model so far, metrics and the report.
    nlohmann::json provenance;
    provenance["command"] = options.command;
    provenance["epochs"] = m.epoch;
    provenance["steps"] = m.steps;
    provenance["train_samples"] = n;
    provenance["validation_samples"] = data.validation.size();
    provenance["train_seconds"] = result.train_seconds;
    provenance["val_acc"] = m.val_acc;
    provenance["seed"] = options.seed;
    if (!options.init.empty()) {
      provenance["init"] = {{"path", options.init.string()}, {"digest", init_digest}};
      // The starting model's own record, parsed when it is JSON (ours always is).
      const nlohmann::json parent = nlohmann::json::parse(init_provenance, nullptr, false);
      provenance["init"]["provenance"] = parent.is_discarded() ? nlohmann::json(init_provenance)
                                                               : parent;
    }
    model.set_provenance(provenance.dump());
    torch::serialize::OutputArchive archive;
    archive.write("format", c10::IValue(std::string(kCheckpointFormat)));
    archive.write("options", c10::IValue(key));
    archive.write("epoch", c10::IValue(static_cast<int64_t>(m.epoch)));
    archive.write("steps", c10::IValue(static_cast<int64_t>(step)));
    archive.write("history", c10::IValue(HistoryToJson(result.history)));
    archive.write("train_seconds", c10::IValue(result.train_seconds));
    torch::serialize::OutputArchive weights, optimizer_state;
    net->save(weights);
    optimizer.save(optimizer_state);
    archive.write("weights", weights);
    archive.write("optimizer", optimizer_state);
    std::ostringstream stream;
    archive.save_to(stream);
    io::WriteFileAtomically(checkpoint, stream.str());
    model.Save(result.model_path);
    WriteTrainingOutputs(outdir, result.history, provenance.dump());
  }
  result.completed = !result.interrupted && !result.history.empty() &&
                     (result.history.back().epoch == options.epochs ||
                      result.history.back().steps >= total_steps);
  return result;
}

}  // namespace assemble::learn
