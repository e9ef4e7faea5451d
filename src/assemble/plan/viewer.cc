#include "assemble/plan/viewer.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "assemble/io/atomic_file.h"

namespace assemble::plan {

// Generated at build time from viewer/index.html and viewer/viewer.js (viewer_assets.cc).
extern const char* const kViewerIndexHtml;
extern const char* const kViewerJs;

namespace {

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  ASSEMBLE_INPUT_UNLESS(in.good(), "{}: cannot read", path.string());
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Six significant digits: well below a pixel at any zoom the viewer offers, a third of the size.
void AppendNumber(std::string* out, double x) {
  *out += fmt::format("{:.6g}", std::abs(x) < 1e-300 ? 0.0 : x);
}

std::string PlanDataJs(const Plan& plan) {
  const geometry::Assembly& assembly = *plan.assembly;
  std::string out = "// Plan and meshes for the assemble viewer (generated; see plan.json).\n";
  out += "window.ASSEMBLE_PLAN = {\"plan\": ";
  out += PlanToJson(plan);
  out += ", \"meshes\": {";
  for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
    const geometry::TriangleMesh& mesh = assembly.part(i).mesh;
    if (i > 0) out += ",";
    out += '\n';
    out += nlohmann::json(assembly.part(i).id).dump();
    out += ": {\"positions\": [";
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
      for (int k = 0; k < 3; ++k) {
        if (v + k > 0) out += ",";
        AppendNumber(&out, mesh.vertices[v][k]);
      }
    }
    out += "], \"indices\": [";
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      if (f > 0) out += ",";
      out += fmt::format("{},{},{}", mesh.faces[f][0], mesh.faces[f][1], mesh.faces[f][2]);
    }
    out += "]}";
  }
  out += "}};\n";
  return out;
}

}  // namespace

std::filesystem::path FindThreeJs(const ViewerOptions& options) {
  // The first of: the option, $ASSEMBLE_THREE_DIR, the folder found at build time.
  std::vector<std::filesystem::path> candidates;
  if (!options.three_dir.empty()) {
    candidates.push_back(options.three_dir);
  } else if (const char* env = std::getenv("ASSEMBLE_THREE_DIR"); env != nullptr && *env != '\0') {
    candidates.emplace_back(env);
  } else {
    candidates.emplace_back(ASSEMBLE_THREE_JS_DIR);
  }
  for (const std::filesystem::path& dir : candidates) {
    if (std::filesystem::exists(dir / "three.min.js") &&
        std::filesystem::exists(dir / "examples/js/controls/OrbitControls.js")) {
      return dir;
    }
  }
  throw InputError(fmt::format(
      "{}: three.js for the viewer not found (needs three.min.js and "
      "examples/js/controls/OrbitControls.js; install Debian's libjs-three or set "
      "ASSEMBLE_THREE_DIR)",
      candidates.front().string()));
}

std::filesystem::path WriteViewer(const Plan& plan, const std::filesystem::path& outdir,
                                  const ViewerOptions& options) {
  ASSEMBLE_DEMAND(plan.assembly != nullptr);
  const std::filesystem::path three = FindThreeJs(options);
  io::WriteFileAtomically(outdir / "three.min.js", ReadText(three / "three.min.js"));
  io::WriteFileAtomically(outdir / "OrbitControls.js",
                          ReadText(three / "examples/js/controls/OrbitControls.js"));
  io::WriteFileAtomically(outdir / "viewer.js", kViewerJs);
  io::WriteFileAtomically(outdir / "plan-data.js", PlanDataJs(plan));
  const std::filesystem::path index = outdir / "index.html";
  io::WriteFileAtomically(index, kViewerIndexHtml);
  return index;
}

std::vector<std::filesystem::path> WriteSnapshots(const std::filesystem::path& index_html,
                                                  std::size_t steps,
                                                  const std::filesystem::path& outdir,
                                                  const SnapshotOptions& options) {
  ASSEMBLE_INPUT_UNLESS(std::filesystem::exists(options.chromium),
                        "{}: Chromium not found (needed for --snapshots; install Debian's "
                        "chromium)",
                        options.chromium.string());
  const std::filesystem::path page = std::filesystem::absolute(index_html);
  std::vector<std::filesystem::path> written;
  for (std::size_t k = 0; k <= steps; ++k) {
    const std::filesystem::path png = outdir / fmt::format("step_{:02d}.png", k);
    const std::filesystem::path partial = outdir / fmt::format(".step_{:02d}.partial.png", k);
    // Headless Chromium with SwiftShader WebGL (the flags that worked offline in
    // ../shared/DEPENDENCIES.md); its own output goes to a log beside the images.
    const std::string command = fmt::format(
        "'{}' --headless --no-sandbox --disable-gpu --use-angle=swiftshader "
        "--enable-unsafe-swiftshader --disable-background-networking --disable-component-update "
        "--disable-sync --no-first-run --hide-scrollbars --window-size={},{} "
        "--virtual-time-budget=8000 --screenshot='{}' 'file://{}?step={}&t={}' "
        ">>'{}' 2>&1",
        options.chromium.string(), options.width, options.height, partial.string(),
        page.string(), k, k == steps ? 1.0 : options.t, (outdir / "snapshots.log").string());
    const int status = std::system(command.c_str());
    if (status != 0 || !std::filesystem::exists(partial)) {
      std::filesystem::remove(partial);
      throw InputError(fmt::format("{}: Chromium could not render the snapshot (exit {}; see {})",
                                   png.string(), status, (outdir / "snapshots.log").string()));
    }
    std::filesystem::rename(partial, png);
    written.push_back(png);
  }
  return written;
}

}  // namespace assemble::plan
