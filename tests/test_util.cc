#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"

namespace assemble::testing {
namespace fs = std::filesystem;

TempDir::TempDir() {
  std::string pattern = (fs::temp_directory_path() / "assemble-test-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) std::abort();
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void WriteFile(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void WriteObj(const geometry::TriangleMesh& mesh, const fs::path& path) {
  std::ofstream out(path);
  out.precision(17);
  for (const Eigen::Vector3d& v : mesh.vertices) out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const Eigen::Vector3i& f : mesh.faces) {
    out << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
  }
}

void WriteBinaryStl(const geometry::TriangleMesh& mesh, const fs::path& path) {
  std::ofstream out(path, std::ios::binary);
  char header[80] = {};
  out.write(header, 80);
  const auto count = static_cast<std::uint32_t>(mesh.faces.size());
  out.write(reinterpret_cast<const char*>(&count), 4);
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    float data[12];
    const Eigen::Vector3d n = mesh.FaceNormal(i);
    for (int k = 0; k < 3; ++k) data[k] = static_cast<float>(n[k]);
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) data[3 + 3 * c + k] = static_cast<float>(mesh.vertices[mesh.faces[i][c]][k]);
    }
    out.write(reinterpret_cast<const char*>(data), sizeof(data));
    const std::uint16_t attribute = 0;
    out.write(reinterpret_cast<const char*>(&attribute), 2);
  }
}

void WriteAsciiStl(const geometry::TriangleMesh& mesh, const fs::path& path) {
  std::ofstream out(path);
  out.precision(9);
  out << "solid test\n";
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    const Eigen::Vector3d n = mesh.FaceNormal(i);
    out << " facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n  outer loop\n";
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d& v = mesh.vertices[mesh.faces[i][c]];
      out << "   vertex " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    }
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid test\n";
}

fs::path AssembliesDir() { return ASSEMBLE_ASSEMBLIES_DIR; }
fs::path SourceDir() { return ASSEMBLE_SOURCE_DIR; }

CommandResult RunCommand(const std::string& command) {
  TempDir dir;
  const std::string full = command + " >" + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int status = std::system(full.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = ReadFile(dir / "out");
  result.err = ReadFile(dir / "err");
  return result;
}

std::string Assemble(const std::string& args) { return std::string(ASSEMBLE_BINARY) + " " + args; }

void ExpectBadInput(const CommandResult& r, const std::string& what) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
}

geometry::Assembly MakeWorldAssembly(
    std::vector<std::pair<std::string, geometry::TriangleMesh>> meshes, const std::string& name) {
  std::vector<geometry::Part> parts;
  for (auto& [id, mesh] : meshes) {
    geometry::Part part;
    part.id = id;
    part.mesh = geometry::CleanMesh(mesh, {}, &part.mesh_report);
    parts.push_back(std::move(part));
  }
  return geometry::Assembly(name, std::move(parts), geometry::Units::kMillimeter,
                            Eigen::Vector3d::UnitZ());
}

std::vector<std::pair<std::string, geometry::TriangleMesh>> ItemInClosedBox(double hole_radius) {
  const auto box = [](const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
    return geometry::MakeBox(max - min)
        .Transformed(Eigen::Isometry3d(Eigen::Translation3d(0.5 * (min + max))));
  };
  geometry::TriangleMesh shell = box({-24, -24, -4}, {24, 24, 0});
  shell.Append(box({-24, -24, 0}, {-20, 24, 20}));
  shell.Append(box({20, -24, 0}, {24, 24, 20}));
  shell.Append(box({-20, -24, 0}, {20, -20, 20}));
  shell.Append(box({-20, 20, 0}, {20, 24, 20}));
  geometry::TriangleMesh lid =
      hole_radius > 0
          ? geometry::MakePlateWithHole({48, 48, 4}, hole_radius, 32)
                .Transformed(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 22.5)))
          : box({-24, -24, 20.5}, {24, 24, 24.5});
  return {{"box", shell}, {"item", box({-10, -10, 0.5}, {10, 10, 12})}, {"lid", lid}};
}

}  // namespace assemble::testing
