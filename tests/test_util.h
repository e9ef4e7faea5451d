#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "assemble/geometry/assembly.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::testing {

/// A fresh temporary folder, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

void WriteFile(const std::filesystem::path& path, const std::string& content);
std::string ReadFile(const std::filesystem::path& path);
void WriteObj(const geometry::TriangleMesh& mesh, const std::filesystem::path& path);
void WriteBinaryStl(const geometry::TriangleMesh& mesh, const std::filesystem::path& path);
void WriteAsciiStl(const geometry::TriangleMesh& mesh, const std::filesystem::path& path);

/// Folder of real assemblies (CMake cache variable ASSEMBLE_ASSEMBLIES_DIR).
std::filesystem::path AssembliesDir();
std::filesystem::path SourceDir();

/// Result of running a command: exit code and what it printed.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
/// Runs `command` through /bin/sh, capturing stdout and stderr.
CommandResult RunCommand(const std::string& command);

/// The `assemble` binary under test followed by `args`, for RunCommand.
std::string Assemble(const std::string& args);

/// Expects exit 2 and exactly one line on stderr, starting with "error: " and containing `what`.
void ExpectBadInput(const CommandResult& r, const std::string& what);

/// An assembly named `name` whose parts are given in world coordinates (identity assembled
/// poses, meshes cleaned), millimetres, up +z.
geometry::Assembly MakeWorldAssembly(
    std::vector<std::pair<std::string, geometry::TriangleMesh>> meshes,
    const std::string& name = "test");

/// An open box (floor and four walls, 40 x 40 x 20 inside, 48 x 48 outside) with an item inside
/// it and a lid over it, `hole_radius` wide open in the middle (0: none), as the parts "box",
/// "item" and "lid" in world coordinates: the item is caged until the lid goes.
std::vector<std::pair<std::string, geometry::TriangleMesh>> ItemInClosedBox(double hole_radius);

}  // namespace assemble::testing

/// Expects `statement` to throw `exception_type` whose what() contains `substring`.
#define ASSEMBLE_EXPECT_THROWS_MESSAGE(statement, exception_type, substring)               \
  do {                                                                                    \
    try {                                                                                 \
      statement;                                                                          \
      ADD_FAILURE() << "expected " #exception_type " containing '" << (substring) << "'"; \
    } catch (const exception_type& e) {                                                   \
      EXPECT_NE(std::string(e.what()).find(substring), std::string::npos)                 \
          << "message: " << e.what() << "\nexpected to contain: " << (substring);         \
    }                                                                                     \
  } while (false)
