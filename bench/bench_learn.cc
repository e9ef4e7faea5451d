// bench_learn: PAST's speed on this machine, and a small end-to-end training run.
//
//   bench_learn                       forward / forward+backward ms per batch and CT (ms per whole
//                                     greedy sequence) for the small and the paper configuration
//   bench_learn --train-demo OUTDIR   also: a synthetic corpus of primitive assemblies (cups, pegs,
//                                     caps, free blocks; labelled by the disassembly planner's
//                                     enumeration), the small configuration trained on 80 % of the
//                                     blueprints and evaluated (Table I columns) on the rest
//
// Options: --small (time the small configuration only), --assemblies N (demo corpus size, default 120), --epochs N (default 12),
// --max-samples N (per blueprint, default 24), --seed N.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "assemble/common/rng.h"
#include "assemble/common/timer.h"
#include "assemble/dataset/blueprint.h"
#include "assemble/disassembly/planner.h"
#include "assemble/disassembly/removal.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"
#include "assemble/learn/eval.h"
#include "assemble/learn/network.h"
#include "assemble/learn/train.h"
#include "bench/bench_util.h"

namespace {

using namespace assemble;
using geometry::TriangleMesh;

dataset::PointCloud RandomCloud(Rng& rng, int rows, double spread) {
  dataset::PointCloud c(rows, 6);
  for (int i = 0; i < rows; ++i) {
    Eigen::Vector3f n;
    for (int k = 0; k < 3; ++k) {
      c(i, k) = static_cast<float>(rng.Uniform(-spread, spread));
      n[k] = static_cast<float>(rng.Uniform(-1, 1));
    }
    c.row(i).tail<3>() = n.normalized().transpose();
  }
  return c;
}

// A record with random clouds and no labels, at the model's cloud sizes.
dataset::BlueprintRecord RandomRecord(Rng& rng, std::uint32_t parts, const learn::PastConfig& c) {
  dataset::BlueprintRecord r;
  r.num_parts = parts;
  r.target = RandomCloud(rng, c.target_points, 10);
  for (std::uint32_t i = 0; i < parts; ++i) {
    r.part_clouds.push_back(RandomCloud(rng, c.part_points, 2));
    r.poses.push_back(dataset::PoseVector::Zero());
  }
  return r;
}

void TimingTable(bool small_only) {
  learn::ConfigureTorchThreads();  // what the models below would set: OMP_NUM_THREADS, else 1
  std::printf("## PAST speed (%s, %d usable CPUs, libtorch threads %d)\n\n",
              bench::CpuModel().c_str(), bench::UsableCpus(), torch::get_num_threads());
  std::printf(
      "CT is one whole greedy sequence: the encoders once (target cloud and every part), then one "
      "pass of the attention blocks per step; the last two columns split it for 6 parts.\n\n");
  std::printf(
      "| config | params | batch | parts/sample | forward ms | fwd+bwd+AdamW ms | CT 6 parts ms | "
      "CT 12 parts ms | encoders ms (6 parts) | attention ms per step (6 parts) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string name : {"small", "paper"}) {
    if (small_only && name != "small") continue;
    const learn::PastConfig config = learn::ConfigByName(name);
    learn::PastModel model(config, 1);
    Rng rng(1);
    const int batch = name == "small" ? 16 : 4, parts = 6, reps = name == "small" ? 5 : 2;
    std::vector<dataset::BlueprintRecord> records;
    std::vector<learn::PastExample> examples;
    std::vector<float> labels(parts, 1.0f);
    labels[0] = 0;
    std::vector<std::uint32_t> remaining(parts);
    for (int i = 0; i < parts; ++i) remaining[i] = i;
    for (int b = 0; b < batch; ++b) {
      records.push_back(RandomRecord(rng, parts, config));
      examples.push_back(learn::MakeExample(records.back(), remaining, labels, {}, config, &rng));
    }
    std::vector<const learn::PastExample*> pointers;
    for (const auto& e : examples) pointers.push_back(&e);
    auto& net = model.impl().net;
    torch::optim::AdamW optimizer(net->parameters(), torch::optim::AdamWOptions(1e-4));
    const learn::internal::Batch tensors = learn::internal::MakeBatch(pointers);
    double forward_ms = 0, train_ms = 0;
    for (int r = 0; r <= reps; ++r) {  // the first round warms up
      Stopwatch clock;
      {
        torch::NoGradGuard no_grad;
        net->eval();
        net->forward(tensors);
      }
      if (r > 0) forward_ms += clock.ElapsedMs();
      clock.Restart();
      net->train();
      optimizer.zero_grad();
      const auto losses = learn::internal::ComputeLosses(config, net->forward(tensors), tensors);
      losses.total.backward();
      optimizer.step();
      if (r > 0) train_ms += clock.ElapsedMs();
    }
    double ct[2] = {0, 0};
    const int sizes[2] = {6, 12};
    for (int s = 0; s < 2; ++s) {
      const dataset::BlueprintRecord record = RandomRecord(rng, sizes[s], config);
      learn::GreedySequence(model, record);  // warm-up
      const Stopwatch clock;
      for (int r = 0; r < reps; ++r) learn::GreedySequence(model, record);
      ct[s] = clock.ElapsedMs() / reps;
    }
    // The two halves of CT: the encoders, and one step's attention blocks.
    const dataset::BlueprintRecord record = RandomRecord(rng, parts, config);
    const learn::PastExample whole = learn::MakeExample(record, remaining, {}, {}, config, nullptr);
    std::vector<std::size_t> slots(parts);
    for (int i = 0; i < parts; ++i) slots[i] = static_cast<std::size_t>(i);
    const learn::PastModel::Encoded encoded = model.Encode(whole);
    model.PredictSubset(encoded, slots);  // warm-up
    Stopwatch clock;
    for (int r = 0; r < 4 * reps; ++r) model.Encode(whole);
    const double encode_ms = clock.ElapsedMs() / (4 * reps);
    clock.Restart();
    for (int r = 0; r < 4 * reps; ++r) model.PredictSubset(encoded, slots);
    const double step_ms = clock.ElapsedMs() / (4 * reps);
    std::printf("| %s | %zu | %d | %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f |\n", name.c_str(),
                model.num_parameters(), batch, parts, forward_ms / reps, train_ms / reps, ct[0],
                ct[1], encode_ms, step_ms);
    std::fflush(stdout);
  }
}

TriangleMesh Moved(TriangleMesh mesh, const Eigen::Vector3d& offset) {
  return mesh.Transformed(Eigen::Isometry3d(Eigen::Translation3d(offset)));
}

TriangleMesh Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  return Moved(geometry::MakeBox(max - min), 0.5 * (min + max));
}

// A random assembly: 1-3 chains (cup with a blind hole, its peg, sometimes a cap over the peg,
// so cup -> peg -> cap), 0-2 free blocks. Sizes and spacing vary.
geometry::Assembly RandomAssembly(Rng& rng, int index) {
  std::vector<std::pair<std::string, TriangleMesh>> meshes;
  const int chains = 1 + static_cast<int>(rng.UniformIndex(3));
  double x = 0;
  for (int c = 0; c < chains; ++c) {
    const double size = rng.Uniform(28, 44), depth = rng.Uniform(14, 22);
    const double r = rng.Uniform(3, 6.5), clearance = 0.2;
    const double peg_height = depth + rng.Uniform(3, 8);
    TriangleMesh cup = Moved(geometry::MakePlateWithHole({size, size, depth}, r, 24), {x, 0, depth / 2});
    cup.Append(Box({x - size / 2, -size / 2, -5}, {x + size / 2, size / 2, 0}));
    meshes.push_back({fmt::format("cup{}", c), cup});
    meshes.push_back({fmt::format("peg{}", c),
                      Moved(geometry::MakeCylinder(r - clearance, peg_height, 24), {x, 0, peg_height / 2})});
    if (rng.Uniform() < 0.5) {
      const double over = peg_height - depth + 2, cap = size * 0.8;
      TriangleMesh lid = Moved(geometry::MakePlateWithHole({cap, cap, over}, r, 24),
                               {x, 0, depth + over / 2});
      lid.Append(Box({x - cap / 2, -cap / 2, depth + over}, {x + cap / 2, cap / 2, depth + over + 4}));
      meshes.push_back({fmt::format("cap{}", c), lid});
    }
    x += size + rng.Uniform(12, 30);
  }
  const int blocks = static_cast<int>(rng.UniformIndex(3));
  for (int b = 0; b < blocks; ++b) {
    const double w = rng.Uniform(6, 16), h = rng.Uniform(5, 15), bx = rng.Uniform(-10, x - 10);
    const double by = 30 + 25 * b;
    meshes.push_back({fmt::format("block{}", b), Box({bx, by, -5}, {bx + w, by + w, -5 + h})});
  }
  std::vector<geometry::Part> parts;
  for (auto& [id, mesh] : meshes) {
    geometry::Part part;
    part.id = id;
    part.mesh = geometry::CleanMesh(mesh, {}, &part.mesh_report);
    parts.push_back(std::move(part));
  }
  return geometry::Assembly(fmt::format("synthetic{:04d}", index), std::move(parts),
                            geometry::Units::kMillimeter, Eigen::Vector3d::UnitZ());
}

int TrainDemo(const std::filesystem::path& outdir, int assemblies, int epochs, int max_samples,
              std::uint64_t seed) {
  const learn::PastConfig config = learn::SmallConfig();
  Rng rng(seed);
  std::vector<dataset::BlueprintRecord> records;
  std::vector<dataset::Sample> train, test;
  const Stopwatch clock;
  for (int i = 0; i < assemblies; ++i) {
    const geometry::Assembly assembly = RandomAssembly(rng, i);
    disassembly::RemovalOptions removal;
    removal.use_physics = false;  // the shapes interlock: pushes free nothing sweeps cannot
    const disassembly::PhysicsRemovalOracle oracle(assembly, removal);
    disassembly::PlannerOptions options;
    options.enumerate_all = true;
    const disassembly::DisassemblyResult result =
        disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{}, options);
    if (result.status != disassembly::PlanStatus::kSolved) continue;
    dataset::CloudOptions clouds;
    clouds.seed = seed + i;
    dataset::BlueprintRecord record = dataset::MakeBlueprintGeometry(assembly, clouds);
    dataset::SetLabels(result, &record);
    const auto index = static_cast<std::uint32_t>(records.size());
    std::vector<dataset::Sample> samples = dataset::MakeSamples(record, index);
    // At most max_samples per blueprint (a seeded draw), like the dataset writer's option.
    for (std::size_t k = samples.size(); k > 1; --k) std::swap(samples[k - 1], samples[rng.UniformIndex(k)]);
    if (static_cast<int>(samples.size()) > max_samples) samples.resize(max_samples);
    const bool is_test = i % 5 == 4;
    for (dataset::Sample& s : samples) (is_test ? test : train).push_back(std::move(s));
    records.push_back(std::move(record));
  }
  std::printf("\n## Demo training on synthetic primitive assemblies\n\n%zu blueprints (%d asked), "
              "%zu training and %zu test samples, labelled in %.1f s\n\n",
              records.size(), assemblies, train.size(), test.size(), clock.ElapsedMs() / 1000);
  std::fflush(stdout);
  learn::TrainOptions options;
  options.config = config;
  options.epochs = epochs;
  options.seed = seed;
  options.command = fmt::format("bench_learn --train-demo {} --assemblies {} --epochs {} "
                                "--max-samples {} --seed {}",
                                outdir.string(), assemblies, epochs, max_samples, seed);
  const learn::TrainResult result =
      learn::Train(learn::TrainData{&records, train, test}, options, outdir);
  std::printf("\ntraining: %zu epochs, %.0f s\n\n", result.history.size(), result.train_seconds);
  const learn::PastModel model = learn::PastModel::Load(result.model_path);
  std::printf("```\n%s```\n", learn::FormatEvalTable("small (test split)", learn::Evaluate(model, records, test)).c_str());
  std::printf("```\n%s```\n", learn::FormatEvalTable("small (train split)", learn::Evaluate(model, records, train)).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_learn: PAST forward/backward and CT per configuration; --train-demo"};
  std::string demo;
  int assemblies = 120, epochs = 12, max_samples = 24;
  std::uint64_t seed = 1;
  bool no_timing = false, small_only = false;
  app.add_flag("--no-timing", no_timing, "Skip the timing table");
  app.add_flag("--small", small_only, "Time the small configuration only");
  app.add_option("--train-demo", demo, "Train and evaluate the demo model into this folder");
  app.add_option("--assemblies", assemblies, "Demo assemblies")
      ->capture_default_str()
      ->check(assemble::bench::Positive());
  app.add_option("--epochs", epochs, "Demo epochs")
      ->capture_default_str()
      ->check(assemble::bench::Positive());
  app.add_option("--max-samples", max_samples, "Demo samples per assembly")
      ->capture_default_str()
      ->check(assemble::bench::Positive());
  app.add_option("--seed", seed, "Demo seed")->capture_default_str();
  if (const auto code = assemble::bench::ParseCommandLine(app, argc, argv)) return *code;
  const bool timing = !no_timing;
  if (timing) TimingTable(small_only);
  if (!demo.empty()) return TrainDemo(demo, assemblies, epochs, max_samples, seed);
  return 0;
}
