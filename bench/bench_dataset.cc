// bench_dataset: what `assemble dataset` costs, as Markdown tables.
//  1. Storage (the reason for the layout): one-record work files against one shard, written and
//     read back, for records of realistic size (1024-point target, 8 parts × 512 points).
//  2. Throughput: blueprints/s and blueprints/s per thread of a whole run over a corpus (default
//     the bundled example and the factory and industreal assemblies of ASSEMBLE_ASSEMBLIES_DIR)
//     with 1 thread and with every core.
//
//   bench_dataset [--time-limit S] [--storage-only] [CORPUS...]
#include <fmt/format.h>

#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "assemble/common/rng.h"
#include "assemble/common/timer.h"
#include "assemble/dataset/builder.h"
#include "assemble/dataset/shard.h"
#include "bench/bench_util.h"

namespace fs = std::filesystem;
using namespace assemble;
using namespace assemble::dataset;

namespace {

BlueprintRecord RealisticRecord(int index) {
  Rng rng(static_cast<std::uint64_t>(index));
  BlueprintRecord r;
  r.id = fmt::format("{:06d}", index);
  r.family = "bench";
  r.units = "mm";
  r.num_parts = 8;
  r.target.resize(1024, 6);
  for (Eigen::Index k = 0; k < r.target.size(); ++k)
    r.target.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
  for (int i = 0; i < 8; ++i) {
    PointCloud cloud(512, 6);
    for (Eigen::Index k = 0; k < cloud.size(); ++k)
      cloud.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
    r.part_clouds.push_back(cloud);
    r.poses.push_back(PoseVector::Zero());
  }
  for (PartBits s = 0; s < 100; ++s) {
    r.feasible_states.push_back(s);
    r.next_parts.push_back(~s & 0xFF);
  }
  r.num_sequences = 1000;
  return r;
}

void Storage() {
  const int n = 200;
  std::vector<BlueprintRecord> records;
  for (int k = 0; k < n; ++k) records.push_back(RealisticRecord(k));
  const fs::path dir = fs::temp_directory_path() / fmt::format("bench_dataset_{}", ::getpid());
  fs::create_directories(dir);
  Stopwatch watch;
  for (const BlueprintRecord& r : records) internal::WriteShard(dir / (r.id + ".h5"), {&r}, "");
  const double write_files = watch.ElapsedSeconds();
  watch.Restart();
  std::size_t read = 0;
  for (const BlueprintRecord& r : records) read += internal::ReadShard(dir / (r.id + ".h5")).size();
  const double read_files = watch.ElapsedSeconds();
  std::uintmax_t files_bytes = 0;
  for (const BlueprintRecord& r : records) files_bytes += fs::file_size(dir / (r.id + ".h5"));
  std::vector<const BlueprintRecord*> pointers;
  for (const BlueprintRecord& r : records) pointers.push_back(&r);
  watch.Restart();
  internal::WriteShard(dir / "shard.h5", pointers, "train");
  const double write_shard = watch.ElapsedSeconds();
  watch.Restart();
  read += internal::ReadShard(dir / "shard.h5").size();
  const double read_shard = watch.ElapsedSeconds();
  const std::uintmax_t shard_bytes = fs::file_size(dir / "shard.h5");
  fs::remove_all(dir);
  std::printf("## Storage: %d blueprints of 8 parts (1024 + 8 × 512 points, 100 states)\n\n", n);
  std::printf(
      "| layout | write ms/blueprint | read ms/blueprint | KB/blueprint |\n|---|---:|---:|---:|\n");
  std::printf("| one file per blueprint (work files) | %.2f | %.2f | %.1f |\n",
              1e3 * write_files / n, 1e3 * read_files / n, files_bytes / 1024.0 / n);
  std::printf("| one shard of %d | %.2f | %.2f | %.1f |\n\n", n, 1e3 * write_shard / n,
              1e3 * read_shard / n, shard_bytes / 1024.0 / n);
  if (read != 2u * n) std::printf("error: read %zu records\n", read);
}

void Throughput(const std::vector<fs::path>& corpus, double time_limit) {
  const std::size_t cores = static_cast<std::size_t>(std::max(1, bench::UsableCpus()));
  std::printf("## Throughput (%s, %zu usable cores, --time-limit %.0f s)\n\n",
              bench::CpuModel().c_str(), cores, time_limit);
  std::printf(
      "| threads | blueprints | done | failed | sequences | samples | seconds | blueprints/s | per "
      "thread |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<std::size_t> thread_counts = {1};
  if (cores > 1) thread_counts.push_back(cores);
  for (std::size_t threads : thread_counts) {
    BuildOptions options;
    options.corpus = corpus;
    options.out =
        fs::temp_directory_path() / fmt::format("bench_dataset_run_{}_{}", ::getpid(), threads);
    options.time_limit_s = time_limit;
    options.threads = threads;
    const BuildSummary s = BuildDataset(options);
    std::size_t failed = 0;
    for (const auto& [reason, count] : s.failed) failed += count;
    double sequences = s.band_sequences[0] + s.band_sequences[1] + s.band_sequences[2];
    const double rate = s.processed / std::max(s.seconds, 1e-9);
    std::printf("| %zu | %zu | %zu | %zu | %.0f | %zu | %.1f | %.3f | %.3f |\n", threads,
                s.corpus_blueprints, s.blueprints, failed, sequences, s.samples, s.seconds, rate,
                rate / threads);
    std::fflush(stdout);
    fs::remove_all(options.out);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_dataset: storage layouts, and assemble dataset's blueprints/s"};
  double time_limit = 60;
  bool storage_only = false;
  std::vector<fs::path> corpus;
  app.add_option("--time-limit", time_limit, "Seconds per blueprint")
      ->capture_default_str()
      ->check(assemble::bench::Positive());
  app.add_flag("--storage-only", storage_only, "Only the storage layouts");
  app.add_option("corpus", corpus,
                 "Assembly folders or folders of them (default: the beam, factory, industreal)");
  if (const auto code = assemble::bench::ParseCommandLine(app, argc, argv)) return *code;
  try {
    Storage();
    if (storage_only) return 0;
    if (corpus.empty()) {
      corpus.push_back(fs::path(ASSEMBLE_SOURCE_DIR) / "examples" / "beam");
      for (const char* source : {"factory", "industreal"}) {
        const fs::path folder = fs::path(ASSEMBLE_ASSEMBLIES_DIR) / source;
        if (fs::is_directory(folder)) corpus.push_back(folder);
      }
    }
    Throughput(corpus, time_limit);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
