#pragma once

#include <ctime>
#include <iostream>
#include <vector>

#include "assemble/physics/push_simulator.h"

namespace assemble::testing {

/// CPU time of this thread (the machines these run on are shared, so wall time is noisy).
inline double ThreadSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Runs a push, times it and prints its cost (the numbers in the physics report come from here).
inline physics::PushResult TimedPush(const char* label, const geometry::PartGeometry& moving,
                            const Eigen::Isometry3d& X, const std::vector<physics::StaticBody>& statics,
                            const physics::PushOptions& options) {
  const double start = ThreadSeconds();
  physics::PushResult result = physics::SimulatePush(moving, X, statics, options);
  const double seconds = ThreadSeconds() - start;
  std::cout << "[push] " << label << ": " << physics::ToString(result.status) << ", " << result.steps
            << " steps (" << result.rejected_steps << " halved), " << result.path_W.size()
            << " poses, " << result.sdf_lookups << " lookups, " << seconds * 1e3 << " ms, "
            << (result.steps > 0 ? seconds * 1e6 / result.steps : 0.0) << " us/step, max pen "
            << result.max_penetration << ", initial " << result.initial_penetration << " ("
            << result.message << ")\n";
  return result;
}

}  // namespace assemble::testing
