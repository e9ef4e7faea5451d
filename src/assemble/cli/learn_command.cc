// `assemble train` and `assemble eval`: PAST on a dataset written by `assemble dataset`.
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "assemble/cli/commands.h"
#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/dataset/reader.h"
#include "assemble/io/atomic_file.h"
#include "assemble/learn/eval.h"
#include "assemble/learn/model.h"
#include "assemble/learn/train.h"

namespace assemble::cli {
namespace {

dataset::Split SplitFromString(const std::string& name) {
  if (name == "train") return dataset::Split::kTrain;
  if (name == "test") return dataset::Split::kTest;
  if (name == "all") return dataset::Split::kAll;
  throw InputError(fmt::format("unknown split '{}' (expected train, test or all)", name));
}

std::vector<dataset::BlueprintRecord> Records(const dataset::Dataset& data) {
  std::vector<dataset::BlueprintRecord> records;
  records.reserve(data.num_blueprints());
  for (std::size_t i = 0; i < data.num_blueprints(); ++i) records.push_back(data.blueprint(i));
  return records;
}

}  // namespace

Runner AddTrainCommand(CLI::App& app) {
  struct Args {
    std::string dataset, outdir, config, aux, init;
    learn::TrainOptions options;
    int hidden = 0, layers = 0, heads = 0, target_points = 0, part_points = 0, knn = 0;
    bool no_augment = false, no_resume = false;
    std::string command;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("train", kTrainDescription);
  cmd->add_option("dataset", args->dataset, "Dataset folder (with index.json)")->required();
  cmd->add_option("-o,--output", args->outdir, "Output folder")->required();
  cmd->add_option("--config", args->config, "Sizes: small (CPU, default) or paper");
  cmd->add_option("--init", args->init,
                  "Start from this model's weights and sizes (fine-tune, or a warm restart with "
                  "a new learning-rate cycle)");
  cmd->add_option("--aux", args->aux, "Auxiliary head: pose (PAST, default), none (NoAux-PAST), "
                                      "seg (Seg-PAST)");
  cmd->add_option("--hidden", args->hidden, "Override h");
  cmd->add_option("--layers", args->layers, "Override L");
  cmd->add_option("--heads", args->heads, "Override the attention heads");
  cmd->add_option("--knn", args->knn, "Override k of the EdgeConv graphs");
  cmd->add_option("--target-points", args->target_points, "Override N_t");
  cmd->add_option("--part-points", args->part_points, "Override N_r");
  cmd->add_option("--epochs", args->options.epochs, "Epochs (default 30)");
  cmd->add_option("--batch", args->options.batch_size, "Samples per batch (default 16)");
  cmd->add_option("--lr", args->options.max_lr, "Peak one-cycle learning rate (default 1e-3)");
  cmd->add_option("--weight-decay", args->options.weight_decay, "AdamW weight decay (default 0.01)");
  cmd->add_option("--seed", args->options.seed, "Seed of the weights, shuffles and augmentation");
  cmd->add_option("--stop-after", args->options.stop_after_epochs,
                  "Stop after this many epochs of this run (rerun to resume)");
  cmd->add_flag("--no-augment", args->no_augment, "No random rotation or jitter");
  cmd->add_flag("--no-resume", args->no_resume, "Start afresh even if OUTDIR/checkpoint.pt exists");
  return [args]() {
    learn::TrainOptions& o = args->options;
    ASSEMBLE_INPUT_UNLESS(args->init.empty() || args->config.empty(),
                          "--init takes its sizes from the model file; drop --config {}",
                          args->config);
    if (!args->init.empty()) {
      o.init = args->init;
      o.config = learn::PastModel::Load(o.init).config();
    } else {
      o.config = learn::ConfigByName(args->config.empty() ? "small" : args->config);
    }
    if (!args->aux.empty()) o.config.aux = learn::AuxHeadFromString(args->aux);
    if (args->hidden) o.config.hidden = args->hidden;
    if (args->layers) o.config.layers = args->layers;
    if (args->heads) o.config.heads = args->heads;
    if (args->knn) o.config.knn = args->knn;
    if (args->target_points) o.config.target_points = args->target_points;
    if (args->part_points) o.config.part_points = args->part_points;
    learn::ValidateConfig(o.config, "--config");
    if (args->no_augment) {
      o.augment.rotate = false;
      o.augment.jitter_sigma = 0;
    }
    o.resume = !args->no_resume;
    o.command = fmt::format(
        "assemble train {} -o {} {} --aux {} --epochs {} --batch {} --lr {} --seed {}{} "
        "(sizes {})",
        args->dataset, args->outdir,
        args->init.empty() ? "--config " + (args->config.empty() ? "small" : args->config)
                           : "--init " + args->init,
        learn::ToString(o.config.aux), o.epochs,
        o.batch_size, o.max_lr, o.seed, args->no_augment ? " --no-augment" : "",
        learn::ConfigToJson(o.config));
    const dataset::Dataset data = dataset::Dataset::Open(args->dataset);
    const std::vector<dataset::BlueprintRecord> records = Records(data);
    learn::TrainData train{&records, data.samples(dataset::Split::kTrain),
                           data.samples(dataset::Split::kTest)};
    ASSEMBLE_INPUT_UNLESS(!train.train.empty(), "{}: no training samples", args->dataset);
    std::printf("dataset    %s: %zu blueprints, %zu training and %zu test samples\n",
                args->dataset.c_str(), records.size(), train.train.size(), train.validation.size());
    std::printf("model      %s\nseed       %llu\n", learn::ConfigToJson(o.config).c_str(),
                static_cast<unsigned long long>(o.seed));
    std::fflush(stdout);
    InstallInterruptHandler();
    const learn::TrainResult result = learn::Train(train, o, args->outdir);
    if (result.history.empty()) {
      std::fprintf(stderr, "interrupted before the first epoch ended: nothing written\n");
      return kExitNoSolution;
    }
    const learn::EpochMetrics& last = result.history.back();
    std::printf("%s after epoch %d of %d (%.0f s of training%s): test 1-Acc %.1f%%\nwrote      %s\n",
                result.completed ? "done" : result.interrupted ? "interrupted" : "stopped",
                last.epoch, o.epochs, result.train_seconds, result.resumed ? ", resumed" : "",
                100 * last.val_acc, result.model_path.string().c_str());
    return kExitOk;
  };
}

Runner AddEvalCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> paths;
    std::string split = "test", json, chart;
    learn::EvalOptions options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval", kEvalDescription);
  cmd->add_option("model_and_dataset", args->paths, "MODEL.pt [MODEL.pt ...] DATASET")
      ->required()
      ->expected(2, 64);
  cmd->add_option("--split", args->split, "test (default), train or all");
  cmd->add_option("--seed", args->options.seed, "Seed of the 1-Acc draws (default 1)");
  cmd->add_option("--json", args->json, "Also write the results as JSON (one file, all models)");
  cmd->add_option("--chart", args->chart,
                  "Also write the accuracy / pose error against parts chart (SVG; first model)");
  return [args]() {
    const std::string dataset_dir = args->paths.back();
    const dataset::Split split = SplitFromString(args->split);
    std::vector<learn::PastModel> models;
    for (std::size_t i = 0; i + 1 < args->paths.size(); ++i) {
      models.push_back(learn::PastModel::Load(args->paths[i]));
    }
    const dataset::Dataset data = dataset::Dataset::Open(dataset_dir);
    const std::vector<dataset::BlueprintRecord> records = Records(data);
    const std::vector<dataset::Sample> samples = data.samples(split);
    ASSEMBLE_INPUT_UNLESS(!samples.empty(), "{}: no samples in the {} split", dataset_dir,
                          args->split);
    std::printf("dataset    %s, %s split: %zu samples\n\n", dataset_dir.c_str(),
                args->split.c_str(), samples.size());
    args->options.show_progress = true;
    std::string json = "[";
    for (std::size_t i = 0; i < models.size(); ++i) {
      const std::string& name = args->paths[i];
      const learn::EvalResult r = learn::Evaluate(models[i], records, samples, args->options);
      std::printf("%s\n", learn::FormatEvalTable(name, r).c_str());
      std::fflush(stdout);
      json += (i ? "," : "") + learn::EvalToJson(name, r);
      if (i == 0 && !args->chart.empty()) {
        io::WriteFileAtomically(args->chart, learn::EvalChartSvg(r));
        std::printf("wrote      %s\n", args->chart.c_str());
      }
    }
    if (!args->json.empty()) {
      io::WriteFileAtomically(args->json, json + "]\n");
      std::printf("wrote      %s\n", args->json.c_str());
    }
    return kExitOk;
  };
}

}  // namespace assemble::cli
