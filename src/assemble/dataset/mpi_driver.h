#pragma once

// `assemble dataset` under Open MPI (`mpirun -n K assemble dataset ...`): rank 0 hands out
// blueprint indices one at a time to whichever worker asks (dynamic scheduling); workers process
// them and write their work files; rank 0 writes the index and the summary. No MPI types here.

#include <optional>

#include "assemble/dataset/builder.h"

namespace assemble::dataset {

/// True when this process was started by mpirun (Open MPI's or a PMI launcher's environment is
/// set). MPI is initialised only then, so plain runs pay nothing for it.
bool LaunchedByMpi();

/// True when this build has MPI support.
bool HaveMpi();

/// Runs the whole build across the MPI job. Returns the summary on rank 0, nullopt on the other
/// ranks. On bad input rank 0 throws InputError (after telling the workers to stop); the other
/// ranks return nullopt. Throws PreconditionError when the build has no MPI.
std::optional<BuildSummary> BuildDatasetMpi(const BuildOptions& options);

}  // namespace assemble::dataset
