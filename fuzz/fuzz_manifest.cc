// Fuzzes io::LoadAssembly on a manifest: the input is written as assembly.json into a folder that
// also holds two valid tetrahedra, a.obj and b.obj, for the manifest to reference. InputError is
// the expected answer to bad input; any other exception escapes and aborts, and a crash or
// sanitizer report is a bug.
#include <cstddef>
#include <cstdint>

#include "assemble/common/error.h"
#include "assemble/io/assembly_loader.h"
#include "fuzz/fuzz_util.h"

namespace assemble::fuzz {
namespace {

constexpr const char kTetrahedronA[] =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
constexpr const char kTetrahedronB[] =
    "v 2 0 0\nv 3 0 0\nv 2 1 0\nv 2 0 1\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

void FuzzOne(const std::uint8_t* data, std::size_t size) {
  WriteFile(ScratchDir() / "assembly.json", data, size);
  io::LoadOptions options;
  options.mesh.max_triangles = 100'000;
  options.mesh.max_file_bytes = 1 << 20;
  try {
    const io::LoadedAssembly loaded = io::LoadAssembly(ScratchDir(), options);
    if (loaded.assembly.num_parts() < 2) Fail("LoadAssembly accepted fewer than two parts");
    if (loaded.format != io::AssemblyFormat::kManifest) Fail("assembly.json not read as manifest");
    if (!loaded.assembly.Bounds().sizes().allFinite()) Fail("non-finite assembly bounds");
  } catch (const InputError&) {
  }
}

}  // namespace
}  // namespace assemble::fuzz

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  using assemble::fuzz::ScratchDir;
  assemble::fuzz::WriteFile(ScratchDir() / "a.obj", assemble::fuzz::kTetrahedronA);
  assemble::fuzz::WriteFile(ScratchDir() / "b.obj", assemble::fuzz::kTetrahedronB);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  assemble::fuzz::FuzzOne(data, size);
  return 0;
}
