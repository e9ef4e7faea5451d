#include "assemble/io/assembly_loader.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <tbb/parallel_for.h>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/io/json_util.h"

namespace assemble::io {
namespace fs = std::filesystem;
using geometry::Assembly;
using geometry::Part;
using geometry::Units;
using nlohmann::json;

const char* ToString(AssemblyFormat format) {
  switch (format) {
    case AssemblyFormat::kPlainFolder: return "plain-folder";
    case AssemblyFormat::kAsapConfig: return "asap-config";
    case AssemblyFormat::kManifest: return "manifest";
  }
  return "unknown";
}

std::vector<fs::path> FindAssemblyFolders(const fs::path& root) {
  std::vector<fs::path> folders;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) return folders;
  for (const auto& source : fs::directory_iterator(root, ec)) {
    if (!source.is_directory(ec)) continue;
    for (const auto& assembly : fs::directory_iterator(source.path(), ec)) {
      if (assembly.is_directory(ec)) folders.push_back(assembly.path());
    }
  }
  std::sort(folders.begin(), folders.end());
  return folders;
}

std::optional<Eigen::Vector3d> ParseUpAxis(const std::string& text) {
  std::string t;
  for (char c : text) {
    if (!std::isspace(static_cast<unsigned char>(c))) t += static_cast<char>(std::tolower(c));
  }
  double sign = 1;
  std::string axis = t;
  if (!axis.empty() && (axis[0] == '+' || axis[0] == '-')) {
    sign = axis[0] == '-' ? -1 : 1;
    axis = axis.substr(1);
  }
  if (axis == "x") return Eigen::Vector3d(sign, 0, 0);
  if (axis == "y") return Eigen::Vector3d(0, sign, 0);
  if (axis == "z") return Eigen::Vector3d(0, 0, sign);
  std::replace(t.begin(), t.end(), ',', ' ');
  std::istringstream in(t);
  Eigen::Vector3d v;
  if (!(in >> v.x() >> v.y() >> v.z())) return std::nullopt;
  std::string rest;
  if (in >> rest) return std::nullopt;
  if (!v.allFinite() || v.norm() < 1e-12) return std::nullopt;
  return v.normalized();
}

namespace {

struct PartSpec {
  std::string id;
  fs::path mesh_path;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Isometry3d> X_WP_rest;
};

json ReadJsonFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open for reading");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line 3, column 5: ...".
    std::string what = e.what();
    const std::size_t at = what.find("] ");
    throw InputError(path.string() + ": malformed JSON: " +
                     (at == std::string::npos ? what : what.substr(at + 2)));
  }
}

// ASAP states are [x, y, z, ex, ey, ez]: extrinsic x-y-z Euler angles, v_world = R v + p with
// R = Rz(ez) Ry(ey) Rx(ex).
Eigen::Isometry3d PoseFromAsapState(const json& state, const std::string& context) {
  if (!state.is_array() || state.size() != 6 ||
      !std::all_of(state.begin(), state.end(), [](const json& x) { return x.is_number(); })) {
    throw InputError(context + ": expected [x, y, z, ex, ey, ez] numbers");
  }
  double s[6];
  for (int i = 0; i < 6; ++i) {
    s[i] = state[static_cast<std::size_t>(i)].get<double>();
    if (!std::isfinite(s[i])) throw InputError(context + ": non-finite value");
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(s[5], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(s[4], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(s[3], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(s[0], s[1], s[2]);
  return X;
}

bool IsAsapConfig(const json& j) {
  if (!j.is_object()) return false;
  const json& parts = j.contains("parts") && j["parts"].is_object() ? j["parts"] : j;
  return std::any_of(parts.begin(), parts.end(),
                     [](const json& v) { return v.is_object() && v.contains("final_state"); });
}

std::vector<fs::path> MeshFilesIn(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    if (p.filename().string().starts_with(".")) continue;
    std::error_code file_ec;
    if (!it->is_regular_file(file_ec)) continue;
    if (IsMeshExtension(p.extension().string())) files.push_back(p);
  }
  if (ec) throw InputError(folder.string() + ": cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<PartSpec> PlainFolderParts(const fs::path& folder) {
  std::vector<PartSpec> specs;
  for (const fs::path& file : MeshFilesIn(folder)) {
    PartSpec spec;
    spec.id = file.stem().string();
    spec.mesh_path = file;
    specs.push_back(std::move(spec));
  }
  return specs;
}

std::vector<PartSpec> AsapParts(const fs::path& config_path, const json& config) {
  const fs::path folder = config_path.parent_path();
  const json& parts = config.contains("parts") && config["parts"].is_object() ? config["parts"] : config;
  // Meshes are found by id: <id>.<any mesh extension> beside the config.
  std::map<std::string, fs::path> by_stem;
  for (const fs::path& file : MeshFilesIn(folder)) by_stem.emplace(file.stem().string(), file);
  std::vector<PartSpec> specs;
  for (auto it = parts.begin(); it != parts.end(); ++it) {
    if (!it.value().is_object() || !it.value().contains("final_state")) continue;
    const std::string context = fmt::format("{}: part '{}'", config_path.string(), it.key());
    PartSpec spec;
    spec.id = it.key();
    const auto mesh = by_stem.find(spec.id);
    if (mesh == by_stem.end()) {
      throw InputError(fmt::format("{}: no mesh file named '{}.*' in {}", context, spec.id,
                                   folder.string()));
    }
    spec.mesh_path = mesh->second;
    spec.X_WP = PoseFromAsapState(it.value()["final_state"], context + " final_state");
    if (it.value().contains("initial_state")) {
      spec.X_WP_rest = PoseFromAsapState(it.value()["initial_state"], context + " initial_state");
    }
    specs.push_back(std::move(spec));
  }
  return specs;
}

struct ManifestInfo {
  std::string name;
  std::optional<Units> units;
  std::optional<Eigen::Vector3d> up;
};

std::vector<PartSpec> ManifestParts(const fs::path& manifest_path, const json& manifest,
                                    ManifestInfo* info) {
  const std::string file = manifest_path.string();
  if (!manifest.is_object()) throw InputError(file + ": the manifest must be a JSON object");
  if (manifest.contains("format") &&
      (!manifest["format"].is_string() || manifest["format"] != "assemble-assembly/1")) {
    throw InputError(file + ": unsupported format " + manifest["format"].dump() +
                     " (expected \"assemble-assembly/1\")");
  }
  if (manifest.contains("name")) {
    if (!manifest["name"].is_string()) throw InputError(file + ": 'name' must be a string");
    info->name = manifest["name"].get<std::string>();
  }
  if (manifest.contains("units")) {
    const json& u = manifest["units"];
    const std::optional<Units> units = u.is_string() ? geometry::ParseUnits(u.get<std::string>())
                                                     : std::nullopt;
    if (!units) throw InputError(file + ": 'units' must be one of \"m\", \"cm\", \"mm\", \"unknown\"");
    info->units = units;
  }
  if (manifest.contains("up")) {
    const Eigen::Vector3d up = internal::Vector3FromJson(manifest["up"], file + ": 'up'");
    if (up.norm() < 1e-12) throw InputError(file + ": 'up' must be non-zero");
    info->up = up.normalized();
  }
  if (!manifest.contains("parts") || !manifest["parts"].is_array()) {
    throw InputError(file + ": missing 'parts' array");
  }
  std::vector<PartSpec> specs;
  std::size_t index = 0;
  for (const json& entry : manifest["parts"]) {
    const std::string context = fmt::format("{}: parts[{}]", file, index++);
    if (!entry.is_object()) throw InputError(context + ": must be an object");
    if (!entry.contains("mesh") || !entry["mesh"].is_string()) {
      throw InputError(context + ": missing 'mesh' (a path string)");
    }
    PartSpec spec;
    fs::path mesh = entry["mesh"].get<std::string>();
    spec.mesh_path = mesh.is_absolute() ? mesh : manifest_path.parent_path() / mesh;
    if (entry.contains("id")) {
      if (!entry["id"].is_string() && !entry["id"].is_number_integer()) {
        throw InputError(context + ": 'id' must be a string");
      }
      spec.id = entry["id"].is_string() ? entry["id"].get<std::string>() : entry["id"].dump();
    } else {
      spec.id = spec.mesh_path.stem().string();
    }
    if (entry.contains("assembled_pose")) {
      spec.X_WP = internal::PoseFromJson(entry["assembled_pose"], context + " assembled_pose");
    }
    if (entry.contains("resting_pose")) {
      spec.X_WP_rest = internal::PoseFromJson(entry["resting_pose"], context + " resting_pose");
    }
    specs.push_back(std::move(spec));
  }
  return specs;
}

}  // namespace

LoadedAssembly LoadAssembly(const fs::path& path, const LoadOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string() + ": no such file or folder");

  AssemblyFormat format = AssemblyFormat::kPlainFolder;
  ManifestInfo info;
  std::vector<PartSpec> specs;
  fs::path source = path;
  fs::path described_by = path;  // the file that lists the parts, for messages
  if (fs::is_directory(path, ec)) {
    info.name = fs::absolute(path).lexically_normal().filename().string();
    if (info.name.empty()) info.name = fs::absolute(path).parent_path().filename().string();
    if (fs::exists(path / "assembly.json", ec)) {
      format = AssemblyFormat::kManifest;
      described_by = path / "assembly.json";
      specs = ManifestParts(described_by, ReadJsonFile(described_by), &info);
    } else if (fs::exists(path / "config.json", ec) &&
               IsAsapConfig(ReadJsonFile(path / "config.json"))) {
      format = AssemblyFormat::kAsapConfig;
      described_by = path / "config.json";
      specs = AsapParts(described_by, ReadJsonFile(described_by));
    } else {
      specs = PlainFolderParts(path);
      // A generated blueprint (`assemble generate`) states its units beside the meshes.
      if (fs::exists(path / "blueprint.json", ec)) {
        const fs::path file = path / "blueprint.json";
        const json blueprint = ReadJsonFile(file);
        if (blueprint.is_object() && blueprint.contains("format") && blueprint["format"].is_string() &&
            blueprint["format"] == "assemble-blueprint/1" &&
            blueprint.contains("units")) {
          const json& u = blueprint["units"];
          info.units = u.is_string() ? geometry::ParseUnits(u.get<std::string>()) : std::nullopt;
          if (!info.units) {
            throw InputError(file.string() + ": 'units' must be one of \"m\", \"cm\", \"mm\", \"unknown\"");
          }
        }
      }
      if (specs.empty()) {
        throw InputError(path.string() +
                         ": no mesh files in the folder (expected one .obj/.stl/.ply/... per "
                         "part, or an assembly.json)");
      }
    }
  } else {
    if (path.extension() != ".json") {
      throw InputError(path.string() +
                       ": not an assembly (give a folder of part meshes, an assembly.json or an "
                       "ASAP config.json)");
    }
    const json j = ReadJsonFile(path);
    info.name = path.parent_path().filename().string();
    if (IsAsapConfig(j)) {
      format = AssemblyFormat::kAsapConfig;
      specs = AsapParts(path, j);
    } else {
      format = AssemblyFormat::kManifest;
      specs = ManifestParts(path, j, &info);
    }
  }
  const std::string where = described_by.string();
  if (specs.size() < 2) {
    throw InputError(fmt::format("{}: an assembly needs at least two parts, found {}", where,
                                 specs.size()));
  }
  std::set<std::string> ids;
  for (const PartSpec& spec : specs) {
    if (spec.id.empty()) throw InputError(where + ": a part has an empty id");
    if (!ids.insert(spec.id).second) {
      throw InputError(fmt::format("{}: duplicate part id '{}' ({})", where, spec.id,
                                   spec.mesh_path.string()));
    }
  }

  // Read and clean the meshes in parallel; the first failure (in part order) is reported.
  std::vector<Part> parts(specs.size());
  std::vector<std::string> errors(specs.size());
  tbb::parallel_for(std::size_t{0}, specs.size(), [&](std::size_t i) {
    try {
      Part& part = parts[i];
      part.id = specs[i].id;
      part.mesh_path = specs[i].mesh_path;
      part.X_WP = specs[i].X_WP;
      part.X_WP_rest = specs[i].X_WP_rest;
      const geometry::TriangleMesh raw = ReadMesh(part.mesh_path, options.mesh);
      part.mesh = geometry::CleanMesh(raw, options.clean, &part.mesh_report);
      if (part.mesh.empty()) {
        throw InputError(part.mesh_path.string() + ": every face is degenerate (zero area)");
      }
      if (!(std::abs(geometry::SignedVolume(part.mesh)) > 1e-12 * std::pow(part.mesh.Diagonal(), 3))) {
        throw InputError(part.mesh_path.string() + ": the part has zero volume (a flat or "
                                                   "degenerate mesh)");
      }
    } catch (const InputError& e) {
      errors[i] = e.what();
    }
  });
  for (const std::string& error : errors) {
    if (!error.empty()) throw InputError(error);
  }
  for (const Part& part : parts) {
    for (const std::string& warning : part.mesh_report.Warnings()) {
      log::Debug("{}: {}", part.mesh_path.string(), warning);
    }
  }

  Units units = info.units.value_or(Units::kUnknown);
  if (options.units) units = *options.units;
  Eigen::Vector3d up = info.up.value_or(Eigen::Vector3d::UnitZ());
  if (options.up) up = *options.up;
  return LoadedAssembly{Assembly(info.name, std::move(parts), units, up), format, source};
}

}  // namespace assemble::io
