#include "assemble/dataset/builder.h"

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/progress.h"
#include "assemble/common/rng.h"
#include "assemble/common/timer.h"
#include "assemble/dataset/blueprint.h"
#include "assemble/dataset/shard.h"
#include "assemble/dataset/writer.h"
#include "assemble/disassembly/planner.h"
#include "assemble/disassembly/removal.h"
#include "assemble/io/assembly_loader.h"
#include "assemble/io/atomic_file.h"
#include "assemble/io/mesh_reader.h"

namespace assemble::dataset {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kFailedSuffix = ".failed.json";
constexpr const char* kOptionsFile = "options.json";
constexpr const char* kSummaryFile = "summary.json";

json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": cannot read the file");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: malformed JSON: {}", path.string(), e.what()));
  }
}

bool IsAssemblyFolder(const fs::path& folder) {
  std::error_code ec;
  if (fs::exists(folder / "assembly.json", ec) || fs::exists(folder / "config.json", ec))
    return true;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code file_ec;
    if (it->is_regular_file(file_ec) && io::IsMeshExtension(it->path().extension().string()))
      return true;
  }
  return false;
}

std::string FamilyOf(const fs::path& folder) {
  const fs::path path = folder / "blueprint.json";
  std::error_code ec;
  if (!fs::exists(path, ec)) return "real";
  const json j = ReadJson(path);
  if (!j.is_object()) throw InputError(path.string() + ": expected a JSON object");
  if (!j.contains("family")) return "real";
  if (!j["family"].is_string() || j["family"].get<std::string>().empty()) {
    throw InputError(path.string() + ": \"family\" must be a non-empty string");
  }
  return j["family"].get<std::string>();
}

// The options that change what a blueprint's record holds: a rerun must use the same ones.
json RecordOptions(const BuildOptions& o) {
  json j = {{"seed", o.seed},
            {"time_limit_s", o.time_limit_s},
            {"max_states", o.max_states},
            {"target_points", o.target_points},
            {"part_points", o.part_points},
            {"max_samples_per_blueprint", o.max_samples_per_blueprint},
            {"chain_pushes", o.chain_pushes}};
  // Only when set, so that folders written before the option existed still resume without it.
  if (o.max_simulations > 0) j["max_simulations"] = o.max_simulations;
  if (o.max_screw_anisotropy < 1) j["max_screw_anisotropy"] = o.max_screw_anisotropy;
  return j;
}

// Keeps `keep` of the record's states, chosen with the blueprint's seed (partial Fisher–Yates),
// in their sorted order.
void CapStates(std::size_t keep, std::uint64_t seed, BlueprintRecord* record) {
  const std::size_t n = record->feasible_states.size();
  if (keep == 0 || n <= keep) return;
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  Rng rng(seed ^ 0x5A4D504C45530000ull);
  for (std::size_t k = 0; k < keep; ++k) std::swap(order[k], order[k + rng.UniformIndex(n - k)]);
  order.resize(keep);
  std::sort(order.begin(), order.end());
  std::vector<PartBits> states, next;
  for (std::size_t k : order) {
    states.push_back(record->feasible_states[k]);
    next.push_back(record->next_parts[k]);
  }
  record->feasible_states = std::move(states);
  record->next_parts = std::move(next);
}

std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

int Band(std::uint32_t num_parts) { return num_parts <= 3 ? 0 : num_parts <= 7 ? 1 : 2; }

}  // namespace

void ValidateOptions(const BuildOptions& o) {
  ASSEMBLE_INPUT_UNLESS(!o.corpus.empty(), "no corpus folder given");
  ASSEMBLE_INPUT_UNLESS(!o.out.empty(), "-o: an output folder is required");
  ASSEMBLE_INPUT_UNLESS(
      std::isfinite(o.time_limit_s) && o.time_limit_s > 0 && o.time_limit_s <= 1e6,
      "--time-limit: expected seconds in (0, 1e6], got {}", o.time_limit_s);
  ASSEMBLE_INPUT_UNLESS(o.target_points >= 1 && o.target_points <= 1000000,
                        "--target-points: expected 1 to 1000000, got {}", o.target_points);
  ASSEMBLE_INPUT_UNLESS(o.part_points >= 1 && o.part_points <= 100000,
                        "--part-points: expected 1 to 100000, got {}", o.part_points);
  ASSEMBLE_INPUT_UNLESS(o.max_states >= 1, "--max-states: expected at least 1");
  ASSEMBLE_INPUT_UNLESS(o.threads <= 4096, "--threads: expected 0 (all cores) to 4096, got {}",
                        o.threads);
  ASSEMBLE_INPUT_UNLESS(o.shard_blueprints >= 1, "--shard-blueprints: expected at least 1");
  // Recorded in options.json, where a NaN would not read back.
  ASSEMBLE_INPUT_UNLESS(std::isfinite(o.max_screw_anisotropy) && o.max_screw_anisotropy >= 0,
                        "max_screw_anisotropy: expected a finite value >= 0, got {}",
                        o.max_screw_anisotropy);
}

std::vector<BlueprintSource> FindBlueprints(const std::vector<fs::path>& corpus) {
  std::vector<BlueprintSource> sources;
  for (const fs::path& argument : corpus) {
    std::error_code ec;
    if (!fs::exists(argument, ec)) throw InputError(argument.string() + ": no such corpus folder");
    if (!fs::is_directory(argument, ec)) {
      throw InputError(argument.string() +
                       ": not a folder (give assembly folders or folders of them)");
    }
    std::vector<fs::path> folders;
    if (IsAssemblyFolder(argument)) {
      folders.push_back(argument);
    } else {
      for (fs::directory_iterator it(argument, ec), end; !ec && it != end; it.increment(ec)) {
        std::error_code dir_ec;
        if (it->is_directory(dir_ec) && !it->path().filename().string().starts_with(".")) {
          folders.push_back(it->path());
        }
      }
      if (ec)
        throw InputError(
            fmt::format("{}: cannot list the folder: {}", argument.string(), ec.message()));
      if (folders.empty()) {
        throw InputError(argument.string() +
                         ": no assemblies in it (neither part meshes nor assembly folders)");
      }
    }
    for (const fs::path& folder : folders) {
      BlueprintSource source;
      source.folder = folder;
      source.id = fs::absolute(folder).lexically_normal().filename().string();
      if (source.id.empty())
        source.id = fs::absolute(folder).lexically_normal().parent_path().filename().string();
      source.family = FamilyOf(folder);
      sources.push_back(std::move(source));
    }
  }
  std::sort(sources.begin(), sources.end(),
            [](const BlueprintSource& a, const BlueprintSource& b) { return a.id < b.id; });
  for (std::size_t k = 1; k < sources.size(); ++k) {
    if (sources[k].id == sources[k - 1].id) {
      throw InputError(
          fmt::format("{}: blueprint id '{}' is also {} (ids are folder names and must be unique)",
                      sources[k].folder.string(), sources[k].id, sources[k - 1].folder.string()));
    }
  }
  return sources;
}

BlueprintOutcome ProcessBlueprint(const BlueprintSource& source, const BuildOptions& options) {
  const Stopwatch watch;
  BlueprintOutcome outcome;
  const auto fail = [&](const std::string& reason, const std::string& message) {
    outcome.status = BlueprintOutcome::Status::kFailed;
    outcome.reason = reason;
    outcome.message = FirstLine(message);
    outcome.seconds = watch.ElapsedSeconds();
    return outcome;
  };
  try {
    std::optional<io::LoadedAssembly> loaded;
    try {
      loaded.emplace(io::LoadAssembly(source.folder));
    } catch (const InputError& e) {
      return fail("load", e.what());
    }
    const geometry::Assembly& assembly = loaded->assembly;
    if (assembly.num_parts() > disassembly::kMaxParts) {
      return fail("too_many_parts", fmt::format("{} parts (at most {})", assembly.num_parts(),
                                                disassembly::kMaxParts));
    }
    disassembly::RemovalOptions removal;
    removal.chain_pushes = options.chain_pushes;
    removal.max_screw_anisotropy = options.max_screw_anisotropy;
    const disassembly::PhysicsRemovalOracle oracle(assembly, removal);
    disassembly::PlannerOptions planner;
    planner.enumerate_all = true;
    planner.time_limit_s = options.time_limit_s;
    planner.max_states = options.max_states;
    planner.max_simulations = options.max_simulations;
    const disassembly::DisassemblyResult result =
        disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{}, planner);
    switch (result.status) {
      case disassembly::PlanStatus::kSolved:
        break;
      case disassembly::PlanStatus::kNoSolution:
        return fail("no_sequence", result.message);
      case disassembly::PlanStatus::kTimeLimit:
        return fail("time_limit", result.message);
      case disassembly::PlanStatus::kStateLimit:
        return fail("state_limit", result.message);
      case disassembly::PlanStatus::kWorkLimit:
        return fail("work_limit", result.message);
      case disassembly::PlanStatus::kInterrupted:
        outcome.status = BlueprintOutcome::Status::kInterrupted;
        outcome.seconds = watch.ElapsedSeconds();
        return outcome;
    }
    const std::uint64_t seed = BlueprintSeed(options.seed, source.id);
    CloudOptions clouds;
    clouds.target_points = options.target_points;
    clouds.part_points = options.part_points;
    clouds.seed = seed;
    outcome.record = MakeBlueprintGeometry(assembly, clouds);
    outcome.record.id = source.id;
    outcome.record.family = source.family;
    SetLabels(result, &outcome.record);
    outcome.num_feasible_states = outcome.record.feasible_states.size();
    CapStates(options.max_samples_per_blueprint, seed, &outcome.record);
    outcome.status = BlueprintOutcome::Status::kDone;
  } catch (const std::exception& e) {
    // A batch driver: one blueprint's internal error must not stop the corpus.
    return fail("error", e.what());
  }
  outcome.seconds = watch.ElapsedSeconds();
  return outcome;
}

fs::path WorkFolder(const fs::path& out) { return out / "work"; }

void StoreOutcome(const fs::path& out, const BlueprintSource& source,
                  const BlueprintOutcome& outcome) {
  const fs::path work = WorkFolder(out);
  if (outcome.status == BlueprintOutcome::Status::kDone) {
    internal::WriteShard(work / (source.id + ".h5"), {&outcome.record}, "");
  } else if (outcome.status == BlueprintOutcome::Status::kFailed) {
    const json j = {{"id", source.id},
                    {"source", source.folder.string()},
                    {"reason", outcome.reason},
                    {"message", outcome.message},
                    {"seconds", outcome.seconds}};
    io::WriteFileAtomically(work / (source.id + kFailedSuffix), j.dump(1) + "\n");
  }
}

std::vector<std::size_t> PrepareRun(const BuildOptions& options,
                                    const std::vector<BlueprintSource>& sources) {
  std::error_code ec;
  const fs::path work = WorkFolder(options.out);
  fs::create_directories(work, ec);
  if (ec)
    throw InputError(fmt::format("{}: cannot create the folder: {}", work.string(), ec.message()));
  const fs::path options_path = options.out / kOptionsFile;
  const json wanted = RecordOptions(options);
  if (fs::exists(options_path, ec)) {
    const json earlier = ReadJson(options_path);
    for (const auto& [key, value] : wanted.items()) {
      if (!earlier.contains(key) || earlier[key] != value) {
        throw InputError(fmt::format(
            "{}: this folder was written with {} = {}, not {}; rerun with the same options or "
            "give another -o folder",
            options_path.string(), key, earlier.contains(key) ? earlier[key].dump() : "(none)",
            value.dump()));
      }
    }
    for (const auto& [key, value] : earlier.items()) {  // a budget set then, unset now
      if (!wanted.contains(key)) {
        throw InputError(fmt::format(
            "{}: this folder was written with {} = {}, not (none); rerun with the same options or "
            "give another -o folder",
            options_path.string(), key, value.dump()));
      }
    }
  } else {
    io::WriteFileAtomically(options_path, wanted.dump(1) + "\n");
  }
  // Temporaries of a killed run; a finished blueprint has exactly its final file.
  std::set<std::string> finished;
  std::vector<fs::path> temporaries;
  for (fs::directory_iterator it(work, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (internal::IsShardTemporary(it->path()) || name.find(".tmp") != std::string::npos) {
      temporaries.push_back(it->path());
    } else if (name.ends_with(kFailedSuffix)) {
      finished.insert(name.substr(0, name.size() - std::string(kFailedSuffix).size()));
    } else if (name.ends_with(".h5")) {
      finished.insert(name.substr(0, name.size() - 3));
    }
  }
  if (ec)
    throw InputError(fmt::format("{}: cannot list the folder: {}", work.string(), ec.message()));
  // And the top-level files' temporaries (WriteFileAtomically names them `<file>.tmp<pid>`).
  for (fs::directory_iterator it(options.out, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    for (const char* file : {kOptionsFile, kSummaryFile, internal::kIndexFile}) {
      if (name.starts_with(std::string(file) + ".tmp")) temporaries.push_back(it->path());
    }
  }
  for (const fs::path& path : temporaries) fs::remove(path, ec);
  std::vector<std::size_t> pending;
  for (std::size_t k = 0; k < sources.size(); ++k) {
    if (!finished.count(sources[k].id)) pending.push_back(k);
  }
  return pending;
}

void FinishDataset(const BuildOptions& options, BuildSummary* summary) {
  const fs::path work = WorkFolder(options.out);
  std::vector<std::string> ids;
  std::vector<BlueprintFailure> failures;
  std::error_code ec;
  std::vector<fs::path> failure_files;
  for (fs::directory_iterator it(work, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (internal::IsShardTemporary(it->path()) || name.find(".tmp") != std::string::npos) continue;
    if (name.ends_with(kFailedSuffix)) {
      failure_files.push_back(it->path());
    } else if (name.ends_with(".h5")) {
      ids.push_back(name.substr(0, name.size() - 3));
    }
  }
  if (ec)
    throw InputError(fmt::format("{}: cannot list the folder: {}", work.string(), ec.message()));
  std::sort(ids.begin(), ids.end());
  std::sort(failure_files.begin(), failure_files.end());
  const std::set<std::string> done(ids.begin(), ids.end());
  for (const fs::path& path : failure_files) {
    const json j = ReadJson(path);
    try {
      BlueprintFailure failure{j.at("id").get<std::string>(), j.value("source", ""),
                               j.at("reason").get<std::string>(), j.value("message", "")};
      if (!done.count(failure.id)) failures.push_back(std::move(failure));
    } catch (const json::exception& e) {
      throw InputError(fmt::format("{}: malformed failure record: {}", path.string(), e.what()));
    }
  }
  DatasetContents contents;
  contents.ids = ids;
  contents.load = [&](std::size_t k) {
    std::vector<BlueprintRecord> records = internal::ReadShard(work / (ids[k] + ".h5"));
    if (records.size() != 1)
      throw InputError(
          fmt::format("{}: expected one blueprint", (work / (ids[k] + ".h5")).string()));
    return std::move(records[0]);
  };
  contents.failures = failures;
  contents.options_json = RecordOptions(options).dump();
  contents.test_count = TestCount(ids.size(), options.test_count);
  contents.shard_blueprints = options.shard_blueprints;
  const std::vector<WrittenBlueprint> written = WriteDataset(options.out, contents);

  BuildSummary& s = *summary;
  s.blueprints = written.size();
  s.failed.clear();
  for (const BlueprintFailure& f : failures) ++s.failed[f.reason];
  std::set<std::string> shards;
  for (const WrittenBlueprint& w : written) {
    const int band = Band(w.num_parts);
    ++s.band_blueprints[band];
    s.band_sequences[band] += w.num_sequences;
    s.band_samples[band] += w.num_samples;
    s.samples += w.num_samples;
    if (w.num_parts == 2) s.pose_only_samples += w.num_samples;
    (w.is_test ? s.test_blueprints : s.train_blueprints) += 1;
    (w.is_test ? s.test_samples : s.train_samples) += w.num_samples;
  }
  s.shards = (s.train_blueprints + options.shard_blueprints - 1) / options.shard_blueprints +
             (s.test_blueprints + options.shard_blueprints - 1) / options.shard_blueprints;
  json failed = json::object();
  for (const auto& [reason, count] : s.failed) failed[reason] = count;
  const json j = {{"format", "assemble-dataset-summary/1"},
                  {"corpus_blueprints", s.corpus_blueprints},
                  {"already_finished", s.already_finished},
                  {"processed", s.processed},
                  {"interrupted", s.interrupted},
                  {"seconds", s.seconds},
                  {"processes", s.processes},
                  {"threads", s.threads},
                  {"blueprints", s.blueprints},
                  {"failed", failed},
                  {"bands", json::array({{{"steps", "<=3"},
                                          {"blueprints", s.band_blueprints[0]},
                                          {"sequences", s.band_sequences[0]},
                                          {"samples", s.band_samples[0]}},
                                         {{"steps", "4-7"},
                                          {"blueprints", s.band_blueprints[1]},
                                          {"sequences", s.band_sequences[1]},
                                          {"samples", s.band_samples[1]}},
                                         {{"steps", ">7"},
                                          {"blueprints", s.band_blueprints[2]},
                                          {"sequences", s.band_sequences[2]},
                                          {"samples", s.band_samples[2]}}})},
                  {"samples", s.samples},
                  {"pose_only_samples", s.pose_only_samples},
                  {"train", {{"blueprints", s.train_blueprints}, {"samples", s.train_samples}}},
                  {"test", {{"blueprints", s.test_blueprints}, {"samples", s.test_samples}}}};
  io::WriteFileAtomically(options.out / kSummaryFile, j.dump(1) + "\n");
}

BuildSummary BuildDataset(const BuildOptions& options) {
  ValidateOptions(options);
  const Stopwatch watch;
  const std::vector<BlueprintSource> sources = FindBlueprints(options.corpus);
  const std::vector<std::size_t> pending = PrepareRun(options, sources);
  BuildSummary summary;
  summary.corpus_blueprints = sources.size();
  summary.already_finished = sources.size() - pending.size();
  const std::size_t threads =
      options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  summary.threads = threads;
  {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    std::mutex mutex;
    std::size_t finished = 0, failed = 0, interrupted = 0;
    ProgressBar bar("dataset", pending.size());
    if (!options.show_progress) bar.Finish();
    bar.Update(0, fmt::format("{} threads", threads));
    const Stopwatch run;
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, pending.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t k = range.begin(); k != range.end(); ++k) {
            if (InterruptRequested()) {
              std::lock_guard<std::mutex> lock(mutex);
              ++interrupted;
              continue;
            }
            const BlueprintSource& source = sources[pending[k]];
            // Isolated: while this blueprint's search waits on its own parallel loops, the thread
            // may not pick up another blueprint, which would stall this one (and its time budget)
            // behind a whole other enumeration.
            const BlueprintOutcome outcome =
                tbb::this_task_arena::isolate([&] { return ProcessBlueprint(source, options); });
            StoreOutcome(options.out, source, outcome);
            std::lock_guard<std::mutex> lock(mutex);
            if (outcome.status == BlueprintOutcome::Status::kInterrupted) {
              ++interrupted;
              continue;
            }
            ++finished;
            if (outcome.status == BlueprintOutcome::Status::kFailed) ++failed;
            const double elapsed = run.ElapsedSeconds();
            const double rate = finished / std::max(elapsed, 1e-9);
            const double eta = (pending.size() - finished) / std::max(rate, 1e-9);
            bar.Update(finished, fmt::format("{:.2f} blueprints/s, ETA {:.0f} s, {} failed", rate,
                                             eta, failed));
          }
        },
        tbb::simple_partitioner());
    bar.Finish();
    summary.processed = finished;
    summary.interrupted = interrupted;
  }
  summary.seconds = watch.ElapsedSeconds();
  FinishDataset(options, &summary);
  return summary;
}

std::string FormatSummary(const BuildOptions& options, const BuildSummary& s) {
  std::string text;
  std::size_t failed = 0;
  std::string reasons;
  for (const auto& [reason, count] : s.failed) {
    failed += count;
    reasons += fmt::format("{}{} {}", reasons.empty() ? "" : ", ", reason, count);
  }
  text += fmt::format("dataset     {} (seed {}, {} blueprints in the corpus)\n",
                      options.out.string(), options.seed, s.corpus_blueprints);
  text += fmt::format("blueprints  {} done, {} failed{}\n", s.blueprints, failed,
                      reasons.empty() ? "" : " (" + reasons + ")");
  text += fmt::format("this run    {} finished, {} already finished, {} left{}\n", s.processed,
                      s.already_finished, s.interrupted,
                      s.interrupted ? " (interrupted: rerun to resume)" : "");
  text += "\n| sequence length | blueprints | sequences | samples |\n|---|---:|---:|---:|\n";
  const char* bands[3] = {"<= 3 steps", "4-7 steps", "> 7 steps"};
  double sequences = 0;
  for (int b = 0; b < 3; ++b) {
    text += fmt::format("| {} | {} | {:.0f} | {} |\n", bands[b], s.band_blueprints[b],
                        s.band_sequences[b], s.band_samples[b]);
    sequences += s.band_sequences[b];
  }
  text += fmt::format("| total | {} | {:.0f} | {} |\n\n", s.blueprints, sequences, s.samples);
  text += fmt::format("samples     {} ({} pose-only, from two-part blueprints)\n", s.samples,
                      s.pose_only_samples);
  text +=
      fmt::format("split       train {} blueprints / {} samples, test {} blueprints / {} samples\n",
                  s.train_blueprints, s.train_samples, s.test_blueprints, s.test_samples);
  const double rate = s.processed / std::max(s.seconds, 1e-9);
  text += fmt::format(
      "time        {:.2f} s, {:.3f} blueprints/s ({:.3f} per thread, {} threads, {} process{})\n",
      s.seconds, rate, rate / std::max<std::size_t>(s.threads, 1), s.threads, s.processes,
      s.processes == 1 ? "" : "es");
  text += fmt::format("written     {}/index.json, {} shard{}, summary.json\n", options.out.string(),
                      s.shards, s.shards == 1 ? "" : "s");
  return text;
}

}  // namespace assemble::dataset
