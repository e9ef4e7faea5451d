#include "assemble/dataset/mpi_driver.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>

#include <fmt/format.h>

#include "assemble/common/error.h"

#ifdef ASSEMBLE_HAVE_MPI
#include <mpi.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "assemble/common/interrupt.h"
#include "assemble/common/progress.h"
#include "assemble/common/timer.h"
#endif

namespace assemble::dataset {

bool LaunchedByMpi() {
  // Open MPI's mpirun sets OMPI_COMM_WORLD_SIZE; PMIx and PMI launchers (srun, MPICH's hydra)
  // set PMIX_RANK / PMI_RANK.
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr ||
         std::getenv("PMI_RANK") != nullptr;
}

#ifndef ASSEMBLE_HAVE_MPI

bool HaveMpi() { return false; }

std::optional<BuildSummary> BuildDatasetMpi(const BuildOptions&) {
  throw PreconditionError("this build of assemble has no MPI support");
}

#else

namespace {

constexpr int kTagStatus = 1;  // rank 0 -> workers: 0 go, 2 bad input
constexpr int kTagHello = 2;   // worker -> rank 0: its number of lanes
constexpr int kTagRequest = 3;  // worker lane -> rank 0: {finished source index or -1, outcome}
constexpr int kTagReply = 4;    // rank 0 -> worker lane: next source index, or -1 to stop

// Outcome codes in a request.
constexpr int kOutcomeNone = 0, kOutcomeDone = 1, kOutcomeFailed = 2, kOutcomeInterrupted = 3;

struct MpiSession {
  MpiSession() {
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  ~MpiSession() { MPI_Finalize(); }
  int provided = MPI_THREAD_SINGLE;
  int rank = 0;
  int size = 1;
};

int OutcomeCode(const BlueprintOutcome& outcome) {
  switch (outcome.status) {
    case BlueprintOutcome::Status::kDone: return kOutcomeDone;
    case BlueprintOutcome::Status::kFailed: return kOutcomeFailed;
    case BlueprintOutcome::Status::kInterrupted: return kOutcomeInterrupted;
  }
  return kOutcomeNone;
}

BuildSummary Coordinate(const BuildOptions& options, int size) {
  const Stopwatch watch;
  int status = 0;
  std::string error;
  std::vector<BlueprintSource> sources;
  std::vector<std::size_t> pending;
  try {
    ValidateOptions(options);
    sources = FindBlueprints(options.corpus);
    pending = PrepareRun(options, sources);
  } catch (const InputError& e) {
    status = 2;
    error = e.what();
  }
  for (int r = 1; r < size; ++r) MPI_Send(&status, 1, MPI_INT, r, kTagStatus, MPI_COMM_WORLD);
  if (status != 0) throw InputError(error);

  BuildSummary summary;
  summary.corpus_blueprints = sources.size();
  summary.already_finished = sources.size() - pending.size();
  summary.processes = static_cast<std::size_t>(size);
  int lanes = 0;
  for (int r = 1; r < size; ++r) {
    int worker_lanes = 0;
    MPI_Recv(&worker_lanes, 1, MPI_INT, r, kTagHello, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    lanes += worker_lanes;
  }
  summary.threads = static_cast<std::size_t>(lanes);
  ProgressBar bar("dataset", pending.size());
  if (!options.show_progress) bar.Finish();
  std::size_t next = 0, finished = 0, failed = 0, interrupted = 0;
  int stops = 0;
  while (stops < lanes) {
    // Poll instead of a blocking receive: Open MPI's blocking calls spin, and the coordinator
    // would take a core from the workers.
    int flag = 0;
    MPI_Status probe;
    MPI_Iprobe(MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &flag, &probe);
    if (!flag) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    int request[2] = {-1, kOutcomeNone};
    MPI_Recv(request, 2, MPI_INT, probe.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (request[0] >= 0) {
      if (request[1] == kOutcomeInterrupted) {
        ++interrupted;
      } else {
        ++finished;
        if (request[1] == kOutcomeFailed) ++failed;
        const double rate = finished / std::max(watch.ElapsedSeconds(), 1e-9);
        bar.Update(finished, fmt::format("{:.2f} blueprints/s, ETA {:.0f} s, {} failed", rate,
                                         (pending.size() - finished - interrupted) / std::max(rate, 1e-9),
                                         failed));
      }
    }
    int reply = -1;
    if (next < pending.size() && !InterruptRequested()) reply = static_cast<int>(pending[next++]);
    if (reply < 0) ++stops;
    MPI_Send(&reply, 1, MPI_INT, probe.MPI_SOURCE, kTagReply, MPI_COMM_WORLD);
  }
  bar.Finish();
  summary.processed = finished;
  summary.interrupted = interrupted + (pending.size() - next);
  summary.seconds = watch.ElapsedSeconds();
  FinishDataset(options, &summary);
  return summary;
}

void Work(const BuildOptions& options, const MpiSession& session) {
  int status = 0;
  MPI_Recv(&status, 1, MPI_INT, 0, kTagStatus, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (status != 0) return;
  const std::vector<BlueprintSource> sources = FindBlueprints(options.corpus);
  const bool threaded = session.provided >= MPI_THREAD_SERIALIZED;
  const int lanes = !threaded ? 1
                    : options.threads > 0
                        ? static_cast<int>(options.threads)
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                  static_cast<std::size_t>(lanes));
  MPI_Send(&lanes, 1, MPI_INT, 0, kTagHello, MPI_COMM_WORLD);
  std::mutex mpi_mutex;  // MPI_THREAD_SERIALIZED: one MPI call at a time in this process
  const auto lane = [&](int) {
    int request[2] = {-1, kOutcomeNone};
    while (true) {
      int job = -1;
      {
        std::lock_guard<std::mutex> lock(mpi_mutex);
        MPI_Send(request, 2, MPI_INT, 0, kTagRequest, MPI_COMM_WORLD);
        MPI_Recv(&job, 1, MPI_INT, 0, kTagReply, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      }
      if (job < 0 || static_cast<std::size_t>(job) >= sources.size()) return;
      const BlueprintSource& source = sources[static_cast<std::size_t>(job)];
      try {
        // Isolated for the same reason as in BuildDataset.
        const BlueprintOutcome outcome =
            tbb::this_task_arena::isolate([&] { return ProcessBlueprint(source, options); });
        StoreOutcome(options.out, source, outcome);
        request[0] = job;
        request[1] = OutcomeCode(outcome);
      } catch (const std::exception& e) {
        // Cannot write the result (disk full, folder gone): the coordinator would wait forever.
        std::fprintf(stderr, "error: %s\n", e.what());
        MPI_Abort(MPI_COMM_WORLD, 2);
      }
    }
  };
  if (!threaded) {
    lane(0);
    return;
  }
  tbb::parallel_for(
      tbb::blocked_range<int>(0, lanes, 1),
      [&](const tbb::blocked_range<int>& range) {
        for (int k = range.begin(); k != range.end(); ++k) lane(k);
      },
      tbb::simple_partitioner());
}

}  // namespace

bool HaveMpi() { return true; }

std::optional<BuildSummary> BuildDatasetMpi(const BuildOptions& options) {
  const MpiSession session;
  if (session.size < 2) return BuildDataset(options);  // a singleton: no workers to hand out to
  if (session.rank == 0) return Coordinate(options, session.size);
  Work(options, session);
  return std::nullopt;
}

#endif

}  // namespace assemble::dataset
