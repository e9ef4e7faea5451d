#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "assemble/plan/plan.h"

namespace assemble::plan {

struct ViewerOptions {
  /// Where three.min.js and examples/js/controls/OrbitControls.js are (Debian's libjs-three);
  /// empty: $ASSEMBLE_THREE_DIR if set, else the folder configured at build time
  /// (ASSEMBLE_THREE_JS_DIR, default /usr/share/javascript/three).
  std::filesystem::path three_dir;
};

/// The folder that holds three.js for the viewer, or an InputError saying how to get it.
std::filesystem::path FindThreeJs(const ViewerOptions& options = {});

/// Writes the static viewer into `outdir`: index.html, viewer.js, three.min.js, OrbitControls.js
/// and plan-data.js (the plan JSON and every part's mesh, so the page needs no fetch and works
/// from file:// and offline). Each file is written atomically. Returns the path of index.html.
std::filesystem::path WriteViewer(const Plan& plan, const std::filesystem::path& outdir,
                                  const ViewerOptions& options = {});

struct SnapshotOptions {
  std::filesystem::path chromium = "/usr/bin/chromium";
  int width = 1280, height = 800;
  double t = 0.6;  ///< where along each step's path the moving part is shown (0 to 1)
};

/// One PNG per viewer step (0 = the blueprint, k = plan step k), rendered by headless Chromium
/// from `index_html` into `outdir`/step_<k>.png. Returns the files written; throws InputError when
/// Chromium is missing or a snapshot fails.
std::vector<std::filesystem::path> WriteSnapshots(const std::filesystem::path& index_html,
                                                  std::size_t steps,
                                                  const std::filesystem::path& outdir,
                                                  const SnapshotOptions& options = {});

}  // namespace assemble::plan
