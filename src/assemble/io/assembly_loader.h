#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "assemble/geometry/assembly.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/io/mesh_reader.h"

namespace assemble::io {

/// Which input form an assembly came from.
enum class AssemblyFormat {
  kPlainFolder,  ///< one mesh per part, already in assembled pose; file stem = part id
  kAsapConfig,   ///< ASAP: meshes centred in their frame + config.json with initial/final states
  kManifest,     ///< our assembly.json (format "assemble-assembly/1")
};
const char* ToString(AssemblyFormat format);

struct LoadOptions {
  std::optional<geometry::Units> units;  ///< overrides what the input says
  std::optional<Eigen::Vector3d> up;     ///< overrides what the input says (default +z)
  MeshReadOptions mesh;
  geometry::CleanOptions clean;
};

struct LoadedAssembly {
  geometry::Assembly assembly;
  AssemblyFormat format;
  std::filesystem::path source;  ///< the folder or file that was loaded
};

/// Loads an assembly from a folder (plain form, or holding assembly.json or an ASAP config.json)
/// or from a .json file (manifest or ASAP config). Every mesh is read, validated and cleaned.
/// Throws InputError with a one-line message naming the file and the problem for anything that
/// makes the assembly unusable: missing or empty folder, fewer than two parts, duplicate ids,
/// unreadable or malformed meshes and JSON, non-finite or non-rigid poses, empty parts.
LoadedAssembly LoadAssembly(const std::filesystem::path& path, const LoadOptions& options = {});

/// The assembly folders of a benchmark tree laid out as `root/<source>/<assembly>/` (like
/// ../shared/assemblies), sorted. Empty when `root` is not a folder.
std::vector<std::filesystem::path> FindAssemblyFolders(const std::filesystem::path& root);

/// Parses an up axis: "+z", "-y", "x" or "0,0,1" (normalised). nullopt when malformed.
std::optional<Eigen::Vector3d> ParseUpAxis(const std::string& text);

}  // namespace assemble::io
